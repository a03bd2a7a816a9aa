"""A derived block's outputs at 50 digits (mpmath), its locals evaluated one after the
other, each lambdified alone: lambdify of the expanded outputs printed the shared locals
once per use and took ~20 s per box. Shared by the tests of the fast and lane blocks."""

from __future__ import annotations

import sympy as sp


def mp_evaluator(block, args: list, pre: tuple = (), modules: tuple = ("mpmath",)):
    """A function of ``args``' values returning {output name: value}; ``pre``: locals
    evaluated before the block's own; ``modules``: lambdify's (e.g. a C helper's mirror
    first)."""
    steps, known = [], list(args)
    for sym, e in (*pre, *block.locals):
        steps.append(sp.lambdify(known, e, list(modules)))
        known.append(sym)
    outs = {n: sp.lambdify(known, e, list(modules)) for n, e in block.outputs}

    def run(*vals) -> dict:
        env = list(vals)
        for fn in steps:
            env.append(fn(*env))
        return {n: fn(*env) for n, fn in outs.items()}

    return run
