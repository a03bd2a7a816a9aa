"""An independent ||grad V|| and (x, y) Hessian of V in the plane theta = g_theta, in
float64 from the factor terms of the certification (nfgen.analysis.critical.logform):
the detection regions' evaluator of shaped worlds until the generated C held the shapes,
kept as a test oracle for that C (tests/test_regions_shapes.py).

In that plane dV/dtheta = 0 and, with S = rho^(2 kappa) + c beta (rho^2 = |r - g|^2, c the
beta scale of issue #16), L = c beta S^(-1/kappa - 1) and G = F / beta (logform):

    grad V = (1/kappa) L G,    H_xy = (1/kappa) (L dG/dr + G grad(L)^T),
    grad(L) / L = grad(beta) / beta - (1 + 1/kappa) grad(S) / S,
    grad(S) / S = 2 kappa rho^(2 kappa - 2) (r - g) / S + (c beta / S) grad(beta) / beta,

evaluated with logarithms (beta is a product of N + 1 factors).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from nfgen.analysis.critical.logform import Factors, g_float
from nfgen.analysis.critical.system import _Geometry
from nfgen.world import World


def _log_c(world: World) -> float:
    if world.gains.beta_scale == 1.0:
        return 0.0
    from nfgen.beta_scale import log_beta_scale_of

    return float(log_beta_scale_of(world))


def plane_evaluator(world: World) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """poses (n x 3, theta ignored: the plane theta = g_theta) -> (codes, out) with out
    rows (||grad V||, H_xx, H_xy, H_yy) and code 0 in the open free space, 1 elsewhere
    (the layout of the generated C batch, nfgen/analysis/c/critical_batch.c)."""
    geo = _Geometry.of(world)
    factors = Factors.of(geo)
    k = geo.kappa
    log_c = _log_c(world)

    def run(poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x = np.ascontiguousarray(poses[:, 0], dtype=float)
        y = np.ascontiguousarray(poses[:, 1], dtype=float)
        out = np.zeros((x.size, 4))
        free = factors.free(x, y)
        codes = np.where(free, 0, 1).astype(np.intc)
        if not free.any():
            return codes, out
        xf, yf = x[free], y[free]
        q, qx, qy, *_ = factors.point_terms(xf, yf)
        with np.errstate(all="ignore"):
            log_beta = np.sum(np.log(np.abs(q)), axis=1) + float(np.sum(factors.logscale)) + log_c
            sx, sy = (qx / q).sum(axis=1), (qy / q).sum(axis=1)
            gx, gy, jxx, jxy, jyx, jyy = g_float(geo, factors, xf, yf)
            dx, dy = xf - geo.goal[0], yf - geo.goal[1]
            log_r2 = np.log(dx * dx + dy * dy)
            log_s = np.logaddexp(k * log_r2, log_beta)
            big_l = np.exp(log_beta - (1.0 / k + 1.0) * log_s)
            a = 2.0 * k * np.exp((k - 1.0) * log_r2 - log_s)  # 2 kappa rho^(2k-2) / S
            b = np.exp(log_beta - log_s)  # c beta / S
            lx = sx - (1.0 + 1.0 / k) * (a * dx + b * sx)  # grad(L) / L
            ly = sy - (1.0 + 1.0 / k) * (a * dy + b * sy)
            vx, vy = big_l * gx / k, big_l * gy / k
            hxx = big_l / k * (jxx + gx * lx)
            hxy = big_l / k * 0.5 * (jxy + gx * ly + jyx + gy * lx)
            hyy = big_l / k * (jyy + gy * ly)
        vals = np.column_stack([np.hypot(vx, vy), hxx, hxy, hyy])
        vals[~np.isfinite(vals)] = 0.0  # the goal itself: grad V = 0
        out[free] = vals
        return codes, out

    return run
