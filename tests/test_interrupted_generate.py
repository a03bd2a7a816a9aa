"""Killing ``nfgen generate`` at any moment never leaves a partial or mixed tree.

OUTDIR starts as a complete generation of world A (the bundled paper world); then
``nfgen generate WORLD_B --out OUTDIR --name paper`` (same file names, other contents) is
killed with SIGKILL, SIGTERM or SIGINT at many moments: spread over the whole run
(fractions of its measured duration, 0 to 1.2) and, to hit the short write-and-swap phase
reliably without any test hook, a few milliseconds after its temporary directory
``.paper.nfgen-tmp-PID-*`` appears next to OUTDIR. Afterwards OUTDIR must be byte for
byte tree A or tree B. SIGTERM and SIGINT must leave no temporary directory; SIGKILL may,
and the next successful run must remove it.
"""

from __future__ import annotations

import os
import random
import re
import shutil
import signal
import subprocess
import sys
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pytest
from conftest import run_cli

import nfgen.fsio
from nfgen.fsio import remove_stale_siblings, replace_directory
from nfgen.synthetic import lattice_obstacles, world_toml

# kappa 19: what `nfgen tune-kappa` recommends for these obstacles (at 5 V has a spurious
# minimum, and generate refuses an invalid world).
WORLD_B = world_toml(lattice_obstacles(16, seed=1), gains={"kappa": 19.0})
#: Temporary siblings that replace_directory may leave after a SIGKILL.
STALE = re.compile(r"\.paper\.nfgen-(tmp|old)-\d+-[0-9a-f]+")
SEED = 20240611

Snapshot = dict[str, bytes | None]


def no_such_pid() -> int:
    """A process id above the kernel's limit: certainly not a running process."""
    try:
        return int(Path("/proc/sys/kernel/pid_max").read_text()) + 1
    except OSError:
        return 2**22 + 1


def snapshot(directory: Path) -> Snapshot:
    """Every entry under ``directory``: relative path -> bytes (None for a directory)."""
    return {
        p.relative_to(directory).as_posix(): None if p.is_dir() else p.read_bytes()
        for p in sorted(directory.rglob("*"))
    }


@dataclass(frozen=True)
class KillPoint:
    signal: signal.Signals
    #: Spread point: fraction of the measured run time. Window point: milliseconds after
    #: the run's temporary directory appeared.
    at: float
    after_tmp: bool

    @property
    def id(self) -> str:
        when = f"tmp+{self.at:g}ms" if self.after_tmp else f"{self.at:.3f}T"
        return f"{self.signal.name}-{when}"


def schedule(sig: signal.Signals, spread: int, window: int, rng: random.Random) -> list[KillPoint]:
    """``spread`` points stratified over [0, 1.2] x run time, ``window`` after tmp appears."""
    points = [KillPoint(sig, 1.2 * (i + rng.random()) / spread, False) for i in range(spread)]
    delays = (0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 8.0, 12.0)
    return points + [KillPoint(sig, delays[i % len(delays)], True) for i in range(window)]


_RNG = random.Random(SEED)
POINTS = (
    schedule(signal.SIGKILL, 20, 6, _RNG)
    + schedule(signal.SIGTERM, 6, 3, _RNG)
    + schedule(signal.SIGINT, 6, 3, _RNG)
)
WORKERS = 2


@dataclass(frozen=True)
class Trees:
    a: Path
    world_b: Path
    snap_a: Snapshot
    snap_b: Snapshot
    seconds: float  # run time of generating B, measured with WORKERS runs at once


def _generate_b(world_b: Path, out: Path) -> float:
    start = time.perf_counter()
    proc = run_cli("generate", str(world_b), "--out", str(out), "--name", "paper")
    assert proc.returncode == 0, proc.stderr
    return time.perf_counter() - start


