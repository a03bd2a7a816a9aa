"""The CLI's analysis on shaped worlds (issue #11 "Done when"; #16 item 1):
`nfgen critical-points` certifies a world mixing all four shapes in a box room (kappa 14;
`nfgen tune-kappa` certifies 10.73 for it) and exits 1 with the spurious minimum named
when kappa is too small; tools that do not support shapes yet refuse them with exit 2
and one clear line."""

from __future__ import annotations

import json

import pytest
from conftest import run_cli

ROOM = """
[workspace]
shape = "box"
center = [0.2, -0.1]
half_size = [3.5, 2.5]
exponent = 3
angle = 0.1

[goal]
pose = [-0.4, 0.3, 0.5]

[[obstacle]]
center = [1.9, 1.2]
radius = 0.25
margin = 0.1

[[obstacle]]
shape = "ellipse"
center = [1.4, -1.1]
half_axes = [0.5, 0.25]
angle = -0.6
margin = 0.1

[[obstacle]]
shape = "box"
center = [-1.8, -1.0]
half_axes = [0.6, 0.35]
angle = 0.4
exponent = 4
margin = 0.1

[[obstacle]]
shape = "polynomial"
center = [-1.7, 1.3]
beta = "(x + 1.7)**2 + 3*(y - 1.3)**2 - 0.12"

[gains]
kappa = KAPPA
k_w = 0.1
a = 0.5
b_bar = 1.5
eps_g = 1e-4
eps_e = 0.1
eps_f = 0.01

[saddle]
eps_s = 0.01

[robot]
wheel_radius = 0.025
track = 0.145
wheel_speed_max = 12.0
"""


@pytest.fixture(scope="module")
def room(tmp_path_factory: pytest.TempPathFactory):
    d = tmp_path_factory.mktemp("room")
    files = {}
    for k in (2.0, 14.0):
        f = d / f"room_k{int(k)}.toml"
        f.write_text(ROOM.replace("KAPPA", str(k)))
        files[k] = f
    return files


def test_critical_points_certifies_a_shaped_room(room) -> None:
    res = run_cli("critical-points", str(room[14.0]), "--json")
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["valid"] and doc["certification"]["passed"]
    assert doc["morse_count"]["holds"] and doc["morse_count"]["euler_characteristic"] == -3
    kinds = [p["kind"] for p in doc["critical_points"]]
    # 1 - N = -3 with the goal the only minimum: saddles - maxima = 4
    assert kinds.count("minimum") == 1
    assert kinds.count("saddle") - kinds.count("maximum") == 4
    assert "Traceback" not in res.stderr


def test_critical_points_names_a_spurious_minimum_of_a_shaped_room(room) -> None:
    res = run_cli("critical-points", str(room[2.0]), "--json")
    assert res.returncode == 1, res.stderr
    doc = json.loads(res.stdout)
    assert not doc["valid"]
    assert doc["validity"]["spurious_minima"]
    assert "spurious minim" in res.stderr and "tune-kappa" in res.stderr


@pytest.mark.parametrize("command", ["verify"])
def test_circle_only_tools_refuse_shapes(room, command: str) -> None:
    res = run_cli(command, str(room[14.0]))
    assert res.returncode == 2
    assert "supports circular obstacles" in res.stderr and "Traceback" not in res.stderr


def test_runtime_guard_refuses_while_the_generated_code_lacks_shapes(
    room, monkeypatch: pytest.MonkeyPatch
) -> None:
    import nfgen.derive.codegen.layout as layout
    from nfgen.api import load_world
    from nfgen.commands.simulate import require_generated_shapes
    from nfgen.errors import WorldError

    world = load_world(room[14.0])

    def lacking(world):
        raise AttributeError("rho")

    monkeypatch.setattr(layout, "param_values", lacking)
    with pytest.raises(WorldError, match="nfgen simulate supports circular"):
        require_generated_shapes(world, "nfgen simulate")


def test_generate_gates_a_shaped_room(room, tmp_path) -> None:
    # #16's gate on a shaped world: the certified room is written with its verdict in the
    # manifest; the kappa = 2 copy is refused (exit 1) and nothing is written.
    out = tmp_path / "ok"
    res = run_cli("generate", str(room[14.0]), "--out", str(out))
    assert res.returncode == 0, res.stderr
    validity = json.loads((out / "manifest.json").read_text())["validity"]
    assert validity["certified"] is True and validity["kappa"] == 14.0
    bad = tmp_path / "bad"
    res = run_cli("generate", str(room[2.0]), "--out", str(bad))
    assert res.returncode == 1 and "spurious minim" in res.stderr
    assert not bad.exists()


@pytest.mark.parametrize("precision", ["double", "float"])
def test_simulate_reaches_the_goal_in_a_shaped_room(room, precision) -> None:
    """Both precisions: the float simulator failed to compile for a shaped world (nf_sim.c's
    shape clearance mixed float and double under -Wdouble-promotion -Werror)."""
    res = run_cli(
        "simulate", str(room[14.0]), "--start", "2.4,-0.2,3.0", "--json", "--precision", precision
    )
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["converged"] is True
    assert doc["obstacle_clearance"] > 0 and doc["workspace_clearance"] > 0
