"""The head of the stable formulation (docs/numerics.md): from the obstacle loop's sums and
product to V, its gradient and Hessian (eqs. 4, 11, 24 in log-derivative form) and the
controls (eqs. 7-10, 31). The obstacle factors and the loop live in :mod:`stable`.
"""

from __future__ import annotations

import sympy as sp

from nfgen.derive import nf
from nfgen.derive.stable import (
    E_SCALE,
    FACTOR,
    GOAL_OUTPUTS,
    LN2,
    LOG_NEAREST,
    NEAR_FLAG,
    NEAREST,
    PROD,
    STATE,
    SUMS,
    TINY,
    Block,
    _local,
    product_update,
)
from nfgen.derive.symbols import (
    a,
    b_bar,
    eps_e,
    eps_f,
    eps_g,
    kappa,
    log_beta_scale,
)


def _goal_symbols() -> dict[str, sp.Symbol]:
    return {n: sp.Symbol(n, real=True) for n in GOAL_OUTPUTS}


def head_block() -> Block:
    """V, grad V, H(V) (6 unique entries), ||grad V|| and both controls, jointly.

    Inputs: the goal block's outputs, the log-derivative sums of the factors other than
    the nearest (SUMS) with their product (PROD, scale exponent E), the nearest factor
    (NEAREST) and the gains. The bounded ratios are locals, so that SymPy cannot fold their
    products into extra exponentials.
    """
    gs = _goal_symbols()
    c = gs["C"]
    dc = sp.Matrix([gs["C_x"], gs["C_y"], gs["C_t"]])
    hc = sp.Matrix(
        [
            [gs["C_xx"], gs["C_xy"], gs["C_xt"]],
            [gs["C_xy"], gs["C_yy"], gs["C_yt"]],
            [gs["C_xt"], gs["C_yt"], gs["C_tt"]],
        ]
    )
    sx, sy, txx, txy, tyy = SUMS
    defs: list[tuple[sp.Symbol, sp.Expr]] = []

    def let(name: str, expr: sp.Expr) -> sp.Symbol:
        sym = sp.Symbol(name) if isinstance(expr, sp.logic.boolalg.Boolean) else _local(name)
        defs.append((sym, expr))
        return sym

    # beta = f_k R with f_k the nearest factor and R the product of the others, of which
    # only log R and the log-derivative sums S = grad R / R, T = H log R are known. Far
    # from every boundary there is no nearest factor: f_k = 1, its derivatives 0, NEAR = 0.
    kf = NEAREST[0]
    # log R, with ln c of the beta scale (issue #16) folded in: c R stands for R in
    # everything below (grad R / R and H R / R do not change), at the cost of one add.
    lr = let("lR", sp.log(PROD) + E_SCALE * LN2 + log_beta_scale)
    cc = let("cc", sp.Max(c, TINY))
    la = let("la", kappa * sp.log(cc))  # log C^kappa
    lp = let("lp", LOG_NEAREST + lr)  # log beta
    has_p = let("has_p", sp.StrictGreaterThan(kf, 0))
    t_big = let("t_big", sp.Or(sp.Not(has_p), sp.GreaterThan(la, lp)))
    # e = min(C^kappa, beta) / max(C^kappa, beta), flushed to 0 below the normal range:
    # where e is subnormal so is every term it multiplies (q or s below; far from the
    # goal grad V and H(V) are multiples of q), and subnormal arithmetic costs ~100 cycles
    # an operation on Intel x86: the float step at N = 256 took the double's time
    # (docs/performance.md). The outputs move by less than the smallest normal number
    # times the goal terms.
    e_raw = let("e_raw", sp.Piecewise((sp.exp(-sp.Abs(la - lp)), has_p), (0, True)))
    e = let("e", sp.Piecewise((e_raw, sp.GreaterThan(e_raw, TINY)), (0, True)))
    m = let("m", sp.Piecewise((sp.Max(la, lp), has_p), (la, True)))
    inv = let("inv", 1 / (1 + e))
    s = let("s", sp.Piecewise((1, t_big), (e, True)) * inv)  # C^kappa / D
    q = let("q", sp.Piecewise((e, t_big), (1, True)) * inv)  # beta / D
    # log D = m + log(1 + e), e in [0, 1]: log of the rounded 1 + e, not log1p. W and R/D
    # depend on log D through exp(-log D / kappa) and exp(lR - log D), whose relative
    # errors are the absolute error of log D: rounding 1 + e adds at most half an ulp
    # of 1 to it, as much as m itself carries. (glibc's logf is cheaper than its log1pf;
    # newlib's on the Cortex-M4F is not, by ~28 instructions a step: docs/deploy.md.)
    ld = let("ld", m + sp.log(1 + e))
    # R / D: q itself when there is no nearest factor (f_k = 1); else q / f_k, which is
    # as accurate as q and f_k (exp(lR - ld) would carry the rounding of two large
    # logarithms), unless q is so small that it may have lost digits to underflow.
    q_ok = sp.StrictGreaterThan(q, sp.Rational(1, 2**60))
    qr = let("qR", sp.Piecewise((q, sp.Eq(NEAR_FLAG, 0)), (q / kf, q_ok), (sp.exp(lr - ld), True)))
    w = let("w", sp.exp(-ld / kappa))  # D^(-1/kappa)
    # (grad beta, H beta) / R by the product rule on f_k R, with grad R / R = S and
    # H R / R = T + S S^T; times R / D.
    rstate = {
        STATE[0]: 1,
        STATE[1]: sx,
        STATE[2]: sy,
        STATE[3]: txx + sx * sx,
        STATE[4]: txy + sx * sy,
        STATE[5]: tyy + sy * sy,
    }
    fk = dict(zip(FACTOR, NEAREST, strict=True))
    prod = [d.xreplace(rstate).xreplace(fk) for d in product_update()]
    g = sp.Matrix([let("gb_x", qr * prod[1]), let("gb_y", qr * prod[2]), 0])  # grad beta / D
    hbxx, hbxy, hbyy = (
        let(n, qr * v) for n, v in zip(("hb_xx", "hb_xy", "hb_yy"), prod[3:], strict=True)
    )
    hb = sp.Matrix([[hbxx, hbxy, 0], [hbxy, hbyy, 0], [0, 0, 0]])  # H(beta) / D
    s_over_c = let("s_c", s / cc)

    v, grad, hess = stable_derivatives(c, dc, hc, s, q, w, g, hb, s_over_c)
    grad = sp.Matrix([let(f"dV_{i}", grad[i]) for i in range(3)])
    out: list[tuple[str, sp.Expr]] = [("V", v)]
    out += [(f"grad_{i}", grad[i]) for i in range(3)]
    out += [(f"hess_{i}{j}", hess[i, j]) for i in range(3) for j in range(i, 3)]
    out.append(("grad_norm", sp.sqrt(grad.dot(grad))))
    out += control_outputs(grad, gs, let)
    # Divide by kappa once: every 1/kappa^n becomes a power of one local reciprocal.
    rk = _local("rk")

    def reciprocal(e: sp.Expr) -> sp.Expr:
        return e.replace(
            lambda t: t.is_Pow and t.base == kappa and t.exp.is_Integer and t.exp < 0,
            lambda t: rk ** (-t.exp),
        )

    defs = [(rk, 1 / kappa)] + [(n, reciprocal(e)) for n, e in defs]
    return Block("head", tuple(defs), tuple((n, reciprocal(e)) for n, e in out))


