"""A failed check under --json prints one JSON document (the payload with an ``error`` key),
never the payload followed by a second error document: scripts parse stdout whole."""

from __future__ import annotations

import json
from pathlib import Path

from conftest import run_cli


def test_stale_check_prints_one_json_document(tmp_path: Path) -> None:
    out = tmp_path / "gen"
    assert run_cli("generate", "--out", str(out)).returncode == 0
    (out / "nf_paper.c").write_text((out / "nf_paper.c").read_text() + "/* edited */\n")
    proc = run_cli("generate", "--check", "--out", str(out), "--json")
    assert proc.returncode == 1, proc.stderr
    doc = json.loads(proc.stdout)  # raises if a second document follows
    assert doc["up_to_date"] is False and doc["problems"]
    assert doc["error"]["exit_code"] == 1 and "stale" in doc["error"]["problem"]
    assert "stale" in proc.stderr and "Traceback" not in proc.stderr


def test_an_invalid_world_under_critical_points_json_has_the_error(tmp_path: Path) -> None:
    """critical-points' exit 1 carries the same ``error`` object as generate's and simulate's
    (a new user's audit: it had none), and stderr labels it as a failed check."""
    from nfgen.synthetic import world_toml

    path = tmp_path / "flat.toml"
    path.write_text(
        world_toml(
            [(0.5, 0.0, 0.4, 0.1)],
            workspace=(0.0, 0.0, 3.0),
            goal=(2.0, 0.0, 0.0),
            gains={"kappa": 1000.0},
        )
    )
    proc = run_cli("critical-points", str(path), "--json")
    assert proc.returncode == 1, proc.stderr
    doc = json.loads(proc.stdout)
    assert doc["valid"] is False and doc["error"]["exit_code"] == 1
    assert "not a navigation function" in doc["error"]["problem"]
    assert "nfgen critical-points: check failed: " in proc.stderr
