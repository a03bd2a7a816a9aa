"""Geometric validation: obstacles disjoint and inside the workspace, the goal free.

Circles in a circular workspace take the exact vectorised tests below (4096 circles in
a fraction of a second); every pair or inclusion involving another shape goes to
:mod:`nfgen.world.shapecheck` (interval-certified).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from nfgen.errors import WorldError
from nfgen.world.constants import CLEARANCE_REL, MAX_LENGTH
from nfgen.world.model import Obstacle, Polynomial, Shape, Workspace, World


def _shapes():
    """nfgen.world.shapes, imported on first use (it loads numpy: the CLI starts faster)."""
    from nfgen.world import shapes

    return shapes


def _check_lengths(world: World) -> None:
    ws = world.workspace
    size = ws.radius if isinstance(ws, Workspace) else max(ws.half_size)
    lengths = [("[workspace]", (*ws.center, size)), ("[goal].pose", world.goal)]
    n = world.n_obstacles
    for i, o in enumerate(world.obstacles, start=1):
        size = 0.0 if isinstance(o, Polynomial) else _shapes().bounding_circle(o)[1]
        lengths.append((f"[[obstacle]] #{i} of {n}", (*o.center, size)))
    for place, values in lengths:
        if max(abs(v) for v in values) > MAX_LENGTH:
            raise WorldError(
                f"{world.source}: {place}",
                f"a coordinate or length exceeds {MAX_LENGTH:g}",
                "use metres and radians; worlds larger than 10 km are not supported",
            )


def _check_geometry(world: World) -> World:
    """``world`` checked, with each polynomial's ``bound`` set (raises WorldError)."""
    _check_lengths(world)
    if _shapes().is_circle_world(world):
        _check_circles(world)
    else:
        from nfgen.world.shapecheck import check_shapes

        world = check_shapes(world)
    _check_goal(world)
    return world


def _check_circles(world: World) -> None:
    """Circles in a circular workspace: exact, vectorised."""
    import numpy as np  # here, not at import: the CLI starts faster

    src = world.source
    ws = world.workspace
    c0 = np.array(ws.center)
    n = world.n_obstacles
    if n:
        centers = np.array([o.center for o in world.obstacles], dtype=float)
        rho = np.array([o.rho for o in world.obstacles], dtype=float)
        dist0 = np.hypot(*(centers - c0).T)
        bad = np.nonzero(dist0 + rho >= ws.radius)[0]
        if bad.size:
            i = int(bad[0])
            if dist0[i] + ws.radius <= rho[i]:
                relation = "encloses the whole workspace"
            elif dist0[i] - rho[i] < ws.radius:
                relation = "crosses or touches the workspace boundary"
            else:
                relation = "lies outside the workspace boundary"
            raise WorldError(
                f"{src}: [[obstacle]] #{i + 1} of {n} (center {list(world.obstacles[i].center)})",
                f"{relation} (distance to workspace centre {dist0[i]:g} + "
                f"radius + margin {rho[i]:g} >= workspace radius {ws.radius:g})",
                "move the obstacle inwards, shrink it, or enlarge [workspace].radius",
            )
        # Pairwise: centres must be further apart than the sum of inflated radii.
        for start in range(0, n, 512):
            block = slice(start, min(n, start + 512))
            d = np.hypot(
                centers[block, None, 0] - centers[None, :, 0],
                centers[block, None, 1] - centers[None, :, 1],
            )
            clash = d <= rho[block, None] + rho[None, :]
            idx = np.arange(start, block.stop)
            clash[np.arange(clash.shape[0]), idx] = False
            clash &= idx[:, None] < np.arange(n)[None, :]
            hits = np.argwhere(clash)
            if hits.size:
                i, j = int(hits[0][0] + start), int(hits[0][1])
                dij = float(d[hits[0][0], j])
                verb = "touches" if math.isclose(dij, rho[i] + rho[j]) else "overlaps"
                raise WorldError(
                    f"{src}: [[obstacle]] #{j + 1} of {n} "
                    f"(center {list(world.obstacles[j].center)})",
                    f"{verb} obstacle #{i + 1} (centre distance {dij:g} <= sum of radius + "
                    f"margin {rho[i] + rho[j]:g})",
                    "move them apart or reduce radius/margin: the NF needs disjoint obstacles",
                )


