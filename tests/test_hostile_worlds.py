"""Hostile world files through the CLI: exit 2, one clear message line, output untouched.

Every case is a world file (bytes, or something that is not a plain file) given to
``nfgen generate BAD.toml --out OUTDIR``, where OUTDIR holds a previous good generation
plus sentinel files. The command must refuse it with exit code 2 and a single
``nfgen generate: error: PLACE: PROBLEM; fix: FIX`` line on stderr, print nothing on
stdout (a JSON error object with --json), and leave OUTDIR and its parent exactly as they
were. Some cases also go through ``nfgen eval`` and --json.

The main table runs in fresh processes (``python -m nfgen``), concurrently, once per
module; the parametrized tests then check each result. Each process spends ~0.7 s
importing SymPy, so further variants that take the same path through the CLI are run
through :func:`nfgen.cli.main` in this process instead.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import pytest
from conftest import run_cli

import nfgen.cli
from nfgen.errors import WorldError
from nfgen.synthetic import world_toml
from nfgen.world import MAX_OBSTACLES, MAX_WORLD_BYTES, parse_world

#: A valid world: two obstacles of radius + margin 0.33 at (0, -1) and (0, 1), goal at 0.
BASE = world_toml([(0.0, -1.0, 0.13, 0.2), (0.0, 1.0, 0.13, 0.2)])
#: Obstacles with radius + margin exactly 0.5, for tangency (all values exact in binary).
HALVES = world_toml([(1.0, 0.0, 0.25, 0.25), (-2.0, 0.0, 0.25, 0.25)])
BOM = b"\xef\xbb\xbf"
BIG_FILE_BYTES = 100 * 1024 * 1024
LONG = 100_000  # characters of the extremely long key, table name and string
MAX_MESSAGE_CHARS = 400  # "clear": one line a person can read, whatever the input


def line_of(text: str, line: str) -> int:
    """1-based number of the first line of ``text`` equal to ``line``."""
    return text.splitlines().index(line) + 1


def edit(old: str, new: str, text: str = BASE, count: int = 1) -> str:
    """``text`` with the first ``count`` occurrences of ``old`` replaced; ``old`` must occur."""
    assert old in text, f"{old!r} not in the base world"
    return text.replace(old, new, count)


def drop_table(name: str, text: str = BASE) -> str:
    """``text`` without the table ``[name]`` or tables ``[[name]]`` (headers and keys)."""
    out: list[str] = []
    skipping = False
    for line in text.splitlines(keepends=True):
        if line.startswith("["):
            skipping = line.strip() in (f"[{name}]", f"[[{name}]]")
        if not skipping:
            out.append(line)
    assert len(out) < len(text.splitlines()), name
    return "".join(out)


def drop_line(line: str, text: str = BASE) -> str:
    return edit(line + "\n", "", text)


def grid_obstacles(n: int) -> list[tuple[float, float, float, float]]:
    """``n`` tiny disjoint obstacles on a grid inside the workspace, away from the goal."""
    return [(-4.0 + 0.07 * (i % 100), 0.5 + 0.03 * (i // 100), 0.001, 0.0) for i in range(n)]


@dataclass(frozen=True)
class Case:
    id: str
    #: Creates the world at the given path (a file, or a directory, FIFO, link ...).
    make: Callable[[Path], None]
    #: Words the message must contain: the place first, then the problem.
    words: tuple[str, ...]
    #: The commands run: "generate" always, "eval" and --json for some.
    modes: tuple[str, ...] = ("generate",)
    #: True: in a fresh process (``python -m nfgen``); False: through nfgen.cli.main in
    #: this process, for the many variants that take the same path through the CLI.
    cli: bool = True
    #: File name of the world (some cases are about the name).
    filename: str = "bad.toml"


def _bytes(data: bytes) -> Callable[[Path], None]:
    return lambda path: path.write_bytes(data)


def text_case(case_id: str, text: str, *words: str, **options: object) -> Case:
    return Case(case_id, _bytes(text.encode()), words, **options)


def bytes_case(case_id: str, data: bytes, *words: str, **options: object) -> Case:
    return Case(case_id, _bytes(data), words, **options)


def _sparse(path: Path) -> None:
    # A 100 MB file that takes no disk space and no time to create.
    with open(path, "wb") as fh:
        fh.truncate(BIG_FILE_BYTES)


def _dangling_link(path: Path) -> None:
    path.symlink_to(path.parent / "does-not-exist.toml")


GAINS_LINE = line_of(BASE, "[gains]")
KAPPA_LINE = line_of(BASE, "kappa = 5.0")
EVAL = ("generate", "eval")
JSON = ("generate", "generate --json", "eval", "eval --json")

CASES: list[Case] = [
    # -- TOML syntax ------------------------------------------------------------------
    text_case(
        "syntax-unclosed-table-header",
        edit("[gains]", "[gains"),
        "bad.toml:",
        "TOML syntax error",
        f"line {GAINS_LINE}",
        modes=JSON,
    ),
    text_case(
        "syntax-bad-value",
        edit("kappa = 5.0", "kappa = five"),
        "bad.toml:",
        "TOML syntax error",
        f"line {KAPPA_LINE}",
    ),
    text_case(
        "syntax-duplicate-key",
        edit("kappa = 5.0", "kappa = 5.0\nkappa = 6.0"),
        "bad.toml:",
        "TOML syntax error",
        f"line {KAPPA_LINE + 1}",
    ),
    text_case(
        "syntax-duplicate-table",
        BASE + "[gains]\nkappa = 5.0\n",
        "bad.toml:",
        "TOML syntax error",
        "gains",
        "twice",
    ),
    text_case(
        "syntax-missing-value", edit("kappa = 5.0", "kappa ="), "TOML syntax error", cli=False
    ),
    text_case(
        "syntax-unterminated-string",
        edit("kappa = 5.0", 'kappa = "5.0'),
        "TOML syntax error",
        cli=False,
    ),
    text_case(
        "syntax-unclosed-array",
        edit("pose = [0.0, 0.0, 0.0]", "pose = [0.0, 0.0, 0.0"),
        "TOML syntax error",
        cli=False,
    ),
    text_case(
        "syntax-table-over-array",
        edit("[goal]", "[workspace.center]\nx = 1.0\n[goal]"),
        "TOML syntax error",
        cli=False,
    ),
    bytes_case("syntax-nul-byte", BASE.encode() + b"# \x00\n", "TOML syntax error", cli=False),
    # -- wrong types ------------------------------------------------------------------
    text_case(
        "type-string-for-number",
        edit("kappa = 5.0", 'kappa = "5.0"'),
        "[gains].kappa",
        "expected a number",
        "string '5.0'",
    ),
    text_case(
        "type-bool-for-number",
        edit("track = 0.145", "track = true"),
        "[robot].track",
        "expected a number",
        "boolean",
        cli=False,
    ),
    text_case(
        "type-array-for-number",
        edit("radius = 5.0", "radius = [5.0]"),
        "[workspace].radius",
        "expected a number",
        "array of 1",
    ),
    text_case(
        "type-table-for-array",
        edit("center = [0.0, 0.0]", "center = {x = 0.0, y = 0.0}"),
        "[workspace].center",
        "array of 2 numbers",
        "got a table",
    ),
    text_case(
        "type-inline-table-for-number",
        edit("eps_s = 0.01", "eps_s = {value = 0.01}"),
        "[saddle].eps_s",
        "expected a number",
        "got a table",
    ),
    text_case(
        "type-nested-arrays",
        edit("center = [0.0, -1.0]", "center = [[0.0, -1.0], [0.0, 1.0]]"),
        "[[obstacle]] #1 of 2: center[0]",
        "expected a number",
    ),
    text_case(
        "type-integer-too-large",
        edit("kappa = 5.0", "kappa = 1" + "0" * 400),
        "[gains].kappa",
        "too large",
        cli=False,
    ),
    text_case(
        "type-integer-with-5000-digits",
        edit("kappa = 5.0", "kappa = 1" + "0" * 5000),
        "bad.toml:",
        "number cannot be read",
        "digits",
        cli=False,
    ),
    text_case(
        "type-date-for-number",
        edit("kappa = 5.0", "kappa = 1979-05-27"),
        "[gains].kappa",
        "date",
        cli=False,
    ),
    text_case(
        "type-short-pose",
        edit("pose = [0.0, 0.0, 0.0]", "pose = [0.0, 0.0]"),
        "[goal].pose",
        "array of 3 numbers",
        cli=False,
    ),
    text_case(
        "type-table-for-obstacle-array",
        drop_table("obstacle") + "[obstacle]\ncenter = [0.0, 1.0]\nradius = 0.1\n",
        "obstacle",
        "expected an array of tables",
        "[[obstacle]]",
        cli=False,
    ),
    text_case(
        "type-array-of-tables-for-table",
        edit("[gains]", "[[gains]]"),
        "[gains]",
        "expected a table",
        "array of 1",
        cli=False,
    ),
    text_case(
        "type-number-for-table",
        "robot = 5\n" + drop_table("robot"),
        "[robot]",
        "expected a table",
        "number 5",
        cli=False,
    ),
    text_case(
        "type-extremely-long-string",
        edit("kappa = 5.0", f"kappa = '{'x' * LONG}'"),
        "[gains].kappa",
        "expected a number",
        f"{LONG + 2} characters",
        cli=False,
    ),
    # -- missing tables and keys ------------------------------------------------------
    *(
        text_case(
            f"missing-table-{t}",
            drop_table(t),
            f"[{t}]",
            "required table is missing",
            cli=t in ("gains", "workspace"),
        )
        for t in ("gains", "robot", "saddle", "workspace")
    ),
    text_case(
        "missing-key-workspace-radius",
        drop_line("radius = 5.0"),
        "[workspace].radius",
        "required key is missing",
        cli=False,
    ),
    text_case(
        "missing-key-obstacle-center",
        edit("[[obstacle]]\ncenter = [0.0, 1.0]\n", "[[obstacle]]\n"),
        "[[obstacle]] #2 of 2: center",
        "required key is missing",
        cli=False,
    ),
    text_case(
        "missing-key-obstacle-radius",
        drop_line("radius = 0.13"),
        "[[obstacle]] #1 of 2: radius",
        "required key is missing",
        cli=False,
    ),
    text_case(
        "missing-key-robot-track",
        drop_line("track = 0.145"),
        "[robot].track",
        "required key is missing",
        cli=False,
    ),
    text_case(
        "missing-key-saddle-eps_s",
        drop_line("eps_s = 0.01"),
        "[saddle].eps_s",
        "required key is missing",
        cli=False,
    ),
    # -- unknown tables and keys ------------------------------------------------------
    text_case("unknown-table", BASE + "[extra]\nx = 1\n", "[extra]", "unknown table"),
    text_case(
        "unknown-key-typo",
        edit("[gains]\n", "[gains]\nKappa = 5.0\n"),
        "[gains].Kappa",
        "unknown key",
        "did you mean kappa",
        cli=False,
    ),
    text_case(
        "unknown-key-in-obstacle",
        edit("margin = 0.2", 'margin = 0.2\ncolour = "red"'),
        "[[obstacle]] #1 of 2: colour",
        "unknown key",
        modes=EVAL,
    ),
    text_case(
        "unknown-table-typo",
        edit("[[obstacle]]", "[[obstacles]]", count=2),
        "[obstacles]",
        "unknown table",
        "did you mean [obstacle]",
        cli=False,
    ),
    text_case(
        "unknown-top-level-key",
        'name = "paper"\n' + BASE,
        "bad.toml: name",
        "unknown top-level key",
        cli=False,
    ),
    text_case(
        "unknown-sub-table",
        BASE + "[gains.extra]\nx = 1\n",
        "[gains].extra",
        "unknown key",
        cli=False,
    ),
    text_case(
        "deeply-nested-tables",
        BASE + "[" + ".".join(["deep"] * 2000) + "]\nx = 1\n",
        "[deep]",
        "unknown table",
        cli=False,
    ),
    text_case(
        "deeply-nested-arrays",
        edit("kappa = 5.0", "kappa = " + "[" * 5000 + "]" * 5000),
        "bad.toml:",
        "nested too deeply",
        modes=EVAL,
    ),
    text_case(
        "deeply-nested-inline-tables",
        edit("kappa = 5.0", "kappa = " + "{a = " * 3000 + "1" + "}" * 3000),
        "bad.toml:",
        "nested too deeply",
        cli=False,
    ),
    text_case(
        "extremely-long-key",
        edit("[gains]\n", "[gains]\n" + "k" * LONG + " = 1.0\n"),
        '[gains]."kkkk',
        f"({LONG} characters)",
        "unknown key",
    ),
    text_case(
        "extremely-long-table-name",
        BASE + "[" + "t" * LONG + "]\n",
        '["tttt',
        f"({LONG} characters)",
        "unknown table",
        cli=False,
    ),
    text_case(
        "key-with-newline",  # a quoted key: the message must stay on one line
        edit("[robot]\n", '[robot]\n"a\\nb" = 1.0\n'),
        '[robot]."a\\nb"',
        "unknown key",
        cli=False,
    ),
    # -- numbers out of range ---------------------------------------------------------
    text_case(
        "negative-workspace-radius",
        edit("radius = 5.0", "radius = -5.0"),
        "[workspace].radius",
        "must be > 0",
    ),
    text_case(
        "zero-obstacle-radius",
        edit("radius = 0.13", "radius = 0.0", BASE.replace("radius = 0.13", "radius = 0.12", 1)),
        "[[obstacle]] #2 of 2: radius",
        "must be > 0",
        cli=False,
    ),
    text_case(
        "nan-workspace-center",
        edit("center = [0.0, 0.0]", "center = [nan, 0.0]"),
        "[workspace].center[0]",
        "must be finite",
    ),
    text_case(
        "plus-inf-robot",
        edit("wheel_speed_max = 12.0", "wheel_speed_max = +inf"),
        "[robot].wheel_speed_max",
        "must be finite",
    ),
    text_case(
        "minus-inf-margin",
        edit("margin = 0.2", "margin = -inf"),
        "[[obstacle]] #1 of 2: margin",
        "must be finite",
        cli=False,
    ),
    text_case(
        "gain-beyond-single-precision",  # was accepted, and printed as 'inf.0f' in float C
        edit("k_w = 0.1", "k_w = 1e308"),
        "[gains].k_w",
        "single-precision",
        cli=False,
    ),
    *(
        text_case(
            f"absurd-kappa-{value}",
            edit("kappa = 5.0", f"kappa = {value}"),
            "[gains].kappa",
            "must lie in [1, 1000]",
            cli=value == "1e308",
        )
        for value in ("0.5", "1e6", "1e308")
    ),
    text_case("zero-gain", edit("k_w = 0.1", "k_w = 0"), "[gains].k_w", "must be > 0", cli=False),
    text_case(
        "negative-robot-constant",
        edit("wheel_radius = 0.025", "wheel_radius = -0.025"),
        "[robot].wheel_radius",
        "must be > 0",
        cli=False,
    ),
    text_case(
        "negative-saddle-constant",
        edit("eps_s = 0.01", "eps_s = 0.01\nw = -6.0"),
        "[saddle].w",
        "must be > 0",
        cli=False,
    ),
    text_case(
        "nan-goal-heading",
        edit("pose = [0.0, 0.0, 0.0]", "pose = [0.0, 0.0, -nan]"),
        "[goal].pose[2]",
        "must be finite",
        cli=False,
    ),
    text_case(
        "nan-obstacle-radius",
        edit("radius = 0.13", "radius = +nan"),
        "[[obstacle]] #1 of 2: radius",
        "must be finite",
        cli=False,
    ),
    text_case(
        "minus-inf-saddle",
        edit("eps_s = 0.01", "eps_s = -inf"),
        "[saddle].eps_s",
        "must be finite",
        cli=False,
    ),
    text_case(
        "float-literal-overflowing-to-inf",
        edit("eps_e = 0.1", "eps_e = 1e999"),
        "[gains].eps_e",
        "must be finite",
        cli=False,
    ),
    text_case(
        "gain-below-single-precision",  # was accepted, and printed as 0.0f in float C
        edit("b_bar = 1.5", "b_bar = 5e-324"),
        "[gains].b_bar",
        "single-precision",
        cli=False,
    ),
    text_case(
        "negative-kappa",
        edit("kappa = 5.0", "kappa = -5.0"),
        "[gains].kappa",
        "must lie in [1, 1000]",
        cli=False,
    ),
    text_case(
        "huge-obstacle-coordinate",
        edit("center = [0.0, 1.0]", "center = [1e300, 1.0]"),
        "[[obstacle]] #2 of 2",
        "exceeds",
        cli=False,
    ),
    text_case(
        "saddle-escape-too-large",
        edit("eps_s = 0.01", "eps_s = 0.01\nb1 = 2.0"),
        "[saddle]",
        "b1",
        cli=False,
    ),
    # -- geometry ---------------------------------------------------------------------
    text_case(
        "overlapping-obstacles",
        edit("center = [0.0, 1.0]", "center = [0.0, -0.5]"),
        "[[obstacle]] #2 of 2",
        "overlaps obstacle #1",
    ),
    text_case(
        "touching-obstacles-exactly",  # centres 1.0 apart = 0.5 + 0.5
        edit("center = [-2.0, 0.0]", "center = [2.0, 0.0]", HALVES),
        "[[obstacle]] #2 of 2",
        "touches obstacle #1",
        "centre distance 1 <= sum of radius + margin 1",
    ),
    text_case(
        "obstacle-outside-workspace",
        edit("center = [0.0, 1.0]", "center = [0.0, 7.0]"),
        "[[obstacle]] #2 of 2",
        "lies outside the workspace",
    ),
    text_case(
        "obstacle-crossing-workspace-boundary",
        edit("center = [0.0, 1.0]", "center = [0.0, 4.8]"),
        "[[obstacle]] #2 of 2",
        "crosses or touches",
        cli=False,
    ),
    text_case(
        "goal-inside-obstacle",
        edit("pose = [0.0, 0.0, 0.0]", "pose = [0.0, -1.1, 0.0]"),
        "[goal].pose",
        "inside obstacle #1",
    ),
    text_case(
        "goal-on-obstacle-boundary",  # |(1.5, 0) - (1, 0)| = 0.5 = radius + margin
        edit("pose = [0.0, 0.0, 0.0]", "pose = [1.5, 0.0, 0.0]", HALVES),
        "[goal].pose",
        "on the boundary of obstacle #1",
    ),
    text_case(
        "goal-outside-workspace",
        edit("pose = [0.0, 0.0, 0.0]", "pose = [6.0, 0.0, 0.0]"),
        "[goal].pose",
        "not inside the workspace",
        cli=False,
    ),
    text_case(
        "identical-obstacles",
        edit("center = [0.0, 1.0]", "center = [0.0, -1.0]"),
        "[[obstacle]] #2 of 2",
        "overlaps obstacle #1",
        cli=False,
    ),
    text_case(
        "touching-obstacles-diagonal",  # centres (0,-3), (3,1): distance 5 = 2.5 + 2.5
        world_toml([(0.0, -3.0, 2.0, 0.5), (3.0, 1.0, 2.0, 0.5)], workspace=(0.0, 0.0, 10.0)),
        "[[obstacle]] #2 of 2",
        "touches obstacle #1",
        cli=False,
    ),
    text_case(
        "obstacle-touching-workspace-boundary",  # 4.5 + 0.5 = 5
        edit("center = [-2.0, 0.0]", "center = [0.0, 4.5]", HALVES),
        "[[obstacle]] #2 of 2",
        "crosses or touches",
        cli=False,
    ),
    text_case(
        "obstacle-enclosing-workspace",
        world_toml([(0.5, 0.0, 6.0, 0.0)]),
        "[[obstacle]] #1 of 1",
        "encloses the whole workspace",
        cli=False,
    ),
    text_case(
        "goal-on-workspace-boundary",
        edit("pose = [0.0, 0.0, 0.0]", "pose = [3.0, 4.0, 0.0]"),
        "[goal].pose",
        "not inside the workspace",
        cli=False,
    ),
    # -- the file itself --------------------------------------------------------------
    text_case(
        "ten-thousand-obstacles",
        world_toml(grid_obstacles(10_000)),
        "[[obstacle]]",
        "10000 obstacles",
        f"limit of {MAX_OBSTACLES}",
        modes=EVAL,
    ),
    Case(
        "file-of-100-megabytes",
        _sparse,
        ("bad.toml:", f"file is {BIG_FILE_BYTES} bytes", f"{MAX_WORLD_BYTES}-byte limit"),
        modes=JSON,
    ),
    bytes_case(
        "non-utf8-in-comment",
        edit("[gains]", "[gains] # caf\xe9").encode("latin-1"),
        "bad.toml:",
        "0xe9",
        "not valid UTF-8",
        f"line {GAINS_LINE}",
    ),
    bytes_case("utf16-file", BASE.encode("utf-16"), "bad.toml:", "UTF-16", cli=False),
    bytes_case(
        "bom-then-syntax-error",  # the BOM is skipped, the real error is reported
        BOM + edit("[gains]", "[gains").encode(),
        "bad.toml:",
        "TOML syntax error",
        f"line {GAINS_LINE}",
        cli=False,
    ),
    bytes_case("empty-file", b"", "[workspace]", "required table is missing"),
    Case("directory", lambda p: p.mkdir(), ("bad.toml:", "is a directory"), modes=EVAL),
    Case("fifo", lambda p: os.mkfifo(p), ("bad.toml:", "not a regular file")),
    bytes_case(
        "file-one-byte-over-the-limit",
        BASE.encode() + b"#" * (MAX_WORLD_BYTES + 1 - len(BASE.encode())),
        "bad.toml:",
        f"{MAX_WORLD_BYTES}-byte limit",
        cli=False,
    ),
    bytes_case(
        "non-utf8-in-key",
        BASE.encode() + b"[gains.\xff\xfe]\n",
        "bad.toml:",
        "0xff",
        "not valid UTF-8",
        cli=False,
    ),
    bytes_case(
        "comments-only",
        b"# nothing here\n\n   \n",
        "[workspace]",
        "required table is missing",
        cli=False,
    ),
    Case("dangling-symlink", _dangling_link, ("bad.toml:", "world file not found"), cli=False),
    Case(
        "name-from-file-is-reserved",
        _bytes(BASE.encode()),
        ("robot_float.toml:", "'robot_float'", "file name", "--name"),
        cli=False,
        filename="robot_float.toml",
    ),
]
CLI_IDS = [c.id for c in CASES if c.cli]
IN_PROCESS_IDS = [c.id for c in CASES if not c.cli]
BY_ID = {c.id: c for c in CASES}
assert len(BY_ID) == len(CASES), "case ids must be unique"


# -- running the CLI ------------------------------------------------------------------


def snapshot(directory: Path) -> dict[str, bytes | None]:
    """Every entry under ``directory``: relative path -> bytes (None for a directory)."""
    out: dict[str, bytes | None] = {}
    for path in sorted(directory.rglob("*")):
        rel = path.relative_to(directory).as_posix()
        out[rel] = None if path.is_dir() and not path.is_symlink() else path.read_bytes()
    return out


@dataclass(frozen=True)
class Run:
    case: Case
    mode: str  # one of JSON's entries
    returncode: int
    stdout: str
    stderr: str
    seconds: float
    out_before: dict[str, bytes | None]
    out_after: dict[str, bytes | None] | None  # None: OUTDIR is gone
    parent_after: list[str]


@pytest.fixture(scope="module")
def previous_generation(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A complete good generation (the paper world) plus sentinel files."""
    out = tmp_path_factory.mktemp("previous") / "out"
    proc = run_cli("generate", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    (out / "SENTINEL.txt").write_text("not generated by nfgen\n")
    (out / "keep").mkdir()
    (out / "keep" / "nested.bin").write_bytes(bytes(range(256)))
    return out


def run_case(
    case: Case, mode: str, root: Path, previous: Path, in_process: pytest.CaptureFixture | None
) -> Run:
    """Run ``mode`` on the case's world, in a fresh process or (with capsys) in this one."""
    work = root / f"{case.id}-{mode.replace(' --', '-')}"
    (work / "world").mkdir(parents=True)
    (work / "parent").mkdir()
    world = work / "world" / case.filename
    case.make(world)
    out = work / "parent" / "out"
    shutil.copytree(previous, out, symlinks=True)
    before = snapshot(out)
    command, *flags = mode.split()
    args = [command, str(world), *flags]
    args += ["--out", str(out)] if command == "generate" else ["--pose", "1,1,0"]
    start = time.perf_counter()
    if in_process is None:
        proc = subprocess.run(
            [sys.executable, "-m", "nfgen", *args],
            capture_output=True,
            text=True,
            cwd=work,
            timeout=120,
            check=False,
        )
        code, stdout, stderr = proc.returncode, proc.stdout, proc.stderr
    else:
        code = nfgen.cli.main(args)
        stdout, stderr = in_process.readouterr()
    seconds = time.perf_counter() - start
    after = snapshot(out) if out.is_dir() else None
    parent = sorted(os.listdir(work / "parent"))
    return Run(case, mode, code, stdout, stderr, seconds, before, after, parent)


@pytest.fixture(scope="module")
def cli_runs(
    previous_generation: Path, tmp_path_factory: pytest.TempPathFactory
) -> dict[tuple[str, str], Run]:
    """Every CLI case in each of its modes, run once in fresh processes, concurrently."""
    root = tmp_path_factory.mktemp("hostile")
    jobs = [(BY_ID[i], mode) for i in CLI_IDS for mode in BY_ID[i].modes]
    with ThreadPoolExecutor(max_workers=max(2, os.cpu_count() or 2)) as pool:
        done = pool.map(lambda job: run_case(*job, root, previous_generation, None), jobs)
        return {(r.case.id, r.mode): r for r in done}


def check_rejected(run: Run) -> None:
    """Exit 2, one ``nfgen CMD: error: PLACE: PROBLEM; fix: FIX`` line, nothing changed."""
    command = run.mode.split()[0]
    assert "Traceback" not in run.stderr + run.stdout, run.stderr[-2000:]
    assert run.returncode == 2, (run.returncode, run.stderr[-2000:])
    lines = run.stderr.splitlines()
    assert len(lines) == 1, lines[:5]
    line = lines[0]
    prefix = f"nfgen {command}: error: "
    assert line.startswith(prefix), line
    assert "; fix: " in line, line
    assert len(line) <= MAX_MESSAGE_CHARS, f"{len(line)} characters: {line[:300]}..."
    for word in run.case.words:
        assert word in line, f"{word!r} not in {line!r}"
    if run.mode.endswith("--json"):
        error = json.loads(run.stdout)["error"]
        assert all(isinstance(error[k], str) and error[k] for k in ("place", "problem", "fix"))
        assert error["exit_code"] == 2
        assert f"{error['place']}: {error['problem']}; fix: {error['fix']}" == line[len(prefix) :]
    else:
        assert run.stdout == "", run.stdout[:500]
    # OUTDIR unchanged byte for byte, and nothing left next to it (no temp siblings).
    assert run.out_after is not None, "OUTDIR was removed"
    assert run.out_after.keys() == run.out_before.keys()
    changed = [k for k in run.out_before if run.out_after[k] != run.out_before[k]]
    assert not changed, f"changed: {changed}"
    assert run.parent_after == ["out"], run.parent_after


def test_the_table_is_large_enough() -> None:
    assert len(CLI_IDS) >= 30 and len(CASES) >= 60
    assert sum("eval" in BY_ID[i].modes for i in CLI_IDS) >= 6
    assert sum("eval --json" in BY_ID[i].modes for i in CLI_IDS) >= 2


CLI_RUNS = [(i, mode) for i in CLI_IDS for mode in BY_ID[i].modes]


@pytest.mark.parametrize(("case_id", "mode"), CLI_RUNS, ids=[f"{i}-{m}" for i, m in CLI_RUNS])
def test_cli_rejects_hostile_world(
    case_id: str, mode: str, cli_runs: dict[tuple[str, str], Run]
) -> None:
    check_rejected(cli_runs[case_id, mode])


@pytest.mark.parametrize("case_id", IN_PROCESS_IDS)
def test_main_rejects_hostile_world(
    case_id: str,
    previous_generation: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture,
) -> None:
    check_rejected(run_case(BY_ID[case_id], "generate", tmp_path, previous_generation, capsys))


# -- limits that must be cheap --------------------------------------------------------


def test_ten_thousand_obstacles_rejected_before_the_pairwise_check(
    cli_runs: dict[tuple[str, str], Run], monkeypatch: pytest.MonkeyPatch
) -> None:
    # The count limit comes before the O(N^2) geometry check (structural, not timed:
    # speed belongs in benchmarks).
    import nfgen.world as world_module

    def no_geometry(*args, **kwargs):
        raise AssertionError("the pairwise geometry check ran")

    data = world_toml(grid_obstacles(10_000)).encode()
    monkeypatch.setattr(world_module, "_check_geometry", no_geometry)
    with pytest.raises(WorldError, match="10000 obstacles, more than the limit"):
        parse_world(data, source="many.toml", name="many")
    check_rejected(cli_runs["ten-thousand-obstacles", "generate"])


def test_pairwise_check_at_the_limit_finds_the_one_clash() -> None:
    # 4096 obstacles, the most allowed: 8 million pairs (checked in blocks with numpy),
    # of which the last obstacle's with its neighbour is the only overlap.
    clash = [*grid_obstacles(MAX_OBSTACLES - 1), (-4.0, 0.5, 0.001, 0.0)]
    with pytest.raises(WorldError, match=rf"#{MAX_OBSTACLES} of {MAX_OBSTACLES}.*overlaps"):
        parse_world(world_toml(clash).encode(), source="limit.toml", name="limit")


def test_huge_file_is_refused_without_reading_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    big = tmp_path / "big.toml"
    _sparse(big)

    def no_reading(*args: object, **kwargs: object) -> object:
        raise AssertionError("the file's content must not be read")

    monkeypatch.setattr(nfgen.cli.os, "fdopen", no_reading)
    monkeypatch.setattr(nfgen.cli.os, "read", no_reading)
    with pytest.raises(WorldError, match=f"file is {BIG_FILE_BYTES} bytes, more than"):
        nfgen.cli.read_world_file(str(big))


# -- the UTF-8 byte-order mark is accepted --------------------------------------------


def test_utf8_bom_is_accepted_and_changes_nothing_but_the_hash() -> None:
    plain = parse_world(BASE.encode(), source="w.toml", name="w")
    with_bom = parse_world(BOM + BASE.encode(), source="w.toml", name="w")
    assert with_bom.source_sha256 != plain.source_sha256
    assert replace(with_bom, source_sha256=plain.source_sha256) == plain


def test_cli_accepts_a_world_with_utf8_bom(tmp_path: Path) -> None:
    world = tmp_path / "bom.toml"
    world.write_bytes(BOM + BASE.encode())
    proc = run_cli("eval", str(world), "--pose", "1,1,0", "--json")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["world"] == "bom"
