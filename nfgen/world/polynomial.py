"""The whitelisted parser of a polynomial obstacle's ``beta`` string (issue #11.4).

The string is untrusted input. It is read character by character by the recursive-descent
parser below, which knows only: decimal numbers, ``x``, ``y``, ``+ - *``, division by a
constant, ``**`` with a literal non-negative integer, and parentheses. Nothing is ever
handed to ``eval``, ``sympify``, ``parse_expr`` or ``ast``. Arithmetic is exact
(:class:`fractions.Fraction` from the decimal literals); the expanded coefficients are
rounded once, to the nearest double, at the end.

Every limit is checked *before* the work it bounds: the length first, the nesting depth
on entering a parenthesis (so that 10^5 nested parentheses cost nothing and never reach
Python's recursion limit), the degree before a product or power is expanded (so that
``x**99999999`` is refused at once), the size of exact numbers before a power of a
constant is computed and after every product.
"""

from __future__ import annotations

import math
from fractions import Fraction

#: Longest ``beta`` string, in characters.
MAX_CHARS = 2000
#: Highest total degree i + j of a term (issue #11: "say <= 12").
MAX_DEGREE = 12
#: Deepest nesting of parentheses.
MAX_DEPTH = 50
#: Largest exponent of a decimal literal (1e400 is already far beyond a double).
MAX_LITERAL_EXPONENT = 400
#: Largest numerator or denominator of an exact intermediate, in bits (~10^1200).
MAX_BITS = 4000

Poly = dict[tuple[int, int], Fraction]


class PolynomialError(ValueError):
    """A ``beta`` string that is not an allowed polynomial: ``problem`` says what, at
    which 1-based character ``position``."""

    def __init__(self, problem: str, position: int) -> None:
        self.problem = problem
        self.position = position
        super().__init__(f"{problem} at character {position}")


def _degree(p: Poly) -> int:
    return max((i + j for i, j in p), default=0)


def _check_size(value: Fraction, pos: int) -> Fraction:
    if max(value.numerator.bit_length(), value.denominator.bit_length()) > MAX_BITS:
        raise PolynomialError(f"an exact coefficient exceeds {MAX_BITS} bits", pos)
    return value


def _add(p: Poly, q: Poly, sign: int) -> Poly:
    out = dict(p)
    for k, v in q.items():
        out[k] = out.get(k, Fraction(0)) + sign * v
    return {k: v for k, v in out.items() if v != 0}


def _mul(p: Poly, q: Poly, pos: int) -> Poly:
    if p and q and _degree(p) + _degree(q) > MAX_DEGREE:
        raise PolynomialError(
            f"the product has degree {_degree(p) + _degree(q)}, more than {MAX_DEGREE}", pos
        )
    out: Poly = {}
    for (i, j), a in p.items():
        for (k, m), b in q.items():
            key = (i + k, j + m)
            out[key] = out.get(key, Fraction(0)) + a * b
    return {k: _check_size(v, pos) for k, v in out.items() if v != 0}


def _constant(p: Poly) -> Fraction | None:
    """The value of a constant polynomial, None if it depends on x or y."""
    if any(k != (0, 0) for k in p):
        return None
    return p.get((0, 0), Fraction(0))