def _describe(i: int, o: Shape) -> str:
    """``obstacle #i (...)``: the obstacle as messages name it."""
    if isinstance(o, Obstacle):
        return f"obstacle #{i} (centre {list(o.center)}, radius + margin {o.rho:g})"
    if isinstance(o, Polynomial):
        return f"obstacle #{i} (polynomial, centre {list(o.center)})"
    axes = ", ".join(f"{a:.10g}" for a in o.axes)  # sums like 0.8 + 0.05 print short
    return f"obstacle #{i} ({o.kind}, centre {list(o.center)}, half-axes + margin [{axes}])"


def _check_goal(world: World) -> None:
    src = world.source
    gx, gy, _ = world.goal
    ws = world.workspace
    if isinstance(ws, Workspace):
        outside = math.hypot(gx - ws.center[0], gy - ws.center[1]) >= ws.radius
        size = f"radius {ws.radius:g}"
    else:
        outside = float(_shapes().workspace_beta(ws, gx, gy)) <= 0.0
        size = f"a box of half-size {list(ws.half_size)}"
    if outside:
        raise WorldError(
            f"{src}: [goal].pose",
            f"goal ({gx:g}, {gy:g}) is not inside the workspace ({size})",
            "put the goal strictly inside [workspace]",
        )
    for i, o in enumerate(world.obstacles, start=1):
        if isinstance(o, Obstacle):
            d = math.hypot(gx - o.center[0], gy - o.center[1])
            inside, boundary = d <= o.rho, math.isclose(d, o.rho)
        else:
            b = float(_shapes().obstacle_beta(o, gx, gy))
            inside, boundary = b <= 0.0, b == 0.0
        if inside:
            where = "on the boundary of" if boundary else "inside"
            raise WorldError(
                f"{src}: [goal].pose",
                f"goal ({gx:g}, {gy:g}) lies {where} {_describe(i, o)}",
                "move the goal into free space or move the obstacle",
            )
    why = clearance_violation(world, world.goal)
    if why:
        raise WorldError(
            f"{src}: [goal].pose",
            f"goal ({gx:g}, {gy:g}) is {why}",
            f"keep it {clearance_tolerance(world):g} m ({CLEARANCE_REL:g} x workspace radius) "
            "from every boundary",
        )


def clearance_tolerance(world: World) -> float:
    """Least distance [m] of the goal or a start pose from every boundary (relative to
    the workspace's size: its radius, or the circumscribed circle's for a box)."""
    return CLEARANCE_REL * world.workspace.radius


def nearest_boundary(world: World, x: float, y: float) -> tuple[float, str]:
    """Distance [m] from (x, y) to the nearest boundary (negative inside an obstacle or
    outside the workspace) and the boundary's name.

    Circles: exact. Other shapes: a lower bound of the distance (an upper bound when
    negative), :func:`nfgen.world.shapecheck.distance_bound`: the half-width of the largest
    square around (x, y) on which an interval enclosure of beta excludes zero, found by
    bisection; it is within a small factor of the true distance (the enclosure's
    overestimation), never above it.
    """
    ws = world.workspace
    if isinstance(ws, Workspace):
        d0 = ws.radius - math.hypot(x - ws.center[0], y - ws.center[1])
    else:
        from nfgen.world.shapecheck import distance_bound

        d0 = distance_bound(ws, x, y)
    best = (d0, "the workspace boundary")
    for i, o in enumerate(world.obstacles, start=1):
        if isinstance(o, Obstacle):
            d = math.hypot(x - o.center[0], y - o.center[1]) - o.rho
        else:
            c, r = _shapes().bounding_circle(o)
            if math.hypot(x - c[0], y - c[1]) - r >= best[0]:
                continue  # the bounding circle is further than the best so far
            from nfgen.world.shapecheck import distance_bound

            d = distance_bound(o, x, y)
        if d < best[0]:
            best = (d, f"the boundary of {_describe(i, o)}")
    return best


