"""The reference form of V, grad V and H(V) for a world with N obstacles.

This is the form every backend is checked against. It follows eq. (4) literally and
exploits the product structure of beta (eqs. 6, 13, 26) in the logarithmic-derivative
form

    grad beta = beta * S,         S = sum_i grad beta_i / beta_i
    H(beta)   = beta * (T + S S^T),
    T = sum_i (H beta_i / beta_i - grad beta_i grad beta_i^T / beta_i^2)

which is exact wherever every beta_i != 0 (the open free space) and linear in N. grad V
and H(V) follow from the chain rule on V(C, beta), whose partial derivatives SymPy
takes from eq. (4). Nothing here is tuned for floating point: it is meant to be
evaluated at high precision (mpmath), where the cancellation near obstacle boundaries
costs digits that 50-digit arithmetic can spare. Generated code uses the stable form of
:mod:`nfgen.derive.stable` instead.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import mpmath
import sympy as sp

from nfgen.beta_scale import log_beta_scale_of
from nfgen.derive import nf
from nfgen.derive.program import Program
from nfgen.derive.symbols import (
    POSE,
    WORKSPACE,
    WORKSPACE_BOX,
    ParamLayout,
    kappa,
    key_degree,
    log_beta_scale,
    shape_symbols,
    x,
    y,
)
from nfgen.errors import ArgumentError
from nfgen.world import (
    World,
    free_space_violation,
)

# Scalar stand-ins for the chain rule on V(C, beta).
_C, _B = sp.symbols("C beta", positive=True)


def _v_partials() -> dict[str, sp.Expr]:
    """V(C, beta) of eq. (4) and its partial derivatives, in a form regular at C = 0.

    SymPy's own derivatives carry C^kappa / C, which is 0/0 at the goal; these are the
    same functions with the powers of C combined (for kappa >= 1 every exponent of C is
    >= 0). :func:`partials_residual` proves them equal to SymPy's differentiation.
    """
    c, b, k = _C, _B, kappa
    d = c**k + b
    return {
        "V": c * d ** (-1 / k),
        "V_C": d ** (-1 / k) - c**k * d ** (-1 / k - 1),
        "V_B": -(c / k) * d ** (-1 / k - 1),
        "V_CC": -(k + 1) * c ** (k - 1) * b * d ** (-1 / k - 2),
        "V_CB": -(1 / k) * d ** (-1 / k - 1) + (1 + 1 / k) * c**k * d ** (-1 / k - 2),
        "V_BB": (c / k) * (1 / k + 1) * d ** (-1 / k - 2),
    }


def partials_residual() -> dict[str, sp.Expr]:
    """Regular partials minus SymPy's differentiation of eq. (4): all zero."""
    v = nf.navigation_function(_C, _B)
    sympy_form = {
        "V": v,
        "V_C": sp.diff(v, _C),
        "V_B": sp.diff(v, _B),
        "V_CC": sp.diff(v, _C, 2),
        "V_CB": sp.diff(v, _C, _B),
        "V_BB": sp.diff(v, _B, 2),
    }
    ours = _v_partials()
    return {k: sp.simplify(sp.powsimp(ours[k] - sympy_form[k], force=True)) for k in ours}


def factor_functions(layout: ParamLayout) -> list[sp.Expr]:
    """beta_0 .. beta_n of a layout, eqs. (2)-(3) and SHAPES.md section 2, from nf.py."""
    if layout.workspace == "circle":
        funcs = [nf.workspace_function(*WORKSPACE)]
    else:
        funcs = [nf.box_workspace_function(*WORKSPACE_BOX, key_degree(layout.workspace))]
    for i, key in enumerate(layout.obstacle_kinds, start=1):
        syms = shape_symbols(i, key)
        if key == "circle":
            funcs.append(nf.obstacle_function(*syms))
        elif key.startswith("polynomial"):
            funcs.append(nf.polynomial_function(syms, key_degree(key)))
        else:
            funcs.append(nf.box_function(*syms, key_degree(key)))
    return funcs


#: Below this, the superellipse sum s = u^(2p) + v^(2p) of a box is raised to it in the
#: negative powers of its derivatives (0/0 at the centre for p >= 2). It changes nothing
#: but the exact centre and poses within a * 1e-4000^(1/2p) of it, where the derivatives
#: it gives differ from the true ones by less than 1e-250 (first) and, for the second,
#: which have no limit at the centre, pick one bounded value.
_S_FLOOR = sp.Float("1e-4000", 60)


