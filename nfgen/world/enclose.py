"""Interval enclosures of each shape's obstacle function on boxes (nfgen.interval).

The certified checks only need the *sign* of beta on a box, so ellipses, boxes and the box
workspace are enclosed through a function of the same sign: s - 1 with s = (d_x/a)^(2p) +
(d_y/b)^(2p) (beta = a b (s^(1/p) - 1) and t -> t^(1/p) is increasing), which avoids the
root. Every enclosure holds the exact value of that function, computed from the same
doubles as the model (centre, (cos, sin) of the angle, a, b, the polynomial's coefficients).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from nfgen.interval import Interval
from nfgen.world.model import (
    Box,
    BoxWorkspace,
    Ellipse,
    Obstacle,
    Polynomial,
    Shape,
    Workspace,
    WorkspaceShape,
)
from nfgen.world.polynomial import shifted_terms


def ipow(v: Interval, n: int) -> Interval:
    """[x^n : x in v] for an integer n >= 0 (tight: even powers of intervals holding 0
    start at 0)."""
    if n == 0:
        return Interval(np.ones_like(v.lo))
    if n == 1:
        return v
    half = ipow(v.sqr(), n // 2)
    return half * v if n % 2 else half


def _nonneg_pow(v: Interval, n: int) -> Interval:
    """v^n for an interval v >= 0 (endpoint powers, each step rounded outward)."""
    out = v
    for _ in range(n - 1):
        out = out * v
    return out


def _superellipse_minus_one(
    shape: Ellipse | Box | BoxWorkspace, x: Interval, y: Interval
) -> Interval:
    c, s = shape.rotation
    a, b = shape.axes
    ex, ey = x - shape.center[0], y - shape.center[1]
    # d_x = c e_x + s e_y is linear: as two separate products its enclosure is exact up
    # to rounding (each e enters once).
    dx, dy = c * ex + s * ey, (-s) * ex + c * ey
    u2, v2 = (dx / Interval(a)).sqr(), (dy / Interval(b)).sqr()
    p = shape.exponent
    return (_nonneg_pow(u2, p) + _nonneg_pow(v2, p)) - 1.0


def enclose_obstacle(o: Shape, x: Interval, y: Interval) -> Interval:
    """An interval holding a function with the sign of beta_i on the box x * y."""
    if isinstance(o, Obstacle):
        return ((x - o.center[0]).sqr() + (y - o.center[1]).sqr()) - Interval(o.rho) * o.rho
    if isinstance(o, Ellipse | Box):
        return _superellipse_minus_one(o, x, y)
    if isinstance(o, Polynomial):
        return PolyEnclosure(o.terms, o.center)(x, y)
    raise TypeError(f"not an obstacle shape: {o!r}")


def enclose_workspace(ws: WorkspaceShape, x: Interval, y: Interval) -> Interval:
    """An interval holding a function with the sign of beta_0 (> 0 inside)."""
    if isinstance(ws, Workspace):
        return Interval(ws.radius) * ws.radius - (
            (x - ws.center[0]).sqr() + (y - ws.center[1]).sqr()
        )
    if isinstance(ws, BoxWorkspace):
        return -_superellipse_minus_one(ws, x, y)
    raise TypeError(f"not a workspace shape: {ws!r}")


def enclose_terms(terms, x: Interval, y: Interval) -> Interval:
    """sum c x^i y^j on the box (the natural enclosure)."""
    return PolyEnclosure(terms).natural(x, y)


def _outward(value: Fraction) -> Interval:
    """The smallest double interval holding the exact ``value``."""
    f = float(value)
    exact = Fraction(f)
    lo = math.nextafter(f, -math.inf) if exact > value else f
    hi = math.nextafter(f, math.inf) if exact < value else f
    return Interval(lo, hi)


class PolyEnclosure:
    """Enclosures of polynomials sum c x^i y^j and their gradients on boxes.

    Each polynomial is re-expanded exactly about its ``origin`` (its centre: there the
    expanded form in absolute x, y cancels large terms, e.g. 1.58^12 = 244 against a
    depth of 0.001, and its natural enclosure is useless), with each coefficient an
    outward-rounded interval, so the enclosures are of the very function the doubles
    define. Several polynomials can be held at once (:meth:`many`): a box's ``tag``
    says whose coefficients apply, so that one batch of boxes serves all of them.
    """

    def __init__(self, terms, origin: tuple[float, float] = (0.0, 0.0)) -> None:
        self._setup([(terms, origin)])

    @classmethod
    def many(cls, polys) -> PolyEnclosure:
        """One enclosure for the (terms, origin) pairs ``polys`` (tags 0, 1, ...)."""
        out = cls.__new__(cls)
        out._setup(list(polys))
        return out

    def _setup(self, polys) -> None:
        exact = [shifted_terms(t, o) or {(0, 0): Fraction(0)} for t, o in polys]
        self.ox = np.array([o[0] for _, o in polys], dtype=float)
        self.oy = np.array([o[1] for _, o in polys], dtype=float)

        def table(coefficients: list[dict]) -> tuple[list, np.ndarray, np.ndarray]:
            monomials = sorted({m for c in coefficients for m in c})
            lo = np.zeros((len(coefficients), len(monomials)))
            hi = np.zeros_like(lo)
            for p, c in enumerate(coefficients):
                for k, m in enumerate(monomials):
                    if m in c:
                        iv = _outward(c[m])
                        lo[p, k], hi[p, k] = float(iv.lo), float(iv.hi)
            return monomials, lo, hi

        self.beta = table(exact)
        self.gx = table([{(i - 1, j): i * c for (i, j), c in e.items() if i} for e in exact])
        self.gy = table([{(i, j - 1): j * c for (i, j), c in e.items() if j} for e in exact])
        self.deg = max(max(i, j) for e in exact for i, j in e)
        #: Work of one box-evaluation (nfgen.world.boxsearch.cost_of).
        self.cost = 2 * (len(self.beta[0]) + 5)

    def _powers(self, x: Interval, y: Interval, tag: np.ndarray):
        """Powers of u = x - origin_x and v = y - origin_y of each box's polynomial."""
        u, v = x - self.ox[tag], y - self.oy[tag]
        return [ipow(u, k) for k in range(self.deg + 1)], [ipow(v, k) for k in range(self.deg + 1)]

    @staticmethod
    def _sum(table, xp, yp, tag: np.ndarray, cache: dict) -> Interval:
        monomials, lo, hi = table
        total = Interval(np.zeros(tag.shape))
        for k, (i, j) in enumerate(monomials):
            if (i, j) not in cache:
                cache[i, j] = xp[i] * yp[j]
            total = total + cache[i, j] * Interval(lo[tag, k], hi[tag, k])
        return total

    def _tag(self, x: Interval, tag: np.ndarray | None) -> np.ndarray:
        return np.zeros(np.shape(x.lo), dtype=int) if tag is None else tag

    def natural(self, x: Interval, y: Interval, tag: np.ndarray | None = None) -> Interval:
        tag = self._tag(x, tag)
        xp, yp = self._powers(x, y, tag)
        return self._sum(self.beta, xp, yp, tag, {})

    def with_gradient(
        self, x: Interval, y: Interval, tag: np.ndarray | None = None
    ) -> tuple[Interval, Interval, Interval]:
        """(beta, d beta/dx, d beta/dy) on the box; beta is the natural enclosure
        intersected with the mean-value form beta(m) + grad beta(box) . (r - m), m the
        box centre: much tighter on small boxes than the expanded form alone."""
        tag = self._tag(x, tag)
        xp, yp = self._powers(x, y, tag)
        cache: dict = {}
        natural = self._sum(self.beta, xp, yp, tag, cache)
        gx = self._sum(self.gx, xp, yp, tag, cache)
        gy = self._sum(self.gy, xp, yp, tag, cache)
        mx, my = 0.5 * (x.lo + x.hi), 0.5 * (y.lo + y.hi)
        mxp, myp = self._powers(Interval(mx), Interval(my), tag)
        mv = self._sum(self.beta, mxp, myp, tag, {}) + (gx * (x - mx) + gy * (y - my))
        beta = Interval(np.maximum(natural.lo, mv.lo), np.minimum(natural.hi, mv.hi))
        return beta, gx, gy

    def __call__(self, x: Interval, y: Interval) -> Interval:
        return self.with_gradient(x, y)[0]
