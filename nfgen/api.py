"""The Python API: the few entry points a notebook or a script needs.

``import nfgen`` gives these names lazily (``nfgen.__getattr__``), so the CLI's start-up
does not pay for them; each imports its layer (SymPy, the C runtime, the analyses) on
its first call. ``docs/api.md`` shows them in examples that the tests run.

The derivation is ``derive_world``, not ``derive``: ``nfgen.derive`` is the package of
the symbolic derivation, and a function of that name would be shadowed by it.
"""

from __future__ import annotations

from collections.abc import Sequence
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from nfgen.analysis.critical import CriticalAnalysis
    from nfgen.analysis.linear import LinearResult
    from nfgen.experiments.sweep import SweepResult
    from nfgen.runtime.sim import SimResult
    from nfgen.world import World

Pose = Sequence[float]


def load_world(path: str | PathLike | None = None, name: str | None = None) -> World:
    """Read and validate a world file.

    Parameters
    ----------
    path : str or path-like, optional
        A TOML world file (``docs/world-format.md``); None gives the bundled paper world.
    name : str, optional
        The world's name, the prefix of its generated C (default: from the file name).

    Returns
    -------
    World
        The validated world (frozen; ``dataclasses.replace`` makes variants).

    Raises
    ------
    nfgen.errors.WorldError
        The file is missing, malformed or out of range; the message names the key.
    """
    from nfgen.cli import load_world as _load

    return _load(None if path is None else str(path), name)


def _world(world: World | None) -> World:
    from nfgen.world import World, default_world

    if world is None:
        return default_world()
    if not isinstance(world, World):
        from nfgen.errors import ArgumentError

        raise ArgumentError(
            "world",
            f"expected a World or None, got {type(world).__name__}",
            "read a world file with nfgen.load_world(path)",
        )
    return world


def _pose(value: object, name: str, world: World | None = None) -> tuple[float, float, float]:
    """``value`` as three finite floats (ArgumentError naming ``name`` otherwise); with
    ``world``, also in its free space and clear of its boundaries, as the CLI requires."""
    import math

    import numpy as np

    from nfgen.errors import ArgumentError

    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = np.zeros(0)
    q = tuple(float(v) for v in arr) if arr.shape == (3,) else ()
    if isinstance(value, str) or len(q) != 3 or not all(math.isfinite(v) for v in q):
        raise ArgumentError(
            name, f"{value!r} is not three finite numbers"[:200], "give (x, y, theta)"
        )
    if world is not None:
        from nfgen.world import start_violation

        why = start_violation(world, q)
        if why:
            raise ArgumentError(name, f"pose {list(q)} is {why}", "start in the free space")
    return q  # type: ignore[return-value]


def _options(options: dict[str, Any]):
    """SimOptions from keyword arguments; an unknown name is an ArgumentError."""
    import dataclasses

    from nfgen.errors import ArgumentError
    from nfgen.runtime.sim import SimOptions

    known = [f.name for f in dataclasses.fields(SimOptions)]
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise ArgumentError(
            unknown[0], "not an option of the simulation", f"use one of {', '.join(known)}"
        )
    return SimOptions(**options)


def _precision(precision: str) -> str:
    from nfgen.errors import ArgumentError

    if precision not in ("double", "float"):
        raise ArgumentError("precision", f"unknown precision {precision!r}", "use double or float")
    return precision


def derive_world(world: World | None = None) -> dict[str, Any]:
    """V (eq. 4), its gradient and Hessian for a world, as SymPy expressions of the pose.

    Parameters
    ----------
    world : World, optional
        Default: the paper world.

    Returns
    -------
    dict
        ``"V"`` (sympy.Expr), ``"grad"`` (list of 3), ``"hessian"`` (3 x 3
        sympy.Matrix), in the symbols ``"pose"`` = (x, y, theta); the world's numbers are
        substituted (floats, as the generated code holds them).
    """
    import sympy as sp

    from nfgen.derive.reference import reference_expressions
    from nfgen.derive.symbols import POSE, ParamLayout

    w = _world(world)
    layout = ParamLayout.of(w)  # circles, or the world's shapes (issue #11)
    subs = layout.substitution(w)
    expr = {k: e.xreplace(subs) for k, e in reference_expressions(layout).items()}
    return {
        "V": expr["V"],
        "grad": [expr[f"grad_{i}"] for i in range(3)],
        "hessian": sp.Matrix(3, 3, lambda i, j: expr[f"hess_{i}{j}"]),
        "pose": tuple(POSE),
    }


