"""The shape groups' lane blocks (issue #11: mixed step <= 1.5 x all-circle; docs/performance.md).

In the vectorised pass a factor's only use is its contribution to the log-derivative sums,
so a lane block outputs that contribution directly, not f and its five derivatives for the
shared update (stable_shapes.fast_block, which the exact passes keep):

    f, den, g = grad f / f, t = H(f) / f - g g^T   (LANE_NAMES)

written for the fewest operations per lane, with per-obstacle constants moved into
``pack`` (its packed columns, :func:`lane_columns`):

- ellipse: f = e^T Q e - a b with Q = a b J^T J (e = r - centre, J = d(u, v)/d(x, y)), so
  that g = 2 Q e / f and t = 2 Q / f - g g^T: a circle's work and two products more.
- box of exponent p: t(u, v) = (u^(2p) + v^(2p))^(1/p) has H_uv(t) = 2 (2p - 1) r
  diag(u^(2p-2), v^(2p-2)) - 4 (p - 1) (r / sigma) a a^T, so in x, y the Hessian is two
  rank-one terms J_u J_u^T, J_v J_v^T (packed) plus G G^T, G = J^T a: no J^T H J product.
  The factor a b (t - 1) shares its log-derivatives with F = t - 1; a b only signs and
  scales f and den (the box room sits in these lanes with a b negated: beta_0).

  In double for p = 2 and 4 the plain u, v are used (no scaling by max(|u|, |v|), no
  division): sigma^(-1/p) starts from sigma's exponent bits (:class:`root_start`, within
  3.5 %) and takes ROOT_STEPS Newton steps. A sigma below SIGMA_FLOOR (a pose within
  2^-125 (p = 2), 2^-62 (p = 4) half-axes of the room's centre, where t is C^1 but not
  C^2), or above SIGMA_CEIL, is flagged to the exact pass; the padding's sigma is lifted
  to 1 by its column o_pi (and F = t - o_one, o_one = 1 + o_pi, keeps its factor 1).
  Float, and p = 3, 5 .. 8, keep fast_block's scaled variables (U = u / m, sigma in
  [1, 2]): float's range holds u^(2p) only for |u| < 2^(128 / 2p).

By square roots: gcc and clang vectorise sqrt only where it need not set errno
(-fno-math-errno, which nfgen's own builds pass; the compilers then predefine
__NO_MATH_ERRNO__). Under that macro the plain boxes' lanes take t = sqrt(sigma) (p = 2),
sqrt(sqrt(sigma)) (p = 4), and 1/sigma, 1/F from one division R = 1/(F sigma): fewer
operations than the start and Newton's steps, the same outputs to rounding. Without it
(gcc's default, and clang's on glibc) the Newton form is compiled, so such a build still
vectorises.

tests/test_shape_lanes.py checks every block's outputs against stable_shapes.shape_block's
log-derivatives at 50 digits.
"""

from __future__ import annotations

import struct
from functools import lru_cache

import sympy as sp

from nfgen.derive.stable import Block, _local
from nfgen.derive.stable_shapes import PACKED, aliased, inverse_root, scaled_uv
from nfgen.derive.symbols import key_degree, x, y

#: A lane block's outputs, in the template's order.
LANE_NAMES = ("f", "den", "g_x", "g_y", "t_xx", "t_xy", "t_yy")

#: The packed columns an ellipse's lanes read: its centre, Q = a b J^T J, a b.
ELLIPSE_COLUMNS = tuple(
    sp.Symbol(n, real=True) for n in ("o_x", "o_y", "o_A", "o_B", "o_C", "o_ab")
)
#: A box's: stable_shapes.PACKED, then the rank-one terms J_u J_u^T and J_v J_v^T.
BOX_COLUMNS = PACKED + tuple(
    sp.Symbol(n, real=True) for n in ("p_uxx", "p_uxy", "p_uyy", "p_vxx", "p_vxy", "p_vyy")
)

