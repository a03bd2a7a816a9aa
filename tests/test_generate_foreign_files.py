"""nfgen generate replaces its output directory whole; it must never take a user's files
with it (a new user's audit: ``--out .`` deleted the world file and firmware_main.c next
to it, and the API's ``generate(out=<a file>)`` turned the file into a directory)."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import run_cli

import nfgen
from nfgen.errors import NfgenError


def _snapshot(d: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(d.iterdir())}


def test_cli_refuses_a_directory_with_a_users_files(tmp_path: Path) -> None:
    work = tmp_path / "work"
    work.mkdir()
    (work / "firmware_main.c").write_text("int main(void) { return 0; }\n")
    before = _snapshot(work)
    proc = run_cli("generate", "--out", ".", "--no-casadi", cwd=work)
    assert proc.returncode == 2, proc.stderr
    assert "holds files nfgen did not write (firmware_main.c)" in proc.stderr
    assert "error: --out: " in proc.stderr and len(proc.stderr.splitlines()) == 1
    assert _snapshot(work) == before and sorted(p.name for p in tmp_path.iterdir()) == ["work"]


def test_a_previous_generation_is_replaced(tmp_path: Path) -> None:
    out = tmp_path / "gen"
    assert run_cli("generate", "--out", str(out)).returncode == 0
    proc = run_cli("generate", "--out", str(out), "--no-casadi")  # fewer files than before
    assert proc.returncode == 0, proc.stderr
    assert not any(p.suffix == ".casadi" for p in out.iterdir())
    (out / "notes.txt").write_text("mine\n")
    proc = run_cli("generate", "--out", str(out), "--no-casadi")
    assert proc.returncode == 2 and "notes.txt" in proc.stderr
    assert (out / "notes.txt").read_text() == "mine\n"


def test_api_refuses_a_file_and_a_users_directory(tmp_path: Path) -> None:
    world_file = tmp_path / "my.toml"
    world_file.write_bytes(nfgen.world.default_world_bytes())
    with pytest.raises(NfgenError, match="exists and is not a directory"):
        nfgen.generate(None, out=world_file, casadi=False)
    assert world_file.read_bytes() == nfgen.world.default_world_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["my.toml"]
    with pytest.raises(NfgenError, match="holds files nfgen did not write"):
        nfgen.generate(None, out=tmp_path, casadi=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["my.toml"]
