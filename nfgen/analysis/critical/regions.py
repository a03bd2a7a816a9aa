"""Saddle detection regions {||grad V|| < eps_s} (Sec. 5.1), measured on a lattice with
the generated C code (shaped worlds, #11: the float64 factor terms, :mod:`.plane`)."""

from __future__ import annotations

import ctypes
import math
from collections.abc import Callable, Sequence
from functools import lru_cache
from importlib import resources

import numpy as np
from scipy import ndimage

from nfgen.analysis.critical.results import CriticalPoint, DetectionRegion
from nfgen.world import World

#: C of the batch evaluator (package data, compiled with the world's generated source).
_BATCH_SOURCE = "c/critical_batch.c"


@lru_cache(maxsize=8)
def _batch_evaluator(world: World) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """Vectorised ||grad V|| and the (x, y) Hessian block through the generated C code
    (shaped worlds: :func:`.plane.plane_evaluator`, the same functions in float64)."""
    from nfgen.world.shapes import is_circle_world

    if not is_circle_world(world):
        from nfgen.analysis.critical.plane import plane_evaluator

        return plane_evaluator(world)
    from nfgen.runtime.bindings import NfLibrary

    src = resources.files("nfgen.analysis").joinpath(_BATCH_SOURCE).read_text()
    lib = NfLibrary(world, "double", extra_sources=(("nfgen_critical_batch.c", src),))
    fn = getattr(lib.lib, lib.names.prefix + "critical_batch")
    dptr = ctypes.POINTER(ctypes.c_double)
    fn.argtypes = [
        ctypes.POINTER(lib.Params),
        ctypes.c_int,
        dptr,
        dptr,
        ctypes.POINTER(ctypes.c_int),
    ]
    fn.restype = ctypes.c_int
    params = lib.params()

    def run(poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        poses = np.ascontiguousarray(poses, dtype=np.float64)
        n = poses.shape[0]
        out = np.empty((n, 4))
        codes = np.empty(n, dtype=np.intc)
        fn(
            ctypes.byref(params),
            n,
            poses.ctypes.data_as(dptr),
            out.ctypes.data_as(dptr),
            codes.ctypes.data_as(ctypes.POINTER(ctypes.c_int)),
        )
        return codes, out

    return run


def _open_free_space(world: World, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    from nfgen.world.shapes import is_circle_world

    if not is_circle_world(world):
        from nfgen.analysis.critical.logform import Factors
        from nfgen.analysis.critical.system import _Geometry

        return Factors.of(_Geometry.of(world)).free(x, y)
    ws = world.workspace
    ok = (x - ws.center[0]) ** 2 + (y - ws.center[1]) ** 2 < ws.radius**2
    for o in world.obstacles:
        ok &= (x - o.center[0]) ** 2 + (y - o.center[1]) ** 2 > o.rho**2
    return ok


def free_space_area(world: World) -> float:
    """Area of the free space [m^2] (the obstacles are disjoint and inside)."""
    from nfgen.world.shapes import is_circle_world

    if not is_circle_world(world):
        from nfgen.analysis.critical.plane import shape_area

        return shape_area(world.workspace) - sum(shape_area(o) for o in world.obstacles)
    return math.pi * (world.workspace.radius**2 - sum(o.rho**2 for o in world.obstacles))


def _region_on_lattice(
    world: World,
    evaluate: Callable,
    q: tuple[float, float, float],
    eps: float,
    box: tuple,
    n: int,
) -> tuple[np.ndarray, ...]:
    """Lattice over ``box``; returns (xs, ys, component mask, negative-curvature mask,
    outside-the-free-space mask, ||grad V|| with +inf outside the free space); arrays are
    indexed [y, x]. Points outside the open free space never count (the generated code may
    return a value there)."""
    xs = np.linspace(box[0], box[1], n)
    ys = np.linspace(box[2], box[3], n)
    gx, gy = np.meshgrid(xs, ys)  # rows: y, columns: x
    poses = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, q[2])])
    codes, out = evaluate(poses)
    free = (codes == 0) & _open_free_space(world, poses[:, 0], poses[:, 1])
    inside = (free & (out[:, 0] < eps)).reshape(n, n)
    hxx, hxy, hyy = out[:, 1], out[:, 2], out[:, 3]
    neg = ((hxx * hyy - hxy * hxy < 0) | (hxx + hyy < 0)).reshape(n, n)
    labels, _ = ndimage.label(inside)
    i = int(np.argmin(np.abs(ys - q[1])))
    j = int(np.argmin(np.abs(xs - q[0])))
    comp = labels == labels[i, j] if labels[i, j] else np.zeros_like(inside)
    grad = np.where(free, out[:, 0], np.inf).reshape(n, n)
    return xs, ys, comp, neg, (~free).reshape(n, n), grad