@pytest.fixture(scope="module")
def trees(tmp_path_factory: pytest.TempPathFactory, paper_generation: Path) -> Trees:
    root = tmp_path_factory.mktemp("trees")
    a = root / "a" / "paper"
    shutil.copytree(paper_generation, a)
    world_b = root / "world_b.toml"
    world_b.write_text(WORLD_B)
    outs = [root / f"b{i}" / "paper" for i in range(WORKERS)]
    with ThreadPoolExecutor(WORKERS) as pool:
        seconds = max(pool.map(lambda out: _generate_b(world_b, out), outs))
    snap_a, snap_b = snapshot(a), snapshot(outs[0])
    assert snapshot(outs[1]) == snap_b, "generation must be deterministic"
    # Same names, different bytes: a mix of the two trees would not go unnoticed.
    assert snap_a.keys() == snap_b.keys() and len(snap_a) >= 5
    assert all(snap_a[k] != snap_b[k] for k in snap_a), "every file must differ"
    return Trees(a, world_b, snap_a, snap_b, seconds)


@dataclass(frozen=True)
class Outcome:
    point: KillPoint
    returncode: int
    stderr: str
    tree: str  # "A", "B", "missing" or "mixed"
    leftovers: list[str]  # entries next to OUTDIR
    parent: Path
    saw_tmp: bool  # the run's temporary directory was seen while it ran


def classify(snap: Snapshot, trees: Trees) -> str:
    """'A', 'B', or where each entry comes from (a mixed or partial tree)."""
    if snap == trees.snap_a:
        return "A"
    if snap == trees.snap_b:
        return "B"

    def origin(name: str) -> str:
        if name not in snap:
            return "missing"
        for label, tree in (("A", trees.snap_a), ("B", trees.snap_b)):
            if name in tree and snap[name] == tree[name]:
                return label
        return "neither"

    origins = {n: origin(n) for n in sorted(snap.keys() | trees.snap_a.keys())}
    return f"mixed {origins}"


def _kill_run(point: KillPoint, parent: Path, trees: Trees) -> Outcome:
    out = parent / "paper"
    shutil.copytree(trees.a, out)
    command = ["generate", str(trees.world_b), "--out", str(out), "--name", "paper"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "nfgen", *command],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        cwd=parent,
    )
    start = time.monotonic()
    saw_tmp = False
    if point.after_tmp:
        mine = f".paper.nfgen-tmp-{proc.pid}-"
        while proc.poll() is None and time.monotonic() - start < 60:
            if any(n.startswith(mine) for n in os.listdir(parent)):
                saw_tmp = True
                break
            time.sleep(0.0002)
        deadline = time.monotonic() + point.at / 1000
    else:
        deadline = start + point.at * trees.seconds
    while (left := deadline - time.monotonic()) > 0 and proc.poll() is None:
        time.sleep(min(left, 0.01))
    if proc.poll() is None:
        proc.send_signal(point.signal)
    _, stderr = proc.communicate(timeout=120)
    tree = classify(snapshot(out), trees) if out.is_dir() else "missing"
    leftovers = sorted(n for n in os.listdir(parent) if n != "paper")
    return Outcome(point, proc.returncode, stderr, tree, leftovers, parent, saw_tmp)


@pytest.fixture(scope="module")
def outcomes(trees: Trees, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Outcome]:
    """Every kill point run once (WORKERS at a time), each in its own parent directory."""
    root = tmp_path_factory.mktemp("killed")
    parents = [root / f"{i:02d}-{p.id}" for i, p in enumerate(POINTS)]
    for parent in parents:
        parent.mkdir()
    with ThreadPoolExecutor(WORKERS) as pool:
        done = list(pool.map(lambda job: _kill_run(*job, trees), zip(POINTS, parents, strict=True)))
    return {o.point.id: o for o in done}


