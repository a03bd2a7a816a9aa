"""simulate / experiment / eval output (issue #14, item 7): eps_s as used, the clearances
split, the convergence tolerances, units, tidy poses, the paper's figures only for the
paper world, u from the SymPy backend, help for every option."""

from __future__ import annotations

import json
import math
import re
import textwrap

import pytest

from nfgen import cli

SEVEN = textwrap.dedent(
    """
    [workspace]
    center = [0.0, 0.0]
    radius = 4.0
    [goal]
    pose = [0.0, 0.0, 0.0]
    [gains]
    kappa = 8.0  # nfgen tune-kappa: certified above 5.31 (at 5 V has spurious minima)
    k_w = 0.1
    a = 0.5
    b_bar = 1.5
    eps_g = 1e-4
    eps_e = 0.1
    eps_f = 0.01
    [saddle]
    eps_s = 0.02
    a1 = 0.25
    a2 = 2.0
    w = 6.283185307179586
    b1 = 0.05
    [robot]
    wheel_radius = 0.025
    track = 0.145
    wheel_speed_max = 12.0
    """
)
OBSTACLES = [  # x, y, radius (margin 0.2 each)
    (0.0, -1.2, 0.15),
    (0.2, 1.1, 0.12),
    (-1.3, 0.3, 0.14),
    (1.4, 0.2, 0.13),
    (-2.2, -1.5, 0.2),
    (2.0, -1.8, 0.15),
    (-0.8, 2.4, 0.18),
]


@pytest.fixture(scope="module")
def seven(tmp_path_factory) -> str:
    text = SEVEN + "".join(
        f"[[obstacle]]\ncenter = [{x}, {y}]\nradius = {r}\nmargin = 0.2\n" for x, y, r in OBSTACLES
    )
    path = tmp_path_factory.mktemp("w") / "seven.toml"
    path.write_text(text)
    return str(path)


