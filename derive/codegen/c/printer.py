"""C99 printer for double and true single precision.

SymPy's C99 printer with ``type_aliases={real: float32}`` already picks ``sinf`` and
``F`` literals; this subclass adds what a 32-bit FPU needs and what speed needs: no
``pow`` for integer or half-integer exponents (products, ``sqrt``), constants printed in
the target precision (``0.333333343f``, never a double literal that promotes the
expression), compact ternaries for ``Piecewise``, and local names for symbols.
"""

from __future__ import annotations

import sympy as sp
from sympy.codegen.ast import float32, float64, real
from sympy.printing.c import C99CodePrinter
from sympy.printing.precedence import precedence

from nfgen.derive.codegen.c.literals import Precision, literal

#: Largest integer exponent printed as products: the box of exponent 8 needs u^30.
_MAX_POWER = 32


def _binary_power(b: str, n: int) -> str:
    """``b`` to the ``n``th by repeated squaring, as one parenthesised C expression."""
    if n == 1:
        return b
    half = _binary_power(b, n // 2)
    sq = f"({half}*{half})"
    return sq if n % 2 == 0 else f"({sq}*{b})"


class NfCPrinter(C99CodePrinter):
    """Print SymPy expressions as C99 in the chosen precision."""

    def __init__(self, precision: Precision, names: dict[sp.Symbol, str] | None = None) -> None:
        ftype = float32 if precision == "float" else float64
        super().__init__({"type_aliases": {real: ftype}})
        self.precision = precision
        self.names = names or {}

    # -- constants -------------------------------------------------------------------
    def _literal(self, value: float) -> str:
        return literal(self.precision, value)

    def _print_Float(self, expr: sp.Float) -> str:
        return self._literal(float(expr))

    def _print_Integer(self, expr: sp.Integer) -> str:
        return self._literal(int(expr))

    def _print_Rational(self, expr: sp.Rational) -> str:
        return self._literal(float(expr))

    def _print_Half(self, expr: sp.Rational) -> str:
        return self._literal(0.5)

    def _print_One(self, expr: sp.Expr) -> str:
        return self._literal(1)

    def _print_NegativeOne(self, expr: sp.Expr) -> str:
        return self._literal(-1)

    def _print_Zero(self, expr: sp.Expr) -> str:
        return self._literal(0)

    # -- symbols ---------------------------------------------------------------------
    def _print_Symbol(self, expr: sp.Symbol) -> str:
        return self.names.get(expr, expr.name)

    # -- arithmetic ------------------------------------------------------------------
    def _print_Pow(self, expr: sp.Pow) -> str:
        base, exp = expr.base, expr.exp
        prec = precedence(expr)
        if exp.is_Integer and 1 < abs(int(exp)) <= 4:
            b = self.parenthesize(base, prec)
            prod = "*".join([b] * abs(int(exp)))
            return f"({prod})" if exp > 0 else f"({self._literal(1)}/({prod}))"
        if exp.is_Integer and 4 < abs(int(exp)) <= _MAX_POWER:
            # Binary powering (the shapes' u^(2p), up to 4p - 2): a few products instead
            # of a pow call; the repeated squares are one subexpression for the compiler.
            prod = _binary_power(self.parenthesize(base, prec), abs(int(exp)))
            return prod if exp > 0 else f"({self._literal(1)}/{prod})"
        if exp == -1:
            return f"{self._literal(1)}/{self.parenthesize(base, prec)}"
        if exp == sp.Rational(1, 2):
            return f"{self._func('sqrt')}({self._print(base)})"
        if exp == -sp.Rational(1, 2):
            return f"{self._literal(1)}/{self._func('sqrt')}({self._print(base)})"
        if exp.is_Rational and exp.q in (2, 4, 8) and abs(exp.p) <= _MAX_POWER * exp.q:
            # x^(k/2^j) by square roots (the box of exponent p = 2, 4, 8): sqrt is exact
            # to rounding and far cheaper than pow.
            return self._root_power(base, exp)
        return f"{self._func('pow')}({self._print(base)}, {self._print(exp)})"

    def _root_power(self, base: sp.Expr, exp: sp.Rational) -> str:
        whole, rest = divmod(abs(exp.p), exp.q)  # |exp| = whole + rest / q
        b = self._print(base)
        factors = []
        if whole:
            factors.append(_binary_power(self.parenthesize(base, precedence(base**2)), whole))
        root, depth = b, 0
        while rest:
            # rest / q in binary: bit j of rest/q is x^(1/2^(j+1)).
            root, depth = f"{self._func('sqrt')}({root})", depth + 1
            bit = exp.q >> depth
            if rest >= bit:
                factors.append(root)
                rest -= bit
        prod = "(" + "*".join(factors) + ")"
        return prod if exp > 0 else f"({self._literal(1)}/{prod})"

    def _func(self, name: str) -> str:
        return name + ("f" if self.precision == "float" else "")

    def _print_circle(self, expr: sp.Function) -> str:
        # A helper of the generated source (see nfgen.derive.stable.circle).
        return f"nf_circle({', '.join(self._print(a) for a in expr.args)})"

    def _print_root_start(self, expr: sp.Function) -> str:
        # A helper of the generated source (nfgen.derive.stable_lanes.root_start).
        return f"nf_root_start{int(expr.args[1])}({self._print(expr.args[0])})"

    def _print_Max(self, expr: sp.Max) -> str:
        # A ternary, not fmax(): inlined, and the arguments are finite (inputs are checked).
        return self._extremum(expr, ">")

    def _print_Min(self, expr: sp.Min) -> str:
        return self._extremum(expr, "<")

    def _extremum(self, expr: sp.Expr, op: str) -> str:
        args = [self._print(a) for a in expr.args]
        out = args[0]
        for a in args[1:]:
            out = f"(({out}) {op} ({a}) ? ({out}) : ({a}))"
        return out

    def _print_Piecewise(self, expr: sp.Piecewise) -> str:
        if expr.args[-1].cond != sp.true:
            raise ValueError("Piecewise needs a final True branch to print as a ternary")
        out = self._print(expr.args[-1].expr)
        for e, c in reversed(expr.args[:-1]):
            out = f"(({self._print(c)}) ? ({self._print(e)}) : ({out}))"
        return out
