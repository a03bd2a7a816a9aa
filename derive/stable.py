"""The stable, structured form of V, grad V, H(V) and the controls, for code generation.

The reference form (:mod:`nfgen.derive.reference`) is exact but, evaluated in floating
point, overflows (prod beta_i), loses accuracy (C^kappa + beta with V within 1e-15 of 1,
cancellation of 1/beta_i^2 terms near a boundary) and divides 0/0 (on a boundary, at the
goal, where g = 0). Generated code evaluates the same functions in this form instead:

1. **Goal block** - C, grad C, H(C) of eq. (5), by SymPy from :func:`nf.attraction`.
2. **Product of obstacle functions, as a loop** - the aggregate (beta, grad beta,
   H(beta)) is accumulated factor by factor with the product rule, which SymPy derives
   for one generic factor; no division, so exact on boundaries. Generated code applies the
   update in a loop over parameter arrays and rescales the aggregate by a power of two
   every few factors, keeping the exponent ``E`` apart: the state holds
   (beta, grad beta, H beta) / 2^E, which cannot overflow.
3. **Head** - with D = C^kappa + beta, s = C^kappa / D and q = beta / D computed from
   logarithms (never forming C^kappa or beta), W = D^(-1/kappa):

       V     = C W
       grad V = W [q grad C - (C/kappa) g],                  g = grad beta / D
       H(V)  = W [q H(C) - (C/kappa) G - (kappa+1) q (s/C) grad C grad C^T
                  + (s - q/kappa)(grad C g^T + g grad C^T) + C (kappa+1)/kappa^2 g g^T],
                                                            G = H(beta) / D

   Every term is a product of bounded factors: no cancellation of large terms where V
   is near 1 or near 0, no 0/0 at the goal (s/C = C^(kappa-1)/D is finite for kappa >= 1)
   nor on a boundary (q = 0). :func:`head_identity_residual` proves these equal the
   chain rule on eq. (4).
4. **Controls** - eqs. (7)-(10) and (31). b = -b_bar L^T grad V / h(g) is 0/0 where g = 0;
   the control only needs b times gamma, which tends to 0 there. It is computed as
   b e_i = -b_bar L^T grad V (e_i / sqrt g) / (g sqrt g + eps_g), with e = B^T grad V and
   |e_i / sqrt g| <= sqrt g, which is exact for g > 0 and gives u = 0 at g = 0.

``TINY`` (the smallest normal number of the target precision) only guards logarithms
and square roots of exact zeros; it does not perturb any value above it.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from sympy.codegen.cfunctions import log1p

from nfgen.derive import nf
from nfgen.derive.symbols import (
    OBSTACLE,
    WORKSPACE,
    a,
    b_bar,
    eps_e,
    eps_f,
    eps_g,
    gtheta,
    gx,
    gy,
    kappa,
    theta,
    x,
    y,
)

TINY = sp.Symbol("TINY", positive=True)
LN2 = sp.Symbol("LN2", positive=True)
#: The loop-carried aggregate: beta, grad beta (x, y) and H(beta) (xx, xy, yy), / 2^E.
STATE = sp.symbols("P G_x G_y H_xx H_xy H_yy", real=True)
E_SCALE = sp.Symbol("E", real=True)
#: Names of the head's inputs taken from the goal block.
GOAL_OUTPUTS = (
    "C",
    "C_x",
    "C_y",
    "C_t",
    "C_xx",
    "C_xy",
    "C_xt",
    "C_yy",
    "C_yt",
    "C_tt",
    "nq",
    "cth",
    "sth",
)


@dataclass(frozen=True)
class Block:
    """A piece of straight-line code: local definitions, then named outputs.

    Output expressions refer to pose, parameters, state and the ``locals`` (by symbol);
    an emitter prints the locals, then all outputs under one joint CSE.
    """

    name: str
    locals: tuple[tuple[sp.Symbol, sp.Expr], ...]
    outputs: tuple[tuple[str, sp.Expr], ...]

    def expr(self, name: str) -> sp.Expr:
        return dict(self.outputs)[name]

    def expanded(self) -> dict[str, sp.Expr]:
        """Outputs with the locals substituted (for tests and other backends)."""
        values: dict[sp.Symbol, sp.Expr] = {}
        for sym, e in self.locals:
            values[sym] = e.xreplace(values)
        return {n: e.xreplace(values) for n, e in self.outputs}


def _local(name: str) -> sp.Symbol:
    return sp.Symbol(name, real=True)


def _translated(expr: sp.Expr, origin: tuple[sp.Expr, sp.Expr, sp.Expr | None]) -> tuple:
    """Rewrite ``expr`` in offsets d_x = x - o_x, ... and differentiate in the offsets.

    Translation-invariant pieces (C about the goal, beta_i about its centre) then keep the
    structure (x - p_x)^2 in their derivatives; d/dx equals d/dd_x.
    """
    dx, dy, dth = _local("d_x"), _local("d_y"), _local("d_t")
    subs = {x: dx + origin[0], y: dy + origin[1]}
    offsets = [dx, dy]
    local_defs = [(dx, x - origin[0]), (dy, y - origin[1])]
    if origin[2] is not None:
        subs[theta] = dth + origin[2]
        offsets.append(dth)
        local_defs.append((dth, theta - origin[2]))
    return expr.subs(subs), tuple(offsets), tuple(local_defs)


def goal_block() -> Block:
    """C, its derivatives (eqs. 5, 12, 25), ||q|| relative to the goal, cos and sin of theta."""
    c, (dx, dy, dth), local_defs = _translated(nf.attraction(), (gx, gy, gtheta))
    out: list[tuple[str, sp.Expr]] = [("C", c)]
    tag = {dx: "x", dy: "y", dth: "t"}
    offsets = (dx, dy, dth)
    out += [(f"C_{tag[v]}", sp.diff(c, v)) for v in offsets]
    for i, vi in enumerate(offsets):
        for vj in offsets[i:]:
            out.append((f"C_{tag[vi]}{tag[vj]}", sp.diff(c, vi, vj)))
    out += [
        ("nq", sp.sqrt(dx**2 + dy**2 + dth**2)),
        ("cth", sp.cos(theta)),
        ("sth", sp.sin(theta)),
    ]
    return Block("goal", local_defs, tuple(out))


FACTOR = sp.symbols("f f_x f_y f_xx f_xy f_yy", real=True)
STATE_NAMES = ("P", "G_x", "G_y", "H_xx", "H_xy", "H_yy")


def _factor_derivatives(f: sp.Expr, dx: sp.Symbol, dy: sp.Symbol) -> tuple[sp.Expr, ...]:
    return (
        f,
        sp.diff(f, dx),
        sp.diff(f, dy),
        sp.diff(f, dx, 2),
        sp.diff(f, dx, dy),
        sp.diff(f, dy, 2),
    )


class circle(sp.Function):  # lower case: printed as the C helper nf_circle
    """circle(x, c_x, y, c_y, r) = (x - c_x)^2 + (y - c_y)^2 - r^2, evaluated accurately.

    Near the circle the plain polynomial cancels: 1e-12 m from a boundary it keeps only
    a few digits, and grad V (which grows like 1/beta_i there) inherits that error.
    Emitters print it as a helper that switches to error-free transformations when
    |value| < 2^-8 (|r - c|^2) (C), or as the plain polynomial (CasADi). Its derivatives
    are the polynomial's.
    """

    nargs = 5

    def fdiff(self, argindex: int = 1) -> sp.Expr:
        px_, cx, py_, cy, r = self.args
        return {
            1: 2 * (px_ - cx),
            2: -2 * (px_ - cx),
            3: 2 * (py_ - cy),
            4: -2 * (py_ - cy),
            5: -2 * r,
        }[argindex]

    def _eval_rewrite_as_Pow(self, px_, cx, py_, cy, r, **kwargs) -> sp.Expr:
        return (px_ - cx) ** 2 + (py_ - cy) ** 2 - r**2

    def polynomial(self) -> sp.Expr:
        px_, cx, py_, cy, r = self.args
        return (px_ - cx) ** 2 + (py_ - cy) ** 2 - r**2


def workspace_block() -> Block:
    """The aggregate's initial value: beta_0 of eq. (3) and its derivatives."""
    f, (dx, dy), local_defs = _translated(nf.workspace_function(*WORKSPACE), (*WORKSPACE[:2], None))
    vals = list(_factor_derivatives(f, dx, dy))
    vals[0] = -circle(x, WORKSPACE[0], y, WORKSPACE[1], WORKSPACE[2])
    return Block("workspace", local_defs, tuple(zip(STATE_NAMES, vals, strict=True)))