def stable_derivatives(
    c: sp.Expr,
    dc: sp.Matrix,
    hc: sp.Matrix,
    s: sp.Expr,
    q: sp.Expr,
    w: sp.Expr,
    g: sp.Matrix,
    hb: sp.Matrix,
    s_over_c: sp.Expr,
) -> tuple[sp.Expr, sp.Matrix, sp.Matrix]:
    """V, grad V and H(V) from the bounded quantities of the head (see module doc).

    s = C^kappa/D, q = beta/D, w = D^(-1/kappa), g = grad beta/D, hb = H(beta)/D and
    s_over_c = s/C, with D = C^kappa + beta.
    """
    grad = w * (q * dc - (c / kappa) * g)
    hess = w * (
        q * hc
        - (c / kappa) * hb
        - (kappa + 1) * q * s_over_c * (dc * dc.T)
        + (s - q / kappa) * (dc * g.T + g * dc.T)
        + c * (kappa + 1) / kappa**2 * (g * g.T)
    )
    # V = C W <= 1 in exact arithmetic; the rounding of the logarithms can put C W a few
    # ulps times |log C| above 1 (issue #17), and min(., 1) only removes that error.
    return sp.Min(c * w, 1), grad, hess


def control_outputs(grad: sp.Matrix, gs: dict[str, sp.Symbol], let) -> list[tuple[str, sp.Expr]]:
    """Controls of the new algorithm, eqs. (7)-(10), and of the reference, eq. (31).

    ``let`` defines a local and returns its symbol.
    """
    cth, sth, nq = gs["cth"], gs["sth"], gs["nq"]
    e1 = let("e_1", cth * grad[0] + sth * grad[1])  # B^T grad V
    e2 = grad[2]
    g2 = let("g_2", e1**2 + e2**2)
    g = let("g", sp.sqrt(g2))
    sg = let("sg", sp.sqrt(sp.Max(g, TINY)))
    lv = let("lv", sth * grad[0] - cth * grad[1])  # L^T grad V
    # b = -b_bar L^T grad V / (sg (g sg + eps_g)) enters u only as b e1 and b e2, with
    # |e_i| <= g: b sg times e_i / sg, each bounded (|e_i / sg| <= sqrt(g)), where b alone
    # overflows float at g = 0 and |grad V| > 2e15 (e_i = 0 there: 0 * inf; fuzz finding
    # F12, docs/reliability.md).
    bsg = let("bsg", -b_bar * lv / (g * sg + eps_g))  # b sg
    isg = let("isg", 1 / sg)
    # Locals, so that the printer's CSE cannot regroup bsg * isg, i.e. b, again.
    e1s, e2s = let("e_1s", e1 * isg), let("e_2s", e2 * isg)
    gain_new = let("gam", (nq + eps_e) / (g2 + eps_f))
    out = []
    for tag, gain in (("new", gain_new), ("ref", sp.Integer(1))):
        out.append((f"u_{tag}_v", -gain * (a * e1 + bsg * e2s)))
        out.append((f"u_{tag}_w", -gain * (a * e2 - bsg * e1s)))
    return out


