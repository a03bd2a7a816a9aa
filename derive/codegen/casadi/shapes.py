"""CasADi eval for worlds with shaped obstacles or a box workspace (issue #11).

The same blocks as the C code (factor blocks per kind from nfgen.derive.stable_shapes, the
fold and head with f_xy), unrolled over the world's obstacles in file order as
:func:`emit.build_eval` unrolls circles: the nearest factor is always kept apart and its
value recomputed with error-free transformations (the C helpers nf_circle, nf_box_value
and nf_poly_value). Inputs: pose, goal, workspace (cx, cy, rho_0 or cx, cy, c, s, a, b),
obstacles (every obstacle's numbers in file order, symbols.runtime_values: a polynomial
as its centre and centred coefficients) and gains.
"""

from __future__ import annotations

import math

import casadi as ca
import sympy as sp

from nfgen.derive import stable
from nfgen.derive.codegen.blocks import derived_blocks, full_blocks, shape_blocks
from nfgen.derive.codegen.casadi.assemble import head_outputs, run_block
from nfgen.derive.codegen.casadi.translate import _opaque, _two_sum, accurate_circle
from nfgen.derive.codegen.precision import CIRCLE, RENORM_BLOCK
from nfgen.derive.nf import monomials
from nfgen.derive.symbols import (
    GAINS,
    GOAL,
    OBSTACLE,
    SHAPE,
    WORKSPACE,
    WORKSPACE_BOX,
    ParamLayout,
    key_degree,
    log_beta_scale,
    polynomial_parameters,
    runtime_values,
    theta,
    x,
    y,
)

SPLIT = CIRCLE["double"]["splitter"]


def _two_prod(a, b):
    ca_, cb_ = _opaque(SPLIT * a), _opaque(SPLIT * b)
    ah, bh = _opaque(ca_ - (ca_ - a)), _opaque(cb_ - (cb_ - b))
    al, bl = a - ah, b - bh
    p = _opaque(a * b)
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


def _dw_mul(ah, al, bh, bl):
    p, e = _two_prod(ah, bh)
    e = e + ah * bl + al * bh
    h = _opaque(p + e)
    return h, e - (h - p)


def _rot(c, s, exh, exl, eyh, eyl):
    p1, e1 = _two_prod(c, exh)
    p2, e2 = _two_prod(s, eyh)
    t, te = _two_sum(p1, p2)
    lo = ((te + e1) + e2) + (c * exl + s * eyl)
    h = _opaque(t + lo)
    return h, lo - (h - t)


def _dw_div(hi, lo, d):
    h = _opaque(hi / d)
    p, e = _two_prod(h, d)
    return h, (((hi - p) - e) + lo) / d


def accurate_box(px, py, q, p: int):
    """a b (t - 1) as the C helper nf_box_value computes it (double-words)."""
    exh, exl = _two_sum(px, -q[0])
    eyh, eyl = _two_sum(py, -q[1])
    dxh, dxl = _rot(q[2], q[3], exh, exl, eyh, eyl)
    dyh, dyl = _rot(q[2], -q[3], eyh, eyl, exh, exl)
    uh, ul = _dw_div(dxh, dxl, q[4])
    vh, vl = _dw_div(dyh, dyl, q[5])
    wh, wl = _dw_mul(uh, ul, uh, ul)
    zh, zl = _dw_mul(vh, vl, vh, vl)
    uph, upl, vph, vpl = wh, wl, zh, zl
    for _ in range(1, p):
        uph, upl = _dw_mul(uph, upl, wh, wl)
        vph, vpl = _dw_mul(vph, vpl, zh, zl)
    t, te = _two_sum(uph, vph)
    sh, sl = _two_sum(t, -1.0)
    k = sh + ((sl + te) + (upl + vpl))
    tau = 1.0 if p == 1 else (1.0 + k) ** (1.0 / p)
    total, pw = 0.0, 1.0
    for _ in range(p):
        total, pw = total + pw, pw * tau
    return q[4] * q[5] * (k / total)


