"""World files: the public input format and its validation (issue: foundation, item 2)."""

from __future__ import annotations

import math

import pytest
from conftest import run_cli, world_from_text

from nfgen.errors import WorldError
from nfgen.synthetic import world_toml
from nfgen.world import MAX_WORLD_BYTES, default_world, parse_world

PAPER = default_world()


def test_bundled_paper_world_matches_section_6_2() -> None:
    w = PAPER
    assert w.name == "paper"
    assert w.workspace.center == (0.0, 0.0) and w.workspace.radius == 5.0
    assert w.goal == (0.0, 0.0, 0.0)
    assert [o.center for o in w.obstacles] == [(0.0, -1.0), (0.0, 1.0), (-1.0, 0.0), (1.0, 0.0)]
    assert all(o.radius == 0.13 and o.margin == 0.2 for o in w.obstacles)
    g = w.gains
    assert (g.kappa, g.k_w, g.a, g.b_bar, g.eps_g, g.eps_e, g.eps_f) == (
        5.0,
        0.1,
        0.5,
        1.5,
        1e-4,
        0.1,
        0.01,
    )
    assert (w.robot.wheel_radius, w.robot.track, w.robot.wheel_speed_max) == (0.025, 0.145, 12.0)
    assert w.saddle.eps_s == 0.01


def test_goal_defaults_to_origin_and_margin_to_zero() -> None:
    text = world_toml([(1.0, 1.0, 0.2, 0.0)]).replace("[goal]\npose = [0.0, 0.0, 0.0]\n", "")
    text = text.replace("margin = 0.0\n", "")
    w = world_from_text(text)
    assert w.goal == (0.0, 0.0, 0.0)
    assert w.obstacles[0].margin == 0.0 and w.obstacles[0].rho == 0.2


def _base() -> str:
    return world_toml([(0.0, -1.0, 0.13, 0.2), (0.0, 1.0, 0.13, 0.2)])


# Each case: (label, text transformation, words the message must contain).
BAD = [
    ("unknown table", lambda t: t + "[extra]\nx = 1\n", ["[extra]", "unknown table", "remove"]),
    (
        "unknown key",
        lambda t: t.replace("[gains]\n", "[gains]\nkapa = 5.0\n"),
        ["[gains].kapa", "unknown key"],
    ),
    ("missing table", lambda t: t.replace("[robot]", "[robotx]"), ["[robotx]", "unknown table"]),
    (
        "missing gain",
        lambda t: t.replace("eps_f = 0.01\n", ""),
        ["[gains].eps_f", "missing", "paper: 0.01"],
    ),
    (
        "non-numeric",
        lambda t: t.replace("kappa = 5.0", 'kappa = "five"'),
        ["[gains].kappa", "expected a number"],
    ),
    ("boolean", lambda t: t.replace("kappa = 5.0", "kappa = true"), ["[gains].kappa", "boolean"]),
    ("nan", lambda t: t.replace("k_w = 0.1", "k_w = nan"), ["[gains].k_w", "finite"]),
    ("inf", lambda t: t.replace("radius = 5.0", "radius = inf"), ["[workspace].radius", "finite"]),
    ("zero gain", lambda t: t.replace("a = 0.5", "a = 0.0"), ["[gains].a", "> 0"]),
    (
        "negative radius",
        lambda t: t.replace("radius = 0.13", "radius = -0.13", 1),
        ["[[obstacle]] #1", "radius", "> 0"],
    ),
    (
        "negative margin",
        lambda t: t.replace("margin = 0.2", "margin = -0.1", 1),
        ["[[obstacle]] #1", "margin", ">= 0"],
    ),
    (
        "kappa below 1",
        lambda t: t.replace("kappa = 5.0", "kappa = 0.5"),
        ["[gains].kappa", "[1, 1000]"],
    ),
    (
        "short vector",
        lambda t: t.replace("center = [0.0, 0.0]", "center = [0.0]"),
        ["[workspace].center", "array of 2"],
    ),
    (
        "overlap",
        lambda t: t.replace("center = [0.0, 1.0]", "center = [0.0, -0.5]"),
        ["[[obstacle]] #2", "overlaps obstacle #1", "move them apart"],
    ),
    (
        "touching",
        lambda t: t.replace("center = [0.0, 1.0]", "center = [0.0, -0.34]"),
        ["[[obstacle]] #2", "touches obstacle #1"],
    ),
    (
        "outside workspace",
        lambda t: t.replace("center = [0.0, 1.0]", "center = [0.0, 7.0]"),
        ["[[obstacle]] #2", "outside the workspace"],
    ),
    (
        "crossing workspace",
        lambda t: t.replace("center = [0.0, 1.0]", "center = [0.0, 4.8]"),
        ["[[obstacle]] #2", "crosses or touches"],
    ),
    (
        "goal in obstacle",
        lambda t: t.replace("pose = [0.0, 0.0, 0.0]", "pose = [0.0, -1.1, 0.0]"),
        ["[goal].pose", "inside obstacle #1"],
    ),
    (
        "goal outside",
        lambda t: t.replace("pose = [0.0, 0.0, 0.0]", "pose = [6.0, 0.0, 0.0]"),
        ["[goal].pose", "not inside the workspace"],
    ),
    (
        "syntax",
        lambda t: t.replace("[gains]", "[gains"),
        ["TOML syntax error", "correct the TOML syntax"],
    ),
    (
        "escape ratio",
        lambda t: t.replace("eps_s = 0.01", "eps_s = 0.01\na2 = 10.0\nw = 5.0"),
        ["[saddle]", "a2/w"],
    ),
    (
        "huge coordinate",
        lambda t: t.replace("center = [0.0, 0.0]", "center = [1e6, 0.0]"),
        ["[workspace]", "exceeds"],
    ),
]