@pytest.mark.parametrize("point", POINTS, ids=[p.id for p in POINTS])
def test_killed_generate_leaves_old_or_new_tree(
    point: KillPoint, outcomes: dict[str, Outcome]
) -> None:
    o = outcomes[point.id]
    context = f"exit {o.returncode}, leftovers {o.leftovers}, stderr {o.stderr[-500:]!r}"
    assert o.tree in ("A", "B"), f"OUTDIR is {o.tree}; {context}"
    if o.returncode == 0:  # the run finished before the signal
        assert o.tree == "B" and not o.leftovers, context
        return
    if point.signal == signal.SIGKILL:
        assert o.returncode == -signal.SIGKILL, context
        assert all(STALE.fullmatch(n) for n in o.leftovers), context
        return
    # SIGTERM / SIGINT: exit 130 with one message while the command runs; before that
    # (start-up, imports) and after it (interpreter exit) the default action ends the
    # process. Only Python's own SIGINT handling, before nfgen's main(), may print a
    # traceback.
    assert o.returncode in (130, -point.signal), context
    if o.returncode == 130:
        assert o.stderr == "nfgen generate: interrupted\n", context
    if point.signal == signal.SIGTERM:
        assert "Traceback" not in o.stderr, context
    assert not o.leftovers, f"temporary directories left after {point.signal.name}; {context}"


def test_kill_points_cover_the_run(outcomes: dict[str, Outcome]) -> None:
    trees_seen = Counter(o.tree for o in outcomes.values())
    assert trees_seen["A"] and trees_seen["B"], trees_seen  # killed before and after the swap
    assert sum(o.saw_tmp for o in outcomes.values()) >= 4, "the write phase was never hit"
    # Killed while writing or swapping: at least once interrupted inside replace_directory.
    assert any(o.saw_tmp and o.returncode != 0 for o in outcomes.values())


def test_next_generate_removes_stale_temp_dirs(
    outcomes: dict[str, Outcome], trees: Trees, tmp_path: Path
) -> None:
    # Gather what the SIGKILLed runs left behind next to one OUTDIR (renames keep mtimes),
    # plus a stale directory made here in case no kill landed inside the write phase.
    parent = tmp_path / "parent"
    shutil.copytree(trees.a, parent / "paper")
    stale = []
    for o in outcomes.values():
        for name in o.leftovers:
            os.rename(o.parent / name, parent / name)
            stale.append(name)
    gone = no_such_pid()
    made = parent / f".paper.nfgen-tmp-{gone}-0123abcd"
    (made / "partial").mkdir(parents=True)
    stale.append(made.name)
    # Not ours to remove: other targets and names, a file, a live process's directory.
    keep = [
        f".paperx.nfgen-tmp-{gone}-0123abcd",
        f".other.nfgen-old-{gone}-0123abcd",
        f"paper.nfgen-tmp-{gone}-0123abcd",
        ".paper.nfgen-tmp",
        f".paper.nfgen-tmp-{os.getpid()}-0123abcd",
    ]
    for name in keep:
        (parent / name).mkdir()
    (parent / f".paper.nfgen-tmp-{gone}-feedface").write_text("a file, not a directory")
    keep.append(f".paper.nfgen-tmp-{gone}-feedface")
    time.sleep(0.05)  # all of the above is older than the run below
    proc = run_cli(
        "generate", str(trees.world_b), "--out", str(parent / "paper"), "--name", "paper"
    )
    assert proc.returncode == 0, proc.stderr
    assert snapshot(parent / "paper") == trees.snap_b
    assert sorted(os.listdir(parent)) == sorted(["paper", *keep]), f"stale: {stale}"


# -- the same guarantees, deterministically, in this process ---------------------------


def _tree(path: Path, files: dict[str, bytes]) -> None:
    path.mkdir(parents=True)
    for name, data in files.items():
        (path / name).write_bytes(data)


# Trees as nfgen writes them (a manifest listing the other files): replace_directory
# refuses to replace anything else (fsio.check_replaceable).
OLD = {"x.c": b"old x", "y.h": b"old y", "manifest.json": b'{"files": {"x.c": "", "y.h": ""}}'}
NEW = {
    "x.c": b"new x",
    "y.h": b"new y",
    "manifest.json": b'{"files": {"x.c": "", "y.h": "", "n": 1}}',
}


