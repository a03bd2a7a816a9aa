"""The runtime's clearance on shaped worlds (runtime/c, issue #11): a lower bound of the
distance to every shape, >= 0 in the free space, so that the escape of eq. (27), which
needs clearance >= its reach, never relies on the circle terms alone."""

from __future__ import annotations

import ctypes
import dataclasses
from pathlib import Path

import numpy as np
import pytest
from shape_sampling import ray_boundary

from nfgen.runtime.sim import Simulator
from nfgen.world import parse_world
from nfgen.world import shapes as sh

DATA = Path(__file__).parent / "data"


def _world(name: str):
    return parse_world((DATA / f"{name}.toml").read_bytes(), f"{name}.toml", name)


def _boundaries(world) -> np.ndarray:
    """Points on every boundary: outlines, polynomials by bisection on 720 rays from
    their centre (star-shaped, the validation certified it)."""
    pts = []
    for k, s in enumerate((world.workspace, *world.obstacles)):
        o = sh.outline(s, 4000)
        if o is None:
            o = [ray_boundary(world, k, phi)[:2] for phi in np.linspace(0, 2 * np.pi, 720)]
        pts.append(np.asarray(o, float))
    return np.vstack(pts)


def _clearance(world):
    """The simulator's C clearance of ``world`` at its default parameters, as (x, y) -> m."""
    sim = Simulator(world, "double")
    fn = getattr(sim.lib, sim.names.prefix + "clearance")
    fn.argtypes = [ctypes.POINTER(sim.Params), ctypes.c_double, ctypes.c_double]
    fn.restype = ctypes.c_double
    p = sim.params()
    return lambda x, y: fn(ctypes.byref(p), x, y)


@pytest.mark.parametrize("name", ["mixed", "mixed_box"])
def test_clearance_is_a_lower_bound_of_the_distance(name) -> None:
    world = _world(name)
    clearance = _clearance(world)
    rng = np.random.default_rng(2)
    edge = _boundaries(world)
    checked = 0
    for _ in range(400):
        x, y = rng.uniform(-3.5, 3.5, 2)
        if float(sh.workspace_beta(world.workspace, x, y)) <= 0 or any(
            float(sh.obstacle_beta(o, x, y)) <= 0 for o in world.obstacles
        ):
            continue
        c = clearance(float(x), float(y))
        true = float(np.min(np.hypot(edge[:, 0] - x, edge[:, 1] - y)))
        assert 0.0 <= c <= true + 1e-9, (x, y, c, true)
        checked += 1
    assert checked > 100


@pytest.mark.parametrize("name", ["mixed", "mixed_box"])
def test_clearance_is_tight_beside_a_shapes_side(name) -> None:
    """Beside the middle of a box's or an ellipse's side (along its shorter axis, delta
    out: the nearest boundary point is the side's middle, the shapes being convex, so the
    distance is delta exactly) the clearance is that distance (the norm bound), not 0 as
    the circumscribed circle alone gave: the escape's guard is not blocked next to every
    long shape."""
    world = _world(name)
    clearance = _clearance(world)
    delta, seen = 0.02, 0
    for k, o in enumerate(world.obstacles):
        if o.kind not in ("ellipse", "box"):
            continue
        others = [q for j, q in enumerate(world.obstacles) if j != k]
        rest = _boundaries(dataclasses.replace(world, obstacles=tuple(others)))
        (a, b), (c, s) = o.axes, o.rotation
        for sign in (1.0, -1.0):
            along = (-s, c) if b <= a else (c, s)
            r = min(a, b) + delta
            x, y = o.center[0] + sign * r * along[0], o.center[1] + sign * r * along[1]
            if float(np.min(np.hypot(rest[:, 0] - x, rest[:, 1] - y))) < 2 * delta:
                continue  # another boundary is about as near
            got = clearance(x, y)
            assert got == pytest.approx(delta, rel=1e-6), (o, x, y, got)
            seen += 1
    assert seen >= 3
