"""``nfgen verify`` on a world that is not the paper's: a seven-obstacle world of our own."""

from __future__ import annotations

import json

import pytest
from conftest import run_cli

from nfgen.synthetic import world_toml

SEVEN = world_toml(
    [
        (1.5, 0.3, 0.2, 0.1),
        (-1.2, 1.4, 0.25, 0.1),
        (0.4, -2.0, 0.3, 0.1),
        (-2.5, -1.0, 0.2, 0.1),
        (2.8, 2.5, 0.35, 0.1),
        (-0.3, 3.2, 0.2, 0.1),
        (3.5, -1.5, 0.25, 0.1),
    ],
    workspace=(0.0, 0.0, 6.0),
    goal=(0.2, -0.1, 0.3),  # not the origin, not heading 0: the goal frame is exercised
    gains={"kappa": 6.0},
)

#: Rows #15 and #14 ask for (every one must be in the JSON).
KEYS = {
    "eq2",
    "eq3",
    "eq4",
    "eq5",
    "eq6",
    "eq10",
    "eq11",
    "eq12",
    "eq13",
    "eq24",
    "eq25",
    "eq26",
    "sec3_c2",
    "sec3_kappa_minima",
    "critical_points",
    "sec3_vtt",
    "eq14",
    "fd_A",
    "eq17_18",
    "eq20",
    "eq22_prefactor",
    "eq22_matrix",
    "lambda_23",
    "real_sufficient",
    "saddle_unstable",
    "eq27",
    "eq27_lowers_v",
    "eq27_side",
    "sec4_prefactor_speed",
    "sec4_local_far",
    "sec62_controls",
    "sec62_saturation",
    "sec62_ref_saturation",
    "sec62_improvement",
    "sec63_eps_s",
}
FIELDS = {
    "key",
    "section",
    "equation",
    "order",
    "claim",
    "printed",
    "holds",
    "verdict",
    "kind",
    "corrected",
    "explanation",
    "max_error",
    "error_kind",
    "derivation_ok",
    "paper_specific",
    "test",
    "measured",
}


@pytest.fixture(scope="module")
def seven(tmp_path_factory) -> dict:
    path = tmp_path_factory.mktemp("seven") / "seven.toml"
    path.write_text(SEVEN)
    proc = run_cli("verify", str(path), "--json", timeout=900)
    assert proc.returncode in (0, 1), proc.stderr  # never 2 for a valid world
    # On exit 1 the CLI appends its error object after the payload: take the first document.
    out, _ = json.JSONDecoder().raw_decode(proc.stdout)
    return {"rc": proc.returncode, "out": out, "stderr": proc.stderr}


def test_verify_runs_on_a_seven_obstacle_world(seven) -> None:
    out = seven["out"]
    assert out["world"] == "seven"
    assert out["derivation_ok"], [c["key"] for c in out["checks"] if not c["derivation_ok"]]
    assert seven["rc"] == (0 if out["derivation_ok"] else 1)
    keys = {c["key"] for c in out["checks"]}
    assert keys >= KEYS
    for c in out["checks"]:
        assert set(c) >= FIELDS, c["key"]


def test_verify_rows_in_reading_order_with_a_summary(seven) -> None:
    checks = seven["out"]["checks"]
    orders = [tuple(c["order"]) for c in checks]
    assert orders == sorted(orders)
    s = seven["out"]["summary"]
    assert s["total"] == len(checks) and s["do_not_hold"] == sum(not c["holds"] for c in checks)
    # not the paper's world: the headline leaves out the re-enacted Sec. 6 experiments
    assert seven["out"]["paper_world"] is False and s["paper_specific"] > 0
    assert f"of {len(checks) - s['paper_specific']} printed formulas or claims" in s["line"]
    assert f"Not counted: {s['paper_specific']} claims" in s["line"]


def test_verify_finds_this_worlds_points(seven) -> None:
    """The counterexample and the points of H come from this world, not the paper's."""
    by = {c["key"]: c for c in seven["out"]["checks"]}
    q0 = by["eq14"]["measured"]["q0"]
    assert q0 != [0.0, 0.5, 0.0] and q0[2] == pytest.approx(0.3)
    assert by["critical_points"]["holds"]  # goal + 7 saddles at kappa 6
    assert by["sec62_controls"]["paper_specific"] and not by["eq24"]["paper_specific"]
    assert not by["eq24"]["holds"] and by["eq24"]["kind"] == "misprint"


def test_verify_bad_world_is_exit_2(tmp_path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(SEVEN.replace("kappa = 6.0", "kappa = -1.0"))
    proc = run_cli("verify", str(bad))
    assert proc.returncode == 2 and "kappa" in proc.stderr and "Traceback" not in proc.stderr


def test_every_row_names_a_test_that_exists(seven) -> None:
    """Each verdict cites the test that asserts it: the file and the function exist."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    for c in seven["out"]["checks"]:
        path, _, name = c["test"].partition("::")
        text = (root / path).read_text()
        if name:
            assert re.search(rf"def {re.escape(name.split('[')[0])}\(", text), c["test"]


def test_verify_plot_bad_path_is_exit_2_before_any_work(tmp_path) -> None:
    f = tmp_path / "a_file"
    f.write_text("x")
    proc = run_cli("verify", "--plot", str(f / "sub"), timeout=60)
    assert proc.returncode == 2 and "--plot" in proc.stderr and "Traceback" not in proc.stderr
