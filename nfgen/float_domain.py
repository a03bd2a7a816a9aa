"""Where generated code may refuse a world: the range domain of docs/numerics.md.

Generated ``eval`` never returns wrong values with status OK: where an intermediate
leaves the normal range of its precision it returns ``ERR_NONFINITE`` (issue #17). For
worlds inside the domain below that never happens at a pose of the free space (with
|theta - theta_goal| <= 1e6 rad). :func:`domain_warnings` tells, from the world alone,
whether a world can leave it, so that the user learns it at validation time (a warning,
not a refusal: the code is still safe, and other precisions or poses may be fine).

The three ways out, per precision (smallest normal number TINY; factors f_i of beta;
a factor is "near" below 2^-s (|r - c|^2 + rho^2), s = NEAR_SHIFT):

1. **W = D^(-1/kappa) underflows**, D = C^kappa + c beta (c = beta_scale): where
   log(c beta) > kappa ln(1/TINY). V = C W < 4e8 TINY there. Checked with the largest beta
   over the workspace, beta_max = rho_0^2 prod_i ((|c_i - c_0| + rho_0)^2 - rho_i^2).
2. **The product of factors underflows** within a block of B + 1 factors (B obstacles per
   renormalisation, plus the workspace in the first block): every factor but the
   nearest is >= 2^-s rho_min^2, so (2^-s rho_min^2)^(B+1) >= TINY suffices.
3. **Two boundaries close together**: a pose near both folds the second one's factor,
   >= g rho_min for a gap g between the circles, into the product:
   g rho_min (2^-s rho_min^2)^B >= TINY suffices.

Shapes (issue #11): rule 1 uses an upper bound of each |beta_i| over the workspace's
circumscribed disc (:func:`_log_factor_max`); rules 2 and 3 use a size per obstacle (the
smallest half-axis of an ellipse or box, the bound of a polynomial, the smallest half-size
of a box workspace) and gaps between bounding circles: approximate for shapes other than
circles (an estimate of the same form, not a proof), as the warnings are advice, not a
refusal. Polynomials add rule 4, an accuracy rule, not a range one: a polynomial whose
condition number about its centre (:func:`poly_condition`) exceeds POLY_CONDITION_MAX of a
precision loses that precision's accuracy target.

The constants repeat those of :mod:`nfgen.derive.codegen.precision` (this module is in the
model layer and may not import the code generator); a test checks that they agree.
"""

from __future__ import annotations

import math

from nfgen.beta_scale import log_beta_scale_of
from nfgen.world import Obstacle, Polynomial, Workspace, World
from nfgen.world.model import Shape
from nfgen.world.shapes import bounding_circle, obstacle_beta, workspace_beta

#: Float's unit roundoff, and the float accuracy target of grad V (docs/numerics.md).
_FLOAT_EPS, _FLOAT_TARGET = 2.0**-24, 1.0e-4

#: Smallest normal number per precision.
TINY = {"double": 2.0**-1022, "float": 2.0**-126}
#: Obstacles per renormalisation of the product (precision.RENORM_BLOCK).
RENORM_BLOCK = {"double": 32, "float": 3}
#: A factor is near its boundary below 2^-shift (|r - c|^2 + rho^2) (precision.NEAR_SHIFT).
NEAR_SHIFT = {"double": 13, "float": 6}


def _poly_abs_max(o: Polynomial, world: World) -> float:
    """sum |c_ij| X^i Y^j, X, Y the largest |x|, |y| on the workspace's circumscribed disc."""
    ws = world.workspace
    mx, my = abs(ws.center[0]) + ws.radius, abs(ws.center[1]) + ws.radius
    return sum(abs(c) * mx**i * my**j for i, j, c in o.terms)


def _log_factor_max(o: Shape, world: World) -> float:
    """log of an upper bound of |beta_i| on the workspace's circumscribed disc."""
    ws = world.workspace
    far = math.hypot(o.center[0] - ws.center[0], o.center[1] - ws.center[1]) + ws.radius
    if isinstance(o, Obstacle):
        return math.log(far * far - o.rho * o.rho)
    if isinstance(o, Polynomial):
        return math.log(_poly_abs_max(o, world))
    # a b (s^(1/p) - 1) <= a b (u^2 + v^2) <= far^2 max(a, b) / min(a, b) (p-norm <= 1-norm)
    a, b = o.axes
    return math.log(far * far * max(a, b) / min(a, b))


