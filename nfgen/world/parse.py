"""Parsing a world file: bytes -> TOML -> checked values -> :class:`World`."""

from __future__ import annotations

import hashlib
import re
import tomllib
from dataclasses import fields
from importlib import resources

from nfgen.errors import WorldError
from nfgen.world.constants import GAIN_NAMES, KAPPA_MAX, KAPPA_MIN, MAX_OBSTACLES, MAX_WORLD_BYTES
from nfgen.world.geometry import _check_geometry
from nfgen.world.model import Gains, Robot, Saddle, World
from nfgen.world.parse_shapes import build_obstacle, build_workspace
from nfgen.world.schema import (
    _REQUIRED_TABLES,
    _SCHEMA,
    _clip,
    _did_you_mean,
    _kind,
    _positive,
    _show_key,
    _values,
)

_UTF8_BOM = b"\xef\xbb\xbf"
_NAME_RE = re.compile(r"^[a-z][a-z0-9_]{0,31}$")


def default_world_bytes() -> bytes:
    """The bundled paper world (Sec. 6.2), used when a command is given no world."""
    return resources.files("nfgen").joinpath("worlds/paper.toml").read_bytes()


def default_world() -> World:
    return parse_world(default_world_bytes(), source="paper.toml (bundled)", name="paper")


def _paper_line(table: str) -> str | None:
    """The paper world's ``table`` as one TOML line (an inline table, valid where pasted:
    above the first [table]); None for the workspace (geometry is the user's)."""
    paper = tomllib.loads(default_world_bytes().decode()).get(table)
    if table == "workspace" or not isinstance(paper, dict):
        return None
    values = ", ".join(f"{k} = {_toml_value(v)}" for k, v in paper.items())
    return f"{table} = {{ {values} }}"


_TUNE = "(then `nfgen tune-kappa FILE --write FILE` certifies kappa)"


def _missing_table_fix(table: str) -> str:
    """How to add a missing table: the paper world's values where it has them (ready to
    paste; kappa then wants `nfgen tune-kappa` for the new world), else its keys."""
    line = _paper_line(table)
    if line is None:
        return f"add a [{table}] table with keys {', '.join(_SCHEMA[table])}"
    whose = "the MTracker's (the paper's robot)" if table == "robot" else "the paper's"
    then = f" {_TUNE}" if table == "gains" else ""
    return f"add a [{table}] table, e.g. {whose} as this line at the top of the file: {line}{then}"


def _missing_tables_fix(tables: list[str]) -> str:
    """How to add several missing parameter tables: the paper world's lines, one each."""
    lines = [_paper_line(t) or f"[{t}] with keys {', '.join(_SCHEMA[t])}" for t in tables]
    return (
        "add them, e.g. the paper's values as these lines at the top of the file:\n  "
        + "\n  ".join(lines)
        + (f"\n{_TUNE}" if "gains" in tables else "")
    )


def _toml_value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return repr(v)


def world_name_from_filename(filename: str) -> str:
    """A C-identifier world name from a file name: 'My-World.toml' -> 'my_world'."""
    stem = re.sub(r"\.toml$", "", filename.rsplit("/", 1)[-1], flags=re.IGNORECASE)
    name = re.sub(r"[^a-z0-9_]", "_", stem.lower()).strip("_") or "world"
    if not name[0].isalpha():
        name = "w_" + name
    return name[:32]


def check_name(name: str, place: str = "--name") -> str:
    if not _NAME_RE.match(name) or name.endswith("_float"):
        raise WorldError(
            place,
            f"world name {name!r} is not usable as a C prefix",
            "use 1-32 characters [a-z0-9_], starting with a letter, not ending in '_float'",
        )
    return name


def parse_world(data: bytes, source: str = "<world>", name: str | None = None) -> World:
    """Parse and validate a world file given as bytes.

    Parameters
    ----------
    data
        The file's content.
    source
        How the file is named in error messages.
    name
        The world's name (C prefix); defaults to one derived from ``source``.

    Raises
    ------
    WorldError
        On any syntax, type, range or geometry problem, naming the place and the fix.
    """
    if len(data) > MAX_WORLD_BYTES:
        raise WorldError(
            source,
            f"file is {len(data)} bytes, more than the {MAX_WORLD_BYTES}-byte limit",
            "a world file holds a few tables and at most 4096 obstacles; check it is the "
            "right file",
        )
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise WorldError(
            source,
            "file starts with a UTF-16 or UTF-32 byte-order mark",
            "save the file as UTF-8 text",
        )
    # A UTF-8 byte-order mark (as some Windows editors write) is accepted and skipped:
    # TOML itself does not allow it.
    body = data[len(_UTF8_BOM) :] if data.startswith(_UTF8_BOM) else data
    try:
        text = body.decode("utf-8")
    except UnicodeDecodeError as exc:
        offset = exc.start + len(data) - len(body)
        line = data.count(b"\n", 0, offset) + 1
        raise WorldError(
            source,
            f"byte 0x{data[offset]:02x} at offset {offset} is not valid UTF-8 (line {line})",
            "save the file as UTF-8 text",
        ) from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise WorldError(
            source, f"TOML syntax error: {_clip(str(exc), 160)}", "correct the TOML syntax"
        ) from None
    except ValueError as exc:  # int() refusing a literal of more than 4300 digits
        raise WorldError(
            source,
            f"a number cannot be read: {_clip(str(exc).split(';')[0], 120)}",
            "write numbers with at most 17 significant digits",
        ) from None
    except RecursionError:
        raise WorldError(
            source,
            "arrays or inline tables are nested too deeply to parse",
            "a world file needs no nesting deeper than [x, y] arrays in tables",
        ) from None

    name = check_name(name if name is not None else world_name_from_filename(source))
    world = _build(doc, source, name)
    world = _check_geometry(world)
    return World(
        **{f.name: getattr(world, f.name) for f in fields(World) if f.name != "source_sha256"},
        source_sha256=hashlib.sha256(data).hexdigest(),
    )


