"""The validity gate (#16.1): nfgen acts on the certification.

A world is valid when the certification passes, the goal is the only minimum and every
critical point is nondegenerate (docs/validity.md). The κ = 1 copy of the paper world has
four spurious minima at (±3.0637, ±3.0637) (they merge with saddles as κ grows, eq. (3)'s
V only becomes a navigation function for κ large enough, Koditschek-Rimon): every
command that uses V must refuse it with exit 1, unless --allow-invalid is given.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from conftest import run_cli

from nfgen.analysis import validity
from nfgen.analysis.critical import analyse_critical_points
from nfgen.world import default_world_bytes, parse_world

#: The four spurious minima of the κ = 1 paper world, by symmetry on the diagonals.
SPURIOUS = 3.0637


def kappa_copy(kappa: float) -> bytes:
    text = default_world_bytes().decode()
    assert "kappa = 5.0" in text
    return text.replace("kappa = 5.0", f"kappa = {kappa!r}").encode()


@pytest.fixture(scope="module")
def k1_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("k1") / "paper_k1.toml"
    path.write_bytes(kappa_copy(1.0))
    return path


@pytest.fixture(scope="module")
def k1_report(k1_file: Path):
    text = run_cli("critical-points", str(k1_file))
    return text, run_cli("critical-points", str(k1_file), "--json")


def snapshot(directory: Path) -> dict[str, bytes]:
    return {p.relative_to(directory).as_posix(): p.read_bytes() for p in directory.rglob("*")}


def test_critical_points_exits_1_naming_the_four_spurious_minima(k1_report, k1_file) -> None:
    text, _ = k1_report
    assert text.returncode == 1, text.stderr
    first = text.stdout.splitlines()[0]
    assert "INVALID" in first and "4 spurious minima" in first
    assert f"nfgen tune-kappa {k1_file}" in first
    for sx in ("-", ""):
        for sy in ("-", ""):
            assert f"({sx}{SPURIOUS}, {sy}{SPURIOUS})" in first
    assert "check failed" in text.stderr and "tune-kappa" in text.stderr


def test_critical_points_json_names_the_spurious_minima(k1_report) -> None:
    _, js = k1_report
    assert js.returncode == 1
    doc = json.loads(js.stdout)
    assert doc["valid"] is False
    v = doc["validity"]
    assert v["certified"] is False and v["kappa"] == 1.0
    assert (v["minima"], v["saddles"]) == (5, 8)
    spurious = sorted(v["spurious_minima"])
    assert len(spurious) == 4
    for q in spurious:
        assert abs(abs(q[0]) - SPURIOUS) < 1e-4 and abs(abs(q[1]) - SPURIOUS) < 1e-4


def test_detection_regions_stay_inside_the_free_space_and_warn(k1_report) -> None:
    # The saddles at (±4.34, 0), (0, ±4.34) of the κ = 1 world: ||grad V|| < eps_s almost
    # everywhere. The measured area cannot exceed the free space (pi (5^2 - 4 0.33^2)),
    # the linearised area (10^7 m^2) is not reported, and a warning says what to change.
    text, js = k1_report
    free = math.pi * (25.0 - 4 * 0.33**2)
    doc = json.loads(js.stdout)
    regions = [p["detection_region"] for p in doc["critical_points"] if "detection_region" in p]
    assert regions
    for r in regions:
        assert r["area"] <= free
        assert r["bbox"][0] >= -5.0 and r["bbox"][1] <= 5.0
        assert r["linearised_area"] is None or r["linearised_area"] <= free
    big = [r for r in regions if r["free_space_fraction"] > 0.5]
    assert len(big) == 4 and all(r["reaches_boundary"] and r["warning"] for r in big)
    assert "warning: saddle #" in text.stderr and "eps_s" in text.stderr
    assert "kappa" in text.stderr


def test_generate_refuses_and_leaves_the_output_untouched(k1_file, tmp_path) -> None:
    out = tmp_path / "out"
    out.mkdir()  # a previous generation (a manifest listing the files)
    (out / "nf_old.c").write_text("/* a previous generation */\n")
    (out / "manifest.json").write_text('{"files": {"nf_old.c": ""}}')
    before = snapshot(out)
    proc = run_cli("generate", str(k1_file), "--out", str(out))
    assert proc.returncode == 1, proc.stderr
    assert snapshot(out) == before and sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("nfgen generate: check failed: ")
    assert "4 spurious minima" in lines[0] and "nfgen tune-kappa" in lines[0]
    assert "--allow-invalid" in lines[0]
    fresh = tmp_path / "fresh"
    assert run_cli("generate", str(k1_file), "--out", str(fresh)).returncode == 1
    assert not fresh.exists()


def test_generate_with_the_override_writes_and_records_certified_false(k1_file, tmp_path) -> None:
    out = tmp_path / "out"
    proc = run_cli("generate", str(k1_file), "--out", str(out), "--no-casadi", "--allow-invalid")
    assert proc.returncode == 0, proc.stderr
    assert "warning" in proc.stderr
    manifest = json.loads((out / "manifest.json").read_text())
    v = manifest["validity"]
    assert v["certified"] is False and v["kappa"] == 1.0
    assert (v["minima"], v["saddles"]) == (5, 8) and len(v["spurious_minima"]) == 4
    assert v["certification"]["passed"] is True and v["certification"]["unresolved"] == 0


@pytest.mark.parametrize(
    "args",
    [
        ("simulate", "--start", "3,3,0"),
        ("sweep", "--grid", "2,2"),
        ("experiment", "1"),
    ],
    ids=["simulate", "sweep", "experiment"],
)
def test_commands_using_v_refuse_an_invalid_world(k1_file, args) -> None:
    command, *rest = args
    proc = run_cli(command, str(k1_file), *rest)
    assert proc.returncode == 1, proc.stderr[-2000:]
    assert proc.stdout == ""
    assert f"nfgen {command}: check failed: " in proc.stderr and "spurious minima" in proc.stderr


def test_checked_in_manifest_records_a_certified_paper_world() -> None:
    manifest = Path(__file__).resolve().parents[1] / "generated" / "paper" / "manifest.json"
    v = json.loads(manifest.read_text())["validity"]
    assert v["certified"] is True and v["kappa"] == 5.0
    assert (v["minima"], v["saddles"], v["degenerate"]) == (1, 4, 0)
    assert v["spurious_minima"] == [] and v["certification"]["unresolved"] == 0


def test_verdict_is_cached_by_content_and_a_repeat_does_no_analysis(
    tmp_path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("NFGEN_CACHE", str(tmp_path))
    monkeypatch.delenv("NFGEN_NO_CACHE", raising=False)
    world = parse_world(kappa_copy(1.0), source="a.toml", name="a")
    first = validity.check_validity(world)
    assert not first.certified and not first.cached
    import nfgen.analysis.critical as critical

    def no_analysis(*args, **kwargs):
        raise AssertionError("the analysis ran again")

    monkeypatch.setattr(critical, "analyse_critical_points", no_analysis)
    # Same numbers under another name and file: same verdict, from the cache.
    renamed = parse_world(kappa_copy(1.0) + b"\n# a comment\n", source="b.toml", name="b")
    again = validity.check_validity(renamed)
    assert again.cached and again.manifest_json() == first.manifest_json()
    with pytest.raises(AssertionError, match="ran again"):  # other numbers: not cached
        validity.check_validity(parse_world(kappa_copy(1.5), source="c.toml", name="c"))


def test_verdict_reasons_degenerate_and_failed_certification(paper_world) -> None:
    # A certification that failed or a degenerate point makes the world invalid even
    # without spurious minima (the verdict is built from the analysis alone).
    analysis = analyse_critical_points(paper_world, regions=False)
    assert validity.verdict_of(paper_world, analysis).certified
    analysis.certification.failures.append("1 box(es) could not be excluded")
    v = validity.verdict_of(paper_world, analysis)
    assert not v.certified and "certification failed" in v.problem()
    analysis.certification.failures.clear()
    analysis.points[1].kind = "degenerate"
    analysis.morse.degenerate = 1
    v = validity.verdict_of(paper_world, analysis)
    assert not v.certified and "degenerate" in v.problem()
