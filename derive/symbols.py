"""The symbols of the derivation and the layout of the runtime parameters.

Pose, goal, gains and obstacle geometry are SymPy symbols, so that generated code takes
them as runtime parameters. :class:`ParamLayout` fixes the order in which a world's
numbers fill a flat parameter vector (the CasADi input, the mpmath reference and the
manifest all use it).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from nfgen.beta_scale import log_beta_scale_of
from nfgen.world import GAIN_NAMES, World

x, y, theta = sp.symbols("x y theta", real=True)
POSE = (x, y, theta)

gx, gy, gtheta = sp.symbols("g_x g_y g_theta", real=True)
GOAL = (gx, gy, gtheta)

kappa, k_w, a, b_bar, eps_g, eps_e, eps_f = sp.symbols(
    "kappa k_w a b_bar epsilon_g epsilon_e epsilon_f", positive=True
)
GAINS = (kappa, k_w, a, b_bar, eps_g, eps_e, eps_f)
#: ln c of the beta scale (issue #16): V = C (C^kappa + c beta)^(-1/kappa). A runtime
#: parameter like the gains; its logarithm, so that any c > 0 (1e-300 for hundreds of
#: obstacles) is representable in single precision too, and c = 1 is an exact 0.
log_beta_scale = sp.Symbol("lambda_beta", real=True)

# Workspace boundary (obstacle 0 of the paper): centre p_0 and radius rho_0.
p0x, p0y = sp.symbols("p_0x p_0y", real=True)
rho0 = sp.Symbol("rho_0", positive=True)
WORKSPACE = (p0x, p0y, rho0)

# A generic obstacle, for per-obstacle kernels that generated loops apply to arrays.
px, py = sp.symbols("p_x p_y", real=True)
rho = sp.Symbol("rho", positive=True)
OBSTACLE = (px, py, rho)


#: A generic shape (ellipse, box; the box workspace): centre, (cos, sin) of its angle and
#: its half-axes with the margin added, SHAPES.md section 2.
qx, qy, qc, qs = sp.symbols("q_x q_y q_c q_s", real=True)
qa, qb = sp.symbols("q_a q_b", positive=True)
SHAPE = (qx, qy, qc, qs, qa, qb)
#: The box workspace's rotation and half-sizes (its centre is p_0x, p_0y).
wc, ws_ = sp.symbols("w_c w_s", real=True)
wa, wb = sp.symbols("w_a w_b", positive=True)
WORKSPACE_BOX = (p0x, p0y, wc, ws_, wa, wb)

#: Parameter count of one obstacle of each kind key ("circle", "ellipse", "box<p>",
#: "polynomial<D>") and of the workspace ("circle", "box<p>").


def kind_key(shape) -> str:
    """The structural kind of an obstacle or workspace: circle, ellipse, box<p>, polynomial<D>."""
    kind = shape.kind
    if kind == "box":
        return f"box{shape.exponent}"
    if kind == "polynomial":
        return f"polynomial{shape.degree}"
    return kind


def key_degree(key: str) -> int:
    """p of box<p>, D of polynomial<D> (1 for an ellipse)."""
    if key == "ellipse":
        return 1
    return int(key.lstrip("abcdefghijklmnopqrstuvwxyz"))


def coefficient_symbols(i: int, degree: int) -> tuple[sp.Symbol, ...]:
    """The coefficients of obstacle ``i``'s polynomial (or a generic one, i = 0)."""
    from nfgen.derive.nf import monomials

    tag = f"{i}_" if i else ""
    return tuple(sp.Symbol(f"c_{tag}{a}_{b}", real=True) for a, b in monomials(degree))


def shape_symbols(i: int, key: str) -> tuple[sp.Symbol, ...]:
    """The runtime parameters of obstacle ``i`` (1-based) of kind ``key``."""
    if key == "circle":
        return obstacle_symbols(i)
    if key.startswith("polynomial"):
        return coefficient_symbols(i, key_degree(key))
    return (
        sp.Symbol(f"q_{i}x", real=True),
        sp.Symbol(f"q_{i}y", real=True),
        sp.Symbol(f"q_{i}c", real=True),
        sp.Symbol(f"q_{i}s", real=True),
        sp.Symbol(f"q_{i}a", positive=True),
        sp.Symbol(f"q_{i}b", positive=True),
    )


