"""Two processes publishing the same directory (two runs filling one cached bundle, e.g.
`python -m nfgen.benchmarks.accuracy --workers 2`): the one that finds the target gone at
its test but present at its rename swaps its tree in instead of failing with ENOTEMPTY,
which it did (an OSError out of the accuracy run, 22 Dec 2026)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from nfgen import fsio


def test_losing_the_publish_race_swaps_instead_of_failing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "bundle"
    real_rename = os.rename
    calls = []

    def rename(src, dst):  # the other process publishes target just before our rename
        if not calls and Path(dst) == target:
            target.mkdir()
            (target / "a.txt").write_text("theirs")
        calls.append((src, dst))
        return real_rename(src, dst)

    monkeypatch.setattr(fsio.os, "rename", rename)
    fsio.replace_directory(target, {"a.txt": "ours", "b.txt": "ours too"})
    assert sorted(p.name for p in target.iterdir()) == ["a.txt", "b.txt"]
    assert (target / "a.txt").read_text() == "ours"
    assert [p.name for p in tmp_path.iterdir()] == ["bundle"]  # no sibling left


def test_other_rename_errors_still_raise(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def rename(src, dst):
        raise PermissionError(13, "denied")

    monkeypatch.setattr(fsio.os, "rename", rename)
    with pytest.raises(PermissionError):
        fsio.replace_directory(tmp_path / "bundle", {"a.txt": "x"})
    assert list(tmp_path.iterdir()) == []
