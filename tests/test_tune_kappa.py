"""``nfgen tune-kappa`` (#16.2): the smallest certified kappa, by bisection on the certification.

V = C / (C^kappa + beta)^(1/kappa) (eq. (3) with C of eq. (5)) is a navigation function for
kappa large enough (Koditschek-Rimon). The tests check the answer independently of the
bisection: the spurious minima reported at ``kappa_lower`` are minima of V there by the
50-digit reference (gradient zero: the Newton step is below 1e-9 m; the Hessian's (x, y)
block positive definite), and the world at ``kappa`` passes ``nfgen critical-points``.
"""

from __future__ import annotations

import json
from pathlib import Path

import mpmath
import pytest
from conftest import run_cli

from nfgen.analysis.tune import round_up, with_kappa, world_text_with_kappa
from nfgen.derive.reference import evaluate
from nfgen.synthetic import world_toml
from nfgen.world import default_world_bytes, parse_world

#: A 7-obstacle world of our own (not the paper's): radii 0.2..0.4 m, margins 0.1 m.
SEVEN = world_toml(
    [
        (1.5, 0.5, 0.3, 0.1),
        (-1.2, 1.4, 0.4, 0.1),
        (-1.0, -1.6, 0.35, 0.1),
        (2.2, -1.8, 0.3, 0.1),
        (0.2, 2.6, 0.3, 0.1),
        (-2.8, 0.1, 0.4, 0.1),
        (0.6, -0.9, 0.2, 0.1),
    ],
    goal=(0.3, 0.2, 0.0),
)
KEYS = {"kappa", "kappa_lower", "spurious_minima_at_lower", "certified", "evaluations", "seconds"}


@pytest.fixture(scope="module", params=["paper", "seven"])
def tuned(request, tmp_path_factory: pytest.TempPathFactory):
    root = tmp_path_factory.mktemp(request.param)
    path = root / f"{request.param}.toml"
    path.write_bytes(default_world_bytes() if request.param == "paper" else SEVEN.encode())
    out = root / "tuned.toml"
    proc = run_cli("tune-kappa", str(path), "--json", "--write", str(out))
    assert proc.returncode == 0, proc.stderr
    world = parse_world(path.read_bytes(), source=str(path), name=request.param)
    return world, path, out, json.loads(proc.stdout)


def test_json_has_the_issue_keys_and_bisects_to_one_percent(tuned) -> None:
    _, _, _, doc = tuned
    assert doc.keys() >= KEYS
    assert doc["certified"] is True
    assert doc["kappa_lower"] is not None  # both worlds have spurious minima at kappa = 1
    assert 1.0 < doc["kappa"] / doc["kappa_lower"] <= 1.01
    assert doc["evaluations"] == len(doc["tried"]) and doc["seconds"] > 0
    assert all(isinstance(q, list) and len(q) == 3 for q in doc["spurious_minima_at_lower"])
    assert doc["spurious_minima_at_lower"]
    assert doc["recommended"] >= doc["kappa"] * 1.25 and doc["recommended_certified"]
    assert doc["checks_above"] and all(c["certified"] for c in doc["checks_above"])


def test_spurious_minima_at_lower_are_minima_by_the_reference(tuned) -> None:
    world, _, _, doc = tuned
    lower = with_kappa(world, doc["kappa_lower"])
    for q in doc["spurious_minima_at_lower"]:
        ref = evaluate(lower, q, dps=50)
        with mpmath.workdps(50):
            h = mpmath.matrix([[ref.hessian[i][j] for j in range(2)] for i in range(2)])
            step = mpmath.lu_solve(h, mpmath.matrix([ref.grad[0], ref.grad[1]]))
            assert float(mpmath.norm(step)) < 1e-9  # a zero of grad V within 1e-9 m
            assert abs(float(ref.grad[2])) < 1e-12  # theta = goal theta
            ev = mpmath.eigsy(h)[0]
            assert all(v > 0 for v in ev), [float(v) for v in ev]  # a minimum in (x, y)
        assert q[2] == world.goal[2]


def test_world_at_kappa_certifies_and_the_written_copy_is_valid(tuned, tmp_path) -> None:
    world, path, out, doc = tuned
    at_kappa = tmp_path / "at_kappa.toml"
    at_kappa.write_bytes(world_text_with_kappa(path.read_bytes(), str(path), doc["kappa"]))
    proc = run_cli("critical-points", str(at_kappa), "--json")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["valid"] is True
    # --write: the recommended kappa, every other number unchanged, comments kept.
    assert doc["written"] == {"path": str(out), "kappa": doc["recommended"]}
    written = parse_world(out.read_bytes(), source=str(out), name=world.name)
    assert written.gains.kappa == doc["recommended"]
    assert with_kappa(world, doc["recommended"]).obstacles == written.obstacles
    original_comments = [ln for ln in path.read_text().splitlines() if "#" in ln]
    assert original_comments == [ln for ln in out.read_text().splitlines() if "#" in ln]
    assert (
        run_cli("generate", str(out), "--out", str(tmp_path / "gen"), "--no-casadi").returncode == 0
    )


