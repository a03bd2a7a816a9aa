"""The closed loop of Sec. 4: control laws, vector fields and their linearisation A(q0).

Everything is written in terms of the gradient of V, so that the same expressions serve
an abstract smooth V (a SymPy ``Function``, giving A in terms of V's partial derivatives,
as in the paper) and a concrete world (numbers plugged in for the partials).

Decisions the paper leaves open:

* ``||q||`` is the Euclidean norm of the pose relative to the goal,
  sqrt((x - g_x)^2 + (y - g_y)^2 + (theta - g_theta)^2), mixing metres and radians.
* b of eq. (8) is 0/0 where h(g) = 0 (g = ||B^T grad V|| = 0). The control only uses
  b gamma, and |b gamma| <= b_bar |L^T grad V| (||q|| + eps_e) sqrt(g) / (eps_g eps_f) -> 0,
  so u is continuous with u = 0 on H = {B^T grad V = 0}; b itself is not defined there.
* In the smoothed field (15), tanh(h/eps) b = -b_bar L^T grad V phi(h) with
  phi(h) = tanh(h/eps)/h, phi(0) = 1/eps. Near q0 in H, phi(h) - 1/eps = O(h^2) =
  O(||dq||) and it multiplies gamma = O(||dq||), so its contribution to f is O(||dq||^2):
  A(q0) is the Jacobian of the field with phi replaced by the constant 1/eps
  (:func:`smoothed_field_frozen`). The unsmoothed field (14) is not differentiable on H:
  b gamma behaves like sqrt(g).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from nfgen.derive.symbols import a, b_bar, eps_e, eps_f, eps_g, theta, x, y

#: Smoothing parameter epsilon of eq. (15) (analysis only, not used by the controller).
eps_s15 = sp.Symbol("epsilon", positive=True)
#: Pose and gradient stand-ins for numeric evaluation of the fields.
VX, VY, VT = sp.symbols("V_x V_y V_theta", real=True)
NQ = sp.Symbol("n_q", nonnegative=True)


def b_matrix(th: sp.Expr) -> sp.Matrix:
    """B(q) of eq. (1)."""
    return sp.Matrix([[sp.cos(th), 0], [sp.sin(th), 0], [0, 1]])


@dataclass(frozen=True)
class ControlTerms:
    e: sp.Matrix  # B^T grad V
    g2: sp.Expr  # g^2
    lv: sp.Expr  # L^T grad V


def control_terms(grad: sp.Matrix, th: sp.Expr) -> ControlTerms:
    e = b_matrix(th).T * grad
    lv = sp.sin(th) * grad[0] - sp.cos(th) * grad[1]
    return ControlTerms(e, e[0] ** 2 + e[1] ** 2, lv)


def gamma_scale(algorithm: str, nq: sp.Expr, g2: sp.Expr) -> sp.Expr:
    """gamma = scale * B^T grad V: eq. (9) for "new", eq. (31) for "reference"."""
    if algorithm == "new":
        return (nq + eps_e) / (g2 + eps_f)
    if algorithm == "reference":
        return sp.Integer(1)
    raise ValueError(f"unknown algorithm {algorithm!r}")


def h_of_g(g: sp.Expr) -> sp.Expr:
    """h(g) of eq. (10)."""
    return g**2 + eps_g * sp.sqrt(g)


def control(
    grad: sp.Matrix, th: sp.Expr, nq: sp.Expr, algorithm: str, b_times: sp.Expr | None = None
) -> sp.Matrix:
    """u of eq. (7): -(a I + b J) gamma. ``b_times`` replaces b (for eq. 15)."""
    t = control_terms(grad, th)
    g = sp.sqrt(t.g2)
    b = -b_bar * t.lv / h_of_g(g) if b_times is None else b_times
    gamma = gamma_scale(algorithm, nq, t.g2) * t.e
    jm = sp.Matrix([[0, 1], [-1, 0]])
    return -(a * sp.eye(2) + b * jm) * gamma


def field(grad: sp.Matrix, th: sp.Expr, nq: sp.Expr, algorithm: str) -> sp.Matrix:
    """The closed loop (14): q' = B(q) u."""
    return b_matrix(th) * control(grad, th, nq, algorithm)


