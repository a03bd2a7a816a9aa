"""Factor blocks of the shaped obstacles and the box workspace (issue #11, SHAPES.md 3).

Each block outputs f, f_x, f_y, f_xx, f_xy, f_yy and ``den``, the normaliser of the
nearness test f/den, like :func:`stable.factor_block` for circles; the loop, the fold
and the head are shared. The derivatives are SymPy's, taken from :mod:`nf`:

- ellipse: a b ((d_x/a)^2 + (d_y/b)^2 - 1), a polynomial; den = |b/a| d_x^2 + |a/b| d_y^2 + |a b|.
- box of exponent p >= 2 (and the box workspace, its negative): a b (t - 1) with
  t = (u^(2p) + v^(2p))^(1/p), u = d_x/a, v = d_y/b. The plain s = u^(2p) + v^(2p)
  overflows in float (p = 8, |u| = 1000: 1e48) and s^(1/p - 1) is infinite at s = 0 (the
  box workspace's centre is free space), so t and its derivatives in u, v are written in
  the scaled variables m = max(|u|, |v|), U = u/m, V = v/m (|U|, |V| <= 1, one of them
  +-1, so sigma = U^(2p) + V^(2p) is in [1, 2]): t = m^2 sigma^(1/p) and every derivative
  a bounded power of U, V times sigma^(1/p - 1) or ^(1/p - 2). :func:`scaled_box_residual`
  proves them equal to SymPy's derivatives of the plain form. At m = 0 (the centre) U = 1,
  V = 0 is taken: t is C^1 there but not C^2 for p >= 2 (t_uu = 2 along the u axis,
  p 2^(1/p) along the diagonal); the value returned is the limit along the u axis.
  den = |a b| (t + 1).
- polynomial of degree D: sum c'_ij e_x^i e_y^j in the offsets e = r - centre from the
  obstacle's ``center``, c'_ij the world's polynomial re-expanded exactly about it and
  rounded once (``Polynomial.centred``): in absolute x, y a polynomial far from the origin
  cancels large terms (a disc of degree 12 about (1.5, 1): 3.25^6 against a depth of
  0.4^12), in e it does not. den = sum |c'_ij e_x^i e_y^j|, the denominator of its
  condition number. Powers of e_x, e_y are locals (products).
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from nfgen.derive import nf
from nfgen.derive.stable import FACTOR_NAMES, Block, _factor_derivatives, _local
from nfgen.derive.symbols import (
    SHAPE,
    WORKSPACE_BOX,
    key_degree,
    polynomial_parameters,
    x,
    y,
)


def _params(role: str) -> tuple[sp.Symbol, ...]:
    return WORKSPACE_BOX if role == "workspace" else SHAPE


def ellipse_block() -> Block:
    cx, cy, c, s, a, b = SHAPE
    ex, ey = _local("e_x"), _local("e_y")
    f = nf.box_function(*SHAPE, 1).subs({x: ex + cx, y: ey + cy})
    f = sp.expand(f)
    vals = _factor_derivatives(f, ex, ey)
    dx, dy = c * ex + s * ey, -s * ex + c * ey
    # |.|: den >= 0 even for half-axes params_check refuses (< 0, -inf), so that f >= NEAR den
    # implies f >= 0 in every pass (fuzz finding F11, docs/reliability.md).
    den = sp.Abs(b / a) * dx**2 + sp.Abs(a / b) * dy**2 + sp.Abs(a * b)
    return Block(
        "ellipse",
        ((ex, x - cx), (ey, y - cy)),
        (*zip(FACTOR_NAMES, vals, strict=True), ("den", den)),
    )


def scaled_t(p: int) -> dict[str, sp.Expr]:
    """t(u, v) and its derivatives in the scaled variables m, U, V (module docstring)."""
    m, uu, vv = _local("m"), _local("U"), _local("V")
    sigma = uu ** (2 * p) + vv ** (2 * p)
    r = sigma ** sp.Rational(1, p) / sigma
    return {
        "t": m**2 * sigma ** sp.Rational(1, p),
        "t_u": 2 * m * r * uu ** (2 * p - 1),
        "t_v": 2 * m * r * vv ** (2 * p - 1),
        "t_uu": r * (2 * (2 * p - 1) * uu ** (2 * p - 2) - 4 * (p - 1) * uu ** (4 * p - 2) / sigma),
        "t_uv": -4 * (p - 1) * r * uu ** (2 * p - 1) * vv ** (2 * p - 1) / sigma,
        "t_vv": r * (2 * (2 * p - 1) * vv ** (2 * p - 2) - 4 * (p - 1) * vv ** (4 * p - 2) / sigma),
    }


def scaled_box_residual(p: int) -> dict[str, sp.Expr]:
    """Scaled t-derivatives minus SymPy's derivatives of the plain t, at u, v > 0 with
    m = u (the case u >= v; the other is symmetric): all simplify to zero."""
    u, v = sp.symbols("u v", positive=True)
    plain = nf.superellipse(u, v, p)
    ours = scaled_t(p)
    subs = {_local("m"): u, _local("U"): sp.Integer(1), _local("V"): v / u}
    want = {
        "t": plain,
        "t_u": sp.diff(plain, u),
        "t_v": sp.diff(plain, v),
        "t_uu": sp.diff(plain, u, 2),
        "t_uv": sp.diff(plain, u, v),
        "t_vv": sp.diff(plain, v, 2),
    }
    return {k: sp.simplify(ours[k].subs(subs) - want[k]) for k in ours}


def box_block(p: int, role: str = "obstacle") -> Block:
    """A box of exponent p >= 2 (role "obstacle") or the box workspace (role "workspace")."""
    cx, cy, c, s, a, b = _params(role)
    ex, ey, u, v = _local("e_x"), _local("e_y"), _local("u"), _local("v")
    m, uu, vv = _local("m"), _local("U"), _local("V")
    locs = [
        (ex, x - cx),
        (ey, y - cy),
        (u, (c * ex + s * ey) / a),
        (v, (-s * ex + c * ey) / b),
        (m, sp.Max(sp.Abs(u), sp.Abs(v))),
        (uu, sp.Piecewise((u / m, m > 0), (sp.Integer(1), True))),
        (vv, sp.Piecewise((v / m, m > 0), (sp.Integer(0), True))),
    ]
    t = scaled_t(p)
    sign = -1 if role == "workspace" else 1
    ux, uy, vx, vy = c / a, s / a, -s / b, c / b
    k = sign * a * b
    f = k * (t["t"] - 1)
    fx = k * (t["t_u"] * ux + t["t_v"] * vx)
    fy = k * (t["t_u"] * uy + t["t_v"] * vy)
    fxx = k * (t["t_uu"] * ux**2 + 2 * t["t_uv"] * ux * vx + t["t_vv"] * vx**2)
    fxy = k * (t["t_uu"] * ux * uy + t["t_uv"] * (ux * vy + uy * vx) + t["t_vv"] * vx * vy)
    fyy = k * (t["t_uu"] * uy**2 + 2 * t["t_uv"] * uy * vy + t["t_vv"] * vy**2)
    den = sp.Abs(a * b) * (t["t"] + 1)  # >= 0: see ellipse_block
    name = f"box{p}" if role == "obstacle" else f"workspace_box{p}"
    outs = (*zip(FACTOR_NAMES, (f, fx, fy, fxx, fxy, fyy), strict=True), ("den", den))
    return Block(name, tuple(locs), outs)


def polynomial_block(degree: int) -> Block:
    """sum c'_ij e_x^i e_y^j, e = r - centre: the parameters are the centre and the
    centred coefficients (symbols.polynomial_parameters), so that the powers are of the
    small offsets near the obstacle (module docstring)."""
    cx, cy, *coef = polynomial_parameters(degree)
    ex, ey = _local("e_x"), _local("e_y")
    f = nf.polynomial_function(tuple(coef), degree, (ex, ey))
    vals = _factor_derivatives(f, ex, ey)
    den = sp.Add(
        *(sp.Abs(c * ex**i * ey**j) for c, (i, j) in zip(coef, nf.monomials(degree), strict=True))
    )
    xs = {k: _local(f"e_x{k}") for k in range(2, degree + 1)}
    ys = {k: _local(f"e_y{k}") for k in range(2, degree + 1)}
    locs = [(ex, x - cx), (ey, y - cy)]
    for k in range(2, degree + 1):
        locs.append((xs[k], (xs.get(k - 1, ex)) * ex))
        locs.append((ys[k], (ys.get(k - 1, ey)) * ey))

    def powers(e: sp.Expr) -> sp.Expr:
        return e.replace(
            lambda t: t.is_Pow and t.base in (ex, ey) and t.exp.is_Integer and t.exp > 1,
            lambda t: (xs if t.base == ex else ys)[int(t.exp)],
        )

    outs = (*zip(FACTOR_NAMES, vals, strict=True), ("den", den))
    return Block(f"polynomial{degree}", tuple(locs), tuple((n, powers(e)) for n, e in outs))


@lru_cache(maxsize=32)
def shape_block(key: str, role: str = "obstacle") -> Block:
    """The factor block of kind ``key`` (symbols.kind_key) as an obstacle or the workspace."""
    if role == "workspace":
        return box_block(key_degree(key), "workspace")
    if key == "ellipse":
        return ellipse_block()
    if key.startswith("box"):
        p = key_degree(key)
        return box_block(p) if p >= 2 else ellipse_block()
    if key.startswith("polynomial"):
        return polynomial_block(key_degree(key))
    raise ValueError(key)


#: The packed form of a rotated shape (ellipse or box), derived from its parameters by
#: ``pack`` (the public struct keeps SHAPE): the centre, the frame's Jacobian
#: J = d(u, v)/d(x, y) (u = (c e_x + s e_y)/a, v = (c e_y - s e_x)/b) and a b.
PACKED = tuple(
    sp.Symbol(n, real=True) for n in ("j_x", "j_y", "j_ux", "j_uy", "j_vx", "j_vy", "j_ab")
)


def packed_values(role: str = "obstacle") -> tuple[sp.Expr, ...]:
    """PACKED in terms of the public parameters (SHAPE, or WORKSPACE_BOX)."""
    cx, cy, c, s, a, b = _params(role)
    return (cx, cy, c / a, s / a, -s / b, c / b, a * b)


#: Newton steps of :func:`inverse_root` from its quadratic start (relative error below
#: 4e-3 on [1, 2] for every p <= 8, squared by each step): to a few ulps of double, float.
INVERSE_ROOT_STEPS = {53: 3, 24: 2}


def inverse_root(sigma: sp.Symbol, p: int, bits: int, out: sp.Symbol):
    """Locals computing ``out`` = sigma^(-1/p) for sigma in [1, 2] (to rounding) without
    division or libm: a quadratic through sigma^(-1/p) at the Chebyshev nodes of [1, 2],
    then Newton's step for y^(-p) = sigma, y <- y (p + 1 - sigma y^p) / p, which needs
    no division. Off [1, 2] (sigma NaN: a non-finite factor) the result is meaningless and
    the caller's tests flag it."""
    nodes = [sp.Rational(3, 2) - sp.cos(sp.pi * (2 * k + 1) / 6) / 2 for k in range(3)]
    z = sp.Symbol("z")
    quad = sp.interpolate([(n, n ** sp.Rational(-1, p)) for n in nodes], z)
    coeffs = sp.Poly(sp.expand(quad), z).all_coeffs()[::-1]
    c = [sp.Float(sp.N(ci, 30), 30) for ci in coeffs]
    steps = INVERSE_ROOT_STEPS[bits]
    ys = [_local(f"y_{k}") for k in range(steps)] + [out]
    locs = [(ys[0], c[0] + sigma * (c[1] + sigma * c[2]))]
    for k in range(steps):
        y = ys[k]
        locs.append((ys[k + 1], y * (p + 1 - sigma * y**p) * sp.Float(1 / sp.Integer(p), 30)))
    return locs