class _Parser:
    def __init__(self, text: str) -> None:
        self.text = text
        self.pos = 0  # index of the next character
        self.depth = 0

    # -- characters ----------------------------------------------------------------

    def _skip(self) -> None:
        while self.pos < len(self.text) and self.text[self.pos] in " \t":
            self.pos += 1

    def _peek(self) -> str:
        self._skip()
        return self.text[self.pos] if self.pos < len(self.text) else ""

    def _fail(self, problem: str, pos: int | None = None) -> PolynomialError:
        return PolynomialError(problem, (self.pos if pos is None else pos) + 1)

    def _unexpected(self) -> PolynomialError:
        if self.pos >= len(self.text):
            return self._fail("the expression ends too early")
        ch = self.text[self.pos]
        if ch.isalpha() or ch == "_":
            end = self.pos
            while end < len(self.text) and (self.text[end].isalnum() or self.text[end] == "_"):
                end += 1
            word = self.text[self.pos : end]
            if word.lower() in ("nan", "inf", "infinity"):
                return self._fail(f"{word!r} is not allowed: coefficients must be finite")
            return self._fail(f"the name {_show(word)} is not allowed (only x and y)")
        return self._fail(f"the character {_show(ch)} is not allowed here")

    # -- grammar -------------------------------------------------------------------
    # expr   := term (('+' | '-') term)*
    # term   := unary (('*' term-factor) | ('/' constant-unary))*
    # unary  := ('+' | '-')* power
    # power  := atom ('**' INTEGER)?
    # atom   := NUMBER | 'x' | 'y' | '(' expr ')'

    def parse(self) -> Poly:
        if len(self.text) > MAX_CHARS:
            raise PolynomialError(
                f"the string has {len(self.text)} characters, more than {MAX_CHARS}", 1
            )
        if not self.text.strip():
            raise PolynomialError("the string is empty", 1)
        p = self._expr()
        if self._peek():
            if self.text[self.pos] == ")":
                raise self._fail("unbalanced ')'")
            raise (
                self._fail("an operator is missing")
                if self._starts_atom()
                else (self._unexpected())
            )
        return p

    def _starts_atom(self) -> bool:
        ch = self._peek()
        return ch.isdigit() or ch == "(" or ch.isalpha() or ch == "_"

    def _expr(self) -> Poly:
        p = self._term()
        while self._peek() in ("+", "-"):
            sign = 1 if self.text[self.pos] == "+" else -1
            self.pos += 1
            p = _add(p, self._term(), sign)
        return p

    def _term(self) -> Poly:
        p = self._unary()
        while True:
            ch = self._peek()
            if ch == "*" and not self.text.startswith("**", self.pos):
                start = self.pos
                self.pos += 1
                p = _mul(p, self._unary(), start + 1)
            elif ch == "/":
                start = self.pos
                self.pos += 1
                q = self._unary()
                c = _constant(q)
                if c is None:
                    raise self._fail(
                        "division by an expression in x or y (only by a number)", start
                    )
                if c == 0:
                    raise self._fail("division by zero", start)
                p = {k: _check_size(v / c, start + 1) for k, v in p.items()}
            else:
                return p

    def _unary(self) -> Poly:
        sign = 1
        while self._peek() in ("+", "-"):
            if self.text[self.pos] == "-":
                sign = -sign
            self.pos += 1
        p = self._power()
        return p if sign == 1 else {k: -v for k, v in p.items()}

    def _power(self) -> Poly:
        base = self._atom()
        self._skip()
        if not self.text.startswith("**", self.pos):
            return base
        start = self.pos
        self.pos += 2
        self._skip()
        begin = self.pos
        while self.pos < len(self.text) and self.text[self.pos].isdigit():
            self.pos += 1
        digits = self.text[begin : self.pos]
        if not digits or (self.pos < len(self.text) and self.text[self.pos] in ".eE"):
            raise self._fail("'**' must be followed by a literal non-negative integer", start)
        self._skip()
        if self.text.startswith("**", self.pos):
            raise self._fail("chained '**': use parentheses", self.pos)
        if len(digits.lstrip("0")) > 3 or int(digits) > MAX_DEGREE:
            n = digits if len(digits) <= 12 else f"{digits[:6]}...({len(digits)} digits)"
            raise self._fail(f"the exponent {n} exceeds {MAX_DEGREE}", begin)
        n = int(digits)
        c = _constant(base)
        if c is not None:
            bits = max(c.numerator.bit_length(), c.denominator.bit_length())
            if bits * n > MAX_BITS:
                raise self._fail(f"an exact coefficient would exceed {MAX_BITS} bits", start)
            return {(0, 0): c**n} if c != 0 or n == 0 else {}
        if _degree(base) * n > MAX_DEGREE:
            raise self._fail(
                f"the power has degree {_degree(base) * n}, more than {MAX_DEGREE}", start
            )
        out: Poly = {(0, 0): Fraction(1)}
        for _ in range(n):
            out = _mul(out, base, start + 1)
        return out

    def _atom(self) -> Poly:
        ch = self._peek()
        if ch == "(":
            if self.depth >= MAX_DEPTH:
                raise self._fail(f"parentheses are nested more than {MAX_DEPTH} deep")
            open_at = self.pos
            self.pos += 1
            self.depth += 1
            p = self._expr()
            self.depth -= 1
            if self._peek() != ")":
                if not self._peek():
                    raise self._fail("'(' is never closed", open_at)
                raise self._unexpected()
            self.pos += 1
            return p
        if ch in ("x", "y") and not _word_continues(self.text, self.pos + 1):
            self.pos += 1
            return {(1, 0) if ch == "x" else (0, 1): Fraction(1)}
        if ch.isdigit() or ch == ".":
            return self._number()
        raise self._unexpected()

    def _number(self) -> Poly:
        text, begin = self.text, self.pos
        end = begin
        while end < len(text) and text[end].isdigit():
            end += 1
        if end < len(text) and text[end] == ".":
            end += 1
            while end < len(text) and text[end].isdigit():
                end += 1
        mantissa = text[begin:end]
        if mantissa == ".":
            raise self._fail("'.' is not a number")
        exponent = 0
        if end < len(text) and text[end] in "eE":
            e = end + 1
            if e < len(text) and text[e] in "+-":
                e += 1
            start_digits = e
            while e < len(text) and text[e].isdigit():
                e += 1
            if e == start_digits:
                raise self._fail("a number's exponent has no digits", end)
            if (
                len(text[start_digits:e].lstrip("0")) > 3
                or int(text[start_digits:e]) > MAX_LITERAL_EXPONENT
            ):
                raise self._fail(
                    f"a number's exponent exceeds {MAX_LITERAL_EXPONENT} in magnitude", end
                )
            exponent = int(text[end + 1 : e])
            end = e
        if end < len(text) and (text[end].isalpha() or text[end] == "_"):
            self.pos = end
            raise self._fail("an operator is missing (write 2*x, not 2x)")
        value = Fraction(mantissa) * Fraction(10) ** exponent
        self.pos = end
        return {(0, 0): value} if value != 0 else {}


