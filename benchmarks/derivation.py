"""Derivation time and expression size against the number of obstacles.

    python -m nfgen.benchmarks.derivation [N ...]      (default: 4 16 64)

For each N: the reference program (product structure, linear in N), its expansion to
plain SymPy expressions of V, grad V and H(V), the program's operation count and the
number of distinct nodes of the expanded expressions. The stable blocks that generated
code uses do not depend on N; their derivation time is printed once.
"""

from __future__ import annotations

import sys
import time

import sympy as sp

from nfgen.derive import reference
from nfgen.derive.codegen.c import emit


def measure(n: int) -> dict[str, float]:
    t0 = time.perf_counter()
    prog = reference.reference_program(n)
    t1 = time.perf_counter()
    exprs = prog.expanded(reference.OUTPUT_NAMES)
    t2 = time.perf_counter()
    nodes = set()
    for e in exprs.values():
        nodes.update(sp.preorder_traversal(e))
    return {
        "n": n,
        "program_s": t1 - t0,
        "expand_s": t2 - t1,
        "derive_s": t2 - t0,
        "program_ops": prog.op_count(),
        "distinct_nodes": len(nodes),
    }


def stable_blocks_seconds() -> float:
    """Derive and print every block of the generated C (double), as without a cache."""
    emit.derived_blocks.cache_clear()
    t0 = time.perf_counter()
    emit.printed_blocks("double")
    return time.perf_counter() - t0


def main(argv: list[str]) -> None:
    ns = [int(a) for a in argv] or [4, 16, 64]
    print(f"{'N':>5} {'derive s':>9} {'(program':>9} {'expand)':>8} {'ops':>7} {'nodes':>7}")
    for n in ns:
        m = measure(n)
        print(
            f"{n:5d} {m['derive_s']:9.3f} {m['program_s']:9.3f} {m['expand_s']:8.3f} "
            f"{m['program_ops']:7d} {m['distinct_nodes']:7d}"
        )
    print(
        "stable blocks of the generated C, derived and printed (independent of N): "
        f"{stable_blocks_seconds():.3f} s"
    )


if __name__ == "__main__":
    main(sys.argv[1:])
