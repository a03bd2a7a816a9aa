"""The obstacle functions of every shape, evaluated numerically (numpy, float64).

For the geometric checks, plots and start sampling of the model layer, which cannot use
the generated code. The functions are those of docs/world-format.md; nfgen.derive.nf
holds the same definitions symbolically, and tests check that the two agree.
"""

from __future__ import annotations

import math

import numpy as np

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


def _frame(center: tuple[float, float], angle_cs: tuple[float, float], x, y):
    """d = R(-angle)(r - center)."""
    c, s = angle_cs
    ex, ey = np.asarray(x, dtype=float) - center[0], np.asarray(y, dtype=float) - center[1]
    return c * ex + s * ey, -s * ex + c * ey


def _superellipse(dx, dy, a: float, b: float, p: int):
    """((d_x/a)^(2p) + (d_y/b)^(2p))^(1/p)."""
    return ((dx / a) ** (2 * p) + (dy / b) ** (2 * p)) ** (1.0 / p)


def obstacle_beta(o: Shape, x, y) -> np.ndarray:
    """beta_i at (x, y): < 0 inside, 0 on the boundary, > 0 outside."""
    if isinstance(o, Obstacle):
        return (np.asarray(x) - o.center[0]) ** 2 + (np.asarray(y) - o.center[1]) ** 2 - o.rho**2
    if isinstance(o, Ellipse | Box):
        a, b = o.axes
        dx, dy = _frame(o.center, o.rotation, x, y)
        return a * b * (_superellipse(dx, dy, a, b, o.exponent) - 1.0)
    if isinstance(o, Polynomial):
        # In the offsets from the centre (o.centred), as generated code: the absolute
        # form cancels large terms far from the origin (docs/numerics.md).
        ex = np.asarray(x, dtype=float) - o.center[0]
        ey = np.asarray(y, dtype=float) - o.center[1]
        total = np.zeros(np.broadcast(ex, ey).shape)
        for i, j, c in o.centred:
            total = total + c * ex**i * ey**j
        return total
    raise TypeError(f"not an obstacle shape: {o!r}")


def workspace_beta(ws: WorkspaceShape, x, y) -> np.ndarray:
    """beta_0 at (x, y): > 0 inside the workspace, 0 on its boundary."""
    if isinstance(ws, Workspace):
        ex, ey = np.asarray(x) - ws.center[0], np.asarray(y) - ws.center[1]
        return ws.radius**2 - ex**2 - ey**2
    if isinstance(ws, BoxWorkspace):
        a, b = ws.half_size
        dx, dy = _frame(ws.center, ws.rotation, x, y)
        return a * b * (1.0 - _superellipse(dx, dy, a, b, ws.exponent))
    raise TypeError(f"not a workspace shape: {ws!r}")


def in_free_space(world: World, x, y) -> np.ndarray:
    """(x, y) in the open free space: beta_i > 0 for the workspace and every obstacle."""
    ok = workspace_beta(world.workspace, x, y) > 0
    for o in world.obstacles:
        ok &= obstacle_beta(o, x, y) > 0
    return ok


def _superellipse_grad(shape, x, y, sign: float):
    """grad of sign * a b (s^(1/p) - 1) in world coordinates (0 where s = 0)."""
    a, b = shape.axes
    p = shape.exponent
    c, s_ = shape.rotation
    dx, dy = _frame(shape.center, shape.rotation, x, y)
    u, v = dx / a, dy / b
    total = u ** (2 * p) + v ** (2 * p)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.where(total > 0, total ** (1.0 / p - 1.0), 0.0)
    gdx, gdy = 2.0 * b * k * u ** (2 * p - 1), 2.0 * a * k * v ** (2 * p - 1)
    return sign * (c * gdx - s_ * gdy), sign * (s_ * gdx + c * gdy)


def obstacle_grad(o: Shape, x, y) -> tuple[np.ndarray, np.ndarray]:
    """grad beta_i at (x, y) (d/dx, d/dy)."""
    xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if isinstance(o, Obstacle):
        return 2.0 * (xa - o.center[0]), 2.0 * (ya - o.center[1])
    if isinstance(o, Ellipse | Box):
        return _superellipse_grad(o, xa, ya, 1.0)
    if isinstance(o, Polynomial):
        ex, ey = xa - o.center[0], ya - o.center[1]
        gx = np.zeros(np.broadcast(ex, ey).shape)
        gy = np.zeros_like(gx)
        for i, j, c in o.centred:
            if i:
                gx = gx + i * c * ex ** (i - 1) * ey**j
            if j:
                gy = gy + j * c * ex**i * ey ** (j - 1)
        return gx, gy
    raise TypeError(f"not an obstacle shape: {o!r}")


