"""Shaped test worlds (issue #11) built from the model classes, and an independent
mpmath evaluation of their obstacle functions (the table of issue #11 / docs/world-format.md)
and of V (eq. (4)), for the analysis tests. Not the paper's world."""

from __future__ import annotations

import dataclasses

import mpmath

from nfgen.world import World, default_world
from nfgen.world.model import (
    Box,
    BoxWorkspace,
    Ellipse,
    Obstacle,
    Polynomial,
    Workspace,
)


def room_world() -> World:
    """The bundled room, nfgen/worlds/room.toml (box room, boxes, an ellipse, two circles)."""
    from importlib import resources

    from nfgen.world import parse_world

    text = resources.files("nfgen.worlds").joinpath("room.toml").read_bytes()
    return parse_world(text, source="room.toml")


def ellipse_poly(cx: float, cy: float, r: float) -> Polynomial:
    """The polynomial (x - cx)^2 + 4 (y - cy)^2 - r^2, expanded (absolute x, y)."""
    terms = (
        (2, 0, 1.0),
        (0, 2, 4.0),
        (1, 0, -2.0 * cx),
        (0, 1, -8.0 * cy),
        (0, 0, cx * cx + 4.0 * cy * cy - r * r),
    )
    return Polynomial((cx, cy), f"(x - {cx})**2 + 4*(y - {cy})**2 - {r * r}", terms, bound=r)


def quartic_poly(cx: float, cy: float, r: float) -> Polynomial:
    """(x - cx)^4 + (y - cy)^4 + (x - cx)^2 (y - cy)^2 - r^4 (degree 4), expanded."""
    from math import comb

    acc: dict[tuple[int, int], float] = {}

    def add(i: int, j: int, c: float) -> None:
        acc[(i, j)] = acc.get((i, j), 0.0) + c

    def shifted(px: int, py: int) -> None:  # (x - cx)^px (y - cy)^py
        for a in range(px + 1):
            for b in range(py + 1):
                add(
                    a,
                    b,
                    comb(px, a) * (-cx) ** (px - a) * comb(py, b) * (-cy) ** (py - b),
                )

    shifted(4, 0)
    shifted(0, 4)
    shifted(2, 2)
    add(0, 0, -(r**4))
    terms = tuple((i, j, c) for (i, j), c in sorted(acc.items()) if c != 0.0)
    return Polynomial((cx, cy), "quartic", terms, bound=1.1 * r)


def mixed_world(box_workspace: bool = False, kappa: float = 12.0) -> World:
    """One obstacle of each kind (a box of exponent 2 and one of exponent 4)."""
    w = default_world()
    obstacles = (
        Obstacle((1.8, 0.9), 0.25, 0.1),
        Ellipse((1.0, -1.4), (0.5, 0.25), 0.4, 0.1),
        Box((-1.6, -1.0), (0.5, 0.3), 0.2, 2, 0.1),
        Box((-0.3, 2.0), (0.3, 0.3), -0.5, 4, 0.05),
        ellipse_poly(-2.0, 1.2, 0.3),
    )
    ws = (
        BoxWorkspace((0.0, 0.0), (4.0, 3.2), 2, 0.1)
        if box_workspace
        else Workspace((0.1, 0.0), 4.2)
    )
    return dataclasses.replace(
        w,
        name="mixed_box" if box_workspace else "mixed",
        source="mixed-box.toml" if box_workspace else "mixed.toml",
        workspace=ws,
        obstacles=obstacles,
        goal=(0.2, -0.1, 0.3),
        gains=dataclasses.replace(w.gains, kappa=kappa),
    )


def lone_ellipse_world(kappa: float = 4.0) -> World:
    """A rotated-by-zero ellipse on the x axis, goal and workspace on the axis too: by
    symmetry in y the one saddle (Morse count 1 - N = 0: goal minus one saddle) sits at
    y = 0 behind the ellipse."""
    w = default_world()
    return dataclasses.replace(
        w,
        name="lone_ellipse",
        workspace=Workspace((0.0, 0.0), 3.0),
        obstacles=(Ellipse((1.0, 0.0), (0.3, 0.6), 0.0, 0.05),),
        goal=(-0.5, 0.0, 0.0),
        gains=dataclasses.replace(w.gains, kappa=kappa),
    )


# -- independent mpmath evaluation ----------------------------------------------------------


def beta_mp(shape, x, y):
    """beta_i (or beta_0) of the table of issue #11, in mpmath, with the canonical
    (cos, sin) doubles of the shape's angle."""
    x, y = mpmath.mpf(x), mpmath.mpf(y)
    if isinstance(shape, Workspace):
        return (
            mpmath.mpf(shape.radius) ** 2 - (x - shape.center[0]) ** 2 - (y - shape.center[1]) ** 2
        )
    if isinstance(shape, Obstacle):
        return (x - shape.center[0]) ** 2 + (y - shape.center[1]) ** 2 - mpmath.mpf(shape.rho) ** 2
    if isinstance(shape, Polynomial):
        return mpmath.fsum(mpmath.mpf(c) * x**i * y**j for i, j, c in shape.terms)
    c, s = (mpmath.mpf(v) for v in shape.rotation)
    a, b = (mpmath.mpf(v) for v in shape.axes)
    ex, ey = x - shape.center[0], y - shape.center[1]
    dx, dy = c * ex + s * ey, -s * ex + c * ey
    p = shape.exponent
    t = ((dx / a) ** (2 * p) + (dy / b) ** (2 * p)) ** (mpmath.mpf(1) / p)
    return a * b * (1 - t) if isinstance(shape, BoxWorkspace) else a * b * (t - 1)


def beta_product_mp(world: World, x, y):
    out = beta_mp(world.workspace, x, y)
    for o in world.obstacles:
        out *= beta_mp(o, x, y)
    return out


def v_plane_mp(world: World, x, y):
    """V of eq. (4) in the plane theta = goal theta: rho^2 / (rho^(2 kappa) + beta)^(1/kappa)."""
    k = mpmath.mpf(world.gains.kappa)
    r2 = (x - world.goal[0]) ** 2 + (y - world.goal[1]) ** 2
    return r2 / (r2**k + beta_product_mp(world, x, y)) ** (1 / k)


def g_mp(world: World, x, y):
    """G = F / beta = 2 kappa (r - g) - |r - g|^2 grad(beta) / beta from the product form."""
    k = mpmath.mpf(world.gains.kappa)

    def logb(px, py):
        return mpmath.log(abs(beta_product_mp(world, px, py)))

    lx = mpmath.diff(logb, (x, y), (1, 0))
    ly = mpmath.diff(logb, (x, y), (0, 1))
    dx, dy = x - world.goal[0], y - world.goal[1]
    r2 = dx * dx + dy * dy
    return 2 * k * dx - r2 * lx, 2 * k * dy - r2 * ly