def product_update() -> tuple[sp.Expr, ...]:
    """New aggregate after multiplying by a factor - the product rule, derived by SymPy.

    The old aggregate and the factor are unknown functions of (x, y); SymPy
    differentiates their product and the state (STATE) and factor (FACTOR) symbols are
    substituted for their values and derivatives.
    """
    pf, ff = sp.Function("P")(x, y), sp.Function("F")(x, y)
    derivs = _factor_derivatives(pf * ff, x, y)

    def values(fn: sp.Function, syms: tuple[sp.Symbol, ...]) -> dict:
        return {
            sp.Derivative(fn, (x, 2)): syms[3],
            sp.Derivative(fn, x, y): syms[4],
            sp.Derivative(fn, (y, 2)): syms[5],
            sp.Derivative(fn, x): syms[1],
            sp.Derivative(fn, y): syms[2],
            fn: syms[0],
        }

    subs = values(pf, STATE) | values(ff, FACTOR)
    return tuple(d.xreplace(subs) for d in derivs)


def obstacle_block() -> Block:
    """One loop iteration: the aggregate times obstacle function (2), and the factor
    itself (negative means the pose is inside that obstacle)."""
    f, (dx, dy), local_defs = _translated(nf.obstacle_function(*OBSTACLE), (*OBSTACLE[:2], None))
    fvals = list(_factor_derivatives(f, dx, dy))
    fvals[0] = circle(x, OBSTACLE[0], y, OBSTACLE[1], OBSTACLE[2])
    # Constant derivatives (here the second ones) are folded in; the rest stay locals.
    locals_ = list(local_defs)
    fold: dict[sp.Symbol, sp.Expr] = {}
    for sym, val in zip(FACTOR, fvals, strict=True):
        if val.is_number:
            fold[sym] = val
        else:
            locals_.append((sym, val))
    new = [e.xreplace(fold) for e in product_update()]
    return Block(
        "obstacle",
        tuple(locals_),
        (("beta_i", FACTOR[0]), *zip(STATE_NAMES, new, strict=True)),
    )