def _offset_powers(px, py, q, degree: int):
    """Double-word powers 0..degree of the exact offsets (TwoSum) d = (px, py) - (q0, q1)."""
    ex, ey = _two_sum(px, -q[0]), _two_sum(py, -q[1])
    xs, ys = [(ca.SX(1.0), ca.SX(0.0))], [(ca.SX(1.0), ca.SX(0.0))]
    for _ in range(degree):
        xs.append(_dw_mul(*xs[-1], *ex))
        ys.append(_dw_mul(*ys[-1], *ey))
    return xs, ys


def accurate_poly(px, py, q, degree: int):
    """sum c'_ij d_x^i d_y^j with double-words, q = (centre, c'), as nf_poly_value."""
    xs, ys = _offset_powers(px, py, q, degree)
    sh, sl = ca.SX(0.0), ca.SX(0.0)
    for c, (i, j) in zip(q[2:], monomials(degree), strict=True):
        ph, pl = _dw_mul(*xs[i], *ys[j])
        th, tl = _dw_mul(ph, pl, c, 0.0)
        sh, e = _two_sum(sh, th)
        sl = sl + e + tl
    return sh + sl


def accurate_poly_all(px, py, q, degree: int) -> list:
    """f and its five derivatives with double-words, as the C helper nf_poly_dw."""
    xs, ys = _offset_powers(px, py, q, degree)
    acc = [(ca.SX(0.0), ca.SX(0.0)) for _ in range(6)]
    for c, (i, j) in zip(q[2:], monomials(degree), strict=True):
        slots = ((i, j, 1), (i - 1, j, i), (i, j - 1, j), (i - 2, j, i * (i - 1)))
        slots += ((i - 1, j - 1, i * j), (i, j - 2, j * (j - 1)))
        for k, (a, b, m) in enumerate(slots):
            if m == 0:
                continue
            ph, pl = _dw_mul(*xs[a], *ys[b])
            th, tl = _dw_mul(ph, pl, c, 0.0)
            ph, pl = _dw_mul(th, tl, float(m), 0.0)
            sh, e = _two_sum(acc[k][0], ph)
            acc[k] = (sh, acc[k][1] + e + pl)
    return [h + lo for h, lo in acc]