def _word_continues(text: str, index: int) -> bool:
    return index < len(text) and (text[index].isalnum() or text[index] == "_")


def _show(text: str) -> str:
    shown = text[:20].encode("unicode_escape").decode("ascii")
    return repr(shown + ("..." if len(text) > 20 else ""))


def parse_polynomial(text: str) -> Poly:
    """The exact expanded polynomial {(i, j): coefficient of x^i y^j} of ``text``.

    Raises :class:`PolynomialError` for anything outside the whitelist or the limits.
    """
    return _Parser(text).parse()


def _rounded(exact: dict[tuple[int, int], Fraction], monomial: str) -> tuple:
    """Exact coefficients rounded each to the nearest double, sorted by degree, then by i
    descending, zeros left out; one beyond the double range is refused, naming its
    ``monomial`` (a format string of i and j)."""
    out = []
    for (i, j), c in sorted(exact.items(), key=lambda kv: (sum(kv[0]), -kv[0][0])):
        try:
            value = float(c)  # Fraction -> float is correctly rounded
        except OverflowError:
            value = math.inf
        if not math.isfinite(value):
            name = monomial.format(i=i, j=j)
            raise PolynomialError(f"the coefficient of {name} exceeds the double range", 1)
        if value != 0.0:
            out.append((i, j, value))
    return tuple(out)


def polynomial_terms(text: str) -> tuple[tuple[int, int, float], ...]:
    """``text`` parsed and expanded, each coefficient rounded to the nearest double:
    the :attr:`nfgen.world.Polynomial.terms` (sorted by degree, then by i descending)."""
    exact = parse_polynomial(text)
    if _degree(exact) == 0:
        raise PolynomialError("beta is a constant: it needs x or y", 1)
    out = _rounded(exact, "x^{i} y^{j}")
    if not out or max(i + j for i, j, _ in out) == 0:
        raise PolynomialError("beta is a constant after rounding: it needs x or y", 1)
    return tuple(out)


def shifted_terms(terms, origin: tuple[float, float]) -> dict[tuple[int, int], Fraction]:
    """The exact coefficients d_ij of sum c x^i y^j = sum d_ij u^i v^j, (u, v) = r - origin
    (the double coefficients and origin taken as exact numbers: the same function)."""
    ox, oy = Fraction(origin[0]), Fraction(origin[1])
    out: dict[tuple[int, int], Fraction] = {}
    for i, j, c in terms:
        cf = Fraction(c)
        for k in range(i + 1):  # (u + ox)^i = sum C(i, k) u^k ox^(i - k)
            ak = cf * math.comb(i, k) * ox ** (i - k)
            if ak == 0:
                continue
            for m in range(j + 1):
                d = ak * math.comb(j, m) * oy ** (j - m)
                if d:
                    out[(k, m)] = out.get((k, m), Fraction(0)) + d
    return {key: v for key, v in out.items() if v != 0}


def centred_terms(terms, center: tuple[float, float]) -> tuple[tuple[int, int, float], ...]:
    """The coefficients generated code evaluates (issue #11, docs/numerics.md): ``terms``
    (sum c_ij x^i y^j, the model's doubles) re-expanded exactly about ``center`` into
    sum c'_ij d_x^i d_y^j, d = r - center (:func:`shifted_terms`, rationals), each c'_ij
    then rounded once to the nearest double. Sorted by degree, then by i descending; zero
    coefficients left out. Near the obstacle |d| is small, so the centred sums do not
    cancel the large terms that absolute coordinates far from the origin carry. Raises
    :class:`PolynomialError` if a centred coefficient exceeds the double range."""
    return _rounded(shifted_terms(terms, center), "d_x^{i} d_y^{j} about the center")