def scaled_uv(u: sp.Symbol, v: sp.Symbol, p: int) -> list[tuple[sp.Symbol, sp.Expr]]:
    """A box's scaled variables as locals m, m_0, m_1, r_m, U, V, U2, V2, Q_u, Q_v, sigma:
    m = max(|u|, |v|), U = u / m, V = v / m, Q = U^(2p - 2), sigma = U^2p + V^2p in [1, 2]
    (fast_block and stable_lanes' scaled path)."""
    m, m0, m1, rm, uu, vv, u2, v2, qu, qv, sig = (
        _local(n) for n in ("m", "m_0", "m_1", "r_m", "U", "V", "U2", "V2", "Q_u", "Q_v", "sigma")
    )
    return [
        (m, sp.Max(sp.Abs(u), sp.Abs(v))),
        # At the centre (m = 0, so u = v = 0) U = 1, V = 0 as in box_block, by adding
        # m_0 = [m = 0]: the one selection is between constants, and 1/m_1 is never
        # 1/0, so that the lanes stay branch-free under the default -ftrapping-math.
        (m0, sp.Piecewise((sp.Integer(0), m > 0), (sp.Integer(1), True))),
        (m1, m + m0),
        (rm, 1 / m1),
        (uu, u * rm + m0),
        (vv, v * rm),
        (u2, uu**2),
        (v2, vv**2),
        (qu, u2 ** (p - 1)),  # U^(2p - 2)
        (qv, v2 ** (p - 1)),
        (sig, qu * u2 + qv * v2),
    ]


