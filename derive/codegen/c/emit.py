"""C99 emitter: the stable blocks of :mod:`nfgen.derive.stable` as one source and header.

Pure: :func:`emit_c` maps a world and a precision to file names and texts. The loop over
obstacles is emitted once (its body is the product-rule update for a generic obstacle)
and runs over the parameter arrays, so code size and derivation time do not depend on
the number of obstacles.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import jinja2
import sympy as sp

from nfgen.derive import stable
from nfgen.derive.codegen import layout, provenance
from nfgen.derive.codegen.c.printer import NfCPrinter, Precision
from nfgen.derive.symbols import (
    GAIN_NAMES,
    GAINS,
    GOAL,
    OBSTACLE,
    WORKSPACE,
    theta,
    x,
    y,
)
from nfgen.world import World

#: Obstacles per renormalisation of the aggregate. Each factor grows it by at most
#: ~2^29 (coordinates within 1e4 m), so 32 factors stay below 2^1023 in double and 4
#: below 2^127 in float.
RENORM_BLOCK = {"double": 32, "float": 4}

#: nf_circle: Veltkamp splitter 2^ceil(p/2) + 1 for p mantissa bits, and the switch to
#: the exact evaluation at |value| < 2^-shift |r - c|^2, where the plain sum's error
#: (about 8 eps |r - c|^2) would exceed 2^(shift + 3) eps of the value: 2^-42 in double,
#: 2^-17 in float.
CIRCLE = {
    "double": {"splitter": 2.0**27 + 1, "shift": 8},
    "float": {"splitter": 2.0**12 + 1, "shift": 4},
}

_TEMPLATE_DIR = "templates"


@lru_cache(maxsize=1)
def derived_blocks() -> dict[str, stable.Block]:
    """The four blocks; independent of the world, derived once per process."""
    return {
        "goal": stable.goal_block(),
        "workspace": stable.workspace_block(),
        "obstacle": stable.obstacle_block(),
        "head": stable.head_block(),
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


def _symbol_names() -> dict[sp.Symbol, str]:
    names = {s: n for s, n in zip(GAINS, GAIN_NAMES, strict=True)}
    names |= {stable.TINY: "NF_TINY", stable.LN2: "NF_LN2", stable.E_SCALE: "E_real"}
    return names


def _c_type(expr: sp.Basic, real: str) -> str:
    return "int" if isinstance(expr, sp.logic.boolalg.Boolean) else real


def print_block(
    block: stable.Block,
    printer: NfCPrinter,
    temp_prefix: str,
    targets: dict[str, str],
    real: str,
) -> list[str]:
    """Lines of C for a block: locals, CSE temporaries, then output assignments.

    ``targets`` maps an output name to the lvalue it is assigned to; outputs not listed
    become ``const`` locals of that name.
    """
    lines = [
        f"const {_c_type(e, real)} {printer.doprint(s)} = {printer.doprint(e)};"
        for s, e in block.locals
    ]
    names = [n for n, _ in block.outputs]
    temps, reduced = sp.cse(
        [e for _, e in block.outputs],
        symbols=sp.numbered_symbols(temp_prefix, real=True),
        order="none",
    )
    lines += [
        f"const {_c_type(e, real)} {printer.doprint(s)} = {printer.doprint(e)};" for s, e in temps
    ]
    for name, expr in zip(names, reduced, strict=True):
        target = targets.get(name)
        if target is None:
            lines.append(f"const {real} {name} = {printer.doprint(expr)};")
        else:
            lines.append(f"{target} = {printer.doprint(expr)};")
    return lines


def _param_unpacking(blocks: dict[str, stable.Block], real: str) -> dict[str, list[str]]:
    """Local copies of the parameters each block uses, so that printed code uses plain
    names (and no unused variable is declared)."""
    sources: dict[sp.Symbol, tuple[str, str]] = {}
    sources |= {s: (s.name, f"prm->goal[{i}]") for i, s in enumerate(GOAL)}
    sources |= {s: (s.name, f"prm->workspace[{i}]") for i, s in enumerate(WORKSPACE)}
    sources |= {s: (s.name, f"prm->obstacle[i][{i}]") for i, s in enumerate(OBSTACLE)}
    sources |= {s: (n, f"prm->{n}") for s, n in zip(GAINS, GAIN_NAMES, strict=True)}
    out = {}
    for key, block in blocks.items():
        used: set[sp.Symbol] = set()
        for _, e in (*block.locals, *block.outputs):
            used |= e.free_symbols
        out[key] = [
            f"const {real} {sources[s][0]} = {sources[s][1]};"
            for s in sorted(used & set(sources), key=lambda s: list(sources).index(s))
        ]
    return out


def emit_c(world: World, precision: Precision) -> dict[str, str]:
    """Source and header for ``world`` in ``precision``: ``{file name: text}``."""
    names = CNames(world.name, precision)
    printer = NfCPrinter(precision, _symbol_names())
    blocks = derived_blocks()
    real = names.real
    state_targets = {n: n for n in stable.STATE_NAMES}
    next_state = {n: f"const {real} n_{n}" for n in stable.STATE_NAMES}
    out_targets = {"V": "out->V", "grad_norm": "out->grad_norm"}
    out_targets |= {f"grad_{i}": f"out->grad[{i}]" for i in range(3)}
    out_targets |= {
        f"hess_{i}{j}": f"out->hess[{3 * i + j}]" for i in range(3) for j in range(i, 3)
    }
    out_targets |= {
        "u_new_v": "out->u_new[0]",
        "u_new_w": "out->u_new[1]",
        "u_ref_v": "out->u_ref[0]",
        "u_ref_w": "out->u_ref[1]",
    }
    code = {
        "goal": print_block(blocks["goal"], printer, "g", {}, real),
        "workspace": print_block(blocks["workspace"], printer, "w", state_targets, real),
        "obstacle": print_block(blocks["obstacle"], printer, "o", next_state, real),
        "head": print_block(blocks["head"], printer, "h", out_targets, real),
    }
    # Declare the loop-carried state once; the workspace block then assigns it.
    state_decl = f"{real} {', '.join(stable.STATE_NAMES)};"
    values = layout.param_values(world)
    context = {
        "names": names,
        "world": world,
        "real": real,
        "lit": printer._literal,
        "f": "f" if precision == "float" else "",
        "n_obstacles": world.n_obstacles,
        "capacity": layout.capacity(world.n_obstacles),
        "renorm_block": RENORM_BLOCK[precision],
        "splitter": CIRCLE[precision]["splitter"],
        "circle_shift": CIRCLE[precision]["shift"],
        "circle_threshold": 2.0 ** -CIRCLE[precision]["shift"],
        "exponent_clamp": 120 if precision == "float" else 1000,
        "param_fields": layout.PARAM_FIELDS,
        "out_fields": layout.OUT_FIELDS,
        "return_codes": layout.RETURN_CODES,
        "values": values,
        "unpack": _param_unpacking(blocks, real),
        "code": code,
        "state_names": stable.STATE_NAMES,
        "state_decl": state_decl,
        "pose": (x.name, y.name, theta.name),
        "versions": provenance.versions(),
        "derivation_sha256": provenance.derivation_sha256(),
        "gain_names": GAIN_NAMES,
    }
    env = _environment()
    files = {}
    for template, suffix in (("nf.h.jinja", ".h"), ("nf.c.jinja", ".c")):
        context["template"] = template
        context["template_sha256"] = provenance.template_sha256(template)
        files[names.stem + suffix] = env.get_template(template).render(context)
    return files