@pytest.mark.parametrize(("label", "edit", "words"), BAD, ids=[b[0] for b in BAD])
def test_bad_world_names_place_and_fix(label: str, edit, words: list[str]) -> None:
    text = edit(_base())
    assert text != _base(), "the edit must change the file"
    with pytest.raises(WorldError) as exc:
        parse_world(text.encode(), source="bad.toml", name="bad")
    msg = exc.value.message
    for w in words:
        assert w in msg, f"{label}: {w!r} not in {msg!r}"
    assert "; fix: " in msg


def test_non_utf8_and_oversized_files() -> None:
    with pytest.raises(WorldError, match="offset 2 is not valid UTF-8"):
        parse_world(b"# \xa0\xff", source="bin.toml")
    with pytest.raises(WorldError, match="byte limit"):
        parse_world(b"#" * (MAX_WORLD_BYTES + 1), source="big.toml")


def test_too_many_obstacles() -> None:
    obs = [(0.0, 0.0, 0.001, 0.0)] * 4097
    with pytest.raises(WorldError, match="more than the limit of 4096"):
        parse_world(world_toml(obs).encode(), source="many.toml")


def test_cli_reports_bad_world_with_exit_2_and_no_traceback(tmp_path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(_base().replace("a = 0.5", "a = -1"))
    proc = run_cli("eval", str(bad), "--pose", "2,2,0")
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert "[gains].a" in proc.stderr and "fix:" in proc.stderr
    missing = run_cli("eval", str(tmp_path / "nope.toml"), "--pose", "2,2,0")
    assert missing.returncode == 2 and "world file not found" in missing.stderr


def test_world_name_is_a_c_identifier() -> None:
    w = parse_world(_base().encode(), source="dir/My-World 2.toml")
    assert w.name == "my_world_2"
    with pytest.raises(WorldError, match="not usable as a C prefix"):
        parse_world(_base().encode(), source="x.toml", name="bad-name")


def test_inflated_radius_is_radius_plus_margin() -> None:
    assert math.isclose(PAPER.obstacles[0].rho, 0.33)