def _touches_edge(comp: np.ndarray) -> bool:
    return bool(comp[0].any() or comp[-1].any() or comp[:, 0].any() or comp[:, -1].any())


def detection_region(
    world: World,
    point: CriticalPoint,
    eps_s: float,
    lattice: int = 401,
    others: Sequence[CriticalPoint] = (),
) -> DetectionRegion:
    """Size of {||grad V|| < eps_s} around a saddle (Sec. 5.1).

    Parameters
    ----------
    world
        The world.
    point
        The saddle (refined).
    eps_s
        Detection threshold on ||grad V||.
    lattice
        Lattice points per side of the final window.
    others
        The other critical points: reported if they lie in the same region.

    Returns
    -------
    DetectionRegion
        Linearised semi-axes eps_s / |lambda_i| and the measured area and extent of the
        connected component around the saddle in the plane theta = g_theta. The window
        starts at a few linearised semi-axes, doubles until the component no longer touches
        its edge, then is fitted to the component and sampled with ``lattice`` points
        per side; the area is the count of lattice points in the component times the cell
        area, bracketed by the cells with all / any corners in it.
    """
    evaluate = _batch_evaluator(world)
    lam = point.hessian_eigenvalues
    semi = tuple(eps_s / abs(v) for v in lam)
    q = point.q
    l1, l2 = point.xy_eigenvalues
    r0 = world.workspace.radius
    # The region lies in the free space: a window centred on the saddle never needs a
    # half-width beyond the workspace's diameter, whatever the linearisation says.
    half = min(3.0 * eps_s / min(abs(l1), abs(l2)), 2.0 * r0)
    bounded = False
    for _ in range(16):  # coarse pass: grow the window until the component is inside it
        box = (q[0] - half, q[0] + half, q[1] - half, q[1] + half)
        xs, ys, comp, *_ = _region_on_lattice(world, evaluate, q, eps_s, box, 129)
        if not _touches_edge(comp):
            bounded = True
            break
        if half >= 2.0 * r0:
            break
        half = min(2.0 * half, 2.0 * r0)
    rows, cols = np.nonzero(comp.any(axis=1))[0], np.nonzero(comp.any(axis=0))[0]
    step = xs[1] - xs[0]
    if rows.size:  # fit the window to the component, with two coarse cells to spare
        box = (xs[cols[0]], xs[cols[-1]], ys[rows[0]], ys[rows[-1]])
    else:  # the saddle's own lattice point is not in it: a region below the coarse step
        box = (q[0], q[0], q[1], q[1])
    side = min(max(box[1] - box[0], box[3] - box[2]) + 4.0 * step, 4.0 * r0)  # square cells
    mx, my = 0.5 * (box[0] + box[1]), 0.5 * (box[2] + box[3])
    for _ in range(8):  # fine pass; grow if the fine lattice shows more than the coarse
        box = (mx - side / 2, mx + side / 2, my - side / 2, my + side / 2)
        xs, ys, comp, neg, outside, grad = _region_on_lattice(
            world, evaluate, q, eps_s, box, lattice
        )
        if not bounded or not _touches_edge(comp) or side >= 4.0 * r0:
            break
        side = min(1.5 * side, 4.0 * r0)
    step = float(xs[1] - xs[0])
    cell = step * float(ys[1] - ys[0])
    corners = np.stack([comp[:-1, :-1], comp[1:, :-1], comp[:-1, 1:], comp[1:, 1:]])
    lower = float(corners.all(axis=0).sum()) * cell
    upper = float(corners.any(axis=0).sum()) * cell
    rows, cols = np.nonzero(comp.any(axis=1))[0], np.nonzero(comp.any(axis=0))[0]
    if rows.size:  # the cells of the lattice points, as in the area count
        hx, hy = 0.5 * step, 0.5 * float(ys[1] - ys[0])
        bbox = (
            float(xs[cols[0]]) - hx,
            float(xs[cols[-1]]) + hx,
            float(ys[rows[0]]) - hy,
            float(ys[rows[-1]]) + hy,
        )
    else:
        bbox = (q[0], q[0], q[1], q[1])
    shared = []
    for o in others:
        if o is point or not (xs[0] <= o.q[0] <= xs[-1] and ys[0] <= o.q[1] <= ys[-1]):
            continue
        if comp[int(np.argmin(np.abs(ys - o.q[1]))), int(np.argmin(np.abs(xs - o.q[0])))]:
            shared.append(o.q)
    # Lattice points next to the region that are outside the free space: it reaches a
    # boundary (where V -> 1 is flat only far from the goal, e.g. the workspace edge).
    reaches = bool((ndimage.binary_dilation(comp) & outside).any())
    area = float(comp.sum()) * cell
    free = free_space_area(world)
    linearised = math.pi * eps_s**2 / abs(l1 * l2)
    suggested = hint = None
    if reaches or area / free > MAX_REGION_FRACTION:
        ij = (int(np.argmin(np.abs(ys - q[1]))), int(np.argmin(np.abs(xs - q[0]))))
        suggested = suggest_eps_s(grad, outside, ij, cell, free, eps_s, l1 * l2)
        hint = beta_scale_hint(world)
    return DetectionRegion(
        eps_s=eps_s,
        semi_axes=semi,
        axes=point.hessian_eigenvectors,
        area=area,
        area_bounds=(lower, upper),
        area_negative_curvature=float((comp & neg).sum()) * cell,
        bbox=bbox,
        extent=(bbox[1] - bbox[0], bbox[3] - bbox[2]),
        # A linearisation larger than the free space says nothing: not reported.
        linearised_area=linearised if linearised <= free else None,
        lattice_step=step,
        lattice_points=int(comp.size),
        bounded=bounded and not _touches_edge(comp),
        shared_with=tuple(shared),
        reaches_boundary=reaches,
        free_space_fraction=area / free,
        suggested_eps_s=None if suggested is None else _round_down(suggested),
        warning=region_warning(area / free, reaches, eps_s, suggested, hint),
    )