def clearance_violation(world: World, pose: Sequence[float]) -> str | None:
    """Why a pose in the free space is too close to a boundary, or None.

    A goal (or start) a rounding error away from a boundary is accepted by the plain
    inside/outside test but makes V's Hessian huge there (e.g. 2122 I at 4e-17 m); the
    tolerance :data:`CLEARANCE_REL` times the workspace radius is far above rounding (in
    double and float) and far below any physical safety margin. For shapes other than
    circles one interval test on the square of half-width tolerance decides first; where
    it cannot, the conservative bound of :func:`nearest_boundary`.
    """
    x, y = float(pose[0]), float(pose[1])
    if _certainly_clear(world, x, y)[0]:
        return None
    d, which = nearest_boundary(world, x, y)
    tol = clearance_tolerance(world)
    if d >= tol:
        return None
    return f"{d:.3g} m from {which}, closer than the clearance tolerance {tol:g} m"


def _certainly_clear(world: World, x, y):
    """Where (x, y) is certainly in the free space with every boundary at least the
    clearance tolerance away: circles exactly, other shapes by one interval test on the
    square of that half-width (:func:`shapecheck.free_beyond`: it holds the disc)."""
    import numpy as np

    x, y = np.atleast_1d(np.asarray(x, dtype=float)), np.atleast_1d(np.asarray(y, dtype=float))
    tol = clearance_tolerance(world)
    ws = world.workspace
    if isinstance(ws, Workspace):
        ok = ws.radius - np.hypot(x - ws.center[0], y - ws.center[1]) >= tol
    else:
        from nfgen.world.shapecheck import free_beyond

        ok = free_beyond(ws, x, y, tol)
    for o in world.obstacles:
        if isinstance(o, Obstacle):
            ok &= np.hypot(x - o.center[0], y - o.center[1]) - o.rho >= tol
            continue
        c, r = _shapes().bounding_circle(o)
        near = ok & (np.hypot(x - c[0], y - c[1]) - r < tol)
        if near.any():
            from nfgen.world.shapecheck import free_beyond

            ok[near] = free_beyond(o, x[near], y[near], tol)
    return ok


def clear_of_boundaries(world: World, x, y):
    """A boolean array: where :func:`clearance_violation` finds nothing, for many points
    at once (the start poses of a sweep), with one vectorised test for most of them."""
    import numpy as np

    x, y = np.atleast_1d(np.asarray(x, dtype=float)), np.atleast_1d(np.asarray(y, dtype=float))
    ok = _certainly_clear(world, x, y)
    for i in (~ok).nonzero()[0]:  # near a boundary, or the enclosure too wide: decide
        ok[i] = clearance_violation(world, (float(x[i]), float(y[i]))) is None
    return ok


def start_violation(world: World, pose: Sequence[float]) -> str | None:
    """Why ``pose`` cannot start a run (or be linearised about): outside the closed free
    space or within the clearance tolerance of a boundary; None if it can."""
    return free_space_violation(world, pose) or clearance_violation(world, pose)


def free_space_violation(world: World, pose: Sequence[float]) -> str | None:
    """Why ``pose`` is not in the closed free space, or None if it is (float test).

    A heading beyond +-MAX_LENGTH rad is refused too: V is not periodic in theta (it
    grows with (theta - theta_goal)^2), and such a heading overflows the float build and
    the reference's digit estimate.
    """
    px_, py_ = float(pose[0]), float(pose[1])
    if len(pose) > 2 and not abs(float(pose[2])) <= MAX_LENGTH:
        return f"at a heading of {float(pose[2]):g} rad, beyond +-{MAX_LENGTH:g} rad"
    ws = world.workspace
    if isinstance(ws, Workspace):
        if (px_ - ws.center[0]) ** 2 + (py_ - ws.center[1]) ** 2 > ws.radius**2:
            return f"outside the workspace (radius {ws.radius:g} around {list(ws.center)})"
    elif float(_shapes().workspace_beta(ws, px_, py_)) < 0.0:
        return f"outside the workspace (a box of half-size {list(ws.half_size)})"
    for i, o in enumerate(world.obstacles, start=1):
        if isinstance(o, Obstacle):
            if (px_ - o.center[0]) ** 2 + (py_ - o.center[1]) ** 2 < o.rho**2:
                return f"inside {_describe(i, o)}"
        elif float(_shapes().obstacle_beta(o, px_, py_)) < 0.0:
            return f"inside {_describe(i, o)}"
    return None