#: Plain-variable roots: (bits, p) -> Newton steps from root_start (3.5 % -> below 2^-57).
ROOT_STEPS = {(53, 2): 4, (53, 4): 4}
#: The plain root's least sigma (module doc): sigma^(1/p - 2) stays below 2^1000 for p <= 4.
SIGMA_FLOOR = 2.0**-500
#: Its largest: beyond it the square-root form's 1/(F sigma) would overflow to 0 (F sigma ~
#: sigma^(1 + 1/p) passes 2^1023 above sigma = 2^682 for p = 2, 2^819 for p = 4: 50 m from
#: a box of half-axes 1e-30 m), silently dropping the factor's terms. Both forms flag
#: sigma outside [SIGMA_FLOOR, SIGMA_CEIL] to the exact pass (Newton's holds to 2^1000).
SIGMA_CEIL = 2.0**600
#: The plain boxes' padding columns: 1, 2 in the padding, 0, 1 for every entry else.
PAD_COLUMNS = (sp.Symbol("o_pi", real=True), sp.Symbol("o_one", real=True))
#: root_start's offset mu in K_p = (1 + 1/p)(1023 - mu) 2^52, by a search over mu for the
#: least largest error (tests/test_shape_lanes.py checks the 3.5 % over SIGMA_FLOOR .. 2^1000).
ROOT_START_MU = {2: 0.0448, 4: 0.0477}
#: bits(sigma) / p as a shift: log2(p).
ROOT_START_SHIFT = {2: 1, 4: 2}


def root_start_constant(p: int) -> int:
    """K_p: the bits of y = sigma^(-1/p) are about K_p - bits(sigma) / p."""
    return round((1 + 1 / p) * (1023 - ROOT_START_MU[p]) * 2**52)


class root_start(sp.Function):  # lower case: printed as the C helper's name
    """sigma^(-1/p) within 3.5 % for a normal double sigma > 0, from its exponent bits:
    K_p - bits(sigma) >> log2(p) (the template's nf_root_start<p>). Not a SymPy
    function of sigma: only the Newton steps after it are algebra."""

    nargs = 2


def root_start_value(sigma: float, p: int) -> float:
    """root_start as the C helper computes it (for the 50-digit tests)."""
    (bits,) = struct.unpack("<q", struct.pack("<d", float(sigma)))
    shift = ROOT_START_SHIFT[p]
    return struct.unpack("<d", struct.pack("<q", root_start_constant(p) - (bits >> shift)))[0]


#: A packed column's value: a PACKED symbol's name, a number, or (op, left, right) with op
#: one of "+", "-", "*": one rounding per node, evaluated alike by the C of ``pack``
#: (printed fully parenthesised, fp-contract off) and render._tree_value in Python.
Tree = str | int | tuple


def _mul(a: Tree, b: Tree) -> tuple:
    return ("*", a, b)


def lane_columns(key: str, bits: int) -> tuple[tuple[sp.Symbol, Tree, float], ...]:
    """The packed columns of kind ``key``: (symbol, value tree over stable_shapes.PACKED,
    which ``pack`` computes first; padding value, from PACKED's padding J = 0, a b = -1)."""
    kx, ky, jux, juy, jvx, jvy, ab = (s.name for s in PACKED)
    if key == "ellipse":
        vals: tuple[Tree, ...] = (
            kx,
            ky,
            _mul(ab, ("+", _mul(jux, jux), _mul(jvx, jvx))),
            _mul(ab, ("+", _mul(jux, juy), _mul(jvx, jvy))),
            _mul(ab, ("+", _mul(juy, juy), _mul(jvy, jvy))),
            ab,
        )
        cols = tuple(zip(ELLIPSE_COLUMNS, vals, strict=True))
    else:
        extra = (_mul(jux, jux), _mul(jux, juy), _mul(juy, juy), _mul(jvx, jvx),
                 _mul(jvx, jvy), _mul(jvy, jvy))  # fmt: skip
        cols = tuple(zip(BOX_COLUMNS, (kx, ky, jux, juy, jvx, jvy, ab, *extra), strict=True))
    pad = dict(zip(PACKED, (0,) * 6 + (-1,), strict=True))
    out = tuple((c, t, float(tree_sympy(t).xreplace(pad))) for c, t in cols)
    if key != "ellipse" and _plain(key_degree(key), bits):
        out += ((PAD_COLUMNS[0], 0, 1.0), (PAD_COLUMNS[1], 1, 2.0))
    return out