def head_identity_residual() -> sp.Matrix:
    """Stable head minus the chain rule on eq. (4): zero iff the head is right.

    Works on the scalar/vector stand-ins C, grad C, H(C), beta, grad beta, H(beta), with
    the logarithmic detour (e, m, 2^E) replaced by what it computes: s = C^k/D, q = b/D.
    """
    c, bb = sp.symbols("C beta", positive=True)
    dc = sp.Matrix(sp.symbols("C_x C_y C_t", real=True))
    db = sp.Matrix([*sp.symbols("b_x b_y", real=True), 0])
    hcs = sp.symbols("C_xx C_xy C_xt C_yy C_yt C_tt", real=True)
    hc = sp.Matrix([[hcs[0], hcs[1], hcs[2]], [hcs[1], hcs[3], hcs[4]], [hcs[2], hcs[4], hcs[5]]])
    hbs = sp.symbols("b_xx b_xy b_yy", real=True)
    hb = sp.Matrix([[hbs[0], hbs[1], 0], [hbs[1], hbs[2], 0], [0, 0, 0]])

    # Chain rule on V(C, beta) = C (C^kappa + beta)^(-1/kappa).
    v = nf.navigation_function(c, bb)
    vc, vb = sp.diff(v, c), sp.diff(v, bb)
    vcc, vcb, vbb = sp.diff(v, c, 2), sp.diff(v, c, bb), sp.diff(v, bb, 2)
    grad_ref = vc * dc + vb * db
    hess_ref = vc * hc + vb * hb + vcc * dc * dc.T + vcb * (dc * db.T + db * dc.T) + vbb * db * db.T

    d = c**kappa + bb
    s, q, w = c**kappa / d, bb / d, d ** (-1 / kappa)
    g, gg = db / d, hb / d
    _, grad, hess = stable_derivatives(c, dc, hc, s, q, w, g, gg, s / c)
    res = sp.Matrix.vstack(grad - grad_ref, (hess - hess_ref).reshape(9, 1))
    return res.applyfunc(lambda e: sp.simplify(sp.powsimp(sp.expand(e), force=True)))
