"""Sweep starts are the starts nfgen simulate accepts (a new user's audit: a grid point
exactly on an obstacle's boundary was swept, simulate refuses it), and the sweep says
what its min_clearance is (for shapes a lower bound, where simulate gives the exact one)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli

from nfgen.errors import ArgumentError
from nfgen.experiments.starts import check_starts, grid_starts
from nfgen.synthetic import world_toml
from nfgen.world import clear_of_boundaries, clearance_violation, parse_world

#: One circle of radius + margin 0.5 at (0.5, -2) in a disc of radius 3 around (1, -2):
#: the 3 x 3 grid's cell centre (1, -2) is exactly on its boundary.
ONE = world_toml([(0.5, -2.0, 0.4, 0.1)], workspace=(1.0, -2.0, 3.0), goal=(2.5, -2.0, 0.0))


def _one():
    return parse_world(ONE.encode(), source="one.toml", name="one")


def test_a_grid_point_on_a_boundary_is_not_a_start() -> None:
    world = _one()
    poses = grid_starts(world, 3, 3)
    assert len(poses) == 8 and not any(np.allclose(p[:2], (1.0, -2.0)) for p in poses)
    assert all(clearance_violation(world, p) is None for p in poses)


def test_explicit_starts_on_a_boundary_are_refused() -> None:
    with pytest.raises(ArgumentError, match="closer than the clearance tolerance"):
        check_starts(_one(), [(2.5, -1.0, 0.0), (1.0, -2.0, 0.0)])


def test_the_vector_test_agrees_with_the_scalar_one_in_a_shaped_world() -> None:
    """clear_of_boundaries (one interval test per point, the exact test where it does not
    decide) against clearance_violation, at points 0.1 ... 10 tolerances outside each
    non-polynomial shape's boundary (along its outward radius) and at random free points."""
    import math

    from shape_worlds import boundary_point, mixed_box_world

    from nfgen.world import clearance_tolerance, free_space_violation

    world = mixed_box_world()
    tol = clearance_tolerance(world)
    pts = []
    for o in world.obstacles:
        if o.kind == "polynomial":
            continue
        for phi in np.linspace(0.0, 2 * math.pi, 7, endpoint=False):
            bx, by = boundary_point(o, float(phi))
            dx, dy = bx - o.center[0], by - o.center[1]
            n = math.hypot(dx, dy)
            for k in (0.1, 0.5, 0.9, 1.1, 2.0, 10.0):
                pts.append((bx + k * tol * dx / n, by + k * tol * dy / n))
    rng = np.random.default_rng(3)
    pts += [tuple(q) for q in rng.uniform(-3.0, 3.0, size=(300, 2))]
    pts = [q for q in pts if free_space_violation(world, (*q, 0.0)) is None]
    xy = np.array(pts)
    got = clear_of_boundaries(world, xy[:, 0], xy[:, 1])
    want = np.array([clearance_violation(world, q) is None for q in pts])
    assert (got == want).all()
    assert 0 < (~want).sum() < len(pts)  # both kinds of point are present
    # An oracle that shares no code with either: every point said clear has free space
    # all around it within the tolerance (sampled on rings of radius tol/4 ... tol).
    angles = np.linspace(0.0, 2 * math.pi, 48, endpoint=False)
    for (x, y), ok in zip(pts, got, strict=True):
        if ok:
            for rad in (0.25 * tol, 0.5 * tol, tol):
                for a in angles:
                    q = (x + rad * math.cos(a), y + rad * math.sin(a), 0.0)
                    assert free_space_violation(world, q) is None, (x, y, rad, a)


def test_sweep_json_says_what_min_clearance_is(tmp_path: Path) -> None:
    path = tmp_path / "one.toml"
    path.write_text(ONE)
    proc = run_cli("sweep", str(path), "--grid", "3,3", "--workers", "1", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["n"] == 8 and out["min_clearance_kind"] == "exact"
    assert out["min_clearance"] == min(p["min_clearance"] for p in out["poses"]) > 0


def test_points_inside_shapes_or_outside_the_room_are_never_clear() -> None:
    from shape_worlds import mixed_box_world

    world = mixed_box_world()
    pts = [o.center for o in world.obstacles] + [(10.0, 0.0), (0.1, 50.0)]
    xy = np.array(pts, dtype=float)
    assert not clear_of_boundaries(world, xy[:, 0], xy[:, 1]).any()
    assert all(clearance_violation(world, (*q, 0.0)) for q in pts)
