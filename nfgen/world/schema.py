"""The world file's schema (table -> key -> kind) and the checks of single values."""

from __future__ import annotations

import difflib
import math
import re

from nfgen.errors import WorldError
from nfgen.world.constants import GAIN_NAMES, MAX_POSITIVE, MIN_POSITIVE

#: Keys, strings and parser messages are shortened to this many characters in messages.
_SHOW_CHARS = 40
_BARE_KEY_RE = re.compile(r"^[A-Za-z0-9_-]+$")

# Schema: table -> {key: kind}. Kinds: "num", "vec2", "vec3". Required keys have no
# default in the dataclass; optional tables/keys are listed in _OPTIONAL.

#: The [gains] keys, in the order of the generated params struct.
_SCHEMA: dict[str, dict[str, str]] = {
    "workspace": {"shape": "str", "center": "vec2", "radius": "num"},
    "goal": {"pose": "vec3"},
    "obstacle": {"shape": "str", "center": "vec2", "radius": "num", "margin": "num"},
    "gains": {**{k: "num" for k in GAIN_NAMES}, "beta_scale": "scale"},
    "saddle": {k: "num" for k in ("eps_s", "a1", "a2", "w", "b1")},
    "robot": {k: "num" for k in ("wheel_radius", "track", "wheel_speed_max")},
}
#: The keys of each shape (issue #11; docs/world-format.md), for the tables that have one.
_SHAPES: dict[str, dict[str, dict[str, str]]] = {
    "workspace": {
        "circle": _SCHEMA["workspace"],
        "box": {
            "shape": "str",
            "center": "vec2",
            "half_size": "vec2",
            "exponent": "num",
            "angle": "num",
        },
    },
    "obstacle": {
        "circle": _SCHEMA["obstacle"],
        "ellipse": {
            "shape": "str",
            "center": "vec2",
            "half_axes": "vec2",
            "angle": "num",
            "margin": "num",
        },
        "box": {
            "shape": "str",
            "center": "vec2",
            "half_axes": "vec2",
            "angle": "num",
            "exponent": "num",
            "margin": "num",
        },
        "polynomial": {"shape": "str", "center": "vec2", "beta": "str"},
    },
}
_REQUIRED_TABLES = ("workspace", "gains", "saddle", "robot")
_OPTIONAL_KEYS = {
    "workspace": {"shape", "exponent", "angle"},
    "obstacle": {"shape", "margin", "angle", "exponent"},
    "saddle": {"a1", "a2", "w", "b1"},
    "gains": {"beta_scale"},
}

_HINT = {
    "kappa": "kappa is the NF's design exponent (paper: 5)",
    "k_w": "k_w weighs orientation against distance in C, eq. (5) (paper: 0.1)",
    "a": "a is the gain of eq. (7) (paper: 0.5)",
    "b_bar": "b_bar is the gain of eq. (8) (paper: 1.5)",
    "eps_g": "eps_g is the small constant of h(g), eq. (10) (paper: 1e-4)",
    "eps_e": "eps_e is the distance offset of eq. (9) (paper: 0.1)",
    "eps_f": "eps_f is the gradient offset of eq. (9) (paper: 0.01)",
    "shape": "give shape as a string",
    "half_axes": "give half_axes as [a, b] in metres",
    "half_size": "give half_size as [a, b] in metres (half the room's width and depth)",
    "exponent": "give exponent as an integer from 2 to 8 (2: a rounded box)",
    "angle": "give angle in radians",
    "beta": 'give beta as a string, e.g. "(x - 1)**2 + 4*y**2 - 0.25"',
}


def _clip(text: str, limit: int = _SHOW_CHARS) -> str:
    """``text`` shortened in the middle to at most about ``limit`` characters."""
    if len(text) <= limit:
        return text
    return f"{text[: limit * 2 // 3]}...({len(text)} characters)...{text[-(limit // 3) :]}"


def _show_key(key: str) -> str:
    """A key or table name as it can be shown in a one-line message (quoted if unusual)."""
    if _BARE_KEY_RE.match(key) and len(key) <= _SHOW_CHARS:
        return key
    # Quoted keys may be huge or hold newlines and control characters: show them escaped.
    escaped = key[:_SHOW_CHARS].encode("unicode_escape").decode("ascii").replace('"', '\\"')
    more = f"...({len(key)} characters)" if len(key) > _SHOW_CHARS else ""
    return f'"{escaped}{more}"'


#: Keys of one table that users write where the other is meant: the box workspace's
#: half_size and an obstacle's half_axes.
_ALIASES = {"workspace": {"half_axes": "half_size"}, "obstacle": {"half_size": "half_axes"}}


def _did_you_mean(word: str, choices: object, form: str = "{}") -> str:
    close = difflib.get_close_matches(word.lower(), list(choices), n=1, cutoff=0.75)
    return f"did you mean {form.format(close[0])}? otherwise " if close else ""


