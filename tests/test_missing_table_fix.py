"""A world file without [gains], [saddle] or [robot]: the error's fix offers the paper
world's values as one TOML line, and pasting each at the top of the file as printed gives
a world that parses, with the paper's gains, escape constants and robot (the tables stay
required: a robot's wheel data must not default silently)."""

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


def _fix_for(text: bytes) -> tuple[str, str]:
    with pytest.raises(WorldError) as err:
        parse_world(text, source="mine.toml", name="mine")
    m = re.search(r"\[(\w+)\]", err.value.place)
    assert m and err.value.problem == "required table is missing", err.value
    return m.group(1), err.value.fix


def test_pasting_each_fix_gives_the_paper_values() -> None:
    text = GEOMETRY
    seen = []
    for _ in range(3):
        table, fix = _fix_for(text)
        seen.append(table)
        line = fix.split("at the top of the file: ", 1)[1].split(" (then")[0]
        assert line.startswith(f"{table} = {{") and "\n" not in line
        text = line.encode() + b"\n" + text  # pasted as printed, where the fix says
    world = parse_world(text, source="mine.toml", name="mine")
    paper = default_world()
    assert seen == ["gains", "saddle", "robot"]
    assert (world.gains, world.saddle, world.robot) == (paper.gains, paper.saddle, paper.robot)


def test_the_gains_fix_names_tune_kappa_for_the_file() -> None:
    _, fix = _fix_for(GEOMETRY)
    assert "`nfgen tune-kappa FILE --write FILE`" in fix


def test_a_missing_workspace_gets_no_paper_values() -> None:
    _, fix = _fix_for(b"[gains]\nkappa = 5.0\n")
    assert fix.startswith("add a [workspace] table with keys") and "e.g." not in fix
