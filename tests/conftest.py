"""Shared fixtures: the paper world, world files on disk, the CLI in a subprocess."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from nfgen.world import World, default_world, parse_world


@pytest.fixture(scope="session", autouse=True)
def _hermetic_cache(tmp_path_factory: pytest.TempPathFactory) -> None:
    # Compiled libraries go to a per-run cache, so that tests never load stale builds.
    os.environ.setdefault("NFGEN_CACHE", str(tmp_path_factory.mktemp("nfgen-cache")))
    # Text is laid out to $COLUMNS when set (nfgen.commands.output); pytest-xdist's workers
    # set it to 80. The tests assume the plain width unless they set it themselves.
    os.environ.pop("COLUMNS", None)
    os.environ.pop("LINES", None)


@pytest.fixture(scope="session")
def paper_world() -> World:
    return default_world()


@pytest.fixture(scope="session")
def paper_generation(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``nfgen generate --out DIR`` of the paper world, run once per session in a fresh
    process. Shared: copy it before changing anything in it."""
    out = tmp_path_factory.mktemp("paper-generation") / "paper"
    proc = run_cli("generate", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    return out


def world_from_text(text: str, name: str = "test") -> World:
    return parse_world(text.encode(), source=f"{name}.toml", name=name)


def run_cli(
    *args: str, cwd: Path | None = None, timeout: float = 300
) -> subprocess.CompletedProcess:
    """Run ``nfgen ARGS`` as a user would (a fresh process)."""
    return subprocess.run(
        [sys.executable, "-m", "nfgen", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout,
        check=False,
    )
