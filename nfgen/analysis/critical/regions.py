"""Saddle detection regions {||grad V|| < eps_s} (Sec. 5.1), measured on a lattice with
the world's generated C code (every shape, #11); saddles in one region share its lattice;
the advice for a large one is :mod:`.region_advice`."""

from __future__ import annotations

import ctypes
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import numpy as np
from scipy import ndimage

from nfgen.analysis.critical.region_advice import (
    MAX_REGION_FRACTION,
    beta_scale_hint,
    region_warning,
    round_down,
    suggest_eps_s,
)
from nfgen.analysis.critical.results import CriticalPoint, DetectionRegion
from nfgen.world import World
from nfgen.world.shapes import in_free_space

#: C of the batch evaluator (package data, compiled with the world's generated source).
_BATCH_SOURCE = "c/critical_batch.c"


@lru_cache(maxsize=8)
def _batch_evaluator(world: World) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """Vectorised ||grad V|| and the (x, y) Hessian block through the world's generated C
    code (every shape: issue #11). tests/plane_oracle.py computes the same from the factor
    terms in float64, an independent check; as the evaluator here it was 36 times slower
    (10.3 s against 0.28 s for 401^2 points of a 48-shape world)."""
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
    free = (codes == 0) & in_free_space(world, poses[:, 0], poses[:, 1])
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


@dataclass(frozen=True)
class _Lattice:
    """The fine lattice a region was measured on (arrays indexed [y, x])."""

    eps_s: float
    points: int
    xs: np.ndarray
    ys: np.ndarray
    comp: np.ndarray
    neg: np.ndarray
    outside: np.ndarray
    grad: np.ndarray
    bounded: bool

    def index(self, q) -> tuple[int, int] | None:
        """The lattice point nearest q, if q lies in the window."""
        if not (self.xs[0] <= q[0] <= self.xs[-1] and self.ys[0] <= q[1] <= self.ys[-1]):
            return None
        return int(np.argmin(np.abs(self.ys - q[1]))), int(np.argmin(np.abs(self.xs - q[0])))


def _measure(world: World, point: CriticalPoint, eps_s: float, lattice: int) -> _Lattice:
    """The window fitted to the saddle's component and its fine lattice (detection_region)."""
    evaluate = _batch_evaluator(world)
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
    return _Lattice(eps_s, lattice, xs, ys, comp, neg, outside, grad, bounded)


def detection_region(
    world: World,
    point: CriticalPoint,
    eps_s: float,
    lattice: int = 401,
    others: Sequence[CriticalPoint] = (),
    measured: list | None = None,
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
    measured
        Lattices of earlier calls for the same world (filled here): a saddle whose lattice
        point lies in a component measured already at the same eps_s shares that region,
        and its lattice (in a flat world dozens of saddles share one region: a 48-shape
        world spent 744 s measuring it once per saddle).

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
    q = point.q
    l1, l2 = point.xy_eigenvalues
    lat = None
    for m in measured or ():
        ij = m.index(q) if (m.eps_s, m.points) == (eps_s, lattice) else None
        if ij is not None and m.comp[ij]:
            lat = m
            break
    if lat is None:
        lat = _measure(world, point, eps_s, lattice)
        if measured is not None:
            measured.append(lat)
    xs, ys, comp, neg, outside, grad = lat.xs, lat.ys, lat.comp, lat.neg, lat.outside, lat.grad
    semi = tuple(eps_s / abs(v) for v in point.hessian_eigenvalues)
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
        ij = None if o is point else lat.index(o.q)
        if ij is not None and comp[ij]:
            shared.append(o.q)
    # Lattice points next to the region that are outside the free space: it reaches a
    # boundary (where V -> 1 is flat only far from the goal, e.g. the workspace edge).
    reaches = bool((ndimage.binary_dilation(comp) & outside).any())
    area = float(comp.sum()) * cell
    free = free_space_area(world)
    linearised = math.pi * eps_s**2 / abs(l1 * l2)
    suggested = hint = None
    if reaches or area / free > MAX_REGION_FRACTION:
        ij = lat.index(q)  # the window always holds the saddle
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
        bounded=lat.bounded and not _touches_edge(comp),
        shared_with=tuple(shared),
        reaches_boundary=reaches,
        free_space_fraction=area / free,
        suggested_eps_s=None if suggested is None else round_down(suggested),
        warning=region_warning(area / free, reaches, eps_s, suggested, hint),
    )
