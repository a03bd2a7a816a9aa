"""Command-line values a user can mistype that once gave a traceback, a silent wrap or a
long silence: a heading of 1e300 rad (OverflowError in the reference's digit estimate;
the float build overflows (theta - theta_goal)^2), --dps 100000 (minutes without output)
and a negative --seed (numpy's ValueError in sweep; simulate wrapped it to 2^64 - 1).
Each must give exit 2 and one line naming the flag."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import run_cli

from nfgen.world import default_world, free_space_violation


@pytest.mark.parametrize(
    ("argv", "flag"),
    [
        (("eval", "--pose", "1,0.5,1e300"), "--pose"),
        (("eval", "--pose", "1,0.5,-2e4", "--backend", "c"), "--pose"),
        (("eval", "--pose", "1,0.5,0", "--dps", "100000"), "--dps"),
        (("eval", "--pose", "1,0.5,0", "--dps", "29"), "--dps"),
        (("linearize", "--at", "0,0,1e300"), "--at"),
        (("simulate", "--start", "-2,-0.48,1e300", "--duration", "1"), "--start"),
        (("simulate", "--start", "-2,-0.48,1.5", "--duration", "1", "--seed", "-1"), "--seed"),
        (("sweep", "--random", "2", "--workers", "1", "--seed", "-1"), "--seed"),
        (("sweep", "--random", "2", "--workers", "1", "--seed", "-1", "--json"), "--seed"),
    ],
)
def test_out_of_range_values_are_refused_under_their_flag(argv, flag) -> None:
    proc = run_cli(*argv)
    assert proc.returncode == 2, (proc.returncode, proc.stderr[-2000:])
    assert "Traceback" not in proc.stderr + proc.stdout
    if "--json" in argv:
        assert f'"place": "{flag}"' in proc.stdout
    else:
        lines = proc.stderr.splitlines()
        assert len(lines) == 1 and f"error: {flag}: " in lines[0], lines


def test_heading_limit_is_the_coordinate_limit() -> None:
    world = default_world()
    assert free_space_violation(world, (-2.0, -0.48, 1.0e4)) is None
    assert "heading" in free_space_violation(world, (-2.0, -0.48, -1.0001e4))
    assert free_space_violation(world, (-2.0, -0.48)) is None  # positions only


def test_empty_name_is_refused() -> None:
    proc = run_cli("eval", "--pose", "0,0,0", "--name", "")
    assert proc.returncode == 2 and "error: --name: world name ''" in proc.stderr


def test_check_of_a_directory_that_does_not_exist_says_so(tmp_path) -> None:
    proc = run_cli("generate", "--check", "--out", str(tmp_path / "none"), "--no-casadi")
    assert proc.returncode == 1 and "does not exist: nothing has been generated there" in (
        proc.stderr
    )
    assert not (tmp_path / "none").exists()


def test_experiment_numbers_as_a_range() -> None:
    import json

    proc = run_cli("experiment", "1..2", "--json")
    assert proc.returncode == 0, proc.stderr
    assert list(json.loads(proc.stdout)["experiments"]) == ["1", "2"]


def test_usage_errors_under_json_are_a_json_document() -> None:
    import json

    for argv, words in (
        (("eval", "--json"), "required: --pose"),
        (("eval", "--pose", "1,0.5,0", "--bogus", "--json"), "unrecognized arguments: --bogus"),
    ):
        proc = run_cli(*argv)
        assert proc.returncode == 2
        doc = json.loads(proc.stdout)["error"]
        assert words in doc["problem"] and doc["exit_code"] == 2 and "--help" in doc["fix"]
        assert "Traceback" not in proc.stderr
    proc = run_cli("eval")  # without --json: argparse's text only
    assert proc.returncode == 2 and proc.stdout == ""


def test_a_vector_given_with_spaces_gets_the_comma_form_as_its_fix() -> None:
    """`--pose 1.0 -1.0 0.3` (what a new user types first): argparse takes 1.0 and leaves
    the rest unrecognised; the error says how to write the vector, in text and in JSON."""
    import json

    world = str(Path(__file__).parents[1] / "nfgen" / "worlds" / "paper.toml")
    proc = run_cli("eval", world, "--pose", "1.0", "-1.0", "0.3")
    assert proc.returncode == 2 and proc.stdout == ""
    assert "unrecognized arguments: -1.0 0.3; fix: " in proc.stderr
    assert "one comma-separated value" in proc.stderr and "--pose 1.0,-1.0,0.3" in proc.stderr
    proc = run_cli("eval", "--pose", "1.0", "-1.0", "0.3", "--json")
    doc = json.loads(proc.stdout)["error"]
    assert "comma-separated" in doc["fix"] and doc["exit_code"] == 2
    proc = run_cli("eval", world, "--pose", "1.0,", "-1.0,", "0.3")  # spaces after commas
    assert "--pose takes its vector as one comma-separated value" in proc.stderr
    proc = run_cli("eval", "--pose", "1,0.5,0", "--bogus")  # not numbers: argparse's own
    assert "unrecognized arguments: --bogus" in proc.stderr and "fix:" not in proc.stderr
    proc = run_cli("generate", world, "5")  # a number, but no vector option: no hint
    assert "unrecognized arguments: 5" in proc.stderr and "fix:" not in proc.stderr
