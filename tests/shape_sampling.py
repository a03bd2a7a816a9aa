"""Poses for the shape accuracy tests: random, near each boundary, on each boundary."""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, replace

import numpy as np

from nfgen.beta_scale import log_beta_scale_of
from nfgen.world import Gains, free_space_violation
from nfgen.world import shapes as sh
from nfgen.world.model import Box, BoxWorkspace, Ellipse, Obstacle, Polynomial, Workspace


def _beta(world, k: int, x: float, y: float) -> float:
    if k == 0:
        return float(sh.workspace_beta(world.workspace, x, y))
    return float(sh.obstacle_beta(world.obstacles[k - 1], x, y))


def ray_boundary(world, k: int, phi: float) -> tuple[float, float, float, float]:
    """The boundary of factor k (0 = workspace) on the ray from its centre at angle phi:
    (x, y) of the last double on the free side (beta_k >= 0), and the unit direction
    into the free space."""
    shape = world.workspace if k == 0 else world.obstacles[k - 1]
    cx, cy = shape.center
    ux, uy = math.cos(phi), math.sin(phi)

    def free(t: float) -> bool:
        return _beta(world, k, cx + t * ux, cy + t * uy) >= 0

    # Obstacles: blocked at the centre, free far out; the workspace: the other way round.
    inner, outer = 0.0, 1e-3
    while free(outer) == free(inner):
        outer *= 2.0
    for _ in range(2000):
        mid = 0.5 * (inner + outer)
        if mid in (inner, outer):
            break
        if free(mid) == free(inner):
            inner = mid
        else:
            outer = mid
    t, sgn = (outer, 1.0) if k else (inner, -1.0)
    return cx + t * ux, cy + t * uy, sgn * ux, sgn * uy


def sample(world, count: int, seed: int, box: float) -> list[tuple[float, float, float]]:
    """40 % uniform, 30 % 1e-12 ... 1e-1 m off a boundary (each factor in turn), 30 %
    within 1e-3 ... 0.3 of the goal's neighbourhood or uniform again."""
    rng = random.Random(seed)
    out: list[tuple[float, float, float]] = []
    n = world.n_obstacles
    while len(out) < count:
        u = rng.random()
        th = rng.uniform(-math.pi, math.pi)
        if u < 0.3:
            k = len(out) % (n + 1)
            bx, by, dx, dy = ray_boundary(world, k, rng.uniform(0, 2 * math.pi))
            d = 10 ** rng.uniform(-12, -1)
            x, y = bx + d * dx, by + d * dy
        elif u < 0.4:
            r, phi = 10 ** rng.uniform(-3, -0.5), rng.uniform(0, 2 * math.pi)
            x, y = world.goal[0] + r * math.cos(phi), world.goal[1] + r * math.sin(phi)
        else:
            x, y = rng.uniform(-box, box), rng.uniform(-box, box)
        if free_space_violation(world, (x, y, th)) is None and (x, y) != world.goal[:2]:
            out.append((x, y, th))
    return out


@dataclass(frozen=True)
class _F32Ellipse(Ellipse):
    rot: tuple[float, float] = (1.0, 0.0)

    @property
    def rotation(self) -> tuple[float, float]:
        return self.rot


@dataclass(frozen=True)
class _F32Box(Box):
    rot: tuple[float, float] = (1.0, 0.0)

    @property
    def rotation(self) -> tuple[float, float]:
        return self.rot


@dataclass(frozen=True)
class _F32BoxWorkspace(BoxWorkspace):
    rot: tuple[float, float] = (1.0, 0.0)

    @property
    def rotation(self) -> tuple[float, float]:
        return self.rot


def f32(v: float) -> float:
    return float(np.float32(v))


def f32_polynomial(o: Polynomial) -> Polynomial:
    """The polynomial the float build evaluates: its centre and centred coefficients
    (``o.centred``, as the params hold them) rounded to float32, written back in absolute
    x, y exactly (rationals) and rounded to double (the reference's form)."""
    from nfgen.world.polynomial import shifted_terms

    centre = pair_f32(o.center)
    centred = tuple((i, j, f32(c)) for i, j, c in o.centred)
    exact = shifted_terms(centred, (-centre[0], -centre[1]))
    terms = tuple((i, j, float(c)) for (i, j), c in sorted(exact.items()) if float(c) != 0.0)
    return replace(o, center=centre, terms=terms)


def pair_f32(p) -> tuple[float, float]:
    return (f32(p[0]), f32(p[1]))


def float32_world(world):
    """The world as the float build holds it: every canonical number rounded to float32
    (centres, cos and sin, half-axes, coefficients), so that the reference defines the
    function the float code evaluates."""

    def pair(p):
        return tuple(map(f32, p))

    def shape(o):
        if isinstance(o, Obstacle):
            return replace(o, center=pair(o.center), radius=f32(o.rho), margin=0.0)
        if isinstance(o, Polynomial):
            return f32_polynomial(o)
        cls = _F32Box if isinstance(o, Box) else _F32Ellipse
        kw = {"exponent": o.exponent} if isinstance(o, Box) else {}
        return cls(
            center=pair(o.center), half_axes=pair(o.axes), margin=0.0, rot=pair(o.rotation), **kw
        )

    ws = world.workspace
    if isinstance(ws, Workspace):
        fws = replace(ws, center=pair(ws.center), radius=f32(ws.radius))
    else:
        fws = _F32BoxWorkspace(
            center=pair(ws.center),
            half_size=pair(ws.half_size),
            exponent=ws.exponent,
            rot=pair(ws.rotation),
        )
    return replace(
        world,
        workspace=fws,
        goal=pair(world.goal),
        obstacles=tuple(shape(o) for o in world.obstacles),
        gains=Gains(
            **{k: f32(v) for k, v in world.gains.__dict__.items() if k != "beta_scale"},
            beta_scale=math.exp(f32(log_beta_scale_of(world))),
        ),
    )