def _guard_centre(expr: sp.Expr) -> sp.Expr:
    """``expr`` with every negative power of a box's superellipse sum taken of
    max(sum, _S_FLOOR): finite at a box's centre (the box workspace's is free space)."""

    def is_sum_power(t: sp.Expr) -> bool:
        return t.is_Pow and t.base.is_Add and t.exp.is_negative

    return expr.replace(is_sum_power, lambda t: sp.Max(t.base, _S_FLOOR) ** t.exp)


def reference_program(n: int | ParamLayout) -> Program:
    """The reference straight-line program for ``n`` circles (or a shaped layout).

    Outputs: ``V``, ``grad_0..2`` and ``hess_ij`` for ``0 <= i, j <= 2``; also
    ``beta_0..beta_n``, one of which is negative exactly where the pose is outside the
    free space.
    """
    layout = n if isinstance(n, ParamLayout) else ParamLayout(n)
    prog = Program(inputs=POSE + layout.symbols)

    # Attraction C, eq. (5), and its derivatives by SymPy.
    c_expr = nf.attraction()
    c = prog.let("C", c_expr)
    dc = [prog.let(f"C_{v}", sp.diff(c_expr, v)) for v in POSE]
    hc = [[None] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(i, 3):
            hc[i][j] = hc[j][i] = prog.let(
                f"C_{POSE[i]}{POSE[j]}", sp.diff(c_expr, POSE[i], POSE[j])
            )

    # Obstacle functions beta_0 .. beta_n, eqs. (2)-(3); derivatives by SymPy.
    funcs = factor_functions(layout)
    betas, s_terms, t_terms = [], {"x": [], "y": []}, {"xx": [], "xy": [], "yy": []}
    for i, f in enumerate(funcs):
        b = prog.let(f"beta_{i}", f)
        betas.append(b)
        fx, fy = sp.diff(f, x), sp.diff(f, y)
        fxx, fxy, fyy = sp.diff(f, x, x), sp.diff(f, x, y), sp.diff(f, y, y)
        # Only boxes of exponent >= 2 have negative powers of a sum (of u^2p + v^2p).
        fx, fy, fxx, fxy, fyy = (_guard_centre(e) for e in (fx, fy, fxx, fxy, fyy))
        s_terms["x"].append(fx / b)
        s_terms["y"].append(fy / b)
        t_terms["xx"].append(fxx / b - fx**2 / b**2)
        t_terms["xy"].append(fxy / b - fx * fy / b**2)
        t_terms["yy"].append(fyy / b - fy**2 / b**2)
    # c beta (issue #16): eq. (4) with beta scaled by the constant c = exp(lambda_beta).
    beta = prog.let("beta", sp.exp(log_beta_scale) * sp.Mul(*betas))
    sx = prog.let("S_x", sp.Add(*s_terms["x"]))
    sy = prog.let("S_y", sp.Add(*s_terms["y"]))
    txx = prog.let("T_xx", sp.Add(*t_terms["xx"]))
    txy = prog.let("T_xy", sp.Add(*t_terms["xy"]))
    tyy = prog.let("T_yy", sp.Add(*t_terms["yy"]))
    db = [beta * sx, beta * sy, sp.Integer(0)]
    hb = sp.Matrix(
        [
            [beta * (txx + sx * sx), beta * (txy + sx * sy), 0],
            [beta * (txy + sx * sy), beta * (tyy + sy * sy), 0],
            [0, 0, 0],
        ]
    )

    parts = _v_partials()
    subs = {_C: c, _B: beta}
    pv = {k: prog.let(k, e.xreplace(subs)) for k, e in parts.items()}
    prog.outputs["V"] = pv["V"]
    for i in range(3):
        prog.outputs[f"grad_{i}"] = pv["V_C"] * dc[i] + pv["V_B"] * db[i]
    for i in range(3):
        for j in range(3):
            prog.outputs[f"hess_{i}{j}"] = (
                pv["V_C"] * hc[i][j]
                + pv["V_B"] * hb[i, j]
                + pv["V_CC"] * dc[i] * dc[j]
                + pv["V_CB"] * (dc[i] * db[j] + db[i] * dc[j])
                + pv["V_BB"] * db[i] * db[j]
            )
    for i, b in enumerate(betas):
        prog.outputs[f"beta_{i}"] = b
    return prog


OUTPUT_NAMES = (
    "V",
    *(f"grad_{i}" for i in range(3)),
    *(f"hess_{i}{j}" for i in range(3) for j in range(3)),
)


def reference_expressions(n: int | ParamLayout) -> dict[str, sp.Expr]:
    """V, grad V and H(V) as plain SymPy expressions of pose and parameters (``n`` circles
    or a shaped layout)."""
    return reference_program(n).expanded(OUTPUT_NAMES)


@dataclass(frozen=True)
class ReferenceValue:
    """V, grad V (3) and H(V) (3x3) at a pose, as mpmath numbers."""

    pose: tuple[float, float, float]
    V: mpmath.mpf
    grad: tuple[mpmath.mpf, ...]
    hessian: tuple[tuple[mpmath.mpf, ...], ...]
    dps: int


@lru_cache(maxsize=16)
def _compiled(layout: ParamLayout):
    prog = reference_program(layout)
    betas = tuple(f"beta_{i}" for i in range(layout.n + 1))
    return prog.mpmath_function((*OUTPUT_NAMES, *betas)), prog


def _factor_sizes(world: World, x_: float, y_: float) -> list[tuple[float, float]]:
    """|beta_i| and its normaliser (the size of the terms that cancel in it) per factor."""
    from nfgen.world import shapes

    out = []
    for sh in (world.workspace, *world.obstacles):
        if sh.kind == "circle":
            rr = sh.rho if hasattr(sh, "rho") else sh.radius
            d2 = (x_ - sh.center[0]) ** 2 + (y_ - sh.center[1]) ** 2
            out.append((abs(d2 - rr * rr), d2 + rr * rr))
            continue
        f = shapes.workspace_beta if sh is world.workspace else shapes.obstacle_beta
        b = abs(float(f(sh, x_, y_)))
        if sh.kind == "polynomial":
            den = sum(abs(c * x_**i * y_**j) for i, j, c in sh.terms)
        else:
            den = b + 2.0 * sh.axes[0] * sh.axes[1]
        out.append((b, max(den, 1e-300)))
    return out


def working_digits(world: World, pose: Sequence[float], dps: int) -> int:
    """Digits to work with so that ``dps`` digits survive the reference form's cancellation.

    Two places cancel: grad V = V_C grad C + ..., with V_C = D^(-1/k) q and q = beta/D
    (digits lost: log10 of C^kappa/beta where V is near 1), and the 1/beta_i^2 terms of
    H(beta) near a boundary (twice log10 of (d_i^2 + rho_i^2)/|beta_i|).
    """
    x_, y_, th = (float(v) for v in pose)
    gx_, gy_, gth = world.goal
    r2 = (x_ - gx_) ** 2 + (y_ - gy_) ** 2
    c = r2 + (th - gth) ** 2 * world.gains.k_w / (world.gains.k_w + r2)
    log_beta, near = 0.0, 0.0
    for b, den in _factor_sizes(world, x_, y_):
        tiny = max(b, 1e-300 * den)
        log_beta += math.log10(tiny)
        near = max(near, math.log10(den / tiny))
    log_beta += log_beta_scale_of(world) / math.log(10.0)
    lost_q = max(0.0, world.gains.kappa * math.log10(c) - log_beta) if c > 0 else 0.0
    return dps + math.ceil(lost_q) + 2 * math.ceil(near) + 10


def evaluate(world: World, pose: Sequence[float], dps: int = 50) -> ReferenceValue:
    """Evaluate the reference form at ``pose``, accurate to about ``dps`` decimal digits.

    The working precision is raised above ``dps`` by the cancellation the form suffers at
    this pose (:func:`working_digits`).

    Raises
    ------
    ArgumentError
        If the pose is not finite, not in the free space, or exactly on a boundary
        (where the logarithmic-derivative form is 0/0; V = 1 there).
    """
    if len(pose) != 3 or not all(math.isfinite(float(v)) for v in pose):
        raise ArgumentError(
            "pose", f"pose {list(pose)} is not three finite numbers", "give X,Y,THETA"
        )
    why = free_space_violation(world, pose)
    if why:
        raise ArgumentError(
            "pose", f"pose {list(pose)} is {why}", "choose a pose in the free space"
        )
    layout = ParamLayout.of(world)
    fn, _ = _compiled(layout)
    args = [*pose, *layout.values(world)]
    with mpmath.workdps(working_digits(world, pose, dps)):
        try:
            vals = fn(*(mpmath.mpf(float(v)) for v in args))
        except ZeroDivisionError:
            raise ArgumentError(
                "pose",
                f"pose {list(pose)} lies exactly on an obstacle or workspace boundary, where the "
                "reference form is 0/0 (V = 1 there)",
                "evaluate at a pose in the open free space, or use --backend c",
            ) from None
        if (
            min(vals[len(OUTPUT_NAMES) :]) < 0
        ):  # float test above and exact test disagree only at a hair's width
            raise ArgumentError("pose", f"pose {list(pose)} is outside the free space", "move it")
        out = vals
        hess = tuple(tuple(+out[4 + 3 * i + j] for j in range(3)) for i in range(3))
        return ReferenceValue(
            pose=tuple(float(v) for v in pose),
            V=+out[0],
            grad=tuple(+v for v in out[1:4]),
            hessian=hess,
            dps=dps,
        )
