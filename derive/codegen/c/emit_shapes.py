"""Printed C of the shape groups (issue #11): factor blocks, the full fold and head.

Only worlds with shaped obstacles or a box workspace use these; their structure (kinds,
exponents, the polynomial degree) is fixed at generation time, so they are printed per
world signature (:func:`printed_shape_blocks`), not cached with the circle blocks.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from nfgen.derive import stable, stable_lanes, stable_shapes
from nfgen.derive.codegen.blocks import full_blocks, shape_blocks
from nfgen.derive.codegen.c.literals import literal
from nfgen.derive.codegen.c.printer import NfCPrinter, Precision
from nfgen.derive.symbols import SHAPE, WORKSPACE_BOX, key_degree, polynomial_parameters


def _unpack(block: stable.Block, sources: dict[sp.Symbol, str], real: str) -> list[str]:
    used: set[sp.Symbol] = set()
    for _, e in (*block.locals, *block.outputs):
        used |= e.free_symbols
    order = list(sources)
    return [
        f"const {real} {s.name} = {sources[s]};"
        for s in sorted(used & set(sources), key=order.index)
    ]


def _packed_unpack(
    block: stable.Block, printer: NfCPrinter, sources: dict[sp.Symbol, str], role: str, real: str
) -> list[str]:
    """The PACKED values a fast block uses, computed from the public parameters."""
    values = dict(zip(stable_shapes.PACKED, stable_shapes.packed_values(role), strict=True))
    used: set[sp.Symbol] = set()
    for _, e in (*block.locals, *block.outputs):
        used |= e.free_symbols
    need = [s for s in stable_shapes.PACKED if s in used]
    params: set[sp.Symbol] = set()
    for s in need:
        params |= values[s].free_symbols
    order = list(sources)
    lines = [f"const {real} {s.name} = {sources[s]};" for s in order if s in params]
    return lines + [f"const {real} {s.name} = {printer.doprint(values[s])};" for s in need]


def _split_root(block: stable.Block) -> tuple[stable.Block | None, stable.Block, tuple]:
    """A box's lane block cut at its root y_r (t_r by square roots): the locals the root
    needs (phase 1, a short loop over a chunk of obstacles storing it) and the rest (phase 2,
    reading the phase-1 values it uses, the third item, from per-chunk arrays), so that
    neither loop's dependency chain outgrows the processor's reordering window. (None,
    block, ()) for an ellipse (no root)."""
    roots = [s for s, _ in block.locals if s.name in ("y_r", "t_r")]
    if not roots:
        return None, block, ()
    exprs = dict(block.locals)
    need: set[sp.Symbol] = set()
    todo = roots
    while todo:
        s = todo.pop()
        if s in need:
            continue
        need.add(s)
        todo += [t for t in exprs[s].free_symbols if t in exprs]
    first = tuple((s, e) for s, e in block.locals if s in need)
    rest = tuple((s, e) for s, e in block.locals if s not in need)
    used: set[sp.Symbol] = set()
    for _, e in (*rest, *block.outputs):
        used |= e.free_symbols
    exports = tuple(s.name for s, _ in first if s in used)
    return (
        stable.Block(block.name + "_root", first, ()),
        stable.Block(block.name + "_rest", rest, block.outputs),
        exports,
    )


def _tree_c(t: stable_lanes.Tree, precision: Precision) -> str:
    """A packed column's tree as C, fully parenthesised: one rounding per node, in the
    tree's order (render._packed_rows rounds alike)."""
    if isinstance(t, str):
        return t
    if not isinstance(t, tuple):
        return literal(precision, float(t))
    op, a, b = t
    return f"({_tree_c(a, precision)} {op} {_tree_c(b, precision)})"


def _pack_lines(
    values: tuple,
    src: dict,
    columns: tuple,
    printer: NfCPrinter,
    real: str,
    idx: str,
    negate_ab: bool = False,
) -> list[str]:
    """``pack``'s lines for one entry ``idx`` of a group: PACKED from the public
    parameters (``src``; a b negated for the room), then the lane columns."""
    precision: Precision = "float" if real == "float" else "double"
    lines = []
    for s, v in zip(stable_shapes.PACKED, values, strict=True):
        e = printer.doprint(v.xreplace(src))
        if s == stable_shapes.PACKED[-1] and negate_ab:
            e = f"-({e})"
        lines.append(f"const {real} {s.name} = {e};")
    return lines + [
        f"pk->FIELD_soa[{k}][{idx}] = {_tree_c(t, precision)};"
        for k, (_, t, _) in enumerate(columns)
    ]