def tree_sympy(t: Tree) -> sp.Expr:
    """A column tree as an expression in PACKED (for the 50-digit tests)."""
    if isinstance(t, str):
        return {s.name: s for s in PACKED}[t]
    if not isinstance(t, tuple):
        return sp.Integer(t)
    op, a, b = t
    ea, eb = tree_sympy(a), tree_sympy(b)
    return ea + eb if op == "+" else ea - eb if op == "-" else ea * eb


def _plain(p: int, bits: int) -> bool:
    return (bits, p) in ROOT_STEPS


def _ellipse() -> Block:
    kx, ky, qa, qb, qc, ab = ELLIPSE_COLUMNS
    ex, ey, hx, hy, q, f, i2, gx, gy = (
        _local(n) for n in ("e_x", "e_y", "h_x", "h_y", "q", "F", "i_2", "g_x", "g_y")
    )
    locs = (
        (ex, x - kx),
        (ey, y - ky),
        (hx, qa * ex + qb * ey),
        (hy, qb * ex + qc * ey),
        (q, ex * hx + ey * hy),
        (f, q - ab),
        (i2, 2 / f),
        (gx, hx * i2),
        (gy, hy * i2),
    )
    outs = (f, sp.Abs(q) + sp.Abs(ab), gx, gy, qa * i2 - gx**2, qb * i2 - gx * gy,
            qc * i2 - gy**2)  # fmt: skip
    return Block("lane_ellipse", locs, tuple(zip(LANE_NAMES, outs, strict=True)))