@pytest.mark.parametrize("fail_at", range(1, 6))
def test_interrupt_while_writing_keeps_old_tree(
    fail_at: int, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "paper"
    _tree(target, OLD)
    calls = 0
    real_fsync = os.fsync

    def fsync(fd: int) -> None:
        nonlocal calls
        calls += 1
        if calls == fail_at:  # 1-3: a file, 4: the directory; 5: the parent, after the swap
            raise KeyboardInterrupt
        real_fsync(fd)

    monkeypatch.setattr(nfgen.fsio.os, "fsync", fsync)
    with pytest.raises(KeyboardInterrupt):
        replace_directory(target, NEW)
    got = {p.name: p.read_bytes() for p in target.iterdir()}
    assert got == (NEW if fail_at == 5 else OLD)
    assert sorted(os.listdir(tmp_path)) == ["paper"]


@pytest.mark.parametrize("fail_at", [1, 2])
def test_fallback_renames_restore_old_tree(
    fail_at: int, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Without renameat2 the swap is two renames; a failure of either keeps the old tree.
    target = tmp_path / "paper"
    _tree(target, OLD)
    calls = 0
    real_rename = os.rename

    def rename(src: os.PathLike, dst: os.PathLike) -> None:
        nonlocal calls
        calls += 1
        if calls == fail_at:
            raise OSError(5, "simulated I/O error")
        real_rename(src, dst)

    monkeypatch.setattr(nfgen.fsio, "_exchange", lambda a, b: False)
    monkeypatch.setattr(nfgen.fsio.os, "rename", rename)
    with pytest.raises(OSError, match="simulated"):
        replace_directory(target, NEW)
    assert {p.name: p.read_bytes() for p in target.iterdir()} == OLD
    assert sorted(os.listdir(tmp_path)) == ["paper"]
    monkeypatch.setattr(nfgen.fsio.os, "rename", real_rename)
    replace_directory(target, NEW)
    assert {p.name: p.read_bytes() for p in target.iterdir()} == NEW
    assert sorted(os.listdir(tmp_path)) == ["paper"]


def test_remove_stale_siblings_only_takes_old_dead_matching_directories(tmp_path: Path) -> None:
    target = tmp_path / "paper"
    target.mkdir()
    gone = no_such_pid()
    old = {
        f".paper.nfgen-tmp-{gone}-0123abcd",
        f".paper.nfgen-old-{gone}-0123abcd",
        ".paper.nfgen-tmp-k2j4_x9q",  # the random-suffix names of earlier versions
    }
    young = f".paper.nfgen-tmp-{gone}-99999999"
    alive = {f".paper.nfgen-tmp-{os.getpid()}-0123abcd", f".paper.nfgen-tmp-{os.getppid()}-ab"}
    others = {".paper.nfgen-tmpx", f".paper2.nfgen-tmp-{gone}-ab", f"x.paper.nfgen-tmp-{gone}-ab"}
    for name in {*old, young, *alive, *others}:
        (tmp_path / name / "sub").mkdir(parents=True)
    before = time.time() + 3600
    os.utime(tmp_path / young, (before + 60, before + 60))
    removed = remove_stale_siblings(target, before=before)
    assert {p.name for p in removed} == old
    assert set(os.listdir(tmp_path)) == {"paper", young, *alive, *others}


def test_entry_leaves_by_os_exit_after_an_interrupt(monkeypatch: pytest.MonkeyPatch) -> None:
    """The console script's exit after "interrupted" is 130 whatever CPython's exit does
    (it ended a CI run by SIGINT, exit -2, after nfgen had caught the interrupt): entry()
    flushes and calls os._exit(130); any other code leaves through sys.exit."""
    from nfgen import cli

    exits: list[int] = []

    class Left(Exception):
        pass

    def fake_exit(code: int) -> None:
        exits.append(code)
        raise Left

    monkeypatch.setattr(cli.os, "_exit", fake_exit)
    monkeypatch.setattr(cli, "main", lambda: 130)
    with pytest.raises(Left):
        cli.entry()
    assert exits == [130]
    monkeypatch.setattr(cli, "main", lambda: 2)
    with pytest.raises(SystemExit) as done:
        cli.entry()
    assert done.value.code == 2 and exits == [130]
