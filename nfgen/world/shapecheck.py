"""Geometric validation of worlds with shaped obstacles or a box workspace (issue #11.3).

Certified, never by sampling (SHAPES.md section 4):

- **Disjoint** (margins included) and **inside the workspace**: a pair whose bounding
  circles are apart passes at once (vectorised over all pairs); two circles are compared
  exactly; any other pair goes to :func:`nfgen.world.boxsearch.separate`, interval
  branch-and-bound on the intersection of the two axis-aligned bounding boxes, which
  passes only when every point is certified outside one of the two closed sets.
- **Polynomials** (:func:`certify_polynomials`): negative at the centre; on the workspace's
  bounding box every box is certified either beta > 0 on it, or (strictly inside the
  workspace and) beta < 0 on it or the radial derivative (r - centre) . grad beta > 0 on
  it. Then along every ray from the centre beta, once positive, stays positive (where it
  reaches 0 it increases), so {beta <= 0} is one closed star-shaped region about the
  centre, inside the workspace; ``bound`` is the farthest corner of the boxes not
  certified beta > 0.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from nfgen.errors import WorldError
from nfgen.interval import Interval
from nfgen.world.boxsearch import WORLD_WORK, Budget, Found, radial_search, separate
from nfgen.world.enclose import PolyEnclosure, enclose_obstacle, enclose_workspace
from nfgen.world.model import (
    Box,
    BoxWorkspace,
    Ellipse,
    Obstacle,
    Polynomial,
    Shape,
    Workspace,
    WorkspaceShape,
    World,
)
from nfgen.world.shapes import bounding_circle, obstacle_beta, workspace_beta

#: Gaps below this times the workspace radius are not certified (refused, not accepted).
GAP_REL = 1.0e-6


def _aabb(o: Shape | WorkspaceShape) -> tuple[float, float, float, float]:
    """An axis-aligned box (x_lo, x_hi, y_lo, y_hi) holding the (inflated) shape."""
    if isinstance(o, Ellipse | Box | BoxWorkspace):
        c, s = o.rotation
        a, b = o.axes
        hx, hy = abs(c) * a + abs(s) * b, abs(s) * a + abs(c) * b
        (cx, cy), r = (o.center, math.inf) if isinstance(o, BoxWorkspace) else bounding_circle(o)
        hx, hy = min(hx, r), min(hy, r)
    elif isinstance(o, Workspace):
        (cx, cy), hx = o.center, o.radius
        hy = hx
    else:
        (cx, cy), hx = bounding_circle(o)
        hy = hx
    # Widened by a relative 1e-9: the rounding of the centre +- half-width.
    px, py = 1e-9 * (abs(cx) + hx), 1e-9 * (abs(cy) + hy)
    return cx - hx - px, cx + hx + px, cy - hy - py, cy + hy + py


def _where(i: int, n: int, o: Shape, src: str) -> str:
    return f"{src}: [[obstacle]] #{i + 1} of {n} ({o.kind}, center {list(o.center)})"


def _fn(shape: Shape | WorkspaceShape):
    if isinstance(shape, Workspace | BoxWorkspace):
        return lambda x, y: enclose_workspace(shape, x, y)
    if isinstance(shape, Polynomial):
        return PolyEnclosure(shape.terms, shape.center)
    return lambda x, y: enclose_obstacle(shape, x, y)


def _tolerance(world: World) -> float:
    return GAP_REL * world.workspace.radius


# -- polynomials --------------------------------------------------------------------------


def _check_center(world: World, i: int, o: Polynomial) -> None:
    place = _where(i, world.n_obstacles, o, world.source)
    cx, cy = o.center
    if not PolyEnclosure(o.terms, o.center).natural(Interval(cx), Interval(cy)).hi < 0:
        value = float(obstacle_beta(o, cx, cy))
        raise WorldError(
            f"{place}: beta",
            f"beta is not negative at its center (beta = {value:.6g} there)",
            "give a center inside the region beta < 0 (beta is negative inside the obstacle)",
        )
    if not float(workspace_beta(world.workspace, cx, cy)) > 0:
        raise WorldError(
            f"{place}: center",
            "the center is not inside the workspace",
            "put the polynomial obstacle inside [workspace]",
        )


class _BetaRadial:
    """beta and the radial derivative (r - centre) . grad beta of tagged polynomials."""

    def __init__(self, enclosure: PolyEnclosure, centres: np.ndarray) -> None:
        self.enclosure, self.centres = enclosure, centres
        self.cost = enclosure.cost

    def __call__(self, x: Interval, y: Interval, tag: np.ndarray) -> tuple[Interval, Interval]:
        b, gx, gy = self.enclosure.with_gradient(x, y, tag)
        return b, (x - self.centres[tag, 0]) * gx + (y - self.centres[tag, 1]) * gy


def certify_polynomials(
    world: World, indices: list[int], budget: Budget | None = None
) -> dict[int, float]:
    """The certified ``bound`` of each polynomial obstacle ``indices`` (searched together;
    raises WorldError naming the first problem found)."""
    polys = [world.obstacles[i] for i in indices]
    for i, o in zip(indices, polys, strict=True):
        _check_center(world, i, o)
    ws = world.workspace
    centres = np.array([o.center for o in polys], dtype=float)
    enclosure = PolyEnclosure.many([(o.terms, o.center) for o in polys])
    found = radial_search(
        _BetaRadial(enclosure, centres),
        _fn(ws),
        _aabb(ws),
        centres,
        tol=_tolerance(world),
        bound_tol=1e-3 * world.workspace.radius,
        budget=budget,
    )
    if isinstance(found, Found):
        i = indices[found.tag]
        place = _where(i, world.n_obstacles, world.obstacles[i], world.source)
        _refuse_budget(world, found, place)
        x, y = found.point
        at = f"({x:.6g}, {y:.6g})"
        problem = {
            "outside": f"beta <= 0 at {at}, outside the workspace: the region is unbounded "
            "or leaves the workspace",
            "gap": f"cannot certify the region inside the workspace near {at} (a gap below "
            f"{_tolerance(world):g} m)",
        }.get(
            found.kind,
            f"cannot certify beta < 0 as one region star-shaped about the center near {at} "
            "(a second component?)",
        )
        raise WorldError(
            f"{place}: beta",
            problem,
            "make beta < 0 on one bounded region, star-shaped about center, inside the workspace",
        )
    return {i: float(b) for i, b in zip(indices, found, strict=True)}


# -- inclusion and pairs ------------------------------------------------------------------


def _inside_quick(ws: WorkspaceShape, center, r: float) -> bool:
    """The disc (center, r) certainly inside the workspace (a cheap sufficient test)."""
    if isinstance(ws, Workspace):
        return math.hypot(center[0] - ws.center[0], center[1] - ws.center[1]) + r < ws.radius * (
            1.0 - 1e-12
        )
    # A box workspace is convex, symmetric and its function increases with |d_x| and
    # |d_y|, so the disc's bounding square is inside when its outermost corner is.
    c, s = ws.rotation
    ex, ey = center[0] - ws.center[0], center[1] - ws.center[1]
    dx, dy = abs(c * ex + s * ey) + r, abs(-s * ex + c * ey) + r
    a, b = ws.half_size
    p = ws.exponent
    return (dx / a) ** (2 * p) + (dy / b) ** (2 * p) < 1.0 - 1e-9


def _refuse_budget(world: World, found: Found, place: str) -> None:
    if found.kind == "budget":
        raise WorldError(
            place,
            f"certifying the geometry needs more than the work limit ({WORLD_WORK:g} "
            "interval box-evaluations x cost) of one world",
            "simplify the polynomials, use fewer of them, or move shapes further apart",
        )


def _check_inside(world: World, i: int, o: Shape, budget: Budget | None = None) -> None:
    ws, src, n = world.workspace, world.source, world.n_obstacles
    center, r = bounding_circle(o)
    if _inside_quick(ws, center, r):
        return
    fix = "move the obstacle inwards or shrink it"
    if isinstance(o, Obstacle) and isinstance(ws, Workspace):
        d0 = math.hypot(center[0] - ws.center[0], center[1] - ws.center[1])
        if d0 + ws.radius <= r:
            relation = "encloses the whole workspace"
        elif d0 - r < ws.radius:
            relation = "crosses or touches the workspace boundary"
        else:
            relation = "lies outside the workspace boundary"
        raise WorldError(
            f"{src}: [[obstacle]] #{i + 1} of {n} (center {list(o.center)})",
            f"{relation} (distance to workspace centre {d0:g} + radius + margin {r:g} >= "
            f"workspace radius {ws.radius:g})",
            fix,
        )
    if float(workspace_beta(ws, *o.center)) <= 0:
        raise WorldError(_where(i, n, o, src), "lies outside the workspace (its center)", fix)
    found = separate(_fn(o), _fn(ws), _aabb(o), _tolerance(world), budget)
    if found is not None:
        _refuse_budget(world, found, _where(i, n, o, src))
        x, y = found.point
        what = (
            "crosses the workspace boundary"
            if found.kind == "overlap"
            else f"cannot be certified inside the workspace (a gap below {_tolerance(world):g} m)"
        )
        raise WorldError(_where(i, n, o, src), f"{what} near ({x:.6g}, {y:.6g})", fix)


def _pair_error(world: World, i: int, j: int, found: Found) -> WorldError:
    src, n = world.source, world.n_obstacles
    x, y = found.point
    if found.kind == "overlap":
        problem = f"overlaps obstacle #{i + 1} at ({x:.6g}, {y:.6g}), inside both"
    elif found.kind == "touch":
        problem = f"touches or overlaps obstacle #{i + 1} at ({x:.6g}, {y:.6g})"
    else:
        problem = (
            f"cannot be certified apart from obstacle #{i + 1}: a gap below "
            f"{_tolerance(world):g} m near ({x:.6g}, {y:.6g})"
        )
    return WorldError(
        _where(j, n, world.obstacles[j], src),
        problem,
        "move them apart or reduce their size/margin: the NF needs disjoint obstacles",
    )


def _check_pairs(world: World, budget: Budget | None = None) -> None:
    obs = world.obstacles
    n = len(obs)
    discs = [bounding_circle(o) for o in obs]
    c = np.array([d[0] for d in discs], dtype=float)
    r = np.array([d[1] for d in discs], dtype=float)
    circle = np.array([isinstance(o, Obstacle) for o in obs])
    for start in range(0, n, 512):
        blk = slice(start, min(n, start + 512))
        d = np.hypot(c[blk, None, 0] - c[None, :, 0], c[blk, None, 1] - c[None, :, 1])
        # A relative slack of 1e-12: bounding circles can touch exactly where the shapes
        # do (two ellipses vertex to vertex), and hypot rounds.
        near = d <= (r[blk, None] + r[None, :]) * (1.0 + 1e-12)
        idx = np.arange(start, blk.stop)
        near &= idx[:, None] < np.arange(n)[None, :]
        for bi, j in np.argwhere(near):
            i = int(bi + start)
            j = int(j)
            if circle[i] and circle[j]:
                dij = float(d[bi, j])
                if dij > r[i] + r[j]:
                    continue  # the exact test of two circles (as in a circle-only world)
                verb = "touches" if math.isclose(dij, r[i] + r[j]) else "overlaps"
                raise WorldError(
                    f"{world.source}: [[obstacle]] #{j + 1} of {n} (center {list(obs[j].center)})",
                    f"{verb} obstacle #{i + 1} (centre distance {dij:g} <= sum of radius + "
                    f"margin {r[i] + r[j]:g})",
                    "move them apart or reduce radius/margin: the NF needs disjoint obstacles",
                )
            a, b = _aabb(obs[i]), _aabb(obs[j])
            box = (max(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), min(a[3], b[3]))
            if box[0] > box[1] or box[2] > box[3]:
                continue  # the bounding boxes are apart
            if isinstance(obs[i], Polynomial) or isinstance(obs[j], Polynomial):
                w = _aabb(world.workspace)  # polynomials are certified only there
                box = (max(box[0], w[0]), min(box[1], w[1]), max(box[2], w[2]), min(box[3], w[3]))
            found = separate(_fn(obs[i]), _fn(obs[j]), box, _tolerance(world), budget)
            if found is not None:
                _refuse_budget(world, found, _where(j, n, obs[j], world.source))
                raise _pair_error(world, i, j, found)


def check_shapes(world: World) -> World:
    """The geometry of a world with shapes: raises WorldError, returns the world with
    each polynomial's ``bound`` set."""
    budget = Budget()
    obstacles = list(world.obstacles)
    by_degree: dict[int, list[int]] = {}
    for i, o in enumerate(obstacles):
        if isinstance(o, Polynomial):
            by_degree.setdefault(o.degree, []).append(i)
    for indices in by_degree.values():  # one search per degree: equal coefficient tables
        for i, bound in certify_polynomials(world, indices, budget).items():
            obstacles[i] = replace(obstacles[i], bound=bound)
    world = replace(world, obstacles=tuple(obstacles))
    for i, o in enumerate(world.obstacles):
        if not isinstance(o, Polynomial):  # certified inside with its region
            _check_inside(world, i, o, budget)
    _check_pairs(world, budget)
    return world


