"""Render the C source and header of a world from printed blocks (no SymPy).

The printed blocks (:func:`nfgen.derive.codegen.c.emit.printed_blocks`) do not depend on
the world: only the obstacle count, the default parameters and the names do. Keeping this
step free of SymPy lets a regeneration after a model change skip the derivation when the
caller has the printed blocks already (``nfgen generate`` caches them, see
:mod:`nfgen.blockcache`).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from functools import lru_cache

import jinja2

from nfgen.derive.codegen import layout, provenance
from nfgen.derive.codegen.c.literals import Precision, literal
from nfgen.derive.codegen.precision import CIRCLE, NEAR_SHIFT, RENORM_BLOCK
from nfgen.world import (
    GAIN_NAMES,
    KAPPA_MAX,
    KAPPA_MIN,
    MAX_LENGTH,
    MAX_POSITIVE,
    MIN_POSITIVE,
    World,
)

#: The factor slots of a block (nfgen.derive.stable.FACTOR_NAMES; no SymPy here).
FACTOR_NAMES = ("f", "f_x", "f_y", "f_xx", "f_xy", "f_yy")

_TEMPLATE_DIR = "templates"

#: The vectorised obstacle loop: independent partial sums per lane, as many lanes as a
#: 32-byte vector holds (AVX2; two 16-byte SSE2 or NEON vectors); the compiler turns the
#: lane loop into vector code at -O2 without any pragma or flag. On a scalar FPU they are
#: independent dependency chains. Powers of two: the lanes are folded in halves.
LANES = {"double": 4, "float": 8}
assert all(n & (n - 1) == 0 for n in LANES.values())

#: frexp by the bits of a positive normal number: integer types, exponent field position,
#: mask and bias (x = m 2^e, m in [0.5, 1)), IEEE-754 binary64 and binary32.
BITS = {
    "double": {
        "uint": "uint64_t",
        "int": "int64_t",
        "shift": 52,
        "exp_mask": "0x7ffu",
        "bias": 1022,
        "keep": "0x800fffffffffffffu",
        "half": "0x3fe0000000000000u",
    },
    "float": {
        "uint": "uint32_t",
        "int": "int32_t",
        "shift": 23,
        "exp_mask": "0xffu",
        "bias": 126,
        "keep": "0x807fffffu",
        "half": "0x3f000000u",
    },
}


@lru_cache(maxsize=1)
def _environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.PackageLoader("nfgen.derive.codegen.c", _TEMPLATE_DIR),
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        undefined=jinja2.StrictUndefined,
        autoescape=False,
    )


@dataclass(frozen=True)
class CNames:
    """Identifiers of one world and precision: every exported name carries ``prefix``."""

    world: str
    precision: Precision

    @property
    def prefix(self) -> str:
        return f"nf_{self.world}_float_" if self.precision == "float" else f"nf_{self.world}_"

    @property
    def macro(self) -> str:
        return self.prefix.upper()

    @property
    def stem(self) -> str:
        return self.prefix.rstrip("_")

    @property
    def real(self) -> str:
        return "float" if self.precision == "float" else "double"


def _fold_gains(lines: list[str], gains: dict[str, float], precision: Precision) -> list[str]:
    """Parameter unpacking with the gains as literals (the fixed-gain build)."""
    out = []
    for line in lines:
        for g, v in gains.items():
            line = line.replace(f"= prm->{g};", f"= {literal(precision, v)};")
        out.append(line)
    return out


def padded_count(count: int, precision: Precision) -> int:
    """A shape group's length in the packed struct: a multiple of the lanes (the pad
    obstacles' factor is exactly 1 with zero derivatives, so the lanes need no tail)."""
    lanes = LANES[precision]
    return -(-count // lanes) * lanes


def circle_lane_capacity(world: World, precision: Precision) -> int:
    """The packed circle arrays' length (OBSTACLE_LANE_CAPACITY): the circles padded to a
    multiple of the lanes, so that the vector loop takes its last NF_TAIL circles in one
    masked vector step instead of a scalar tail (nf_lanes.c.jinja)."""
    return max(padded_count(layout.n_circles(world), precision), 1)


def room_lane_key(world: World) -> str | None:
    """The shape group whose lanes also take the box room (docs/performance.md): the box
    group of the room's exponent, if the world has one; None: the room stays scalar."""
    if world.workspace.kind != "box":
        return None
    key = f"box{world.workspace.exponent}"
    return key if any(g.key == key for g in layout.groups(world)) else None


def lane_count(world: World, group: layout.Group) -> int:
    """The entries of a group's lanes before the padding: its obstacles, and the room."""
    return group.count + (group.key == room_lane_key(world))


def packed_shape_arrays(world: World, precision: Precision) -> list[tuple[str, int, int]]:
    """The shape groups' arrays of the packed struct after obstacle_r, in order:
    (field, rows, padded length) (the ctypes mirror, benchmarks/packed.py). The rows
    come from the printed shape blocks (SymPy, imported here only: render_c does the same
    for shaped worlds)."""
    from nfgen.derive.codegen.c.emit_shapes import printed_shape_blocks

    groups = layout.groups(world)
    ws_key = "circle" if world.workspace.kind == "circle" else f"box{world.workspace.exponent}"
    shapes = printed_shape_blocks(precision, tuple(g.key for g in groups), ws_key)
    return [
        (
            f"{g.field}_soa",
            shapes["groups"][g.key]["soa_width"],
            padded_count(lane_count(world, g), precision),
        )
        for g in groups
    ]


def _packed_rows(
    group: layout.Group, rows: list, precision: Precision, shapes: dict, room: list | None = None
) -> list[list[float]]:
    """A group's arrays in the packed struct (packed_default): the transposed
    coefficients of a polynomial; an ellipse's or box's lane columns
    (stable_lanes.lane_columns), rounded as ``pack`` computes them in this precision:
    PACKED (c/a, s/a, -s/b, c/b, a b), then each column's tree, one rounding per node (one
    operation on two floats, computed in double and rounded once more to float, is
    correctly rounded); ``room``: the box room's (cx, cy, c, s, a, b), after the obstacles
    with a b negated (room_lane_key)."""

    def rnd(v: float) -> float:
        return struct.unpack("f", struct.pack("f", v))[0] if precision == "float" else v

    sg = shapes["groups"][group.key]

    def packed(cx, cy, c, s, a, b, sign: float = 1.0) -> list[float]:
        vals = (cx, cy, rnd(c / a), rnd(s / a), rnd(-s / b), rnd(c / b), sign * rnd(a * b))
        env = dict(zip(shapes["packed_names"], vals, strict=True))
        return [_tree_value(t, env, rnd) for t in sg["columns"]]

    q = [[rnd(float(v)) for v in row] for row in rows]
    cols = q if group.key.startswith("polynomial") else [packed(*r) for r in q]
    if room is not None:
        cols.append(packed(*(rnd(float(v)) for v in room), sign=-1.0))
    pad = [float(v) for v in sg["pad"]]
    cols += [pad] * (padded_count(len(cols), precision) - len(cols))
    return [list(col) for col in zip(*cols, strict=True)]


def _tree_value(t, env: dict[str, float], rnd) -> float:
    """A packed column's tree (stable_lanes.Tree) with ``rnd`` after every operation."""
    if isinstance(t, str):
        return env[t]
    if not isinstance(t, tuple | list):
        return float(t)
    op, a, b = t
    va, vb = _tree_value(a, env, rnd), _tree_value(b, env, rnd)
    return rnd(va + vb if op == "+" else va - vb if op == "-" else va * vb)


def render_c(
    world: World, precision: Precision, printed: dict, fixed_gains: bool = False
) -> dict[str, str]:
    """Source and header for ``world`` in ``precision`` from its printed blocks.

    ``fixed_gains``: the world's gains are folded into the code as constants (a build
    specialised for them; the params struct keeps its layout and eval refuses a struct
    whose gains differ, with ERR_PARAMS).
    """
    names = CNames(world.name, precision)
    real = names.real
    groups = layout.groups(world)
    ws_key = "circle" if world.workspace.kind == "circle" else f"box{world.workspace.exponent}"
    shaped = bool(groups) or ws_key != "circle"
    shapes: dict = {"workspace_box": None, "groups": {}}
    if shaped:
        # Structural per world (kinds, exponents, degree): printed for its signature.
        from nfgen.derive.codegen.c.emit_shapes import printed_shape_blocks

        shapes = printed_shape_blocks(precision, tuple(g.key for g in groups), ws_key)
    values = layout.param_values(world)
    room_key = room_lane_key(world)
    room = None if room_key is None else [*values["workspace"][:2], *values["workspace_box"]]
    gains = {g: getattr(world.gains, g) for g in GAIN_NAMES} if fixed_gains else {}
    unpack = {k: _fold_gains(v, gains, precision) for k, v in printed["unpack"].items()}
    context = {
        "names": names,
        "world": world,
        "real": real,
        "lit": lambda v: literal(precision, v),
        "f": "f" if precision == "float" else "",
        "n_obstacles": layout.n_circles(world),
        "capacity": layout.capacity(layout.n_circles(world)),
        "lane_capacity": circle_lane_capacity(world, precision),
        "shaped": shaped,
        "shapes": shapes,
        "groups": [
            {
                "gi": i,
                "key": g.key,
                "field": g.field,
                "count": g.count,
                "width": g.width,
                "size": g.count * g.width,
                "padded": padded_count(lane_count(world, g), precision),
                "room": g.key == room_key,
                # certified discs of the polynomials (params_check's edited-row test)
                "bounds": [world.obstacles[k].bound for k in g.indices]
                if g.key.startswith("polynomial")
                else [],
                "soa": _packed_rows(
                    g,
                    values[g.field],
                    precision,
                    shapes,
                    room if g.key == room_key else None,
                ),
            }
            for i, g in enumerate(groups, start=1)
        ],
        "room_lanes": room_key,
        "factor_names": list(FACTOR_NAMES),
        "ws_exponent": getattr(world.workspace, "exponent", 0),
        "poly_discs": [
            (*world.obstacles[i].center, world.obstacles[i].bound)
            for g in groups
            if g.key.startswith("polynomial")
            for i in g.indices
        ],
        # Plain polynomial sums lose log2(den/|f|) bits: refined beyond 2^10 (double: 2^20).
        "poly_cond": 2.0**10 if precision == "float" else 2.0**20,
        "has_box": world.workspace.kind == "box"
        or any(not g.key.startswith("polynomial") for g in groups),
        # |c^2 + s^2 - 1| allowed in params_check: a few roundings of cos and sin.
        "unit_tolerance": 1e-5 if precision == "float" else 1e-12,
        "renorm_block": RENORM_BLOCK[precision],
        "near_shift": NEAR_SHIFT[precision],
        "compensated": ["S_x", "S_y"] if precision == "float" else [],
        "near_threshold": 2.0 ** -NEAR_SHIFT[precision],
        "splitter": CIRCLE[precision]["splitter"],
        "circle_shift": CIRCLE[precision]["shift"],
        "circle_threshold": 2.0 ** -CIRCLE[precision]["shift"],
        "exponent_clamp": 120 if precision == "float" else 1000,
        "param_fields": layout.param_fields(world),
        "out_fields": layout.OUT_FIELDS,
        "return_codes": layout.RETURN_CODES,
        "values": values,
        "unpack": unpack,
        "fixed_gains": gains,
        "lanes": LANES[precision],
        # The widths of the halving fold of the lanes (nf_lanes.c.jinja): 4, 2, 1 for 8.
        "lane_folds": [LANES[precision] >> k for k in range(1, LANES[precision].bit_length())],
        "bits": BITS[precision],
        "code": printed["code"],
        "selected": printed["selected"],
        "sum_names": printed["sum_names"],
        "pose": tuple(printed["pose"]),
        "versions": provenance.versions(),
        "derivation_sha256": provenance.derivation_sha256(),
        "gain_names": GAIN_NAMES,
        # params_check's physical ranges: the world file's limits, defined once.
        "limits": {
            "kappa_min": KAPPA_MIN,
            "kappa_max": KAPPA_MAX,
            "max_length": MAX_LENGTH,
            "min_positive": MIN_POSITIVE,
            "max_positive": MAX_POSITIVE,
        },
    }
    env = _environment()
    files = {}
    for template, suffix in (("nf.h.jinja", ".h"), ("nf.c.jinja", ".c")):
        context["template"] = template
        context["template_sha256"] = provenance.template_sha256(template)
        files[names.stem + suffix] = env.get_template(template).render(context)
    return files
