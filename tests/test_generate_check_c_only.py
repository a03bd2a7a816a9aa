"""`nfgen generate --check` on a C-only tree, the one docs/deploy.md has users write
(`--no-casadi`): it refused `--check --no-casadi`, and plain `--check` called the tree
stale for its missing CasADi files, so a deploy tree could not be checked at all."""

from __future__ import annotations

import json
from importlib import resources

from conftest import run_cli


def test_c_only_tree_is_checked_as_such(tmp_path) -> None:
    world = tmp_path / "lab.toml"
    world.write_bytes(resources.files("nfgen.worlds").joinpath("paper.toml").read_bytes())
    out = tmp_path / "gen_lab"
    assert run_cli("generate", str(world), "--out", str(out), "--no-casadi").returncode == 0
    ok = run_cli("generate", str(world), "--out", str(out), "--check", "--no-casadi", "--json")
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout)["up_to_date"] is True
    # Without --no-casadi: stale (no CasADi files), and the fix says how to check it.
    plain = run_cli("generate", str(world), "--out", str(out), "--check")
    assert plain.returncode == 1
    assert "--check --no-casadi" in plain.stderr and "Traceback" not in plain.stderr
    # A changed world: stale, and the fix regenerates it C-only again.
    world.write_text(world.read_text().replace("kappa = 5.0", "kappa = 5.5"))
    stale = run_cli("generate", str(world), "--out", str(out), "--check", "--no-casadi")
    assert stale.returncode == 1
    assert stale.stderr.rstrip().endswith(f"--out {out} --no-casadi"), stale.stderr