def _size(o: Shape) -> float:
    """The length scale of rules 2 and 3 (the radius for a circle)."""
    if isinstance(o, Obstacle):
        return o.rho
    if isinstance(o, Polynomial):
        return o.bound
    return min(o.axes)


def log_beta_max(world: World) -> float:
    """log of an upper bound of beta over the workspace (each factor at its largest)."""
    ws = world.workspace
    out = (
        2.0 * math.log(ws.radius)
        if isinstance(ws, Workspace)
        else math.log(ws.half_size[0] * ws.half_size[1])
    )
    return out + sum(_log_factor_max(o, world) for o in world.obstacles)


def log_beta_goal(world: World) -> float:
    """log beta at the goal (a positive number in a valid world)."""
    gx, gy, _ = world.goal
    ws = world.workspace
    out = math.log(float(workspace_beta(ws, gx, gy)))
    for o in world.obstacles:
        out += math.log(float(obstacle_beta(o, gx, gy)))
    return out


#: Unit roundoff and grad V accuracy target per precision (docs/numerics.md).
UNIT_ROUNDOFF = {"double": 2.0**-53, "float": _FLOAT_EPS}
GRAD_TARGET = {"double": 1.0e-9, "float": _FLOAT_TARGET}
#: The domain of a polynomial obstacle (docs/numerics.md, "The domain of a polynomial"):
#: poly_condition(o) <= POLY_CONDITION_MAX[precision] = target / u, about 1.7e3 for float
#: and 9.0e6 for double. The one rule; World.warnings applies it.
POLY_CONDITION_MAX = {p: GRAD_TARGET[p] / UNIT_ROUNDOFF[p] for p in ("double", "float")}
#: Points of the ring at 2 * bound on which poly_condition is taken.
POLY_RING_POINTS = 64


def poly_condition(o: Polynomial) -> float:
    """The condition number of a polynomial obstacle as generated code evaluates it:
    max of sum |c'_ij d_x^i d_y^j| / |beta| (c' = ``o.centred``, d = r - center) at the
    centre and at POLY_RING_POINTS points of the circle of radius 2 * ``o.bound`` about it
    (outside the region, which the disc of radius ``bound`` holds). It is the factor by
    which rounding the coefficients (and the sums) to a precision perturbs beta relative
    to its size at the obstacle's scale; every shape's ratio also grows like 1/distance
    in a boundary layer, where the nearest factor is re-evaluated in double-words."""
    import numpy as np

    phi = np.linspace(0.0, 2.0 * np.pi, POLY_RING_POINTS, endpoint=False)
    r = 2.0 * o.bound
    dx = np.concatenate(([0.0], r * np.cos(phi)))
    dy = np.concatenate(([0.0], r * np.sin(phi)))
    den = np.zeros_like(dx)
    val = np.zeros_like(dx)
    for i, j, c in o.centred:
        t = c * dx**i * dy**j
        den += np.abs(t)
        val += t
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(val != 0.0, den / np.abs(val), np.inf)
    return float(np.max(ratio))


def min_gap(world: World) -> float:
    """Smallest distance between two circles of the world (obstacles and workspace).

    Shapes other than circles: their bounding circles; a pair whose bounding circles
    overlap (certified disjoint by the validation) is left out, and a box workspace's
    gap is the conservative distance bound of its boundary from each bounding circle:
    an estimate.
    """
    import numpy as np

    ws = world.workspace
    if not world.obstacles:
        return math.inf
    discs = [bounding_circle(o) for o in world.obstacles]
    c = np.array([d[0] for d in discs], dtype=float)
    r = np.array([d[1] for d in discs], dtype=float)
    if isinstance(ws, Workspace):
        gap = float(np.min(ws.radius - np.hypot(*(c - np.array(ws.center)).T) - r))
    else:
        from nfgen.world.shapecheck import distance_bounds

        gap = float(np.min(distance_bounds(ws, c[:, 0], c[:, 1]) - r))
        gap = gap if gap > 0 else math.inf
    circles = all(isinstance(o, Obstacle) for o in world.obstacles)
    for start in range(0, len(r), 512):
        blk = slice(start, min(len(r), start + 512))
        d = np.hypot(c[blk, None, 0] - c[None, :, 0], c[blk, None, 1] - c[None, :, 1])
        g = d - r[blk, None] - r[None, :]
        g[np.arange(g.shape[0]), np.arange(start, blk.stop)] = np.inf
        if not circles:
            g[g <= 0] = np.inf  # bounding circles overlap: certified apart, gap unknown
        gap = min(gap, float(g.min()))
    return gap


