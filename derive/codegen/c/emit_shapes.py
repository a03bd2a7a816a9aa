"""Printed C of the shape groups (issue #11): factor blocks, the full fold and head.

Only worlds with shaped obstacles or a box workspace use these; their structure (kinds,
exponents, the polynomial degree) is fixed at generation time, so they are printed per
world signature (:func:`printed_shape_blocks`), not cached with the circle blocks.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from nfgen.derive import stable
from nfgen.derive.codegen.blocks import full_blocks, shape_blocks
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
    names = (*stable.FACTOR_NAMES, "den")
    blocks = shape_blocks(keys, workspace)
    out: dict = {"groups": {}, "workspace_box": None}
    for key in keys:
        block = blocks[key]
        syms = polynomial_parameters(key_degree(key)) if key.startswith("polynomial") else SHAPE
        src = {s: f"prm->FIELD[IDX][{i}]" for i, s in enumerate(syms)}
        out["groups"][key] = {
            "p1": print_block(block, printer, "s", {n: f"const {real} s_{n}" for n in names}, real),
            "p2": print_block(
                _no_den(block), printer, "s", {n: f"const {real} s_{n}" for n in names}, real
            ),
            "unpack": _unpack(block, src, real),
        }
        if key.startswith("polynomial"):  # plain values p_*, refined in C if ill-conditioned
            targets = {n: f"const {real} p_{n}" for n in names}
            out["groups"][key]["poly"] = print_block(block, printer, "s", targets, real)
    if workspace != "circle":
        block = blocks["workspace_box"]
        src = {WORKSPACE_BOX[0]: "prm->workspace[0]", WORKSPACE_BOX[1]: "prm->workspace[1]"}
        src |= {s: f"prm->workspace_box[{i}]" for i, s in enumerate(WORKSPACE_BOX[2:])}
        out["workspace_box"] = {
            "p1": print_block(block, printer, "w", {n: f"const {real} w_{n}" for n in names}, real),
            "p2": print_block(
                _no_den(block), printer, "w", {n: f"const {real} w_{n}" for n in names}, real
            ),
            "unpack": _unpack(block, src, real),
        }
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
    out["head_full"] = print_block(full["head_full"], printer, "h", _targets_for_head(), real)
    return out
