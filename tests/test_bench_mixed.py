"""The mixed 64-obstacle world of `nfgen bench` (issue #11: its step at most 1.5 times an
all-circle world's): each shape lies inside the circle it replaces, so the mixed world is
as valid as the lattice world, and the box room holds the circular workspace."""

from __future__ import annotations

import numpy as np
import pytest

from nfgen.analysis.boundary import polylines
from nfgen.benchmarks.bench import bench_world
from nfgen.benchmarks.mixed import PART_KINDS, mixed_world, text
from nfgen.world import default_world
from nfgen.world.shapes import workspace_beta


def test_mixed_world_shapes_lie_inside_the_circles_they_replace() -> None:
    circles = bench_world(default_world(), 64)
    mixed = mixed_world(circles)
    assert len({o.kind for o in mixed.obstacles}) == 4 and mixed.workspace.kind == "box"
    for c, m in zip(circles.obstacles, mixed.obstacles, strict=True):
        if m is c:
            continue  # kept as a circle
        for line in polylines(m):
            d = np.hypot(line[:, 0] - c.center[0], line[:, 1] - c.center[1])
            assert d.max() < c.rho
    ws = circles.workspace
    t = np.linspace(0, 2 * np.pi, 720)
    rim_x, rim_y = ws.center[0] + ws.radius * np.cos(t), ws.center[1] + ws.radius * np.sin(t)
    assert (workspace_beta(mixed.workspace, rim_x, rim_y) >= -1e-12).all()


def test_the_parts_replace_the_kinds_in_turn() -> None:
    """The breakdown's worlds (benchmarks/mixed.py, parts): the box room with kinds 1..k
    replaced, each a step from the last, the last the mixed world itself."""
    circles = bench_world(default_world(), 64)
    kinds = [o.kind for o in mixed_world(circles).obstacles]
    for k in range(5):
        w = mixed_world(circles, k)
        assert w.workspace == mixed_world(circles).workspace
        pairs = zip(w.obstacles, circles.obstacles, strict=True)
        replaced = [i for i, (o, c) in enumerate(pairs) if o is not c]
        assert replaced == [i for i in range(64) if 0 < i % 5 <= k]
        assert [o.kind for o in w.obstacles if o.kind != "circle"] == [kinds[i] for i in replaced]
    assert mixed_world(circles, 4) == mixed_world(circles) and len(PART_KINDS) == 4


def test_parts_text() -> None:
    parts = {
        "room_excess_ns": 42.0,
        "excess_per_obstacle_ns": {"ellipse": 5.0, "box p=2": 6.3},
        "counts": {"ellipse": 13, "box p=2": 13},
        "allowed_per_shape_ns": 1.58,
        "measured_per_shape_ns": 5.46,
    }
    row = {"n": 64, "kinds": ["box"], "circles_ns": 1000.0, "mixed_ns": 1600.0, "ratio": 1.6,
           "within_target": False, "target_ratio": 1.5, "passes": 3, "poses": 10,
           "parts": parts}  # fmt: skip
    out = text(row)
    assert "the box room +42 ns; then per obstacle over a circle: ellipse +5.0 ns (x13), " in out
    assert "box p=2 +6.3 ns (x13)" in out
    assert "the target allows 1.6 ns per shape over a circle" in out and "take 5.5 ns" in out


def test_text_states_the_ratio_and_the_target() -> None:
    row = {"n": 64, "kinds": ["box"], "circles_ns": 1000.0, "mixed_ns": 1600.0,
           "ratio": 1.6, "within_target": False, "target_ratio": 1.5, "passes": 3,
           "poses": 10}  # fmt: skip
    assert "ratio 1.60 (ABOVE the target 1.5" in text(row)
    assert "eval_packed" in text(row) and "scalar eval" not in text(row)
    row |= {"newton_mixed_ns": 1700.0, "newton_ratio": 1.7, "circles_no_errno_ns": 1040.0}
    assert "(the boxes' Newton roots): mixed 1700 ns: ratio 1.70; circles with it 1040" in text(row)
    row |= {"scalar_circles_ns": 500.0, "scalar_mixed_ns": 2000.0, "scalar_ratio": 4.0}
    assert "scalar eval: circles 500 ns, mixed 2000 ns: ratio 4.00" in text(row)
    assert "float eval_packed" not in text(row)
    row |= {"float_circles_ns": 400.0, "float_mixed_ns": 900.0, "float_ratio": 2.25,
            "float_poses": 9}  # fmt: skip
    assert "float eval_packed: circles 400 ns, mixed 900 ns: ratio 2.25 (9 poses)" in text(row)
    assert "not timed: why" in text({"n": 64, "kinds": ["box"], "skipped": "why"})


def test_a_shaped_world_is_not_timed_as_its_own_circles() -> None:
    """The hand-written loops and the CasADi baseline know circles only: for a shaped world
    of N obstacles the main table times the lattice world of N circles, not the shapes
    read as circles."""
    from importlib import resources

    from nfgen.benchmarks.bench import circles_only
    from nfgen.world import parse_world

    room_file = resources.files("nfgen.worlds").joinpath("room.toml")
    room = parse_world(room_file.read_bytes(), source="room.toml")
    assert not circles_only(room)
    timed = bench_world(room, room.n_obstacles)
    assert circles_only(timed) and timed.gains == room.gains
    paper = default_world()
    assert bench_world(paper, paper.n_obstacles).obstacles == paper.obstacles


def test_lane_ops_counts_every_kind_and_a_box_costs_most() -> None:
    """benchmarks/lane_ops.py (docs/performance.md's instruction table) finds each group's
    loops in the generated source and counts their instructions."""
    import shutil

    from nfgen.benchmarks import lane_ops
    from nfgen.runtime.build import compiler

    if not shutil.which("objdump"):
        pytest.skip("objdump (binutils) not installed")
    rows = lane_ops.measure(compiler())
    assert set(rows) == {"circle", "ellipse", "box2", "box4", "polynomial2"}
    ops = {k: r["arithmetic"] for k, r in rows.items()}
    assert 10 < ops["circle"] < ops["ellipse"] < ops["box2"] <= ops["box4"], ops
    assert all(r["div_sqrt"] >= 1 for r in rows.values()), rows  # 1/f in every factor


def test_tail_times_every_count_in_both_precisions() -> None:
    """benchmarks/tail.py (docs/performance.md's tail figures) runs its worlds: the first
    k circles of one lattice world, k = N, N + 1, N + 4, N + 8 (N + 1: a masked step)."""
    from nfgen.benchmarks import tail

    rows = tail.measure(8, passes=1, poses=50)
    assert set(rows) == {"double", "float"}
    for by_k in rows.values():
        assert sorted(by_k) == [8, 9, 12, 16] and all(0 < v < 1e6 for v in by_k.values())
