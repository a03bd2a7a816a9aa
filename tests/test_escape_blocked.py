"""The clearance guard of docs/saddle.md keeps the escape of eq. (27) from starting within
one period's reach of a boundary; a robot started at such a saddle stands still for the
whole run. simulate and experiment now say so (a new user's audit: "the robot never moves,
no explanation")."""

from __future__ import annotations

import json
import math
from pathlib import Path

from conftest import run_cli

from nfgen.experiments.summary import escape_blocked
from nfgen.runtime.sim import SimOptions, simulator
from nfgen.synthetic import world_toml
from nfgen.world import nearest_boundary, parse_world

#: Two circles 0.4 m apart (radius + margin 0.3): its saddles lie 0.24 m from them, inside
#: the default escape's reach (0.25 + 0.05) 2 pi / 2 pi = 0.3 m.
GAP = world_toml(
    [(0.0, -0.5, 0.2, 0.1), (0.0, 0.5, 0.2, 0.1)],
    workspace=(0.0, 0.0, 3.0),
    goal=(2.0, 0.0, 0.0),
    gains={"kappa": 8.0},
)
SADDLE = (-0.541353206974413, -0.442154291123219, 0.0)  # nfgen critical-points, #2


def test_a_saddle_within_reach_of_a_boundary_is_reported(tmp_path: Path) -> None:
    world = parse_world(GAP.encode(), source="gap.toml", name="gap")
    d, _ = nearest_boundary(world, *SADDLE[:2])
    assert 0.2 < d < 0.3  # the premise: inside the reach
    res = simulator(world).run(SADDLE, SimOptions(duration=3.0))
    assert res.summary()["saddle_activations"] == 0
    blocked = escape_blocked(world, res, world.saddle.eps_s)
    assert blocked is not None and math.isclose(blocked["reach"], 0.3, rel_tol=1e-12)
    assert math.isclose(blocked["clearance"], d, rel_tol=1e-9)  # circles: exact
    path = tmp_path / "gap.toml"
    path.write_text(GAP)
    start = ",".join(repr(v) for v in SADDLE)
    proc = run_cli("simulate", str(path), f"--start={start}", "--duration", "3")
    assert proc.returncode == 0 and "WARNING: the robot stopped" in proc.stdout, proc.stdout
    proc = run_cli("simulate", str(path), f"--start={start}", "--duration", "3", "--json")
    assert json.loads(proc.stdout)["escape_blocked"]["reach"] == blocked["reach"]


def test_no_report_where_the_escape_runs_or_detection_is_off(paper_world) -> None:
    from nfgen.experiments.experiments import saddle_start

    res = simulator(paper_world).run(saddle_start(paper_world), SimOptions(duration=5.0))
    assert res.summary()["saddle_activations"] == 1
    assert escape_blocked(paper_world, res, paper_world.saddle.eps_s) is None
    world = parse_world(GAP.encode(), source="gap.toml", name="gap")
    still = simulator(world).run(SADDLE, SimOptions(duration=1.0, saddle_detection=False))
    assert escape_blocked(world, still, None) is None


def test_no_report_at_the_goal(tmp_path: Path) -> None:
    """At the goal ||grad V|| < eps_s as well; a converged run near a wall is not 'stopped
    without an escape' (the reviewer's case: the goal 0.2 m from the workspace edge)."""
    from nfgen.world import default_world_bytes

    text = (
        default_world_bytes().decode().replace("pose = [0.0, 0.0, 0.0]", "pose = [4.8, 0.0, 0.0]")
    )
    assert "pose = [4.8, 0.0, 0.0]" in text
    world = parse_world(text.encode(), source="goalwall.toml", name="goalwall")
    res = simulator(world).run((4.0, 0.5, 0.0), SimOptions(duration=30.0))
    assert res.summary()["converged"]
    assert escape_blocked(world, res, world.saddle.eps_s) is None
