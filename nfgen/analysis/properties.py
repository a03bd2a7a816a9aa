"""Section 3's listed properties of V, checked on the paper world.

Symbolic where the property is algebraic (V = 1 where beta = 0), otherwise at random
free-space poses with the 50-digit reference, and with a concrete counterexample where a
property does not hold as stated.
"""

from __future__ import annotations

import mpmath
import sympy as sp

from nfgen.analysis.checks import Verdict, free_space_points
from nfgen.derive import nf
from nfgen.derive.reference import evaluate
from nfgen.derive.symbols import kappa
from nfgen.world import World, default_world

#: A pose of the paper world where d2V/dtheta2 < 0 (found by a scan; see the test).
THETA_COUNTEREXAMPLE = (0.3, 0.2, 2.0)


def _f(v) -> float:
    return float(v)


def check_positive(world: World, points: int = 60) -> Verdict:
    goal = evaluate(world, world.goal)
    vals = [evaluate(world, q).V for q in free_space_points(world, points, seed=11)]
    ok = goal.V == 0 and all(v > 0 for v in vals)
    return Verdict(
        "sec3_positive",
        "Sec. 3",
        "V > 0, and V = 0 <=> q = 0",
        ok,
        "true" if ok else "false",
        None,
        True,
        "tests/test_properties.py::test_v_positive_and_zero_at_goal",
        detail=f"V(goal) = {_f(goal.V)}, min V over {points} poses = {_f(min(vals)):.3g}",
    )


def check_bounded_by_boundary_value(world: World, points: int = 60) -> Verdict:
    c, b = sp.symbols("C beta", positive=True)
    at_boundary = sp.simplify(nf.navigation_function(c, 0 * b)) == 1
    vals = [evaluate(world, q).V for q in free_space_points(world, points, seed=12)]
    ok = at_boundary and all(v < 1 for v in vals)
    return Verdict(
        "sec3_vb",
        "Sec. 3",
        "V <= V_b, V_b = 1 the value on obstacle boundaries",
        ok,
        "true" if ok else "false",
        None,
        at_boundary,
        "tests/test_properties.py::test_v_at_most_one_and_one_on_boundaries",
        detail="beta = 0 gives V = C/C = 1 (symbolic); V < 1 in the open free space "
        f"(max over {points} poses {_f(max(vals)):.6g})",
    )


def check_theta_properties(world: World, points: int = 60) -> list[Verdict]:
    """dV/dtheta = 0 <=> theta = 0 => V_xtheta = V_ytheta = 0, and V_thetatheta > 0."""
    out = []
    pts = free_space_points(world, points, seed=13)
    nonzero_off_axis = all(evaluate(world, q).grad[2] != 0 for q in pts if q[2] != 0)
    on_axis = [evaluate(world, (q[0], q[1], 0.0)) for q in pts]
    zero_on_axis = all(r.grad[2] == 0 for r in on_axis)
    cross_zero = all(r.hessian[0][2] == 0 and r.hessian[1][2] == 0 for r in on_axis)
    # On an obstacle boundary V = 1 for every theta, so dV/dtheta = 0 there too.
    th = sp.Symbol("theta", real=True)
    cb = sp.Symbol("C_b", positive=True)
    v_boundary = nf.navigation_function(cb + th**2, 0)
    boundary_caveat = sp.simplify(sp.diff(v_boundary, th)) == 0
    ok = nonzero_off_axis and zero_on_axis and cross_zero
    out.append(
        Verdict(
            "sec3_theta",
            "Sec. 3",
            "dV/dtheta = 0 <=> theta = 0 => V_xtheta = V_ytheta = 0",
            ok,
            "true in the open free space" if ok else "false",
            None,
            boundary_caveat,
            "tests/test_properties.py::test_theta_derivative_vanishes_only_at_theta_zero",
            detail="fails on obstacle boundaries, where V = 1 for every theta (dV/dtheta = 0 with "
            "theta != 0)"
            if boundary_caveat
            else "",
        )
    )
    pos_on_axis = all(r.hessian[2][2] > 0 for r in on_axis)
    counter = evaluate(world, THETA_COUNTEREXAMPLE).hessian[2][2]
    general = counter > 0
    out.append(
        Verdict(
            "sec3_vtt",
            "Sec. 3",
            "d2V/dtheta2 > 0",
            general,
            "true at theta = 0 only"
            if pos_on_axis and not general
            else ("true" if general else "false"),
            None,
            pos_on_axis,
            "tests/test_properties.py::test_vthetatheta_positive_on_axis_not_everywhere",
            detail=f"> 0 at theta = 0 ({points} poses); at q = {list(THETA_COUNTEREXAMPLE)} "
            f"V_thetatheta = {_f(counter):.4g} < 0",
        )
    )
    return out


def check_morse_at_goal(world: World) -> Verdict:
    ref = evaluate(world, world.goal)
    h = mpmath.matrix([list(r) for r in ref.hessian])
    eig = sorted(_f(v) for v in mpmath.eigsy(h)[0])
    ok = all(v > 0 for v in eig)
    return Verdict(
        "sec3_morse",
        "Sec. 3",
        "V is Morse: H(V) nonsingular at the goal",
        ok,
        "true" if ok else "false",
        None,
        True,
        "tests/test_properties.py::test_morse_at_goal",
        detail=f"H(V)(goal) eigenvalues {[round(v, 6) for v in eig]} "
        f"(= 2 beta(goal)^(-1/kappa) each)",
    )


def property_checks(world: World | None = None) -> list[Verdict]:
    world = world or default_world()
    return [
        check_positive(world),
        check_bounded_by_boundary_value(world),
        *check_theta_properties(world),
        check_morse_at_goal(world),
    ]


__all__ = ["THETA_COUNTEREXAMPLE", "kappa", "property_checks"]
