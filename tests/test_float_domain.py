"""Issue #17: large worlds in both precisions, V <= 1 in float, the float domain.

The expected values are the 50-digit reference (``nfgen eval`` with the default sympy
backend, eq. (4) evaluated in mpmath), never the generated code. A backend gives the
right value (to the accuracy targets of docs/numerics.md) or an error code; never status
OK with a wrong value.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from conftest import run_cli
from shaped_worlds import room_world

from nfgen.derive.codegen import precision as render
from nfgen.float_domain import NEAR_SHIFT, RENORM_BLOCK, TINY, domain_warnings
from nfgen.runtime.bindings import NfLibrary
from nfgen.world import default_world_bytes, parse_world

#: The input of issue #17 (found by fuzz/run.py, eval_float).
POSE_17 = "-9184.705078125,1.1920928955078125e-07,0"


def _world_text(radius: float = 5.0, kappa: float = 5.0, goal: str = "[3.0, 3.0, 0.0]") -> str:
    """The paper world with another workspace radius and kappa. The goal moves to (3, 3):
    at 1e4 m the goal clearance rule (1e-4 x the radius, issue #16) refuses the paper's
    goal, 0.67 m from the obstacles."""
    text = default_world_bytes().decode()
    text = text.replace("radius = 5.0", f"radius = {radius!r}", 1)
    text = text.replace("pose = [0.0, 0.0, 0.0]", f"pose = {goal}", 1)
    return text.replace("kappa = 5.0", f"kappa = {kappa!r}", 1)


def _write(tmp_path: Path, name: str, text: str) -> str:
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return str(path)


def _eval(path: str, pose: str, backend: str) -> tuple[int, dict | None, str]:
    args = ("eval", path, f"--pose={pose}", "--json")
    proc = run_cli(*args, "--backend", backend)
    out = json.loads(proc.stdout) if proc.returncode == 0 else None
    return proc.returncode, out, proc.stderr


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def test_issue_17_input_in_a_10_km_world_is_right_in_both_precisions(tmp_path) -> None:
    # Eq. (4) at C ~ 8.4e7: the float build used to return V = 0, grad V = 0, status OK
    # (the product of the workspace and 4 obstacle factors, ~8e38, overflowed float).
    # The issue's own world (goal at the origin) is now refused: a clear error, exit 2.
    rc, _, err = _eval(
        _write(tmp_path, "big0", _world_text(10000.0, goal="[0.0, 0.0, 0.0]")), POSE_17, "c-float"
    )
    assert rc == 2 and "clearance" in err and "Traceback" not in err
    path = _write(tmp_path, "big", _world_text(radius=10000.0))
    _, ref, _ = _eval(path, POSE_17, "sympy")
    assert ref is not None and 0.5 < ref["V"] < 1
    rc, dbl, err = _eval(path, POSE_17, "c")
    assert rc == 0, err
    assert abs(dbl["V"] - ref["V"]) <= 1e-12 * ref["V"]
    assert _rel(dbl["grad"], ref["grad"]) <= 1e-9
    rc, flt, err = _eval(path, POSE_17, "c-float")
    assert rc == 0, err
    assert abs(flt["V"] - ref["V"]) <= 2.0**-14 * ref["V"]
    assert _rel(flt["grad"], ref["grad"]) <= 1e-4
    assert "warning" not in err  # inside the float domain


def test_beyond_the_float_range_float_refuses_and_double_is_right(tmp_path) -> None:
    # kappa = 1 in the 10 km world: beta^(1/kappa) reaches ~8e38 > 1/FLT_MIN, so
    # W = D^(-1/kappa) is not a normal float. Float: a clear error; double: the value.
    path = _write(tmp_path, "big_k1", _world_text(radius=10000.0, kappa=1.0))
    _, ref, _ = _eval(path, POSE_17, "sympy")
    rc, dbl, err = _eval(path, POSE_17, "c")
    assert rc == 0, err
    assert abs(dbl["V"] - ref["V"]) <= 1e-12 * ref["V"]
    assert "float code: beta can reach" in err  # the world validation's warning
    rc, flt, err = _eval(path, POSE_17, "c-float")
    assert rc == 2 and flt is None
    assert "ERR_NONFINITE" in err and "Traceback" not in err


def test_double_at_1e4_m_and_kappa_1000_agrees_with_the_reference(tmp_path) -> None:
    # The analogous scale for double: the largest world and the largest kappa allowed.
    path = _write(tmp_path, "bigk", _world_text(radius=10000.0, kappa=1000.0))
    # Poses where 1 - V is representable (elsewhere it is below 1e-308 and grad V = 0).
    for pose in ("3.02,3.01,0.1", "3.3,2.8,0.4", "2.6,3.4,-2", "3.5,3,0"):
        _, ref, _ = _eval(path, pose, "sympy")
        rc, dbl, err = _eval(path, pose, "c")
        assert rc == 0, err
        assert abs(dbl["V"] - ref["V"]) <= 1e-12 * max(ref["V"], 1e-300)
        assert _rel(dbl["grad"], ref["grad"]) <= 1e-9


def test_float_v_never_exceeds_one() -> None:
    # Eq. (4): V = C (C^kappa + beta)^(-1/kappa) <= 1. Before the clamp, at kappa = 10 the
    # float build returned 1.0000003576 at this pose (rounding of kappa log C).
    lib = NfLibrary(parse_world(default_world_bytes(), name="paper"), "float")
    prm = lib.default_params
    prm.kappa = 10.0
    code, out = lib.evaluate((-0.13769347965717316, -4.998103618621826, -3.8275680541992188), prm)
    assert code == 0 and out["V"] <= 1.0
    rng = np.random.default_rng(17)
    worst = 0.0
    for _ in range(3000):
        a = rng.uniform(0, 2 * math.pi)
        r = 5.0 * (1.0 - 10.0 ** rng.uniform(-8, 0))
        code, out = lib.evaluate((r * math.cos(a), r * math.sin(a), rng.normal() * 4), prm)
        if code == 0:
            worst = max(worst, out["V"])
    assert 0.999 < worst <= 1.0


def test_paper_world_is_inside_both_domains() -> None:
    assert domain_warnings(parse_world(default_world_bytes(), name="paper")) == ()


def _with_obstacles(*obstacles: tuple[float, float, float]) -> str:
    text = default_world_bytes().decode()
    extra = "".join(
        f"\n[[obstacle]]\ncenter = [{x!r}, {y!r}]\nradius = {r!r}\n" for x, y, r in obstacles
    )
    head, gains = text.split("[gains]", 1)
    return head + extra + "\n[gains]" + gains


def test_tiny_radius_warns_for_float_only() -> None:
    # (2^-6 rho^2)^4 < FLT_MIN for rho = 1e-5 m: the product of a block may underflow.
    got = domain_warnings(parse_world(_with_obstacles((3.0, 3.0, 1e-5)).encode(), name="w"))
    assert len(got) == 1 and got[0].startswith("float code: a radius of 1e-05 m"), got


def test_circles_1e_13_m_apart_warn_and_1e_9_m_do_not() -> None:
    a = (2.0, 2.0, 1e-3)
    close = _with_obstacles(a, (2.002 + 1e-13, 2.0, 1e-3))
    got = domain_warnings(parse_world(close.encode(), name="w"))
    assert any(w.startswith("float code: two circles are only") for w in got), got
    apart = _with_obstacles(a, (2.002 + 1e-9, 2.0, 1e-3))
    assert domain_warnings(parse_world(apart.encode(), name="w")) == ()


def test_domain_constants_match_the_c_emitter() -> None:
    assert RENORM_BLOCK == render.RENORM_BLOCK
    assert NEAR_SHIFT == render.NEAR_SHIFT
    assert TINY["float"] == np.finfo(np.float32).tiny
    assert TINY["double"] == np.finfo(np.float64).tiny


def test_a_tiny_beta_scale_warns() -> None:
    # V ~ C (c beta)^(-1/kappa) near the goal: c = 1e-200 makes V a step there.
    text = default_world_bytes().decode().replace("kappa = 5.0", "kappa = 5.0\nbeta_scale = 1e-200")
    got = domain_warnings(parse_world(text.encode(), name="w"))
    assert any(w.startswith("beta_scale: c beta(goal)") for w in got), got
    ok = default_world_bytes().decode().replace("kappa = 5.0", "kappa = 5.0\nbeta_scale = 1e-20")
    assert domain_warnings(parse_world(ok.encode(), name="w")) == ()


def test_float_controls_where_b_alone_overflows_float() -> None:
    """On a chair's boundary in the room, kappa 9.92: |grad V| = 4.3e16, the heading
    across grad V and theta = theta_g, so g = 0 and b = b_bar |L^T grad V| / (sqrt(TINY)
    eps_g) ~ 6e39 > FLT_MAX; u only needs b e_i (e_i = 0), which the head computes as
    (b sg)(e_i / sg). Float returned ERR_NONFINITE there (fuzz finding F12,
    docs/reliability.md); now both precisions give OK and the same controls."""
    room = room_world()
    got = {}
    for precision in ("float", "double"):
        lib = NfLibrary(room, precision)
        p = lib.params()
        p.kappa = float.fromhex("0x1.3d93eep+3")  # the world's ln c kept (as the fuzzer did)
        got[precision] = [lib.evaluate(q, p) for q in ((0.4, -1.0, 0.0), (0.4, -1.0, 1e-3))]
    for (cf, of), (cd, od) in zip(got["float"], got["double"], strict=True):
        assert cf == cd == 0
        assert of["grad"][1] > 1e16
        uf, ud = np.array(of["u_new"] + of["u_ref"]), np.array(od["u_new"] + od["u_ref"])
        assert np.isfinite(uf).all()
        assert np.abs(uf - ud).max() <= 1e-5 * max(np.abs(ud).max(), 1e-30), (uf, ud)
