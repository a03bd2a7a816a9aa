"""Hostile world files: numbers out of range and impossible geometry.

See :mod:`hostile_cases` for the table and :mod:`hostile_support` for what "refused"
means: exit 2, one ``nfgen CMD: error: PLACE: PROBLEM; fix: FIX`` line, OUTDIR untouched.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from hostile_cases import VALUE_CASES, grid_obstacles
from hostile_support import (
    Run,
    check_rejected,
    cli_params,
    cli_runs_fixture,
    previous_generation_fixture,
    run_case,
)

from nfgen.errors import WorldError
from nfgen.synthetic import world_toml
from nfgen.world import MAX_OBSTACLES, parse_world

CASES = VALUE_CASES
BY_ID = {c.id: c for c in CASES}
CLI_RUNS = cli_params(CASES)
previous_generation = previous_generation_fixture()
cli_runs = cli_runs_fixture(CASES)


@pytest.mark.parametrize(("case_id", "mode"), CLI_RUNS, ids=[f"{i}-{m}" for i, m in CLI_RUNS])
def test_cli_rejects_hostile_world(
    case_id: str, mode: str, cli_runs: dict[tuple[str, str], Run]
) -> None:
    check_rejected(cli_runs[case_id, mode])


@pytest.mark.parametrize("case_id", [c.id for c in CASES if not c.cli])
def test_main_rejects_hostile_world(
    case_id: str,
    previous_generation: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture,
) -> None:
    check_rejected(run_case(BY_ID[case_id], "generate", tmp_path, previous_generation, capsys))


def test_pairwise_check_at_the_limit_finds_the_one_clash() -> None:
    # 4096 obstacles, the most allowed: 8 million pairs (checked in blocks with numpy),
    # of which the last obstacle's with its neighbour is the only overlap.
    clash = [*grid_obstacles(MAX_OBSTACLES - 1), (-4.0, 0.5, 0.001, 0.0)]
    with pytest.raises(WorldError, match=rf"#{MAX_OBSTACLES} of {MAX_OBSTACLES}.*overlaps"):
        parse_world(world_toml(clash).encode(), source="limit.toml", name="limit")


# -- start-pose clearance (#16.4) ---------------------------------------------------------


@pytest.mark.parametrize(
    ("start", "words"),
    [
        ("0.0,-0.6699,0", ("m from the boundary of obstacle #1", "clearance tolerance 0.0005 m")),
        ("-4.9999,0,0", ("m from the workspace boundary", "clearance tolerance 0.0005 m")),
    ],
    ids=["obstacle", "workspace"],
)
def test_simulate_refuses_a_start_too_close_to_a_boundary(
    start: str, words: tuple[str, ...], tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    from hostile_cases import BASE

    import nfgen.cli

    world = tmp_path / "w.toml"
    world.write_text(BASE)
    code = nfgen.cli.main(["simulate", str(world), "--start", start, "--duration", "1"])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("nfgen simulate: error: --start: ")
    for word in words:
        assert word in lines[0], lines[0]
    assert re.search(r"start pose \[[^]]*\] is [0-9.e+-]+ m from ", lines[0]), lines[0]


def test_clearance_tolerance_is_relative_to_the_world_size() -> None:
    from nfgen.world import clearance_tolerance

    for radius in (0.5, 5.0, 500.0):
        text = world_toml([(0.0, 0.3 * radius, 0.1 * radius, 0.0)], workspace=(0, 0, radius))
        w = parse_world(text.encode(), source="w.toml", name="w")
        assert clearance_tolerance(w) == pytest.approx(1e-4 * radius)
        # the same goal scaled with the world: accepted at every size
        assert w.goal == (0.0, 0.0, 0.0)