def _goal_symbols() -> dict[str, sp.Symbol]:
    return {n: sp.Symbol(n, real=True) for n in GOAL_OUTPUTS}


def head_block() -> Block:
    """V, grad V, H(V) (6 unique entries), ||grad V|| and both controls, jointly.

    Inputs: the goal block's outputs, the normalised aggregate (STATE, scale exponent E)
    and the gains. The bounded ratios are locals, so that SymPy cannot fold their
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
    p, gx_, gy_, hxx, hxy, hyy = STATE
    defs: list[tuple[sp.Symbol, sp.Expr]] = []

    def let(name: str, expr: sp.Expr) -> sp.Symbol:
        sym = sp.Symbol(name) if isinstance(expr, sp.logic.boolalg.Boolean) else _local(name)
        defs.append((sym, expr))
        return sym

    # la = log(C^kappa / 2^E), lp = log(beta / 2^E); D / 2^E = e^m (1 + e).
    cc = let("cc", sp.Max(c, TINY))
    la = let("la", kappa * sp.log(cc) - E_SCALE * LN2)
    lp = let("lp", sp.log(sp.Max(p, TINY)))
    has_p = let("has_p", sp.StrictGreaterThan(p, 0))
    t_big = let("t_big", sp.Or(sp.Not(has_p), sp.GreaterThan(la, lp)))
    e = let("e", sp.Piecewise((sp.exp(-sp.Abs(la - lp)), has_p), (0, True)))
    m = let("m", sp.Piecewise((sp.Max(la, lp), has_p), (la, True)))
    inv = let("inv", 1 / (1 + e))
    s = let("s", sp.Piecewise((1, t_big), (e, True)) * inv)  # C^kappa / D
    q = let("q", sp.Piecewise((e, t_big), (1, True)) * inv)  # beta / D
    ld = let("ld", m + log1p(e))  # log(D / 2^E)
    r = let("r", sp.exp(-ld))  # 2^E / D
    w = let("w", sp.exp(-(ld + E_SCALE * LN2) / kappa))  # D^(-1/kappa)
    g = sp.Matrix([let("gb_x", gx_ * r), let("gb_y", gy_ * r), 0])  # grad beta / D
    hbxx, hbxy, hbyy = let("hb_xx", hxx * r), let("hb_xy", hxy * r), let("hb_yy", hyy * r)
    hb = sp.Matrix([[hbxx, hbxy, 0], [hbxy, hbyy, 0], [0, 0, 0]])  # H(beta) / D
    s_over_c = let("s_c", s / cc)

    v, grad, hess = stable_derivatives(c, dc, hc, s, q, w, g, hb, s_over_c)
    grad = sp.Matrix([let(f"dV_{i}", grad[i]) for i in range(3)])
    out: list[tuple[str, sp.Expr]] = [("V", v)]
    out += [(f"grad_{i}", grad[i]) for i in range(3)]
    out += [(f"hess_{i}{j}", hess[i, j]) for i in range(3) for j in range(i, 3)]
    out.append(("grad_norm", sp.sqrt(grad.dot(grad))))
    out += control_outputs(grad, gs, let)
    return Block("head", tuple(defs), tuple(out))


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
    return c * w, grad, hess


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
    bfac = let("bsg", -b_bar * lv / (g * sg + eps_g))  # b * sqrt(g)
    gain_new = let("gam", (nq + eps_e) / (g2 + eps_f))
    out = []
    for tag, gain in (("new", gain_new), ("ref", sp.Integer(1))):
        out.append((f"u_{tag}_v", -gain * (a * e1 + bfac * e2 / sg)))
        out.append((f"u_{tag}_w", -gain * (a * e2 - bfac * e1 / sg)))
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