# ---------------------------------------------------------------------------------------


def _build(doc: dict, source: str, name: str) -> World:
    known = ", ".join("[" + t + "]" for t in _SCHEMA)
    for table, value in doc.items():
        if table in _SCHEMA:
            continue
        if isinstance(value, dict) or (
            isinstance(value, list) and value and all(isinstance(v, dict) for v in value)
        ):
            raise WorldError(
                f"{source}: [{_show_key(table)}]",
                "unknown table",
                f"{_did_you_mean(table, _SCHEMA, '[{}]')}remove it; known tables are {known}",
            )
        raise WorldError(
            f"{source}: {_show_key(table)}",
            "unknown top-level key (every value belongs in a table)",
            f"remove it or move it into its table; known tables are {known}",
        )
    missing = [t for t in _REQUIRED_TABLES if t not in doc]
    if len(missing) == 1 or "workspace" in missing:
        table = missing[0]
        raise WorldError(
            f"{source}: [{table}]", "required table is missing", _missing_table_fix(table)
        )
    if missing:  # a new world file without its parameters: every table in one error
        raise WorldError(
            f"{source}: " + ", ".join(f"[{t}]" for t in missing),
            "required tables are missing",
            _missing_tables_fix(missing),
        )

    def table_of(key: str) -> dict:
        value = doc.get(key, {})
        if not isinstance(value, dict):
            raise WorldError(
                f"{source}: [{key}]",
                f"expected a table, got {_kind(value)}",
                f"write it as a [{key}] table",
            )
        return value

    workspace = build_workspace(table_of("workspace"), source)

    goal_table = table_of("goal")
    goal = _values(goal_table, "goal", source, allow_empty=True).get("pose", (0.0, 0.0, 0.0))

    raw_obstacles = doc.get("obstacle", [])
    if not isinstance(raw_obstacles, list) or not all(isinstance(o, dict) for o in raw_obstacles):
        raise WorldError(
            f"{source}: obstacle",
            f"expected an array of tables, got {_kind(raw_obstacles)}",
            "write each obstacle as a [[obstacle]] table",
        )
    if len(raw_obstacles) > MAX_OBSTACLES:
        raise WorldError(
            f"{source}: [[obstacle]]",
            f"{len(raw_obstacles)} obstacles, more than the limit of {MAX_OBSTACLES}",
            "merge or drop obstacles; generated code and checks are sized for at most "
            f"{MAX_OBSTACLES}",
        )
    obstacles = []
    n = len(raw_obstacles)
    for i, raw in enumerate(raw_obstacles, start=1):
        obstacles.append(build_obstacle(raw, source, f"#{i} of {n}"))

    g = _values(table_of("gains"), "gains", source)
    if not KAPPA_MIN <= g["kappa"] <= KAPPA_MAX:
        raise WorldError(
            f"{source}: [gains].kappa",
            f"must lie in [{KAPPA_MIN:g}, {KAPPA_MAX:g}], got {g['kappa']!r}",
            f"set kappa in [{KAPPA_MIN:g}, {KAPPA_MAX:g}] (the paper uses 5; `nfgen tune-kappa "
            "FILE` finds the smallest certified value): below 1 the NF's Hessian is unbounded "
            "at the goal, above 1000 V is a step",
        )
    for key in GAIN_NAMES:
        _positive(g, key, "gains", source)
    gains = Gains(**g)

    s = _values(table_of("saddle"), "saddle", source)
    for key in s:
        _positive(s, key, "saddle", source)
    saddle = Saddle(**s)
    for ratio, value, fix in (
        ("a1/w", saddle.a1 / saddle.w, "lower a1 or raise w"),
        ("a2/w", saddle.a2 / saddle.w, "lower a2 or raise w"),
        ("b1", saddle.b1, "lower b1"),
    ):
        if value >= 1.0:
            raise WorldError(
                f"{source}: [saddle]",
                f"|{ratio}| = {value:g}, but eq. (27) needs it much smaller than 1",
                fix,
            )

    r = _values(table_of("robot"), "robot", source)
    for key in r:
        _positive(r, key, "robot", source)
    robot = Robot(**r)

    return World(
        name=name,
        workspace=workspace,
        goal=goal,
        obstacles=tuple(obstacles),
        gains=gains,
        saddle=saddle,
        robot=robot,
        source=source,
    )
