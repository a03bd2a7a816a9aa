"""The navigation function of the paper, eqs. (2)-(6), as SymPy expressions.

The paper puts the goal at the origin; here the goal is a parameter and C measures the
pose relative to it (x - g_x, y - g_y, theta - g_theta). Obstacles and the workspace stay
in world coordinates. These are the definitions; every derivative elsewhere is derived
from them by SymPy.
"""

from __future__ import annotations

import sympy as sp

from nfgen.derive.symbols import gtheta, gx, gy, k_w, kappa, theta, x, y


def relative_pose() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """Pose relative to the goal: the paper's (x, y, theta) with the goal at the origin."""
    return x - gx, y - gy, theta - gtheta


def attraction() -> sp.Expr:
    """C of eq. (5): ||r||^2 + theta^2 k_w / (k_w + ||r||^2), relative to the goal."""
    dx, dy, dth = relative_pose()
    r2 = dx**2 + dy**2
    return r2 + dth**2 * k_w / (k_w + r2)


def obstacle_function(cx: sp.Expr, cy: sp.Expr, radius: sp.Expr) -> sp.Expr:
    """beta_i of eq. (2): ||r - p_i||^2 - rho_i^2 (rho_i = radius + margin)."""
    return (x - cx) ** 2 + (y - cy) ** 2 - radius**2


def workspace_function(cx: sp.Expr, cy: sp.Expr, radius: sp.Expr) -> sp.Expr:
    """beta_0 of eq. (3): rho_0^2 - ||r - p_0||^2."""
    return radius**2 - (x - cx) ** 2 - (y - cy) ** 2


def navigation_function(c: sp.Expr, beta: sp.Expr) -> sp.Expr:
    """V of eq. (4): C / (C^kappa + beta)^(1/kappa)."""
    return c / (c**kappa + beta) ** (1 / kappa)


def gradient(expr: sp.Expr, variables: tuple[sp.Symbol, ...] = (x, y, theta)) -> list[sp.Expr]:
    return [sp.diff(expr, v) for v in variables]


def hessian(expr: sp.Expr, variables: tuple[sp.Symbol, ...] = (x, y, theta)) -> sp.Matrix:
    return sp.hessian(expr, variables)


# -- Shapes (issue #11, docs/world-format.md). d = R(-angle)(r - center) with (c, s) =
# (cos, sin) of the angle as runtime parameters (the doubles every backend holds).


def frame(cx: sp.Expr, cy: sp.Expr, c: sp.Expr, s: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """d = R(-angle)(r - center): d_x = c e_x + s e_y, d_y = -s e_x + c e_y."""
    ex, ey = x - cx, y - cy
    return c * ex + s * ey, -s * ex + c * ey


def superellipse(u: sp.Expr, v: sp.Expr, p: int) -> sp.Expr:
    """t = (u^(2p) + v^(2p))^(1/p): u^2 + v^2 for p = 1 (an ellipse)."""
    if p == 1:
        return u**2 + v**2
    return (u ** (2 * p) + v ** (2 * p)) ** sp.Rational(1, p)


def box_function(cx, cy, c, s, a, b, p: int) -> sp.Expr:
    """beta_i of a box of exponent p (an ellipse for p = 1): a b (t(d_x/a, d_y/b) - 1)."""
    dx, dy = frame(cx, cy, c, s)
    return a * b * (superellipse(dx / a, dy / b, p) - 1)


def box_workspace_function(cx, cy, c, s, a, b, p: int) -> sp.Expr:
    """beta_0 of a box workspace: a b (1 - t(d_x/a, d_y/b))."""
    return -box_function(cx, cy, c, s, a, b, p)


def monomials(degree: int) -> tuple[tuple[int, int], ...]:
    """Exponents (i, j) of x^i y^j, i + j <= degree: by total degree, then i descending.

    The order of a polynomial's coefficients in the parameters (zero-padded to a degree).
    """
    return tuple((i, k - i) for k in range(degree + 1) for i in range(k, -1, -1))


def polynomial_function(
    coefficients: tuple[sp.Expr, ...], degree: int, variables: tuple[sp.Expr, sp.Expr] = (x, y)
) -> sp.Expr:
    """beta_i of a polynomial obstacle: sum c_ij x^i y^j in absolute coordinates (the
    world's definition); with ``variables`` = (e_x, e_y) the same sum in other variables
    (generated code's centred form, nfgen.derive.stable_shapes)."""
    u, v = variables
    return sp.Add(
        *(c * u**i * v**j for c, (i, j) in zip(coefficients, monomials(degree), strict=True))
    )