def _box(p: int, bits: int, hw_root: bool = False) -> Block:
    kx, ky, jux, juy, jvx, jvy, ab, puxx, puxy, puyy, pvxx, pvxy, pvyy = BOX_COLUMNS
    ex, ey, u, v = (_local(n) for n in ("e_x", "e_y", "u", "v"))
    names = ("Q_u", "Q_v", "sigma", "i_sigma", "r", "rt", "A_u", "A_v", "t", "F", "i_F", "G_x",
             "G_y", "gam", "cf_r", "cf_u", "cf_v", "del", "dG_x", "dG_y", "g_x", "g_y")  # fmt: skip
    (
        qu,
        qv,
        sig,
        isig,
        r,
        rt,
        au,
        av,
        tt,
        ff,
        i_f,
        gx_,
        gy_,
        gam,
        cr,
        cu,
        cv,
        dl,
        dgx,
        dgy,
        gx,
        gy,
    ) = (_local(n) for n in names)
    yk = _local("y_r")
    locs: list[tuple[sp.Symbol, sp.Expr]] = [
        (ex, x - kx),
        (ey, y - ky),
        (u, jux * ex + juy * ey),
        (v, jvx * ex + jvy * ey),
    ]
    one: sp.Expr = sp.Integer(1)
    if _plain(p, bits):
        u2, v2, hs = _local("u2"), _local("v2"), _local("h_s")
        opi, one = PAD_COLUMNS
        locs += [(u2, u**2), (v2, v**2), (qu, u2 ** (p - 1)), (qv, v2 ** (p - 1)),
                 (sig, qu * u2 + qv * v2 + opi)]  # fmt: skip
        if hw_root:  # t by the hardware's square roots; 1/sigma and 1/F from one division
            tr, s1, rr = _local("t_r"), _local("s_1"), _local("RR")
            locs += [(s1, sp.sqrt(sig)), (tr, sp.sqrt(s1))] if p == 4 else [(tr, sp.sqrt(sig))]
            # With R = 1/(F sigma): 1/F = R sigma, 1/sigma = R F and r/F = t/(sigma F) = t R.
            ir = _local("ir")
            locs += [(tt, tr), (ff, tt - one), (rr, 1 / (ff * sig)), (ir, tt * rr),
                     (isig, rr * ff)]  # fmt: skip
        else:
            locs.append((hs, sig * sp.Rational(1, p)))
            ys = [_local(f"y_{k}") for k in range(ROOT_STEPS[(bits, p)])] + [yk]
            locs.append((ys[0], root_start(sig, p)))
            for k in range(len(ys) - 1):
                locs.append((ys[k + 1], ys[k] * (sp.Rational(p + 1, p) - hs * ys[k] ** p)))
            locs += [(isig, yk**p), (r, yk ** (p - 1)), (tt, sig * r)]
        # t = sigma^(1/p), grad t = 2 r G, H(t) = 2 (2p - 1) r (Q_u J_u J_u^T + Q_v J_v
        # J_v^T) - 4 (p - 1) r i_sigma G G^T, G = u^(2p-1) J_u + v^(2p-1) J_v.
        locs += [(au, qu * u), (av, qv * v)]
        scale, curv = 2 * r, 4 * (p - 1) * r * isig
        if hw_root:  # the same products of 1/F by r/F (the tail's i_F is 1 for them)
            scale, curv, r, i_f = 2 * ir, 4 * (p - 1) * ir * isig, ir, sp.Integer(1)
    else:  # fast_block's scaled variables: U = u / m, sigma in [1, 2], t = m^2 sigma^(1/p)
        m, uu, vv = _local("m"), _local("U"), _local("V")
        locs += [
            *scaled_uv(u, v, p),
            *inverse_root(sig, p, bits, yk),
            (isig, yk**p),
            (r, yk ** (p - 1)),
            (rt, sig * r),
            (au, qu * uu * isig),
            (av, qv * vv * isig),
            (tt, m**2 * rt),
        ]
        scale, curv = 2 * m * rt, 4 * (p - 1) * rt
    if not hw_root:
        locs += [(ff, tt - one), (i_f, 1 / ff)]
    locs += [
        (gx_, au * jux + av * jvx),
        (gy_, au * juy + av * jvy),
        (gam, scale * i_f),
        (cr, 2 * (2 * p - 1) * r * i_f),
        (cu, cr * qu),
        (cv, cr * qv),
        (dl, -curv * i_f - gam**2),
        (dgx, dl * gx_),
        (dgy, dl * gy_),
        (gx, gam * gx_),
        (gy, gam * gy_),
    ]
    outs = (
        ab * ff,
        sp.Abs(ab) * (tt + 1),
        gx,
        gy,
        cu * puxx + cv * pvxx + dgx * gx_,
        cu * puxy + cv * pvxy + dgx * gy_,
        cu * puyy + cv * pvyy + dgy * gy_,
    )
    named = list(zip(LANE_NAMES, outs, strict=True))
    if _plain(p, bits):
        named.append(("sigma", sig))  # flagged outside [SIGMA_FLOOR, SIGMA_CEIL]
    kept, alias = aliased(locs)
    name = f"lane_box{p}_{bits}" + ("_sqrt" if hw_root else "")
    return Block(name, tuple(kept), tuple((n, o.xreplace(alias)) for n, o in named))


def has_sqrt_root(key: str, bits: int) -> bool:
    """Whether kind ``key`` has a lane block by square roots (:func:`lane_block`'s
    ``hw_root``): the plain-root boxes."""
    return key != "ellipse" and _plain(key_degree(key), bits)


@lru_cache(maxsize=32)
def lane_block(key: str, bits: int, hw_root: bool = False) -> Block:
    """The lane block of an ellipse or box group (module doc); ``bits``: the precision's
    significand (53 or 24). ``hw_root`` (a plain-root box only, :func:`has_sqrt_root`):
    t by square roots instead of root_start and Newton's steps, 1/sigma and 1/F from the
    one division 1/(F sigma) (module doc, "By square roots")."""
    if key == "ellipse":
        return _ellipse()
    if hw_root and not has_sqrt_root(key, bits):
        raise ValueError(f"{key} in {bits}-bit lanes has no square-root block")
    return _box(key_degree(key), bits, hw_root)