def shape_values(shape, degree: int | None = None) -> tuple[float, ...]:
    """The canonical runtime numbers of an obstacle or workspace (SHAPES.md section 2).

    A polynomial's coefficients in :func:`nf.monomials` order, zero-padded to ``degree``.
    """
    kind = shape.kind
    if kind == "circle":
        return (*shape.center, shape.rho if hasattr(shape, "rho") else shape.radius)
    if kind == "polynomial":
        from nfgen.derive.nf import monomials

        coef = {(i, j): 0.0 for i, j in monomials(degree or shape.degree)}
        for i, j, c in shape.terms:
            coef[(i, j)] += c
        return tuple(coef.values())
    return (*shape.center, *shape.rotation, *shape.axes)


def polynomial_parameters(degree: int) -> tuple[sp.Symbol, ...]:
    """The runtime parameters of a generic polynomial obstacle of ``degree`` in generated
    code: its centre (q_x, q_y) and the centred coefficients c'_ij of d_x^i d_y^j,
    d = r - centre, in :func:`nf.monomials` order (:func:`runtime_values`)."""
    return (qx, qy, *coefficient_symbols(0, degree))


def runtime_values(shape, degree: int | None = None) -> tuple[float, ...]:
    """The numbers generated code (C, CasADi) holds for an obstacle or workspace: those of
    :func:`shape_values`, but a polynomial as its centre and centred coefficients
    (``Polynomial.centred``, zero-padded to ``degree``), not the absolute ones."""
    if shape.kind != "polynomial":
        return shape_values(shape)
    from nfgen.derive.nf import monomials

    coef = {(i, j): 0.0 for i, j in monomials(degree or shape.degree)}
    for i, j, c in shape.centred:
        coef[(i, j)] += c
    return (*shape.center, *coef.values())


def obstacle_symbols(i: int) -> tuple[sp.Symbol, sp.Symbol, sp.Symbol]:
    """Centre and inflated radius of obstacle ``i`` (1-based, as in the paper)."""
    return (
        sp.Symbol(f"p_{i}x", real=True),
        sp.Symbol(f"p_{i}y", real=True),
        sp.Symbol(f"rho_{i}", positive=True),
    )


@dataclass(frozen=True)
class ParamLayout:
    """Order of the runtime parameters for a world with ``n`` obstacles.

    Layout: goal (3), workspace centre (2) and radius (1), then per obstacle centre x,
    centre y and inflated radius (3 n), then the seven gains and ln c of the beta scale.
    """

    n: int
    #: Kind key of each obstacle in file order (:func:`kind_key`); () = n circles.
    kinds: tuple[str, ...] = ()
    workspace: str = "circle"

    @classmethod
    def of(cls, world: World) -> ParamLayout:
        kinds = tuple(kind_key(o) for o in world.obstacles)
        if all(k == "circle" for k in kinds) and world.workspace.kind == "circle":
            return cls(world.n_obstacles)
        return cls(world.n_obstacles, kinds, kind_key(world.workspace))

    @property
    def obstacle_kinds(self) -> tuple[str, ...]:
        return self.kinds or ("circle",) * self.n

    @property
    def symbols(self) -> tuple[sp.Symbol, ...]:
        obs = tuple(
            s for i, k in enumerate(self.obstacle_kinds, start=1) for s in shape_symbols(i, k)
        )
        ws = WORKSPACE if self.workspace == "circle" else WORKSPACE_BOX
        return (*GOAL, *ws, *obs, *GAINS, log_beta_scale)

    def values(self, world: World) -> tuple[float, ...]:
        """The world's numbers in layout order (floats, exactly as generated code holds them)."""
        ws = shape_values(world.workspace)
        obs = tuple(v for o in world.obstacles for v in shape_values(o))
        g = world.gains
        gains = tuple(getattr(g, name) for name in GAIN_NAMES)
        return (*world.goal, *ws, *obs, *gains, log_beta_scale_of(world))

    def substitution(self, world: World) -> dict[sp.Symbol, float]:
        return dict(zip(self.symbols, self.values(world), strict=True))