def aliased(locs: list) -> tuple[list, dict]:
    """Locals that are a bare symbol (y^(p - 1) for p = 2) substituted, not printed: the
    kept locals and the substitution, for the outputs."""
    alias: dict[sp.Symbol, sp.Expr] = {}
    kept = []
    for sym, e in locs:
        e = e.xreplace(alias)
        if isinstance(e, sp.Symbol):
            alias[sym] = e
        else:
            kept.append((sym, e))
    return kept, alias


def fast_block(key: str, role: str = "obstacle", bits: int = 53, scalar: bool = False) -> Block:
    """The factor of an ellipse or box (of the box workspace for role "workspace") in
    PACKED: the same f, ..., f_yy, den as :func:`shape_block`, written for speed.

    u, v are J (x - c); the box's t and its u, v derivatives are :func:`scaled_t`'s with
    the one division 1/m shared by U and V, and sigma^(-1/p) by :func:`inverse_root`
    (``bits``: the precision's significand) giving 1/sigma, sigma^(1/p - 1) and
    sigma^(1/p) by products: no division, sqrt or pow, so that compilers vectorise the
    lanes (a libm call, even sqrt under the default -fmath-errno, stops them). The x, y
    derivatives are J^T (t_u, t_v) and J^T H_uv J. An ellipse (p = 1) needs no scaling:
    t = u^2 + v^2. ``scalar`` (the exact scalar pass, which is not vectorised): for
    p = 2, 4, 8 sigma^(1/p) by square roots and 1/sigma by a division instead, whose
    dependency chain is shorter. tests/test_shapes_fast.py checks the
    outputs against :func:`shape_block`'s to 50 digits.
    """
    kx, ky, jux, juy, jvx, jvy, ab = PACKED
    p = 1 if key == "ellipse" else key_degree(key)
    ex, ey, u, v = _local("e_x"), _local("e_y"), _local("u"), _local("v")
    locs: list[tuple[sp.Symbol, sp.Expr]] = [
        (ex, x - kx),
        (ey, y - ky),
        (u, jux * ex + juy * ey),
        (v, jvx * ex + jvy * ey),
    ]
    if p == 1:
        t, tu, tv, tuu, tuv, tvv = u**2 + v**2, 2 * u, 2 * v, sp.Integer(2), 0, sp.Integer(2)
    else:
        m, uu, vv, qu, qv = (_local(n) for n in ("m", "U", "V", "Q_u", "Q_v"))
        sig, isig, rt, r = _local("sigma"), _local("i_sigma"), _local("rt"), _local("r")
        yk = _local("y_r")
        au, av, tt = _local("A_u"), _local("A_v"), _local("t")
        locs += scaled_uv(u, v, p)
        if scalar and p in (2, 4, 8):  # square roots: a shorter chain than Newton's
            locs += [(rt, sig ** sp.Rational(1, p)), (isig, 1 / sig), (r, rt * isig)]
        else:
            locs += [
                *inverse_root(sig, p, bits, yk),
                (isig, yk**p),  # 1/sigma
                (r, yk ** (p - 1)),  # sigma^(1/p - 1)
                (rt, sig * r),  # sigma^(1/p)
            ]
        locs += [
            (au, qu * uu * isig),  # U^(2p - 1) / sigma
            (av, qv * vv * isig),
            (tt, m**2 * rt),
        ]
        t = tt
        tu, tv = 2 * m * rt * au, 2 * m * rt * av
        tuu = r * (2 * (2 * p - 1) * qu) - 4 * (p - 1) * rt * au**2
        tuv = -4 * (p - 1) * rt * au * av
        tvv = r * (2 * (2 * p - 1) * qv) - 4 * (p - 1) * rt * av**2
    k = -ab if role == "workspace" else ab
    f = k * (t - 1)
    fx = k * (jux * tu + jvx * tv)
    fy = k * (juy * tu + jvy * tv)
    fxx = k * (jux**2 * tuu + 2 * jux * jvx * tuv + jvx**2 * tvv)
    fxy = k * (jux * juy * tuu + (jux * jvy + juy * jvx) * tuv + jvx * jvy * tvv)
    fyy = k * (juy**2 * tuu + 2 * juy * jvy * tuv + jvy**2 * tvv)
    den = sp.Abs(ab) * (t + 1)  # >= 0: see ellipse_block
    outs = (*zip(FACTOR_NAMES, (f, fx, fy, fxx, fxy, fyy), strict=True), ("den", den))
    locs, alias = aliased(locs)
    outs = tuple((n, e.xreplace(alias)) for n, e in outs)
    name = f"fast_{key}" if role == "obstacle" else f"fast_workspace_{key}"
    name += f"_{bits}" + ("_scalar" if scalar else "")
    return Block(name, tuple(locs), outs)