#: A detection region larger than this share of the free space gets a warning.
MAX_REGION_FRACTION = 0.02
#: A suggested eps_s aims at a region of this share of the free space.
TARGET_REGION_FRACTION = 0.01


def _small_enough(grad, outside, ij, eps, limit_cells) -> tuple[bool, int] | None:
    """Whether {||grad V|| < eps} around lattice point ij has at most limit_cells points
    and no neighbour outside the free space, and its size; None if ij is not in it."""
    labels, _ = ndimage.label(grad < eps)
    if not labels[ij]:
        return None
    comp = labels == labels[ij]
    size = int(comp.sum())
    return size <= limit_cells and not (ndimage.binary_dilation(comp) & outside).any(), size


def suggest_eps_s(grad, outside, ij, cell, free, eps_s, curvature) -> float | None:
    """The largest eps <= eps_s (to 0.1 %) whose region around the saddle (lattice point
    ij) covers at most TARGET_REGION_FRACTION of the free space and reaches no boundary,
    bisected on the lattice of ||grad V|| the region at eps_s was measured on (a smaller
    eps gives a subset of it). Where the region is so small that the lattice barely
    resolves it, at most the linearised value (pi eps^2 / |lambda_1 lambda_2| = TARGET
    free: the linear regime). None where even the saddle's own lattice cell is too large
    a region: V is flat around the saddle and no eps_s helps.

    A guess from the linearisation alone fails where it matters: in a flat world (V ~ 1
    far from the goal, Hessian eigenvalues ~1e-6 at the saddles) the region at eps_s / 8
    still covered 58 % of the free space (docs/validity.md)."""
    limit = TARGET_REGION_FRACTION * free / cell
    lo, hi = float(grad[ij]), eps_s
    first = _small_enough(grad, outside, ij, lo * (1.0 + 1e-12) + 1e-300, limit)
    if first is None or not first[0]:
        return None
    size = first[1]
    for _ in range(80):  # geometric bisection; halving where lo = 0
        if hi <= lo * 1.001:
            break
        mid = math.sqrt(lo * hi) if lo > 0.0 else hi / 2.0
        got = _small_enough(grad, outside, ij, mid, limit)
        if got is not None and got[0]:
            lo, size = mid, got[1]
        else:
            hi = mid
    if size < 100:  # a handful of lattice points: the linearisation is the better guide
        lo = min(lo, math.sqrt(TARGET_REGION_FRACTION * free * abs(curvature) / math.pi))
    return lo


