"""Straight-line programs: ordered SymPy assignments with named outputs.

A derivation that exploits structure (the product of obstacle functions, shared
partial sums) is naturally a sequence of assignments ``t_k = expr(t_0 .. t_{k-1})``.
Keeping it in that form keeps its size linear in the number of obstacles; expanding it
gives ordinary SymPy expressions (with shared subtrees) when those are wanted.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import sympy as sp
from sympy.printing.pycode import MpmathPrinter


@dataclass
class Program:
    """Assignments in evaluation order and named outputs (each an expression)."""

    inputs: tuple[sp.Symbol, ...]
    assignments: list[tuple[sp.Symbol, sp.Expr]] = field(default_factory=list)
    outputs: dict[str, sp.Expr] = field(default_factory=dict)

    def let(self, name: str, expr: sp.Expr) -> sp.Symbol:
        """Append ``name = expr`` and return the symbol that stands for it."""
        sym = sp.Symbol(name, real=True)
        if any(s == sym for s, _ in self.assignments):
            raise ValueError(f"program variable {name!r} assigned twice")
        self.assignments.append((sym, sp.sympify(expr)))
        return sym

    def expanded(self, names: Iterable[str] | None = None) -> dict[str, sp.Expr]:
        """Outputs as plain SymPy expressions of the inputs (intermediates substituted)."""
        values: dict[sp.Symbol, sp.Expr] = {}
        for sym, expr in self.assignments:
            values[sym] = expr.xreplace(values)
        keys = list(self.outputs) if names is None else list(names)
        return {k: self.outputs[k].xreplace(values) for k in keys}

    def op_count(self) -> int:
        """Operations in the program (linear in the number of obstacles by construction)."""
        exprs = [e for _, e in self.assignments] + list(self.outputs.values())
        return sum(sp.count_ops(e) for e in exprs)

    def mpmath_function(self, output_names: Sequence[str]) -> Callable[..., tuple]:
        """Compile to a Python function of the inputs evaluating with mpmath.

        The caller sets ``mpmath.mp.dps``; arguments should be ``mpmath.mpf`` (floats
        convert exactly).
        """
        printer = MpmathPrinter({"fully_qualified_modules": False})
        names = {s: f"_a{k}" for k, s in enumerate(self.inputs)}
        names.update({s: f"_t{k}" for k, (s, _) in enumerate(self.assignments)})
        rename = {s: sp.Symbol(n) for s, n in names.items()}
        lines = [f"def _f({', '.join(names[s] for s in self.inputs)}):"]
        for sym, expr in self.assignments:
            lines.append(f"    {names[sym]} = {printer.doprint(expr.xreplace(rename))}")
        outs = ", ".join(printer.doprint(self.outputs[k].xreplace(rename)) for k in output_names)
        lines.append(f"    return ({outs},)")
        import mpmath

        namespace: dict = {name: getattr(mpmath, name) for name in dir(mpmath)}
        exec(compile("\n".join(lines), "<nfgen-program>", "exec"), namespace)
        return namespace["_f"]