def smoothed_field(grad: sp.Matrix, th: sp.Expr, nq: sp.Expr, algorithm: str) -> sp.Matrix:
    """Eq. (15): b replaced by tanh(h(g)/eps) b."""
    t = control_terms(grad, th)
    h = h_of_g(sp.sqrt(t.g2))
    tb = -b_bar * t.lv * sp.tanh(h / eps_s15) / h
    return b_matrix(th) * control(grad, th, nq, algorithm, b_times=tb)


def smoothed_field_frozen(grad: sp.Matrix, th: sp.Expr, nq: sp.Expr, algorithm: str) -> sp.Matrix:
    """Eq. (15) with phi(h) = tanh(h/eps)/h frozen at phi(0) = 1/eps (same A at q0)."""
    t = control_terms(grad, th)
    tb = -b_bar * t.lv / eps_s15
    return b_matrix(th) * control(grad, th, nq, algorithm, b_times=tb)


# -- linearisation for an abstract V ------------------------------------------------------

V = sp.Function("V")(x, y, theta)
#: Partial derivatives of V at q0 that survive in A (V_x = V_theta = V_xtheta = V_ytheta = 0).
V_y, V_xx, V_xy, V_yy, V_tt = sp.symbols("V_y V_xx V_xy V_yy V_thetatheta", real=True)
#: ||q0||.
n0 = sp.Symbol("n_0", nonnegative=True)


def _at_q0(expr: sp.Expr) -> sp.Expr:
    """Evaluate at q0 in H: theta = 0, V_x = V_theta = 0, and V_xtheta = V_ytheta = 0.

    The last two follow from V being even in theta (Sec. 3; checked for the concrete V).
    """
    d = sp.Derivative
    second = {
        d(V, (x, 2)): V_xx,
        d(V, x, y): V_xy,
        d(V, y, x): V_xy,
        d(V, (y, 2)): V_yy,
        d(V, (theta, 2)): V_tt,
        d(V, x, theta): 0,
        d(V, theta, x): 0,
        d(V, y, theta): 0,
        d(V, theta, y): 0,
    }
    first = {d(V, x): 0, d(V, theta): 0, d(V, y): V_y}
    expr = expr.subs(second).subs(first).subs(theta, 0)
    return sp.simplify(expr.subs(sp.sqrt(x**2 + y**2), n0))


@dataclass(frozen=True)
class Linearisation:
    algorithm: str
    A: sp.Matrix  # A(q0) in terms of V's partials at q0
    prefactor: sp.Expr  # the scalar that multiplies the bracket in eq. (22)
    M: sp.Matrix  # A = -prefactor * M
    charpoly: sp.Expr  # det(lambda I - A)
    eigenvalues: tuple[sp.Expr, ...]


LAM = sp.Symbol("lambda")


def linearise_abstract(algorithm: str) -> Linearisation:
    """A(q0) of the smoothed closed loop (15) for an abstract V, derived by SymPy."""
    grad = sp.Matrix([V.diff(x), V.diff(y), V.diff(theta)])
    nq = sp.sqrt(x**2 + y**2 + theta**2)
    f = smoothed_field_frozen(grad, theta, nq, algorithm)
    jac = f.jacobian([x, y, theta])
    a_mat = jac.applyfunc(_at_q0)
    # ||q|| at q0: with theta = 0 the norm is sqrt(x^2 + y^2).
    pref = sp.simplify(gamma_scale(algorithm, n0, 0))
    m = sp.simplify(-a_mat / pref)
    cp = sp.factor(sp.expand((LAM * sp.eye(3) - a_mat).det()))
    eig = tuple(sp.roots(sp.Poly(cp, LAM), multiple=True))
    return Linearisation(algorithm, a_mat, pref, m, cp, eig)


def b_tilde() -> sp.Expr:
    """The effective b at q0: tanh(h/eps) b -> (b_bar/eps) V_y (eq. 23, b read as b_bar)."""
    return b_bar / eps_s15 * V_y