def test_text_output_and_bad_write_path(tmp_path: Path) -> None:
    proc = run_cli("tune-kappa", "--write", str(tmp_path / "missing" / "w.toml"))
    assert proc.returncode == 2 and "--write" in proc.stderr and "does not exist" in proc.stderr
    assert not (tmp_path / "missing").exists()
    proc = run_cli("tune-kappa")  # the paper world; verdicts cached by the module fixture
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("world paper: certified kappa = ")
    assert "recommended kappa = " in proc.stdout and "spurious minimum at" in proc.stdout


def test_round_up_keeps_two_significant_digits() -> None:
    assert round_up(4.665) == 4.7 and round_up(7.0) == 7.0 and round_up(12.01) == 13.0
    assert round_up(0.123) == 0.13 and round_up(999.1) == 1000.0


def test_kappa_rewrite_edits_a_one_line_inline_gains_table() -> None:
    """The form the missing-[gains] fix suggests (one inline-table line at the top) is
    rewritten in place; a form it cannot edit is refused with the value to set by hand."""
    from nfgen.errors import WorldError

    text = default_world_bytes().decode()
    start = text.index("[gains]")
    end = text.index("[saddle]")
    rest = text[:start] + text[end:]
    for head in (
        "gains = { kappa = 5.0, k_w = 0.1, a = 0.5, b_bar = 1.5, eps_g = 1e-4, ",
        "gains = {k_w = 0.1, kappa=5.0, a = 0.5, b_bar = 1.5, eps_g = 1e-4, ",
    ):
        data = (head + "eps_e = 0.1, eps_f = 0.01 }  # pasted\n" + rest).encode()
        before = parse_world(data, source="i.toml", name="i")
        out = world_text_with_kappa(data, "i.toml", 6.5)
        after = parse_world(out, source="i.toml", name="i")
        assert after.gains.kappa == 6.5 and after.gains.k_w == before.gains.k_w
        assert out.decode().splitlines()[0].endswith("}  # pasted")
    dotted = (  # dotted keys: valid TOML, not a form the rewrite edits
        "gains.kappa = 5.0\ngains.k_w = 0.1\ngains.a = 0.5\ngains.b_bar = 1.5\n"
        "gains.eps_g = 1e-4\ngains.eps_e = 0.1\ngains.eps_f = 0.01\n" + rest
    ).encode()
    parse_world(dotted, source="d.toml", name="d")
    with pytest.raises(WorldError, match="cannot be rewritten") as err:
        world_text_with_kappa(dotted, "d.toml", 6.0)
    assert "set kappa = 6.0" in err.value.fix


def test_a_kappa_too_large_is_tuned_downwards(tmp_path: Path) -> None:
    """At kappa = 1000 the single-obstacle world's saddle is degenerate (V flat to rounding
    behind the obstacle), and every kappa above is out of range: the search goes down and
    finds the certified values there instead of reporting none."""
    path = tmp_path / "one.toml"
    one = world_toml(
        [(0.5, 0.0, 0.4, 0.1)],
        workspace=(0.0, 0.0, 3.0),
        goal=(2.0, 0.0, 0.0),
        gains={"kappa": 1000.0},
    )
    path.write_text(one)
    proc = run_cli("critical-points", str(path))
    assert proc.returncode == 1 and "fix: change [gains].kappa" in proc.stderr, proc.stderr
    proc = run_cli("tune-kappa", str(path), "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["certified"] and out["kappa"] < 1000.0 and out["recommended_certified"]
    assert any(t["kappa"] == 1000.0 and not t["certified"] for t in out["tried"])
    assert out["kappa_lower"] is None or out["kappa_lower"] < out["kappa"]
    assert "kappa = 1000.0" in one
    path.write_text(one.replace("kappa = 1000.0", f"kappa = {out['recommended']}"))
    assert run_cli("critical-points", str(path)).returncode == 0


def test_a_certified_larger_world_kappa_is_kept(tuned) -> None:
    """--write never lowers a certified kappa (a new user's world converged in 63 s at the
    margin value 4.1, in 38 s at its own kappa 5): the paper world's 5 is certified and
    above 3.73 x 1.25, so it is recommended; the seven-obstacle world's 5 is not certified,
    so the margin value is."""
    world, _, _, doc = tuned
    margin = round_up(doc["kappa"] * 1.25)
    if world.name == "paper":
        assert doc["recommended_reason"] == "world" and doc["recommended"] == 5.0 > margin
    else:
        assert doc["recommended_reason"] == "margin" and doc["recommended"] == margin
    assert doc["recommended_certified"]