def build_eval_shaped(lay: ParamLayout) -> tuple[list[ca.SX], list[ca.SX]]:
    """SX inputs and outputs of eval for a shaped layout (module docstring)."""
    n_ws = 3 if lay.workspace == "circle" else 6
    sizes = [3 if k == "circle" else len(_syms(k)) for k in lay.obstacle_kinds]
    pose, goal = ca.SX.sym("pose", 3), ca.SX.sym("goal", 3)
    ws, obs = ca.SX.sym("workspace", n_ws), ca.SX.sym("obstacles", sum(sizes))
    gains = ca.SX.sym("gains", len(GAINS) + 1)
    base: dict[sp.Symbol, ca.SX] = {x: pose[0], y: pose[1], theta: pose[2]}
    base |= {s: goal[i] for i, s in enumerate(GOAL)}
    base |= {s: gains[i] for i, s in enumerate(GAINS)}
    base[log_beta_scale] = gains[len(GAINS)]
    circle_blocks, full = derived_blocks(), full_blocks()
    keys = tuple(sorted({k for k in lay.obstacle_kinds if k != "circle"}))
    sblocks = shape_blocks(keys, lay.workspace)
    names = (*stable.FACTOR_NAMES, "den")
    c = CIRCLE["double"]

    def accurate(kind: str, q: list) -> ca.SX:
        if kind == "circle":
            return accurate_circle(
                pose[0], q[0], pose[1], q[1], q[2], c["splitter"], 2.0 ** -c["shift"]
            )
        if kind == "ws_circle":
            return -accurate_circle(
                pose[0], q[0], pose[1], q[1], q[2], c["splitter"], 2.0 ** -c["shift"]
            )
        if kind == "ws_box":
            return -accurate_box(pose[0], pose[1], q, key_degree(lay.workspace))
        if kind.startswith("polynomial"):
            return accurate_poly(pose[0], pose[1], q, key_degree(kind))
        return accurate_box(pose[0], pose[1], q, key_degree(kind))

    factors = []  # (values, accurate value)
    if lay.workspace == "circle":
        out = run_block(
            circle_blocks["workspace"],
            base | dict(zip(WORKSPACE, [ws[i] for i in range(3)], strict=True)),
        )
        factors.append((out, accurate("ws_circle", [ws[i] for i in range(3)])))
    else:
        q = [ws[i] for i in range(6)]
        out = run_block(sblocks["workspace_box"], base | dict(zip(WORKSPACE_BOX, q, strict=True)))
        factors.append((out, accurate("ws_box", q)))
    at = 0
    for kind, size in zip(lay.obstacle_kinds, sizes, strict=True):
        q = [obs[at + k] for k in range(size)]
        at += size
        if kind == "circle":
            out = run_block(circle_blocks["obstacle"], base | dict(zip(OBSTACLE, q, strict=True)))
        else:
            out = run_block(sblocks[kind], base | dict(zip(_syms(kind), q, strict=True)))
            if kind.startswith("polynomial"):  # ill-conditioned sums: as C's NF_POLY_COND
                dw = accurate_poly_all(pose[0], pose[1], q, key_degree(kind))
                bad = out["den"] > 2.0**20 * ca.fabs(out["f"])
                for k, n in enumerate(stable.FACTOR_NAMES):
                    out[n] = ca.if_else(bad, dw[k], out[n])
        factors.append((out, accurate(kind, q)))

    near = [factors[0][0][k] for k in names] + [factors[0][1]]
    sums = [ca.SX(0)] * len(stable.SUM_NAMES)
    prod, e_total = ca.SX(1), ca.SX(0)
    for i, (out, acc) in enumerate(factors[1:]):
        cand = [out[k] for k in names] + [acc]
        nearer = cand[0] * near[6] < near[0] * cand[6]
        fold = [ca.if_else(nearer, a, b) for a, b in zip(near, cand, strict=True)]
        fold_env = base | dict(zip(stable.FACTOR, fold[:6], strict=True))
        contrib = run_block(full["fold_full"], fold_env)
        sums = [s + contrib[k] for s, k in zip(sums, stable.SUM_NAMES, strict=True)]
        prod = prod * fold[0]
        near = [ca.if_else(nearer, b, a) for a, b in zip(near, cand, strict=True)]
        if (i + 1) % RENORM_BLOCK["double"] == 0 or i == len(factors) - 2:
            ok = ca.logic_and(prod > 0, prod <= 1.7976931348623157e308)
            e = ca.if_else(ok, ca.floor(ca.log(ca.if_else(ok, prod, 1.0)) / math.log(2.0)), 0.0)
            prod, e_total = prod * 2.0 ** (-e), e_total + e
    near[0] = near[7]
    outputs = head_outputs(
        circle_blocks["goal"], full["head_full"], base, sums, near, prod, e_total
    )
    return [pose, goal, ws, obs, gains], outputs


def _syms(kind: str) -> tuple[sp.Symbol, ...]:
    return polynomial_parameters(key_degree(kind)) if kind.startswith("polynomial") else SHAPE


def shaped_inputs(world, lay: ParamLayout) -> list[ca.DM]:
    """The world's numbers as DM values of inputs 2..5 (goal, workspace, obstacles, gains):
    those of ``lay.values`` but each polynomial as its centre and centred coefficients
    (symbols.runtime_values), as the C params hold them."""
    vals = lay.values(world)
    obs = [v for o in world.obstacles for v in runtime_values(o)]
    n_ws = 3 if lay.workspace == "circle" else 6
    g = len(GAINS) + 1
    return [
        ca.DM(list(vals[:3])),
        ca.DM(list(vals[3 : 3 + n_ws])),
        ca.DM(obs),
        ca.DM(list(vals[len(vals) - g :])),
    ]
