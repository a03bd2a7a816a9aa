"""The runtime consumes generated bundles (issue 18, item 2).

The simulator and the bindings compile the C of a bundle directory written by
``nfgen generate`` (or, for a world without one, of a bundle the same generator writes
into the cache), checked against ``manifest.json``; an edited file is refused.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from conftest import run_cli

from nfgen.runtime.bindings import NfLibrary
from nfgen.runtime.bundles import BundleError, cached_bundle, load_bundle
from nfgen.runtime.sim import SimOptions, Simulator
from nfgen.world import default_world, parse_world

REPO = Path(__file__).resolve().parent.parent
EXTRA = """
[[obstacle]]
center = [2.0, 2.0]
radius = 0.2
margin = 0.1

[[obstacle]]
center = [-2.5, 2.0]
radius = 0.3
margin = 0.1

[[obstacle]]
center = [2.0, -2.5]
radius = 0.25
margin = 0.1
"""


@pytest.fixture(scope="module")
def seven(tmp_path_factory) -> tuple[Path, Path]:
    """A 7-obstacle world file and the bundle ``nfgen generate`` wrote for it."""
    tmp = tmp_path_factory.mktemp("seven")
    paper = (REPO / "nfgen" / "worlds" / "paper.toml").read_text()
    head, tail = paper.split("[gains]", 1)
    path = tmp / "seven.toml"
    # kappa 8: valid for these obstacles (at the paper's 5 two spurious minima appear)
    tail = tail.replace("kappa = 5.0", "kappa = 8.0", 1)
    assert "kappa = 8.0" in tail
    path.write_text(head + EXTRA + "\n[gains]" + tail)
    proc = run_cli("generate", str(path), "--out", str(tmp / "bundle"), "--no-casadi")
    assert proc.returncode == 0, proc.stderr
    return path, tmp / "bundle"


def _world(path: Path):
    return parse_world(path.read_bytes(), source=str(path), name=path.stem)


def test_bindings_compile_the_bundle_byte_for_byte(seven) -> None:
    path, bundle = seven
    world = _world(path)
    assert world.n_obstacles == 7
    lib = NfLibrary(world, "double", bundle=bundle)
    for name in ("seven.c", "seven.h"):
        assert lib.sources["nf_" + name] == (bundle / ("nf_" + name)).read_text()
    code, out = lib.evaluate((-3.0, -1.0, 0.0))
    assert code == 0 and 0.0 < out["V"] < 1.0
    # The cached bundle comes from the same generator: the same evaluation, to the bit.
    assert NfLibrary(world, "double").evaluate((-3.0, -1.0, 0.0)) == (code, out)


def test_the_checked_in_paper_bundle_is_what_the_cache_generates() -> None:
    world = default_world()
    theirs = load_bundle(REPO / "generated" / "paper", world)
    ours = cached_bundle(world)
    for precision in ("double", "float"):
        assert ours.c_sources(precision) == theirs.c_sources(precision)
    assert (ours.directory / "manifest.json").exists()


def test_an_edited_bundled_source_is_refused(seven, tmp_path) -> None:
    path, bundle = seven
    edited = tmp_path / "edited"
    shutil.copytree(bundle, edited)
    src = edited / "nf_seven.c"
    src.write_text(src.read_text().replace("return", "return /* patched */", 1))
    world = _world(path)
    with pytest.raises(BundleError, match=r"differs from manifest\.json") as err:
        _ = NfLibrary(world, "double", bundle=edited).lib
    assert err.value.place == str(src)
    with pytest.raises(BundleError, match=r"differs from manifest\.json"):
        _ = Simulator(world, "double", edited).lib
    # and through the CLI: exit 2, one message naming the file, no traceback
    proc = run_cli("simulate", str(path), "--start", "-3,-1,0", "--bundle", str(edited))
    assert proc.returncode == 2
    assert f"{src}: sha256" in proc.stderr and "Traceback" not in proc.stderr


def test_a_bundle_of_another_world_is_refused(seven, tmp_path) -> None:
    path, _ = seven
    with pytest.raises(BundleError, match="generated from another world") as err:
        load_bundle(REPO / "generated" / "paper", _world(path))
    # the fix names this world's file, not a placeholder
    assert f"nfgen generate {path} --out " in err.value.fix


def test_a_bundle_of_the_same_file_under_another_name_says_to_give_the_name(seven) -> None:
    """Generated with --name: the fix is the same --name, not a regeneration."""
    import dataclasses

    path, bundle = seven
    world = dataclasses.replace(_world(path), name="other")
    with pytest.raises(BundleError, match="this file under another name") as err:
        load_bundle(bundle, world)
    assert "give --name seven" in err.value.fix


def test_a_bundle_missing_a_file_is_refused(seven, tmp_path) -> None:
    path, bundle = seven
    broken = tmp_path / "broken"
    shutil.copytree(bundle, broken)
    (broken / "nf_seven_float.h").unlink()
    with pytest.raises(BundleError, match="cannot be read"):
        load_bundle(broken, _world(path))
    (broken / "manifest.json").write_text("{not json")
    with pytest.raises(BundleError, match="cannot be read as JSON"):
        load_bundle(broken, _world(path))


def test_a_damaged_cache_entry_is_generated_again(seven) -> None:
    path, _ = seven
    world = _world(path)
    entry = cached_bundle(world).directory
    cached_bundle.cache_clear()
    (entry / "nf_seven.c").write_text("int broken;\n")
    again = cached_bundle(world)
    assert again.directory == entry
    manifest = json.loads((entry / "manifest.json").read_text())
    assert "nf_seven.c" in manifest["files"] and "int broken" not in again.texts["nf_seven.c"]


def test_simulator_runs_the_bundle(seven) -> None:
    path, bundle = seven
    world = _world(path)
    res = Simulator(world, "double", bundle).run((-3.0, -1.0, 0.0), SimOptions(duration=2.0))
    assert res.code == 0 and res.summary()["finite"]


def test_an_unreadable_manifest_in_the_cache_is_regenerated(tmp_path, monkeypatch) -> None:
    """The cache is nfgen's own: an unreadable manifest there is regenerated, while an
    --out directory with one is refused (nothing shows which files nfgen wrote)."""
    from nfgen.fsio import OutputPathError, check_replaceable

    monkeypatch.setenv("NFGEN_CACHE", str(tmp_path / "cache"))
    cached_bundle.cache_clear()
    world = default_world()
    first = cached_bundle(world)
    (first.directory / "manifest.json").write_text("{trunc")
    cached_bundle.cache_clear()
    again = cached_bundle(world)
    assert json.loads((again.directory / "manifest.json").read_text())["files"]
    cached_bundle.cache_clear()
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "manifest.json").write_text("{trunc")
    with pytest.raises(OutputPathError, match="not a readable nfgen manifest"):
        check_replaceable(tmp_path / "out")
