"""The paper's formulas as printed, each tagged with its equation number.

Transcribed from ``rapid-nf-control.md`` as faithfully as the typesetting allows, with
the paper's conventions: the goal at the origin, gradients are row vectors, so
``grad_a^T grad_b`` is the outer product (3 x 3). Nothing here is used to compute
anything: these are the claims that :mod:`nfgen.analysis.checks` tests against SymPy's
own differentiation of eq. (4). Where a printed form is wrong, a ``corrected_*``
function beside it gives the form that holds.
"""

from __future__ import annotations

from collections.abc import Sequence

import sympy as sp

from nfgen.derive.symbols import k_w, kappa, theta, x, y

# -- eqs. (2)-(6): the definitions ------------------------------------------------------


def beta_i_eq2(cx: sp.Expr, cy: sp.Expr, rho_i: sp.Expr) -> sp.Expr:
    """(2) beta_i = ||r - p_i||^2 - rho_i^2."""
    return (x - cx) ** 2 + (y - cy) ** 2 - rho_i**2


def beta_0_eq3(cx: sp.Expr, cy: sp.Expr, rho_0: sp.Expr) -> sp.Expr:
    """(3) beta_0 = rho_0^2 - ||r - p_0||^2."""
    return rho_0**2 - (x - cx) ** 2 - (y - cy) ** 2


def v_eq4(c: sp.Expr, beta: sp.Expr) -> sp.Expr:
    """(4) V = C / (C^kappa + beta)^(1/kappa)."""
    return c / (c**kappa + beta) ** (1 / kappa)


def c_eq5() -> sp.Expr:
    """(5) C = ||r||^2 + theta^2 k_w / (k_w + ||r||^2) (goal at the origin)."""
    r2 = x**2 + y**2
    return r2 + theta**2 * k_w / (k_w + r2)


def beta_eq6(betas: Sequence[sp.Expr]) -> sp.Expr:
    """(6) beta = prod_{i=0}^{N} beta_i."""
    return sp.Mul(*betas)


# -- eqs. (11)-(13): gradients ------------------------------------------------------------


def grad_v_eq11(c: sp.Expr, beta: sp.Expr, dc: sp.Matrix, db: sp.Matrix) -> sp.Matrix:
    """(11) grad V = [grad C D^(1/k) - (C/k) D^(1/k-1) (k C^(k-1) grad C + grad beta)] / D^(2/k)."""
    d = c**kappa + beta
    num = dc * d ** (1 / kappa) - (c / kappa) * d ** (1 / kappa - 1) * (
        kappa * c ** (kappa - 1) * dc + db
    )
    return num / d ** (2 / kappa)


def grad_c_eq12() -> sp.Matrix:
    """(12) grad C = [2x f, 2y f, 2 th k_w/(k_w+r^2)], f = 1 - k_w th^2/(k_w+r^2)^2."""
    r2 = x**2 + y**2
    f = 1 - k_w * theta**2 / (k_w + r2) ** 2
    return sp.Matrix([2 * x * f, 2 * y * f, 2 * theta * k_w / (k_w + r2)])


def grad_beta_eq13(betas: Sequence[sp.Expr]) -> sp.Matrix:
    """(13) grad beta = sum_{i=0}^{N} d beta_i/dq prod_{j != i} beta_j."""
    q = (x, y, theta)
    total = sp.zeros(3, 1)
    for i, bi in enumerate(betas):
        others = sp.Mul(*(bj for j, bj in enumerate(betas) if j != i))
        total += sp.Matrix([sp.diff(bi, v) for v in q]) * others
    return total


# -- eqs. (24)-(26): Hessians -------------------------------------------------------------


def _hess_v(c, beta, dc, db, hc, hb, cross) -> sp.Matrix:
    d = beta + c**kappa
    dd = db + kappa * c ** (kappa - 1) * dc
    return (
        hc / d ** (1 / kappa)
        - c
        * (
            hb
            + kappa * c ** (kappa - 1) * hc
            + kappa * c ** (kappa - 2) * (dc * dc.T) * (kappa - 1)
        )
        / (kappa * d ** (1 / kappa + 1))
        - cross(dd, dc) / (kappa * d ** (1 / kappa + 1))
        + c * (1 / kappa + 1) * (dd * dd.T) / (kappa * d ** (1 / kappa + 2))
    )