def _no_den(block: stable.Block) -> stable.Block:
    return stable.Block(block.name, block.locals, tuple(o for o in block.outputs if o[0] != "den"))


@lru_cache(maxsize=16)
def printed_shape_blocks(precision: Precision, keys: tuple[str, ...], workspace: str) -> dict:
    """{"groups": {key: {"p1", "p2", "unpack"}}, "workspace_box": {...} | None, "fold_full",
    "head_full"}: lines of C; ``FIELD`` and ``IDX`` in the unpacking stand for the
    group's array and the loop index."""
    from nfgen.derive.codegen.c.emit import _symbol_names, _targets_for_head, print_block

    printer = NfCPrinter(precision, _symbol_names())
    real = "float" if precision == "float" else "double"
    bits = 24 if precision == "float" else 53
    names = (*stable.FACTOR_NAMES, "den")
    blocks = shape_blocks(keys, workspace)
    # PACKED's names, for render's rounding of the packed defaults (it has no SymPy).
    out: dict = {
        "groups": {},
        "workspace_box": None,
        "packed_names": [s.name for s in stable_shapes.PACKED],
    }
    s_targets = {n: f"const {real} s_{n}" for n in names}
    # A lane block's log-derivative terms go straight into the lane's partial sums.
    lane_targets = {n: f"const {real} s_{n}" for n in ("f", "den", "sigma")}
    lane_targets |= {
        n: f"l_{s}[l] +="
        for n, s in zip(stable_lanes.LANE_NAMES[2:], stable.SUM_NAMES, strict=True)
    }
    for key in keys:
        if key.startswith("polynomial"):  # plain values p_*, refined in C if ill-conditioned
            block = blocks[key]
            syms = polynomial_parameters(key_degree(key))
            src = {s: f"prm->FIELD[IDX][{i}]" for i, s in enumerate(syms)}
            soa = {s: f"pk->FIELD_soa[{i}][IDX]" for i, s in enumerate(syms)}
            poly = print_block(block, printer, "s", {n: f"const {real} p_{n}" for n in names}, real)
            out["groups"][key] = {
                "unpack": _unpack(block, src, real),
                "lanes2_unpack": _unpack(block, soa, real),
                "poly": poly,
                "pack": [f"pk->FIELD_soa[{i}][i] = prm->FIELD[i][{i}];" for i in range(len(syms))],
                "pad": [0, 0, 1] + [0] * (len(syms) - 3),  # centre 0, c'_00 = 1
                "lanes1": None,
                "exports": (),
                "sqrt_root": None,
                "soa_width": len(syms),
            }
            continue
        # Ellipses and boxes: the fast block (stable_shapes.fast_block) from the public
        # struct in the exact passes; in the lanes stable_lanes.lane_block, which reads its
        # packed columns (stable_lanes.lane_columns, computed by pack from PACKED).
        block = stable_shapes.fast_block(key, "obstacle", bits, scalar=True)
        src = {s: f"prm->FIELD[IDX][{i}]" for i, s in enumerate(SHAPE)}
        pack_src = {s: sp.Symbol(f"prm->FIELD[i][{i}]") for i, s in enumerate(SHAPE)}
        lane = stable_lanes.lane_block(key, bits)
        columns = stable_lanes.lane_columns(key, bits)
        soa = {c: f"pk->FIELD_soa[{i}][IDX]" for i, (c, _, _) in enumerate(columns)}
        lanes1, lanes2, exports = _split_root(lane)
        sqrt_root = None  # the same by square roots, under __NO_MATH_ERRNO__ (stable_lanes)
        if stable_lanes.has_sqrt_root(key, bits):
            s1, s2, s_exports = _split_root(stable_lanes.lane_block(key, bits, hw_root=True))
            assert s1 is not None
            sqrt_root = {
                "lanes1": _unpack(s1, soa, real) + print_block(s1, printer, "s", {}, real),
                "lanes2_unpack": _unpack(s2, soa, real),
                "lanes2": print_block(s2, printer, "s", lane_targets, real),
                "exports": s_exports,
            }
        out["groups"][key] = {
            "sqrt_root": sqrt_root,
            "p1": print_block(block, printer, "s", s_targets, real),
            "p2": print_block(_no_den(block), printer, "s", s_targets, real),
            "unpack": _packed_unpack(block, printer, src, "obstacle", real),
            "lanes1": None
            if lanes1 is None
            else _unpack(lanes1, soa, real) + print_block(lanes1, printer, "s", {}, real),
            "lanes2_unpack": _unpack(lanes2, soa, real),
            "lanes2": print_block(lanes2, printer, "s", lane_targets, real),
            "exports": exports,
            "sigma_floor": stable_lanes.SIGMA_FLOOR
            if any(n == "sigma" for n, _ in lane.outputs)
            else None,
            "sigma_ceil": stable_lanes.SIGMA_CEIL,
            "columns": [t for _, t, _ in columns],
            "pad": [v for _, _, v in columns],
            "pack": _pack_lines(
                stable_shapes.packed_values(), pack_src, columns, printer, real, "i"
            ),
            "soa_width": len(columns),
            "soa_doc": ", ".join(c.name for c, _, _ in columns),
        }
    if workspace != "circle":
        block = stable_shapes.fast_block(workspace, "workspace", bits, scalar=True)
        src = {WORKSPACE_BOX[0]: "prm->workspace[0]", WORKSPACE_BOX[1]: "prm->workspace[1]"}
        src |= {s: f"prm->workspace_box[{i}]" for i, s in enumerate(WORKSPACE_BOX[2:])}
        # The room's lane columns, from its PACKED values with a b negated: in a box
        # group's lanes its factor a b (t - 1) is then beta_0 = a b (1 - t), same den.
        ws_pack = _pack_lines(
            stable_shapes.packed_values("workspace"),
            {s: sp.Symbol(src[s]) for s in src},
            stable_lanes.lane_columns(workspace, bits),
            printer,
            real,
            "COUNT",
            negate_ab=True,
        )
        out["workspace_box"] = {
            "pack": ws_pack,
            "p1": print_block(block, printer, "w", {n: f"const {real} w_{n}" for n in names}, real),
            "p2": print_block(
                _no_den(block), printer, "w", {n: f"const {real} w_{n}" for n in names}, real
            ),
            "unpack": _packed_unpack(block, printer, src, "workspace", real),
        }
    # The exponent-bit starts of the plain roots the lanes use (stable_lanes.root_start;
    # the room is in lanes only beside a box group of its exponent: keys hold its kind).
    kinds = {k for k in keys if k.startswith("box")}
    out["root_starts"] = [
        (p, f"0x{stable_lanes.root_start_constant(p):x}u", stable_lanes.ROOT_START_SHIFT[p])
        for p in sorted({key_degree(k) for k in kinds})
        if (bits, p) in stable_lanes.ROOT_STEPS
    ]
    full = full_blocks()
    fold = print_block(
        full["fold_full"], printer, "c", {n: n + " +=" for n in stable.SUM_NAMES}, real
    )
    if precision == "float":  # compensated S sums, as for the circles (emit.printed_blocks)
        fold = [
            f"NF_KAHAN({ln.split(' += ')[0]}, c{ln.split(' += ')[0]}, {ln.split(' += ')[1][:-1]});"
            if ln.startswith(("S_x +=", "S_y +="))
            else ln
            for ln in fold
        ]
    out["fold_full"] = fold
    # The same update into lane l of the shape lanes' partial sums (plain sums, as the
    # circle lanes: each lane sums few terms).
    out["fold_lanes"] = print_block(
        full["fold_full"], printer, "c", {n: f"l_{n}[l] +=" for n in stable.SUM_NAMES}, real
    )
    out["head_full"] = print_block(full["head_full"], printer, "h", _targets_for_head(), real)
    return out