def _round_down(v: float) -> float:
    """v rounded down to two significant digits (a suggestion must not overshoot)."""
    e = 10.0 ** (math.floor(math.log10(v)) - 1)
    return math.floor(v / e * (1.0 + 1e-12)) * e


@lru_cache(maxsize=8)
def beta_scale_hint(world: World) -> str | None:
    """What ``beta_scale = "auto"`` would change, where the world does not use it and it
    gives V authority over clearly more of the free space (nfgen.world.beta_auto): a
    flat V is what makes detection regions large, and c does not move the saddles."""
    from nfgen.beta_scale import AUTO, log_beta_scale_of, resolve_log_beta_scale
    from nfgen.world.beta_auto import FLOOR, authority

    if world.gains.beta_scale == AUTO:
        return None
    now = authority(world, log_beta_scale_of(world))
    auto = authority(world, resolve_log_beta_scale(world))
    if auto < now + 0.05:
        return None
    return (
        f'set [gains] beta_scale = "auto" (||grad V|| >= {FLOOR:g}/R on {100 * auto:.0f} % '
        f"of the free space with it, {100 * now:.0f} % now)"
    )


def region_warning(
    fraction: float,
    reaches: bool,
    eps_s: float,
    suggested: float | None = None,
    beta_hint: str | None = None,
) -> str | None:
    """What to change when a detection region is not a small neighbourhood of its saddle:
    ``suggested`` (:func:`suggest_eps_s`, measured) and ``beta_hint``
    (:func:`beta_scale_hint`). Not "raise kappa": a larger kappa flattens V far from the
    goal and the regions grow (docs/validity.md, "The margin")."""
    if not reaches and fraction <= MAX_REGION_FRACTION:
        return None
    what = []
    if fraction > MAX_REGION_FRACTION:
        what.append(f"covers {100 * fraction:.3g} % of the free space")
    if reaches:
        what.append("reaches a free-space boundary")
    # The beta scale first: it removes the cause (a flat V) where it applies; an eps_s
    # that small would need |grad V| resolved far below the float build's accuracy.
    fixes = [] if beta_hint is None else [beta_hint]
    if suggested is not None:
        fixes.append(
            f"lower [saddle].eps_s (now {eps_s:g}; at {_round_down(suggested):.2g} the region "
            f"covers at most {100 * TARGET_REGION_FRACTION:g} % and reaches no boundary)"
        )
    if not fixes:
        return (
            f"detection region {' and '.join(what)}: V is flat around the saddle, and no "
            "eps_s makes the region a small neighbourhood of it; move the obstacles or the "
            "goal, or use a smaller kappa if it stays certified (nfgen tune-kappa)"
        )
    return (
        f"detection region {' and '.join(what)}: the escape switches on where V is merely "
        f"flat, not near the saddle; {'; or '.join(fixes)}"
    )
