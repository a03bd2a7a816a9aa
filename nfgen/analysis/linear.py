"""Numeric linear analysis of the closed loop at an equilibrium q0 in H = {B^T grad V = 0}.

A(q0) comes from the *derived* symbolic matrix (:func:`nfgen.derive.closed_loop.
linearise_abstract`) with the world's partial derivatives of V plugged in (50-digit
reference). It is cross-checked against a central finite-difference Jacobian of the
smoothed closed loop (15) itself, and turned into a python-control state-space model
for poles, damping and time constants.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import control as ct
import mpmath
import numpy as np
import sympy as sp

from nfgen.derive import closed_loop as cl
from nfgen.derive.reference import evaluate
from nfgen.derive.symbols import a, b_bar, eps_e, eps_f, eps_g, theta
from nfgen.errors import ArgumentError
from nfgen.world import World, free_space_violation

#: Largest |B^T grad V| accepted as "q0 is in H".
EQUILIBRIUM_TOL = 1e-9


@dataclass
class LinearResult:
    algorithm: str
    q0: tuple[float, float, float]
    A: np.ndarray
    eigenvalues: np.ndarray
    prefactor: float
    epsilon: float
    partials: dict[str, float]
    residual: float  # |B^T grad V| at q0
    fd_A: np.ndarray | None = None
    fd_error: float | None = None
    poles: np.ndarray = field(default_factory=lambda: np.zeros(0))
    damping: np.ndarray = field(default_factory=lambda: np.zeros(0))
    natural_frequency: np.ndarray = field(default_factory=lambda: np.zeros(0))
    time_constants: list[float | None] = field(default_factory=list)

    def as_json(self) -> dict:
        def pairs(z: np.ndarray) -> list[list[float]]:
            return [[float(v.real), float(v.imag)] for v in z]

        return {
            "algorithm": self.algorithm,
            "q0": list(self.q0),
            "A": self.A.tolist(),
            "eigenvalues": pairs(self.eigenvalues),
            "prefactor": self.prefactor,
            "epsilon": self.epsilon,
            "partials": self.partials,
            "equilibrium_residual": self.residual,
            "finite_difference_A": None if self.fd_A is None else self.fd_A.tolist(),
            "finite_difference_error": self.fd_error,
            "poles": pairs(self.poles),
            "damping": [None if math.isnan(v) else float(v) for v in self.damping],
            "natural_frequency": [float(v) for v in self.natural_frequency],
            "time_constants": self.time_constants,
        }


@lru_cache(maxsize=2)
def _symbolic(algorithm: str):
    lin = cl.linearise_abstract(algorithm)
    syms = [cl.V_y, cl.V_xx, cl.V_xy, cl.V_yy, cl.V_tt, cl.n0, a, b_bar, eps_e, eps_f, cl.eps_s15]
    return (
        sp.lambdify(syms, lin.A, modules="mpmath"),
        sp.lambdify(syms, lin.prefactor, modules="mpmath"),
    )


@lru_cache(maxsize=2)
def _field_fn(algorithm: str):
    grad = sp.Matrix([cl.VX, cl.VY, cl.VT])
    f = cl.smoothed_field(grad, theta, cl.NQ, algorithm)
    syms = [cl.VX, cl.VY, cl.VT, theta, cl.NQ, a, b_bar, eps_e, eps_f, eps_g, cl.eps_s15]
    return sp.lambdify(syms, list(f), modules="mpmath")


def _gain_values(world: World) -> list[mpmath.mpf]:
    g = world.gains
    return [mpmath.mpf(v) for v in (g.a, g.b_bar, g.eps_e, g.eps_f)]


def smoothed_field_at(world: World, q, algorithm: str, epsilon: float) -> list[mpmath.mpf]:
    """The closed loop (15) at pose q (50-digit gradient from the reference)."""
    ref = evaluate(world, [float(v) for v in q])
    vx, vy, vt = ref.grad
    th = mpmath.mpf(q[2])
    e1 = mpmath.cos(th) * vx + mpmath.sin(th) * vy
    if e1 == 0 and vt == 0:
        return [mpmath.mpf(0)] * 3  # on H: gamma = 0, and tanh(h/eps) b stays bounded
    rel = [mpmath.mpf(q[k]) - mpmath.mpf(world.goal[k]) for k in range(3)]
    nq = mpmath.sqrt(sum(r * r for r in rel))
    g = world.gains
    args = [vx, vy, vt, th, nq, *(mpmath.mpf(v) for v in (g.a, g.b_bar, g.eps_e, g.eps_f, g.eps_g))]
    return list(_field_fn(algorithm)(*args, mpmath.mpf(epsilon)))


def linearize(
    world: World, q0, algorithm: str = "new", epsilon: float = 1e-3, fd_step: float = 1e-12
) -> LinearResult:
    """A(q0), its eigenvalues and prefactor; finite-difference check; python-control model.

    Raises
    ------
    ArgumentError
        If q0 is not an equilibrium (|B^T grad V| > EQUILIBRIUM_TOL).
    """
    q0 = tuple(float(v) for v in q0)
    why = len(q0) == 3 and free_space_violation(world, q0)
    if why:  # named q0 here, not the reference's "pose"
        raise ArgumentError("q0", f"pose {list(q0)} is {why}", "choose a pose in the free space")
    with mpmath.workdps(50):
        ref = evaluate(world, q0)
        th = mpmath.mpf(q0[2])
        e1 = mpmath.cos(th) * ref.grad[0] + mpmath.sin(th) * ref.grad[1]
        residual = float(mpmath.sqrt(e1**2 + ref.grad[2] ** 2))
        if residual > EQUILIBRIUM_TOL:
            raise ArgumentError(
                "q0",
                f"pose {list(q0)} is not an equilibrium: |B^T grad V| = {residual:.3g}",
                "use the goal, a critical point from 'nfgen critical-points', or a point with "
                "theta = goal theta where dV/dx = 0",
            )
        if abs(q0[2] - world.goal[2]) > 1e-12:
            raise ArgumentError(
                "q0",
                f"theta = {q0[2]} differs from the goal's",
                "equilibria in H have theta equal to the goal's theta",
            )
        h = ref.hessian
        # The derivation works in the goal frame with theta measured from the goal heading;
        # rotate the world-frame partials into that frame (identity when g_theta = 0).
        c, s = mpmath.cos(th), mpmath.sin(th)
        rot = mpmath.matrix([[c, s, 0], [-s, c, 0], [0, 0, 1]])
        hm = rot * mpmath.matrix([list(r) for r in h]) * rot.T
        gv = rot * mpmath.matrix(list(ref.grad))
        partials = {
            "V_y": gv[1],
            "V_xx": hm[0, 0],
            "V_xy": hm[0, 1],
            "V_yy": hm[1, 1],
            "V_thetatheta": hm[2, 2],
        }
        n0 = mpmath.sqrt(sum((mpmath.mpf(q0[k]) - world.goal[k]) ** 2 for k in range(3)))
        a_fn, pref_fn = _symbolic(algorithm)
        args = [*partials.values(), n0, *_gain_values(world), mpmath.mpf(epsilon)]
        # A is derived in the goal frame; the finite differences, and users, work in the
        # world frame: A_world = R^T A_goal R (identity when g_theta = 0).
        r_np = np.array(rot.tolist(), dtype=float)
        amat = r_np.T @ np.array(a_fn(*args).tolist(), dtype=float) @ r_np
        pref = float(pref_fn(*args))
        fd = None
        fd_err = None
        if fd_step:
            cols = []
            for k in range(3):
                qp, qm = list(q0), list(q0)
                qp[k] += fd_step
                qm[k] -= fd_step
                fp = smoothed_field_at(world, qp, algorithm, epsilon)
                fm = smoothed_field_at(world, qm, algorithm, epsilon)
                step = mpmath.mpf(qp[k]) - mpmath.mpf(qm[k])
                cols.append([(p - m) / step for p, m in zip(fp, fm, strict=True)])
            fd = np.array(cols, dtype=float).T
            fd_err = float(np.abs(fd - amat).max() / max(np.abs(amat).max(), 1e-300))
    eig = np.linalg.eigvals(amat)
    eig = eig[np.lexsort((eig.imag, eig.real))]
    sys = ct.ss(amat, np.zeros((3, 1)), np.eye(3), np.zeros((3, 1)))
    with np.errstate(divide="ignore", invalid="ignore"):
        wn, zeta, poles = ct.damp(sys, doprint=False)
    order = np.lexsort((np.imag(poles), np.real(poles)))  # as eig: the JSON lists align
    wn, zeta, poles = np.asarray(wn)[order], np.asarray(zeta)[order], np.asarray(poles)[order]
    # one per eigenvalue, in the eigenvalues' order (ct.damp orders its poles otherwise)
    taus = [None if z.real >= -1e-12 else float(-1.0 / z.real) for z in eig]
    return LinearResult(
        algorithm=algorithm,
        q0=q0,
        A=amat,
        eigenvalues=eig,
        prefactor=pref,
        epsilon=epsilon,
        partials={k: float(v) for k, v in partials.items()},
        residual=residual,
        fd_A=fd,
        fd_error=fd_err,
        poles=np.asarray(poles),
        damping=np.asarray(zeta, dtype=float),
        natural_frequency=np.asarray(wn, dtype=float),
        time_constants=taus,
    )


__all__ = ["EQUILIBRIUM_TOL", "LinearResult", "linearize", "smoothed_field_at"]
