"""The hostile-world table: world files that every command must refuse (exit 2), by topic.

Helpers build each case from a valid base world; the test modules
``test_hostile_{syntax,values,files}.py`` run them (see :mod:`hostile_support`).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from nfgen.synthetic import world_toml
from nfgen.world import MAX_OBSTACLES, MAX_WORLD_BYTES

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


#: What the fix for a missing table offers to paste (the paper world's values).
PASTE = {
    "gains": ("gains = { kappa = 5.0, k_w = 0.1", "nfgen tune-kappa"),
    "robot": ("MTracker", "robot = { wheel_radius = 0.025, track = 0.145"),
    "saddle": ("saddle = { eps_s = 0.01, a1 = 0.25",),
}
GAINS_LINE = line_of(BASE, "[gains]")
KAPPA_LINE = line_of(BASE, "kappa = 5.0")
EVAL = ("generate", "eval")
JSON = ("generate", "generate --json", "eval", "eval --json")

SYNTAX_CASES: list[Case] = [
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
            *PASTE.get(t, ()),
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
]
VALUE_CASES: list[Case] = [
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
    # -- clearance (#16.4): inside by the float test, but a rounding error from a boundary
    text_case(
        "goal-rounding-error-from-obstacle",  # 1.3 - 1.0 lands 5.6e-17 beyond radius 0.3
        world_toml([(1.0, 1.0, 0.3, 0.0)], goal=(1.3, 1.0, 0.0)),
        "[goal].pose",
        "5.55e-17 m from the boundary of obstacle #1",
        "clearance tolerance 0.0005 m",
        modes=EVAL,
    ),
    text_case(
        "goal-just-inside-clearance-of-obstacle",  # 0.33 + 0.0004 from (0, -1)
        edit("pose = [0.0, 0.0, 0.0]", "pose = [0.0, -0.6696, 0.0]"),
        "[goal].pose",
        "m from the boundary of obstacle #1",
        "clearance tolerance 0.0005 m",
        cli=False,
    ),
    text_case(
        "goal-near-workspace-boundary",
        edit("pose = [0.0, 0.0, 0.0]", "pose = [4.9999, 0.0, 0.0]"),
        "[goal].pose",
        "m from the workspace boundary",
        "clearance tolerance 0.0005 m",
        cli=False,
    ),
    text_case(
        "goal-on-workspace-boundary",
        edit("pose = [0.0, 0.0, 0.0]", "pose = [3.0, 4.0, 0.0]"),
        "[goal].pose",
        "not inside the workspace",
        cli=False,
    ),
]
FILE_CASES: list[Case] = [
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
ALL_CASES = [*SYNTAX_CASES, *VALUE_CASES, *FILE_CASES]
assert len({c.id for c in ALL_CASES}) == len(ALL_CASES), "case ids must be unique"