def generate(
    world: World | None = None, out: str | PathLike | None = None, casadi: bool = True
) -> dict[str, str | bytes]:
    """Generate the world's bundle: C (double, float), CasADi functions, ``manifest.json``.

    Parameters
    ----------
    world : World, optional
        Default: the paper world.
    out : str or path-like, optional
        Directory to write the bundle into, atomically (all files or none), as
        ``nfgen generate --out`` does; None writes nothing.
    casadi : bool, optional
        Include the CasADi functions (default True; they take a few seconds).

    Returns
    -------
    dict
        File name -> content (text, or bytes for the serialized CasADi functions).
    """
    from nfgen import blockcache
    from nfgen.derive.codegen.bundle import generate_files
    from nfgen.fsio import replace_directory

    printed = {p: blockcache.printed_blocks(p) for p in ("double", "float")}
    files = generate_files(_world(world), with_casadi=casadi, printed=printed)
    if out is not None:
        replace_directory(Path(out), files)
    return files


def evaluate(world: World | None, pose: Pose, backend: str = "sympy") -> dict[str, Any]:
    """V, grad V and H(V) at one pose, through one backend.

    Parameters
    ----------
    world : World or None
        None: the paper world.
    pose : sequence of 3 floats
        x [m], y [m], theta [rad], in the free space.
    backend : {"sympy", "c", "c-float", "casadi"}
        ``"sympy"``: the 50-digit mpmath reference; ``"c"``/``"c-float"``: the generated
        C (from the world's bundle); ``"casadi"``: the CasADi functions.

    Returns
    -------
    dict
        ``"V"``, ``"grad"`` (3), ``"hessian"`` (3 x 3), ``"grad_norm"``, ``"u_new"``,
        ``"u_ref"`` (the controls [v, omega] of eqs. (7)-(10) and (31)) as floats from
        every backend; sympy adds ``"dps"`` and ``"digits"`` (the same values as decimal
        strings of that many digits).

    Raises
    ------
    nfgen.errors.ArgumentError
        ``pose`` not three finite numbers or outside the free space, an unknown backend,
        ``world`` not a World.
    """
    from nfgen.commands.evaluate import BACKENDS, evaluate_backend
    from nfgen.errors import ArgumentError

    if backend not in BACKENDS:
        raise ArgumentError("backend", f"unknown backend {backend!r}", f"use one of {BACKENDS}")
    return evaluate_backend(_world(world), _pose(pose, "pose"), backend)


def critical_points(world: World | None = None, regions: bool = True) -> CriticalAnalysis:
    """All critical points of V in the free space, classified and certified complete.

    Parameters
    ----------
    world : World, optional
        Default: the paper world.
    regions : bool, optional
        Also measure each saddle's detection region {||grad V|| < eps_s} (Sec. 5.1).

    Returns
    -------
    CriticalAnalysis
        ``.points`` (sorted by V, the goal first; each with ``.q``, ``.kind``, ``.V``),
        ``.morse`` (the Poincare-Hopf count), ``.certification``, ``.passed``.
    """
    from nfgen.analysis.critical import analyse_critical_points

    return analyse_critical_points(_world(world), regions=regions)


def linearize(
    world: World | None = None,
    at: Pose | str = "goal",
    algorithm: str = "new",
    epsilon: float = 1e-3,
) -> LinearResult:
    """A(q0) of the closed loop at an equilibrium, its eigenvalues and prefactor.

    Parameters
    ----------
    world : World, optional
        Default: the paper world.
    at : sequence of 3 floats or "goal"
        The equilibrium q0 (B^T grad V = 0 there), e.g. a saddle from
        :func:`critical_points`.
    algorithm : {"new", "reference"}
        The paper's new control law (7)-(10) or the reference one (31).
    epsilon : float
        Smoothing of eq. (15).

    Returns
    -------
    LinearResult
        ``.A``, ``.eigenvalues``, ``.prefactor``, ``.time_constants``, ``.fd_error``.

    Raises
    ------
    nfgen.errors.ArgumentError
        q0 is not an equilibrium.
    """
    import math

    from nfgen.analysis.linear import linearize as _linearize
    from nfgen.errors import ArgumentError

    w = _world(world)
    if algorithm not in ("new", "reference"):
        raise ArgumentError(
            "algorithm", f"unknown algorithm {algorithm!r}", "use 'new' or 'reference'"
        )
    if not (isinstance(epsilon, int | float) and math.isfinite(epsilon) and epsilon > 0):
        raise ArgumentError("epsilon", f"{epsilon!r} is not a positive number", "e.g. 1e-3")
    if isinstance(at, str) and at != "goal":
        raise ArgumentError(
            "q0", f"{at!r} is neither 'goal' nor a pose", "give 'goal' or (x, y, theta)"
        )
    q0 = w.goal if isinstance(at, str) else _pose(at, "q0")
    return _linearize(w, q0, algorithm, epsilon)