def _json(capsys, *args: str) -> dict:
    assert cli.main([*args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_eps_s_is_reported_as_used(seven, capsys) -> None:
    start = ("--start", "3.0,0.5,0")
    assert _json(capsys, "simulate", seven, *start, "--duration", "0.1")["options"]["eps_s"] == 0.02
    given = _json(capsys, "simulate", seven, *start, "--duration", "0.1", "--saddle", "0.05")
    assert given["options"]["eps_s"] == 0.05
    off = _json(capsys, "simulate", seven, *start, "--duration", "0.1", "--saddle", "off")
    assert off["options"]["eps_s"] is None


def test_clearances_split_by_boundary(seven, capsys) -> None:
    # 0.02 s at <= 0.3 m/s (12 rad/s wheels of radius 0.025 m): the robot moves < 0.01 m,
    # so both clearances are those of the start pose, computed here by hand.
    x, y = 3.5, 0.4
    out = _json(capsys, "simulate", seven, "--start", f"{x},{y},0", "--duration", "0.02")
    obstacle = min(math.hypot(x - ox, y - oy) - (r + 0.2) for ox, oy, r in OBSTACLES)
    workspace = 4.0 - math.hypot(x, y)
    assert out["obstacle_clearance"] == pytest.approx(obstacle, abs=0.01)
    assert out["workspace_clearance"] == pytest.approx(workspace, abs=0.01)
    assert workspace < obstacle  # the case the old single number got wrong in its description
    assert out["min_clearance"] == min(out["obstacle_clearance"], out["workspace_clearance"])


def test_simulate_text_has_units_and_explains_t_converge_05(capsys) -> None:
    assert cli.main(["simulate", "--start", "-2,-0.48,1.5"]) == 0
    out = capsys.readouterr().out
    assert "||q - goal|| stays < 0.05" in out and "||q - goal|| stays < 0.01" in out
    for line in out.splitlines()[1:]:
        value = line.split("  ")[-1].strip()
        if re.search(r"\d", value) and "fraction" not in line and "eps_s" not in line:
            assert re.search(r"\b(s|m|times|rad)$", value), line
    data = _json(capsys, "simulate", "--start", "-2,-0.48,1.5")
    assert data["convergence_tolerance"] == {"t_converge": 0.01, "t_converge_05": 0.05}
    assert data["t_converge_05"] <= data["t_converge"]


def test_paper_figures_only_for_the_paper_world(seven, capsys) -> None:
    assert cli.main(["experiment", "1", "3"]) == 0
    out = capsys.readouterr().out
    assert "paper 15 s" in out and "(Fig. 2)" in out
    assert "start [-1.7366, 0, 0]" in out  # the saddle of eq. (4) on the x axis, no 3.8e-65
    assert not re.search(r"\de-\d", out)
    assert cli.main(["experiment", seven, "1"]) == 0
    out = capsys.readouterr().out
    assert "paper" in out.splitlines()[0] and "not the paper's" in out
    assert "paper 15" not in out and "Fig. 2" not in out
    data = _json(capsys, "experiment", seven, "1")
    assert data["paper_world"] is False and data["experiments"]["1"]["paper"] is None
    assert data["experiments"]["1"]["ours"]["eps_s"] == 0.02
    assert {"obstacle_clearance", "workspace_clearance"} <= set(data["experiments"]["1"]["ours"])


def test_experiment_takes_the_world_after_the_numbers(seven, capsys) -> None:
    """`nfgen experiment 1 my.toml` was an argparse error (invalid int value)."""
    assert cli.main(["experiment", "1", seven]) == 0
    after = capsys.readouterr().out
    assert cli.main(["experiment", seven, "1"]) == 0
    assert capsys.readouterr().out == after
    assert cli.main(["experiment", "1", seven, seven]) == 2
    assert "numbered 1-5" in capsys.readouterr().err


def test_experiment_says_how_long_a_run_that_did_not_converge_lasted(capsys) -> None:
    """Reference algorithm in the workshop (tests/data/workshop.toml, c = 1: V is flat):
    it does not converge; the row says for how long it ran instead of "-"."""
    from pathlib import Path

    shop = str(Path(__file__).parent / "data" / "workshop.toml")
    assert cli.main(["experiment", shop, "2"]) == 0
    row = next(r for r in capsys.readouterr().out.splitlines() if "t_converge" in r)
    assert re.search(r"ours\s+> \d+(\.\d+)? s$", row), row


def test_eval_sympy_prints_u_and_agrees_with_the_generated_c(seven, capsys) -> None:
    pose = ("--pose", "1,0.5,0.3")
    ref = _json(capsys, "eval", seven, *pose)
    c = _json(capsys, "eval", seven, *pose, "--backend", "c")
    for key in ("u_new", "u_ref"):  # eqs. (7)-(10) and (31): SymPy against generated C
        assert ref[key] == pytest.approx(c[key], rel=1e-12)
    assert cli.main(["eval", seven, *pose]) == 0
    assert "u_new  = [v, omega]" in capsys.readouterr().out


def test_every_option_of_every_command_has_help() -> None:
    parser = cli.build_parser([])
    sub = next(a for a in parser._actions if a.dest == "command")
    missing = [
        f"{name} {act.option_strings or act.dest}"
        for name, p in sub.choices.items()
        for act in p._actions
        if act.dest not in ("help", "world_option") and not act.help
    ]
    assert missing == []


def test_poses_print_tidy() -> None:
    from nfgen.commands.output import fmt_pose

    assert fmt_pose([-1.736648994506670, 3.805e-65, -0.0]) == "[-1.7366, 0, 0]"
    assert fmt_pose([-2, -0.48, 1.5]) == "[-2, -0.48, 1.5]"


def test_linearize_prints_q0_tidy_with_units(capsys) -> None:
    assert cli.main(["linearize", "--at", "1.736648994506670,3.805e-65,0"]) == 0
    assert "q0 = [1.7366, 0, 0] [m, m, rad]" in capsys.readouterr().out