def hess_v_eq24(c, beta, dc: sp.Matrix, db: sp.Matrix, hc: sp.Matrix, hb: sp.Matrix) -> sp.Matrix:
    """(24) as printed: the cross term is -2 (grad beta + k C^(k-1) grad C)^T grad C / (...)."""
    return _hess_v(c, beta, dc, db, hc, hb, lambda dd, dc_: 2 * (dd * dc_.T))


def corrected_hess_v_eq24(c, beta, dc, db, hc, hb) -> sp.Matrix:
    """(24) corrected: the cross term must be symmetric, grad D^T grad C + grad C^T grad D."""
    return _hess_v(c, beta, dc, db, hc, hb, lambda dd, dc_: dd * dc_.T + dc_ * dd.T)


def hess_c_eq25() -> sp.Matrix:
    """(25) H(C) by its printed entries h11 ... h33 (h13 is printed twice, identically)."""
    r2 = x**2 + y**2
    k = r2 + k_w
    h11 = 8 * k_w * theta**2 * x**2 / k**3 - 2 * k_w * theta**2 / k**2 + 2
    h22 = 8 * k_w * theta**2 * y**2 / k**3 - 2 * k_w * theta**2 / k**2 + 2
    h33 = 2 * k_w / k
    h12 = 8 * k_w * theta**2 * x * y / k**3
    h13 = -4 * k_w * theta * x / k**2
    h23 = -4 * k_w * theta * y / k**2
    return sp.Matrix([[h11, h12, h13], [h12, h22, h23], [h13, h23, h33]])


def _hess_beta(betas: Sequence[sp.Expr], include_k_equal_i: bool) -> sp.Matrix:
    q = (x, y, theta)
    grads = [sp.Matrix([sp.diff(b, v) for v in q]) for b in betas]
    total = sp.zeros(3, 3)
    n = len(betas)
    for i in range(n):
        others = sp.Mul(*(betas[j] for j in range(n) if j != i))
        total += sp.hessian(betas[i], q) * others
        inner = sp.zeros(3, 1)
        for k in range(n):
            if k == i and not include_k_equal_i:
                continue
            prod = sp.Mul(*(betas[j] for j in range(n) if j not in (i, k)))
            inner += grads[k] * prod
        total += grads[i] * inner.T
    return total


def hess_beta_eq26(betas: Sequence[sp.Expr]) -> sp.Matrix:
    """(26) as printed: the inner sum runs over all k = 0..N, k = i included."""
    return _hess_beta(betas, include_k_equal_i=True)


def corrected_hess_beta_eq26(betas: Sequence[sp.Expr]) -> sp.Matrix:
    """(26) corrected: the inner sum must skip k = i."""
    return _hess_beta(betas, include_k_equal_i=False)


# -- Sec. 4: the linearised closed loop ----------------------------------------------------
#
# Symbols for V's partial derivatives at q0, the smoothing epsilon of (15) and the b
# that the printed formulas use (the paper writes b; the derivation needs b_bar).

V_y, V_xx, V_xy, V_yy, V_tt = sp.symbols("V_y V_xx V_xy V_yy V_thetatheta", real=True)
eps = sp.Symbol("epsilon", positive=True)
b_printed = sp.Symbol("b", positive=True)


def prefactor_eq22(eps_e: sp.Expr, eps_f: sp.Expr) -> sp.Expr:
    """(22) the factor in front of A(q0): eps_e / eps_f^2."""
    return eps_e / eps_f**2


