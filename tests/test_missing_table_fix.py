"""A world file without [gains], [saddle] or [robot]: the error's fix offers the paper
world's values as one TOML line per table (several missing tables in one error), and
pasting them at the top of the file as printed gives a world that parses, with the
paper's gains, escape constants and robot (the tables stay required: a robot's wheel data
must not default silently)."""

from __future__ import annotations

import re

import pytest

from nfgen.errors import WorldError
from nfgen.world import default_world, parse_world

GEOMETRY = b"""[workspace]
center = [0.0, 0.0]
radius = 3.0

[[obstacle]]
center = [1.0, 1.0]
radius = 0.3
"""


def _error_for(text: bytes) -> WorldError:
    with pytest.raises(WorldError) as err:
        parse_world(text, source="mine.toml", name="mine")
    return err.value


def _fix_for(text: bytes) -> tuple[str, str]:
    err = _error_for(text)
    m = re.search(r"\[(\w+)\]", err.place)
    assert m and err.problem == "required table is missing", err
    return m.group(1), err.fix


def test_all_missing_parameter_tables_in_one_error_whose_lines_paste_as_printed() -> None:
    """A new file with its geometry only: one error names [gains], [saddle], [robot] (not
    three round trips), and its fix's lines pasted at the top give the paper's values."""
    err = _error_for(GEOMETRY)
    assert err.place == "mine.toml: [gains], [saddle], [robot]"
    assert err.problem == "required tables are missing"
    assert "`nfgen tune-kappa FILE --write FILE`" in err.fix
    lines = [ln.strip() for ln in err.fix.splitlines()[1:4]]
    assert [ln.split(" = ", 1)[0] for ln in lines] == ["gains", "saddle", "robot"]
    world = parse_world("\n".join(lines).encode() + b"\n" + GEOMETRY, "mine.toml", "mine")
    paper = default_world()
    assert (world.gains, world.saddle, world.robot) == (paper.gains, paper.saddle, paper.robot)


#: The paper's parameter tables as TOML lines, written out here (not taken from the fixes).
PAPER_LINES = {
    "gains": b"gains = { kappa = 5.0, k_w = 0.1, a = 0.5, b_bar = 1.5, eps_g = 0.0001, "
    b"eps_e = 0.1, eps_f = 0.01 }",
    "saddle": b"saddle = { eps_s = 0.01, a1 = 0.25, a2 = 2.0, w = 6.283185307179586, b1 = 0.05 }",
    "robot": b"robot = { wheel_radius = 0.025, track = 0.145, wheel_speed_max = 12.0 }",
}


@pytest.mark.parametrize("table", ["gains", "saddle", "robot"])
def test_one_missing_table_gets_its_own_line_with_the_paper_values(table) -> None:
    text = b"\n".join(v for k, v in PAPER_LINES.items() if k != table) + b"\n" + GEOMETRY
    name, fix = _fix_for(text)
    assert name == table
    line = fix.split("at the top of the file: ", 1)[1].split(" (then")[0]
    assert line.startswith(f"{table} = {{") and "\n" not in line
    world = parse_world(line.encode() + b"\n" + text, source="mine.toml", name="mine")
    paper = default_world()
    assert (world.gains, world.saddle, world.robot) == (paper.gains, paper.saddle, paper.robot)


def test_the_gains_fix_names_tune_kappa_for_the_file() -> None:
    _, fix = _fix_for(PAPER_LINES["saddle"] + b"\n" + PAPER_LINES["robot"] + b"\n" + GEOMETRY)
    assert "`nfgen tune-kappa FILE --write FILE`" in fix


def test_a_missing_workspace_gets_no_paper_values() -> None:
    _, fix = _fix_for(b"[gains]\nkappa = 5.0\n")
    assert fix.startswith("add a [workspace] table with keys") and "e.g." not in fix
