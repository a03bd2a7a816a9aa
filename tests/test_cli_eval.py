"""``nfgen eval``: the reference and the backends print the same numbers."""

from __future__ import annotations

import json

import pytest
from conftest import run_cli

from nfgen.synthetic import lattice_obstacles, world_toml


def _eval(*args: str) -> dict:
    proc = run_cli("eval", *args, "--json")
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


@pytest.fixture(scope="module")
def reference_eval() -> dict:
    """``nfgen eval --pose -2,-0.48,1.5 --json`` (the default backend, the reference): one
    run shared by the tests below, which used to repeat the same deterministic command."""
    return _eval("--pose", "-2,-0.48,1.5")


def test_eval_paper_start_pose_json_keys(reference_eval: dict) -> None:
    out = reference_eval
    assert set(out) >= {"V", "grad", "hessian", "pose"}
    assert out["pose"] == [-2.0, -0.48, 1.5]
    assert (
        len(out["grad"]) == 3
        and len(out["hessian"]) == 3
        and all(len(r) == 3 for r in out["hessian"])
    )
    assert 0 < out["V"] < 1
    assert out["hessian"][0][1] == out["hessian"][1][0]


@pytest.mark.parametrize(("backend", "tol"), [("c", 1e-12), ("casadi", 1e-12), ("c-float", 1e-5)])
def test_backends_agree_with_reference(backend: str, tol: float, reference_eval: dict) -> None:
    ref = reference_eval
    got = _eval("--pose", "-2,-0.48,1.5", "--backend", backend)
    assert abs(got["V"] - ref["V"]) <= tol
    for a, b in zip(got["grad"], ref["grad"], strict=True):
        assert abs(a - b) <= tol * 10
    for ra, rb in zip(got["hessian"], ref["hessian"], strict=True):
        for a, b in zip(ra, rb, strict=True):
            assert abs(a - b) <= tol * 100


def test_eval_seven_obstacle_world(tmp_path) -> None:
    path = tmp_path / "seven.toml"
    path.write_text(world_toml(lattice_obstacles(7, seed=5)))
    out = _eval(str(path), "--pose", "4,0.1,0.3")
    assert out["world"] == "seven" and 0 < out["V"] < 1


def test_pose_in_obstacle_is_an_error() -> None:
    proc = run_cli("eval", "--pose", "0,-1,0")
    assert proc.returncode == 2 and "inside obstacle #1" in proc.stderr
    assert "Traceback" not in proc.stderr
    bad = run_cli("eval", "--pose", "1,2")
    assert bad.returncode == 2 and "expected 3" in bad.stderr


def test_every_backend_names_the_shape_a_pose_is_inside() -> None:
    """The generated code says only ERR_OUTSIDE; the command names the obstacle for every
    backend alike (it used to for the reference and CasADi only)."""
    from pathlib import Path

    yard = str(Path(__file__).parent / "data" / "yard.toml")
    want = (
        "--pose: pose [1.0, -1.45, 0.0] is inside obstacle #2 (box, centre [1.0, -2.0], "
        "half-axes + margin [0.85, 0.55])"
    )
    for backend in ("sympy", "c", "c-float", "casadi"):
        proc = run_cli("eval", yard, "--pose", "1,-1.45,0", "--backend", backend)
        assert proc.returncode == 2 and want in proc.stderr, (backend, proc.stderr)