def _kind(value: object) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return f"an array of {len(value)}"
    if isinstance(value, str):
        return f"the string {_clip(repr(value))}"
    if isinstance(value, int | float):
        return f"the number {_clip(repr(value))}"
    return f"a TOML {type(value).__name__} ({value})"


def _number(value: object, place: str, fix: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise WorldError(place, f"expected a number, got {_kind(value)}", fix)
    try:
        x = float(value)
    except OverflowError:
        raise WorldError(
            place, f"integer of {value.bit_length()} bits is too large for a number", fix
        ) from None
    if not math.isfinite(x):
        raise WorldError(place, f"must be finite, got {value!r}", fix)
    return x


def shape_of(table: dict, name: str, source: str, where: str = "") -> str:
    """The ``shape`` of a [workspace] or [[obstacle]] table (default "circle")."""
    shapes = _SHAPES[name]
    value = table.get("shape", "circle")
    place = f"{source}: [[{name}]] {where}: shape" if where else f"{source}: [{name}].shape"
    known = ", ".join(f'"{k}"' for k in shapes)
    quoted = '"{}"'
    if not isinstance(value, str):
        raise WorldError(place, f"expected a string, got {_kind(value)}", f"use one of {known}")
    if value not in shapes:
        raise WorldError(
            place,
            f"unknown shape {_clip(repr(value))}",
            f"{_did_you_mean(value, shapes, quoted)}use one of {known}",
        )
    return value


def _values(
    table: dict,
    name: str,
    source: str,
    where: str = "",
    allow_empty: bool = False,
    shape: str | None = None,
) -> dict:
    """Check a table's keys against the schema (of ``shape``) and convert its values."""
    schema = _SCHEMA[name] if shape is None else _SHAPES[name][shape]
    prefix = f"{source}: [[{name}]] {where}" if where else f"{source}: [{name}]"
    takes = f"[{name}] takes {', '.join(schema)}"
    if shape is not None:
        takes = f"[{name}] of shape {shape!r} takes {', '.join(schema)}"
    for key in table:
        if key not in schema:
            shown = _show_key(key)
            others = [s for s, keys in _SHAPES.get(name, {}).items() if key in keys]
            hint = ""
            if others and shape:
                kinds = ", ".join(repr(s) for s in others)
                hint = f"{key} is a key of shape{'s' if len(others) > 1 else ''} {kinds}; "
            alias = _ALIASES.get(name, {}).get(key)
            mean = (
                f"did you mean {alias}? otherwise "
                if alias in schema
                else _did_you_mean(key, schema)
            )
            raise WorldError(
                f"{prefix}.{shown}" if not where else f"{prefix}: {shown}",
                "unknown key" if not hint else f"no key {shown} for shape {shape!r}",
                f"{hint}{mean}remove it; {takes}",
            )
    optional = _OPTIONAL_KEYS.get(name, set())
    out: dict = {}
    for key, kind in schema.items():
        place = f"{prefix}.{key}" if not where else f"{prefix}: {key}"
        hint = _HINT.get(key, f"give {key} as {_describe(kind)}")
        if key not in table:
            if key in optional or allow_empty:
                continue
            raise WorldError(place, "required key is missing", f"add it: {hint}")
        value = table[key]
        if kind == "num":
            out[key] = _number(value, place, hint)
        elif kind == "str":
            if not isinstance(value, str):
                raise WorldError(place, f"expected a string, got {_kind(value)}", hint)
            out[key] = value
        elif kind == "scale":  # a number > 0 or "auto" (nfgen.beta_scale)
            from nfgen.beta_scale import check_beta_scale

            out[key] = check_beta_scale(value, place)
        else:
            length = 2 if kind == "vec2" else 3
            if not isinstance(value, list) or len(value) != length:
                raise WorldError(
                    place, f"expected an array of {length} numbers, got {_kind(value)}", hint
                )
            out[key] = tuple(_number(v, f"{place}[{j}]", hint) for j, v in enumerate(value))
    return out


def _describe(kind: str) -> str:
    return {
        "num": "a number",
        "vec2": "[x, y] in metres",
        "vec3": "[x, y, theta]",
        "scale": 'a number > 0 or "auto"',
        "str": "a string",
    }[kind]


def _positive(vals: dict, key: str, table: str, source: str, where: str = "") -> float:
    value = vals[key]
    place = f"{source}: [[{table}]] {where}: {key}" if where else f"{source}: [{table}].{key}"
    fix = _HINT.get(key, f"set a positive {key}")
    if value <= 0:
        raise WorldError(place, f"must be > 0, got {value!r}", fix)
    if not MIN_POSITIVE <= value <= MAX_POSITIVE:
        raise WorldError(
            place,
            f"must lie in [{MIN_POSITIVE:g}, {MAX_POSITIVE:g}] to stay finite and "
            f"nonzero in single-precision code, got {value!r}",
            fix,
        )
    return value