def workspace_grad(ws: WorkspaceShape, x, y) -> tuple[np.ndarray, np.ndarray]:
    """grad beta_0 at (x, y)."""
    xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if isinstance(ws, Workspace):
        return -2.0 * (xa - ws.center[0]), -2.0 * (ya - ws.center[1])
    if isinstance(ws, BoxWorkspace):
        return _superellipse_grad(ws, xa, ya, -1.0)
    raise TypeError(f"not a workspace shape: {ws!r}")


def scale_of(shape: Shape | WorkspaceShape) -> float:
    """|beta| at the shape's centre: a b for ellipses and boxes (and the box workspace),
    rho^2 for circles, |beta(center)| for a polynomial (the depth its values are
    compared with, e.g. 'within 2 % of the boundary' below 0.0404 of it)."""
    if isinstance(shape, Obstacle):
        return shape.rho**2
    if isinstance(shape, Workspace):
        return shape.radius**2
    if isinstance(shape, Polynomial):
        return abs(float(obstacle_beta(shape, *shape.center)))
    a, b = shape.axes
    return a * b


def bounding_circle(o: Shape) -> tuple[tuple[float, float], float]:
    """A disc (centre, radius) that holds the inflated obstacle."""
    if isinstance(o, Obstacle):
        return o.center, o.rho
    if isinstance(o, Ellipse):
        return o.center, max(o.axes)
    if isinstance(o, Box):
        return o.center, math.hypot(*o.axes)
    if isinstance(o, Polynomial):
        return o.center, o.bound
    raise TypeError(f"not an obstacle shape: {o!r}")


def workspace_half_extent(ws: WorkspaceShape) -> tuple[float, float]:
    """Half-width and half-height of the workspace's axis-aligned bounding box (about its
    centre), exact; a circle's are its radius.

    A box room is {|u|^(2p) + |v|^(2p) <= 1} in its frame (u = d_x/a, v = d_y/b) turned by
    its angle; its extent along a unit w is the support function (|a w_u|^q + |b w_v|^q)^(1/q)
    with q = 2p / (2p - 1), the dual exponent (Hoelder); w = x, y in the room's frame is
    (c, -s), (s, c)."""
    if isinstance(ws, Workspace):
        return float(ws.radius), float(ws.radius)
    (a, b), (c, s) = ws.half_size, ws.rotation
    q = 2.0 * ws.exponent / (2.0 * ws.exponent - 1.0)
    hx = (abs(a * c) ** q + abs(b * s) ** q) ** (1.0 / q)
    hy = (abs(a * s) ** q + abs(b * c) ** q) ** (1.0 / q)
    return hx, hy


def outline(shape: Shape | WorkspaceShape, n: int = 256) -> np.ndarray | None:
    """Points (n, 2) on the boundary of a circle, ellipse or box; None for a polynomial
    (draw its zero contour instead)."""
    t = np.linspace(0.0, 2.0 * np.pi, n)
    if isinstance(shape, Obstacle | Workspace):
        r = shape.rho if isinstance(shape, Obstacle) else shape.radius
        return np.column_stack((shape.center[0] + r * np.cos(t), shape.center[1] + r * np.sin(t)))
    if isinstance(shape, Ellipse | Box | BoxWorkspace):
        a, b = shape.axes
        p = shape.exponent
        ct, st = np.cos(t), np.sin(t)
        u = np.sign(ct) * np.abs(ct) ** (1.0 / p) * a
        v = np.sign(st) * np.abs(st) ** (1.0 / p) * b
        c, s = shape.rotation
        return np.column_stack((shape.center[0] + c * u - s * v, shape.center[1] + s * u + c * v))
    return None


def is_circle_world(world: World) -> bool:
    """Circles in a circular workspace: the model every tool of the first wave supports."""
    return isinstance(world.workspace, Workspace) and all(
        isinstance(o, Obstacle) for o in world.obstacles
    )


def require_circles(world: World, what: str, why: str = "") -> None:
    """Refuse a world with shaped obstacles or a box workspace where ``what`` supports
    circles only (issue #11: removed tool by tool as each learns the shapes); ``why``
    says why, for the user."""
    from nfgen.errors import WorldError

    if is_circle_world(world):
        return
    kinds = sorted({o.kind for o in world.obstacles} | {f"{world.workspace.kind} workspace"})
    raise WorldError(
        f"{world.source}",
        f"{what} supports circular obstacles in a circular workspace only{why}; this world "
        f"has {', '.join(kinds)}",
        "give it a world of circles, or use another command on this one",
    )