def simulate(
    world: World | None,
    start: Pose,
    bundle: str | PathLike | None = None,
    precision: str = "double",
    **options: Any,
) -> SimResult:
    """The closed loop from ``start`` through the generated C controller (all in C).

    Parameters
    ----------
    world : World or None
        None: the paper world.
    start : sequence of 3 floats
        Start pose x [m], y [m], theta [rad], in the free space.
    bundle : str or path-like, optional
        A directory written by :func:`generate` / ``nfgen generate`` whose C is run
        (its manifest's hashes are checked); default: the world's cached bundle.
    precision : {"double", "float"}
        The generated code's precision.
    **options
        Fields of :class:`nfgen.runtime.sim.SimOptions`: ``algorithm``, ``duration``
        [s], ``rate`` [Hz], ``saddle_detection``, ``eps_s``, ``noise_sigma``, ``seed``...

    Returns
    -------
    SimResult
        ``.log`` (arrays over time: ``t``, ``x``, ``y``, ``theta``, ``V``, ...) and
        ``.summary()`` (``converged``, ``t_converge`` [s], ``min_clearance`` [m], ...).
    """
    from nfgen.runtime.sim import simulator

    w = _world(world)
    q, opts = _pose(start, "start", w), _options(options)
    sim = simulator(w, _precision(precision), None if bundle is None else Path(bundle))
    return sim.run(q, opts)


def sweep(
    world: World | None = None,
    starts: Sequence[Pose] | None = None,
    grid: tuple[int, int] | tuple[int, int, int] | None = None,
    random: int | None = None,
    seed: int = 0,
    workers: int | None = None,
    **options: Any,
) -> SweepResult:
    """Convergence times of the closed loop from many start poses, in parallel.

    Parameters
    ----------
    world : World, optional
        Default: the paper world.
    starts : sequence of poses, optional
        The start poses; or give ``grid`` or ``random``.
    grid : (nx, ny) or (nx, ny, nth), optional
        Starts at the free cells of a regular grid over the workspace, nth headings each.
    random : int, optional
        That many starts uniform in the free space (reproducible from ``seed``).
    seed : int
        Seed of the random starts.
    workers : int, optional
        Local worker processes (default: all cores; 1 runs in this process).
    **options
        Fields of :class:`nfgen.runtime.sim.SimOptions` (``duration``, ``algorithm``...).

    Returns
    -------
    SweepResult
        ``.poses`` (one outcome per start), ``.converged_fraction``, ``.summary()``.
    """
    from nfgen.errors import ArgumentError
    from nfgen.experiments.starts import grid_starts, random_starts
    from nfgen.experiments.sweep import run_sweep

    w = _world(world)
    opts = _options(options)
    given = [
        k for k, v in (("starts", starts), ("grid", grid), ("random", random)) if v is not None
    ]
    if len(given) != 1:
        raise ArgumentError(
            "starts, grid, random", f"{len(given)} of them given", "give exactly one"
        )
    if grid is not None:
        g = tuple(grid) if isinstance(grid, Sequence) else ()
        if len(g) not in (2, 3) or not all(isinstance(n, int) and n >= 1 for n in g):
            raise ArgumentError(
                "grid", f"{grid!r} is not (nx, ny) or (nx, ny, nth)", "e.g. (20, 20)"
            )
        starts = grid_starts(w, *g)
    elif random is not None:
        starts = random_starts(w, random, seed)
    return run_sweep(w, starts, opts, workers=workers)


__all__ = [
    "critical_points",
    "derive_world",
    "evaluate",
    "generate",
    "linearize",
    "load_world",
    "simulate",
    "sweep",
]
