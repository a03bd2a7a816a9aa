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