def domain_warnings(world: World) -> tuple[str, ...]:
    """One sentence per precision and way in which generated eval may return
    ERR_NONFINITE for this world (empty when the world is inside both domains)."""
    out: list[str] = []
    kappa = world.gains.kappa
    ws = world.workspace
    size0 = ws.radius if isinstance(ws, Workspace) else min(ws.half_size)
    rho_min = min([size0, *(_size(o) for o in world.obstacles)])
    lbeta = log_beta_max(world) + log_beta_scale_of(world)
    gap = min_gap(world)
    lcb_goal = log_beta_goal(world) + log_beta_scale_of(world)
    if lcb_goal < -14.0 * kappa:
        out.append(
            f"beta_scale: c beta(goal) = e^{lcb_goal:.0f} < e^(-14 kappa): V is nearly a step "
            "at the goal, and within 1e-19 m of it (float; 1e-154 m double) generated code "
            "cannot resolve it; choose a larger beta_scale (docs/numerics.md, float domain)"
        )
    conds = {
        i: poly_condition(o)
        for i, o in enumerate(world.obstacles, start=1)
        if isinstance(o, Polynomial)
    }
    for prec in ("float", "double"):
        bad = [i for i, cond in conds.items() if cond > POLY_CONDITION_MAX[prec]]
        if not bad:
            continue
        which = ", ".join(f"#{i}" for i in bad[:5]) + (
            f" and {len(bad) - 5} more" if len(bad) > 5 else ""
        )
        worst = max(conds[i] for i in bad)
        out.append(
            f"{prec} code: polynomial obstacle {which} has condition number {worst:.3g} "
            f"about its center, above {POLY_CONDITION_MAX[prec]:.3g} = target / unit "
            f"roundoff: rounding its coefficients to {prec} alone can exceed the "
            f"{GRAD_TARGET[prec]:g} accuracy target of grad V near it (write beta with less "
            "cancellation between its terms, or use double; docs/numerics.md, the domain "
            "of a polynomial)"
        )
    for prec in ("float", "double"):
        tiny, b, s = TINY[prec], RENORM_BLOCK[prec], NEAR_SHIFT[prec]
        limit = kappa * math.log(1.0 / tiny)
        if lbeta > limit:
            out.append(
                f"{prec} code: beta can reach e^{lbeta:.0f} > e^{limit:.0f} = (1/TINY)^kappa "
                f"(kappa = {kappa:g}), where V < 4e8 TINY and eval returns ERR_NONFINITE; "
                "raise kappa, scale beta ([gains] beta_scale) or use double "
                "(docs/numerics.md, float domain)"
            )
        if prec == "double":
            # Rules 2 and 3 assume every factor at its smallest at once: with 33 factors
            # they would flag radii below 0.02 m in double, which no pose can reach (few
            # disjoint circles are near one point); the run-time check still guards.
            continue
        lf = math.log(2.0**-s * rho_min * rho_min)
        if (b + 1) * lf < math.log(tiny):
            out.append(
                f"{prec} code: a radius of {rho_min:g} m is so small that the product of "
                f"{b + 1} factors may underflow, and eval returns ERR_NONFINITE there; "
                "use radii of at least 1 mm (docs/numerics.md, float domain)"
            )
        elif gap < math.inf and (gap <= 0 or math.log(gap * rho_min) + b * lf < math.log(tiny)):
            out.append(
                f"{prec} code: two circles are only {gap:g} m apart; between them the "
                "product of factors may underflow, and eval returns ERR_NONFINITE there "
                "(docs/numerics.md, float domain)"
            )
    return tuple(out)