def distance_bound(shape: Shape | WorkspaceShape, x: float, y: float) -> float:
    """A lower bound of the distance from (x, y) to the boundary of ``shape`` (an obstacle
    or the workspace), negative where beta < 0 (inside an obstacle, outside the
    workspace): see :func:`distance_bounds`."""
    return float(distance_bounds(shape, np.array([x]), np.array([y]))[0])


def free_beyond(
    shape: Shape | WorkspaceShape, x: np.ndarray, y: np.ndarray, h: float
) -> np.ndarray:
    """Where the square of half-width ``h`` around (x, y) lies certainly on the free side
    of the boundary of ``shape`` (outside an obstacle, inside the workspace: the interval
    enclosure of its function there is > 0), so that the boundary is farther than h. One
    evaluation per point; False does not prove the boundary near."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    return np.asarray(_fn(shape)(Interval(x - h, x + h), Interval(y - h, y + h)).lo > 0.0)


def distance_bounds(shape: Shape | WorkspaceShape, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """:func:`distance_bound` at many points at once: for each, the largest half-width h
    of a square around it on which the interval enclosure of the shape's function
    excludes zero (every point within h, in any direction, is then on the same side),
    searched on a geometric grid of h and refined once (within a few per cent of the
    best the enclosure allows); 0 where even the smallest square fails."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    is_ws = isinstance(shape, Workspace | BoxWorkspace)
    at = (workspace_beta if is_ws else obstacle_beta)(shape, x, y)
    sign = np.where(at > 0, 1.0, -1.0)
    size = shape.radius if is_ws else bounding_circle(shape)[1]
    scale = np.maximum(np.maximum(size, np.abs(x)), np.maximum(np.abs(y), 1e-300))
    fn = _fn(shape)

    def passing(h: np.ndarray) -> np.ndarray:  # h: (points, k)
        xc, yc = x[:, None], y[:, None]
        return fn(Interval(xc - h, xc + h), Interval(yc - h, yc + h)).excludes_zero()

    hs = scale[:, None] * np.logspace(-17, 1, 73)[None, :]
    ok = passing(hs)
    # the last grid value that passes before the first that fails (-1: none passes)
    first_fail = np.where(ok.all(axis=1), ok.shape[1], np.argmin(ok, axis=1))
    k = first_fail - 1
    rows = np.arange(len(x))
    lo = np.where(k >= 0, hs[rows, np.maximum(k, 0)], 0.0)
    hi = hs[rows, np.minimum(k + 1, hs.shape[1] - 1)]
    fine = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, 33)[None, :]
    ok2 = passing(np.maximum(fine, 1e-300)) & (k >= 0)[:, None]
    best = np.where(ok2.any(axis=1), np.max(np.where(ok2, fine, 0.0), axis=1), lo)
    return np.where((at == 0) | (k < 0), 0.0, sign * best)
