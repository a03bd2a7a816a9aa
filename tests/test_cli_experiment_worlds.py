"""``nfgen experiment`` on worlds that are not the paper's (a new user's audit: experiments
1 and 2 ran from the paper's start although it lay outside the world, every step an error
code, exit 0; a world without a saddle gave a traceback for experiments 3-5)."""

from __future__ import annotations

import json
from pathlib import Path

from conftest import run_cli

from nfgen.commands.simulate import controller_error_lines
from nfgen.synthetic import world_toml

#: A world of our own around (5, 5): the paper's start (-2, -0.48) is far outside it.
AWAY = world_toml([(5.5, 5.0, 0.3, 0.1)], workspace=(5.0, 5.0, 2.0), goal=(6.2, 5.0, 0.0))


def _world(tmp_path: Path, text: str, name: str) -> Path:
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return path


def test_the_paper_start_outside_the_world_is_refused(tmp_path: Path) -> None:
    path = _world(tmp_path, AWAY, "away")
    plots = tmp_path / "plots"
    proc = run_cli("experiment", str(path), "1", "2", "--plot", str(plots))
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and "error: --start: " in lines[0], lines
    assert "the paper's start [-2.0, -0.48, 1.5]" in lines[0] and "outside" in lines[0]
    assert not plots.exists() and proc.stdout == ""


def test_start_option_runs_experiments_1_and_2_in_another_world(tmp_path: Path) -> None:
    path = _world(tmp_path, AWAY, "away")
    proc = run_cli("experiment", str(path), "1", "2", "--start", "3.8,5.2,0.3", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["paper_world"] is False
    for n in ("1", "2"):
        ours = out["experiments"][n]["ours"]
        assert ours["start"] == [3.8, 5.2, 0.3] and out["experiments"][n]["paper"] is None
        assert ours["controller_errors"] == 0 and ours["min_clearance"] > 0
    assert out["experiments"]["1"]["ours"]["converged"]


def test_start_option_in_the_paper_world_hides_only_the_moved_figures() -> None:
    proc = run_cli("experiment", "1", "--start", "-2,0.8,0", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["paper_world"] is True and out["experiments"]["1"]["paper"] is None
    assert out["experiments"]["1"]["ours"]["start"] == [-2.0, 0.8, 0.0]


def test_a_start_inside_an_obstacle_is_refused(tmp_path: Path) -> None:
    path = _world(tmp_path, AWAY, "away")
    proc = run_cli("experiment", str(path), "1", "--start", "5.5,5.0,0")
    assert proc.returncode == 2 and "error: --start: " in proc.stderr and "inside" in proc.stderr


def test_saddle_experiments_in_a_world_without_saddles(tmp_path: Path) -> None:
    path = _world(tmp_path, world_toml([], goal=(1.0, 0.0, 0.0)), "empty")
    proc = run_cli("experiment", str(path), "3")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert "no saddle point" in proc.stderr and len(proc.stderr.splitlines()) == 1


def test_controller_errors_are_reported_in_the_text() -> None:
    assert controller_error_lines({"controller_errors": 0}) == []
    (line,) = controller_error_lines({"controller_errors": 4001}, "  ")
    assert line.startswith("  WARNING:") and "4001 step(s)" in line
