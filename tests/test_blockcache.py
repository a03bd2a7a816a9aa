"""The printed-block cache: a cached regeneration writes the same bytes as a derivation."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from nfgen import blockcache
from nfgen.derive.codegen.bundle import generate_files
from nfgen.world import default_world


def _generate(out: Path, cache: Path, *extra: str, no_cache: bool = False) -> dict[str, bytes]:
    env = os.environ | {"NFGEN_CACHE": str(cache)}
    env.pop("NFGEN_NO_CACHE", None)
    if no_cache:
        env["NFGEN_NO_CACHE"] = "1"
    proc = subprocess.run(
        [sys.executable, "-m", "nfgen", "generate", "--out", str(out), *extra],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    return {p.name: p.read_bytes() for p in out.iterdir()}


def test_cached_and_derived_generation_are_byte_identical(tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    derived = _generate(tmp_path / "a", cache, no_cache=True)
    assert not cache.exists()  # NFGEN_NO_CACHE=1 neither reads nor writes
    first = _generate(tmp_path / "b", cache)  # cold: derives and fills the cache
    # The cache also holds other entries (validity verdicts, bundles): count the block files.
    entries = sorted(p.name for p in cache.iterdir() if p.name.startswith("c-blocks-"))
    assert [e.split("-")[2] for e in entries] == ["double", "float"], entries
    warm = _generate(tmp_path / "c", cache)
    assert derived == first == warm


def _warm_cache(cache: Path) -> Path:
    """A fresh cache holding the run's printed blocks (after ``paper_generation`` the run's
    cache has them), so that the tests below need not derive just to fill it; an entry
    that is missing there is derived by the first generation, as before."""
    cache.mkdir()
    for precision in ("double", "float"):
        entry = blockcache.entry_path(precision)
        if blockcache.load(precision) is not None:
            shutil.copy2(entry, cache / entry.name)
    return cache


def test_no_casadi_writes_the_same_c_without_importing_sympy(
    tmp_path: Path, paper_generation: Path
) -> None:
    cache = _warm_cache(tmp_path / "cache")
    full = _generate(tmp_path / "a", cache)
    env = os.environ | {"NFGEN_CACHE": str(cache)}
    env.pop("NFGEN_NO_CACHE", None)
    code = (
        "import sys; from nfgen.cli import main; rc = main(['generate', '--no-casadi', "
        f"'--out', {str(tmp_path / 'b')!r}]); "
        "assert 'sympy' not in sys.modules, 'sympy imported'; sys.exit(rc)"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=False
    )
    assert proc.returncode == 0, proc.stderr
    c_only = {p.name: p.read_bytes() for p in (tmp_path / "b").iterdir()}
    assert not any(n.endswith(".casadi") for n in c_only)
    for name in c_only:
        if name != "manifest.json":
            assert c_only[name] == full[name], name
    manifest = json.loads(c_only["manifest.json"])
    assert "casadi" not in manifest and set(manifest["files"]) == set(c_only) - {"manifest.json"}


@pytest.mark.parametrize("content", ["", "{not json", json.dumps({"code": []}), json.dumps([1, 2])])
def test_a_broken_entry_is_rederived_and_replaced(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, content: str
) -> None:
    monkeypatch.setenv("NFGEN_CACHE", str(tmp_path))
    monkeypatch.delenv("NFGEN_NO_CACHE", raising=False)
    path = blockcache.entry_path("double")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(content)
    assert blockcache.load("double") is None
    blocks = blockcache.printed_blocks("double")
    assert blockcache.load("double") == blocks  # rewritten, valid
    files = generate_files(default_world(), with_casadi=False, printed={"double": blocks})
    assert files == generate_files(default_world(), with_casadi=False)


def test_the_key_changes_with_the_derivation(monkeypatch: pytest.MonkeyPatch) -> None:
    a = blockcache.entry_path("double")
    monkeypatch.setattr(blockcache.provenance, "derivation_sha256", lambda: "0" * 64)
    assert blockcache.entry_path("double") != a
    assert blockcache.entry_path("float") != blockcache.entry_path("double")


def test_check_derives_afresh_and_ignores_the_cache(tmp_path: Path, paper_generation: Path) -> None:
    cache = _warm_cache(tmp_path / "cache")
    _generate(tmp_path / "a", cache)
    entry = next(p for p in cache.iterdir() if "-double-" in p.name)
    doc = json.loads(entry.read_text())
    doc["code"]["head"].insert(0, "/* tampered */")
    entry.write_text(json.dumps(doc))
    tampered = _generate(tmp_path / "b", cache)  # a plain run trusts the cache ...
    assert b"/* tampered */" in tampered["nf_paper.c"]
    env = os.environ | {"NFGEN_CACHE": str(cache)}
    repo = Path(__file__).resolve().parents[1]
    for directory, expect in ((repo / "generated" / "paper", 0), (tmp_path / "b", 1)):
        proc = subprocess.run(  # ... --check does not
            [sys.executable, "-m", "nfgen", "generate", "--check", "--out", str(directory)],
            capture_output=True,
            text=True,
            env=env,
            check=False,
        )
        assert proc.returncode == expect, proc.stdout + proc.stderr