def bracket_eq22(a: sp.Expr, b_tilde: sp.Expr) -> sp.Matrix:
    """(22) the bracket a [..] + b~ [..], as far as the typesetting can be read.

    The a-matrix is legible: [[-V_xx, -V_xy, -V_y], [0, 0, 0], [0, 0, -V_thetatheta]]. The
    b~-matrix is garbled; its legible entries are read as [[0, 0, -V_yy], [0, 0, 0],
    [V_xx, V_xy, V_y]] (a second derivative in y where the top-right entry sits).
    """
    ma = sp.Matrix([[-V_xx, -V_xy, -V_y], [0, 0, 0], [0, 0, -V_tt]])
    mb = sp.Matrix([[0, 0, -V_yy], [0, 0, 0], [V_xx, V_xy, V_y]])
    return a * ma + b_tilde * mb


def b_tilde_eq23() -> sp.Expr:
    """(23) b~ = (b / eps) dV/dy."""
    return b_printed / eps * V_y


def eta_eq(a: sp.Expr, k0: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """eta_a, eta_b of det(lambda I - A) = lambda (lambda^2 + lambda eta_a + eta_b), with the
    printed prefactor k0 = eps_e/eps_f^2."""
    eta_a = k0 * (a * (V_tt + V_xx) - b_printed / eps * V_y**2)
    eta_b = k0**2 * (a**2 + (b_printed / eps * V_y) ** 2) * V_xx * V_tt
    return eta_a, eta_b


def discriminant_printed(a: sp.Expr) -> sp.Expr:
    """The radicand of lambda_{2,3} as printed (with (d2V/dy2)^2 in its last term)."""
    c = b_printed / eps
    return (
        c**2 * V_y**4
        - 2 * a * (V_tt + V_xx) * c * V_y**2
        + a**2 * (V_xx - V_tt) ** 2
        - 4 * c**2 * V_yy**2 * V_xx * V_tt
    )


def corrected_discriminant(a: sp.Expr) -> sp.Expr:
    """The radicand that holds: (dV/dy)^2 in the last term, not (d2V/dy2)^2."""
    c = b_printed / eps
    return (
        c**2 * V_y**4
        - 2 * a * (V_tt + V_xx) * c * V_y**2
        + a**2 * (V_xx - V_tt) ** 2
        - 4 * c**2 * V_y**2 * V_xx * V_tt
    )


def lambdas_eq(a: sp.Expr, k0: sp.Expr, disc: sp.Expr) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """lambda_1 = 0 and lambda_{2,3} = -(k0/2) {a (V_tt + V_xx) - (b/eps) V_y^2 -+ sqrt(disc)}."""
    base = a * (V_tt + V_xx) - b_printed / eps * V_y**2
    return (
        sp.Integer(0),
        -k0 / 2 * (base + sp.sqrt(disc)),
        -k0 / 2 * (base - sp.sqrt(disc)),
    )


def stability_conditions_printed(a: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """Necessary conditions for a stable equilibrium, as printed."""
    return (
        sp.LessThan(V_y**2, eps * a / b_printed * (V_xx + V_tt)),
        sp.GreaterThan(V_xx, 0),
    )


def real_eigenvalue_condition_printed(a: sp.Expr) -> sp.Expr:
    """Condition for real lambda_{2,3}, as printed (again with (d2V/dy2)^2)."""
    c = b_printed / eps
    lhs = 2 * a * (V_tt + V_xx) * c * V_y**2 + 4 * c**2 * V_yy**2 * V_xx * V_tt
    rhs = c**2 * V_y**4 + a**2 * (V_xx - V_tt) ** 2
    return sp.LessThan(lhs, rhs)


def i_bar_eq19(th: sp.Expr, vx: sp.Expr, vy: sp.Expr, vt: sp.Expr) -> sp.Matrix:
    """(19) I_bar = [cos th V_x + sin th V_y, V_theta]."""
    return sp.Matrix([sp.cos(th) * vx + sp.sin(th) * vy, vt])


def j_bar_eq20(th: sp.Expr, vx: sp.Expr, vy: sp.Expr) -> sp.Expr:
    """(20) J_bar as printed: a single entry -cos th V_x + sin th V_y."""
    return -sp.cos(th) * vx + sp.sin(th) * vy
