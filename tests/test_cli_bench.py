"""``nfgen bench`` measures what it is asked and says what its columns are (issue #14,
item 4). The measurement itself is replaced by a stub: these tests are about arguments
and output, not speed (speed is for ``nfgen bench`` itself)."""

from __future__ import annotations

import json

import pytest

from nfgen import cli
from nfgen.benchmarks.bench import BACKENDS
from nfgen.commands.bench import COST_LEGEND, FLOAT_LEGEND, REGEN_LEGEND, STEP_LEGEND


def _row(n: int, timed: bool = True) -> dict:
    row = {
        "n": n,
        "derive_s": 3.0 + n,
        "regen_s": 0.5 + n,
        "casadi_derive_s": 2.0 + n,
        "c_bytes": 1000 * n,
        "text_bytes": 300 * n,
    }
    if timed:
        stat = {"median": 100.0 * n, "min": 90.0 * n, "max": 120.0 * n}
        row |= {
            "timing": {b: stat for b in BACKENDS},
            "ratio_to_casadi": 0.5,
            "ratio_to_hand": 1.2,
            "ratio_to_indep": 1.1,
            "simulation": {"nfgen_ms": 8.7, "casadi_ms": 12.0},
        }
    return row


MCU_CALLS: list[int] = []


@pytest.fixture
def calls(monkeypatch):
    import nfgen.benchmarks.bench as bench

    seen: list[dict] = []

    def run(world, ns, passes=31, poses=1000, with_sim=True, progress=None, regen_only=()):
        seen.append({"world": world, "ns": list(ns), "regen_only": tuple(regen_only)})
        out = {}
        for n in regen_only:  # the library's order: regeneration-only first
            out[str(n)] = _row(n, timed=False)
            progress and progress(out[str(n)])
        for n in ns:
            out[str(n)] = _row(n)
            progress and progress(out[str(n)])
        return out

    monkeypatch.setattr(bench, "run", run)
    from nfgen.commands import bench_mcu

    monkeypatch.setattr(bench_mcu, "measure", lambda: None)  # no qemu run here
    monkeypatch.setattr(bench, "machine", lambda: {"cpu": "test"})
    from nfgen.commands import bench_mcu

    def no_mcu():  # the emulated MCU is not measured here
        MCU_CALLS.append(1)

    monkeypatch.setattr(bench_mcu, "measure", no_mcu)
    import nfgen.benchmarks.certification as certification  # (validity, #16.5) no cost here

    monkeypatch.setattr(certification, "measure", lambda world, ns: {})
    import nfgen.benchmarks.mixed as mixed  # (shapes, #11) no cost here either

    monkeypatch.setattr(mixed, "measure", lambda world, n, passes=31: {})
    return seen


def test_regen_n_is_off_unless_given(calls, capsys) -> None:
    assert cli.main(["bench", "--n", "4,16", "--json"]) == 0
    assert calls[-1]["regen_only"] == ()
    doc = json.loads(capsys.readouterr().out)
    assert set(doc) == {"4", "16", "cost_model", "machine", "world"}
    # the paper world has 4 circles: N = 4 times it, N = 16 a synthetic lattice
    assert doc["world"] == "paper" and doc["4"]["obstacles"] == "world"
    assert doc["16"]["obstacles"] == "synthetic lattice of circles"
    assert cli.main(["bench", "--n", "4", "--regen-n", "1024", "--json"]) == 0
    assert calls[-1]["regen_only"] == (1024,)
    doc = json.loads(capsys.readouterr().out)
    assert doc["cost_model"] == {} and "two or more timed N" in doc["cost_model_note"]


def test_no_mcu_skips_the_emulated_section(calls) -> None:
    MCU_CALLS.clear()
    assert cli.main(["bench", "--n", "4", "--json", "--no-mcu"]) == 0
    assert MCU_CALLS == []
    assert cli.main(["bench", "--n", "4", "--json"]) == 0
    assert MCU_CALLS == [1]


def test_rows_in_n_order_aligned_and_every_column_explained(calls, capsys) -> None:
    assert cli.main(["bench", "--n", "64,4,16", "--regen-n", "1024"]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    first_cells = [ln.split()[0] for ln in lines if ln[:1].isdigit()]
    # Timed tables (double, float beside double) 4, 16, 64; then the regeneration table
    # 4, 16, 64, 1024 (N order).
    assert first_cells == ["4", "16", "64", "4", "16", "64", "4", "16", "64", "1024"]
    step_header = next(i for i, ln in enumerate(lines) if ln.startswith("N "))
    block = lines[step_header : step_header + 5]  # header, rule, 3 rows
    assert len({len(ln.rstrip()) for ln in block}) == 1, block  # right edges line up
    for column in ("nfgen C", "CasADi C", "hand", "indep C", "x CasADi", "x hand", "x indep"):
        assert column in STEP_LEGEND
    for column in ("warm", "cold", "CasADi [s]", ".c", ".text", "sim", "sim CasADi"):
        assert column in REGEN_LEGEND
    for column in ("float C", "float / C", "fixed C", "fixed float", "fixed float / C"):
        assert column in FLOAT_LEGEND
    for column in ("per obstacle", "fixed"):
        assert column in COST_LEGEND
    assert STEP_LEGEND.split()[0] in out and REGEN_LEGEND.split()[0] in out


def test_world_is_the_first_argument_and_world_option_is_deprecated(
    calls, capsys, tmp_path
) -> None:
    from importlib import resources

    path = tmp_path / "mine.toml"
    path.write_text(resources.files("nfgen").joinpath("worlds/paper.toml").read_text())
    assert cli.main(["bench", str(path), "--n", "4", "--json"]) == 0
    assert calls[-1]["world"].name == "mine"
    capsys.readouterr()
    assert cli.main(["bench", "--world", str(path), "--n", "4", "--json"]) == 0
    assert calls[-1]["world"].name == "mine"
    assert "--world is deprecated" in capsys.readouterr().err
    assert cli.main(["bench", str(path), "--world", str(path), "--n", "4"]) == 2


def test_every_bench_option_has_help() -> None:
    parser = cli.build_parser(["bench"])
    sub = next(a for a in parser._actions if a.dest == "command").choices["bench"]
    for action in sub._actions:
        if action.dest in ("help", "world_option"):
            continue
        assert action.help, action.dest
