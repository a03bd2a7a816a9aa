"""What critical-points advises when a saddle's detection region is large (Sec. 5.1): an
eps_s measured on the region's lattice, and the beta scale where a flat V is the cause."""

from __future__ import annotations

import math
from functools import lru_cache

from scipy import ndimage

from nfgen.world import World

#: A detection region larger than this share of the free space gets a warning.
MAX_REGION_FRACTION = 0.02
#: A suggested eps_s aims at a region of this share of the free space.
TARGET_REGION_FRACTION = 0.01


def _small_enough(grad, outside, ij, eps, limit_cells) -> tuple[bool, int] | None:
    """Whether {||grad V|| < eps} around lattice point ij has at most limit_cells points
    and no neighbour outside the free space, and its size; None if ij is not in it."""
    labels, _ = ndimage.label(grad < eps)
    if not labels[ij]:
        return None
    comp = labels == labels[ij]
    size = int(comp.sum())
    return size <= limit_cells and not (ndimage.binary_dilation(comp) & outside).any(), size


def suggest_eps_s(grad, outside, ij, cell, free, eps_s, curvature) -> float | None:
    """The largest eps <= eps_s (to 0.1 %) whose region around the saddle (lattice point
    ij) covers at most TARGET_REGION_FRACTION of the free space and reaches no boundary,
    bisected on the lattice of ||grad V|| the region at eps_s was measured on (a smaller
    eps gives a subset of it). Where the region is so small that the lattice barely
    resolves it, at most the linearised value (pi eps^2 / |lambda_1 lambda_2| = TARGET
    free: the linear regime). None where even the saddle's own lattice cell is too large
    a region: V is flat around the saddle and no eps_s helps.

    A guess from the linearisation alone fails where it matters: in a flat world (V ~ 1
    far from the goal, Hessian eigenvalues ~1e-6 at the saddles) the region at eps_s / 8
    still covered 58 % of the free space (docs/validity.md)."""
    limit = TARGET_REGION_FRACTION * free / cell
    lo, hi = float(grad[ij]), eps_s
    first = _small_enough(grad, outside, ij, lo * (1.0 + 1e-12) + 1e-300, limit)
    if first is None or not first[0]:
        return None
    size = first[1]
    for _ in range(80):  # geometric bisection; halving where lo = 0
        if hi <= lo * 1.001:
            break
        mid = math.sqrt(lo * hi) if lo > 0.0 else hi / 2.0
        got = _small_enough(grad, outside, ij, mid, limit)
        if got is not None and got[0]:
            lo, size = mid, got[1]
        else:
            hi = mid
    if size < 100:  # a handful of lattice points: the linearisation is the better guide
        lo = min(lo, math.sqrt(TARGET_REGION_FRACTION * free * abs(curvature) / math.pi))
    return lo


def round_down(v: float) -> float:
    """v rounded down to two significant digits (a suggestion must not overshoot)."""
    e = 10.0 ** (math.floor(math.log10(v)) - 1)
    return math.floor(v / e * (1.0 + 1e-12)) * e


@lru_cache(maxsize=8)
def beta_scale_hint(world: World) -> str | None:
    """What ``beta_scale = "auto"`` would change, where the world does not use it and it
    gives V authority over clearly more of the free space (nfgen.world.beta_auto): a
    flat V is what makes detection regions large, and c does not move the saddles."""
    from nfgen.beta_scale import AUTO, log_beta_scale_of, resolve_log_beta_scale
    from nfgen.world.beta_auto import FLOOR, authority

    if world.gains.beta_scale == AUTO:
        return None
    now = authority(world, log_beta_scale_of(world))
    auto = authority(world, resolve_log_beta_scale(world))
    if auto < now + 0.05:
        return None
    return (
        f'set [gains] beta_scale = "auto" (||grad V|| >= {FLOOR:g}/R on {100 * auto:.0f} % '
        f"of the free space with it, {100 * now:.0f} % now)"
    )


def region_warning(
    fraction: float,
    reaches: bool,
    eps_s: float,
    suggested: float | None = None,
    beta_hint: str | None = None,
) -> str | None:
    """What to change when a detection region is not a small neighbourhood of its saddle:
    ``suggested`` (:func:`suggest_eps_s`, measured) and ``beta_hint``
    (:func:`beta_scale_hint`). Not "raise kappa": a larger kappa flattens V far from the
    goal and the regions grow (docs/validity.md, "The margin")."""
    if not reaches and fraction <= MAX_REGION_FRACTION:
        return None
    what = []
    if fraction > MAX_REGION_FRACTION:
        what.append(f"covers {100 * fraction:.3g} % of the free space")
    if reaches:
        what.append("reaches a free-space boundary")
    # The beta scale first: where it applies it removes the cause (a flat V); the eps_s
    # that would shrink a region of a flat V can be tiny (1e-11 in the workshop at c = 1).
    fixes = [] if beta_hint is None else [beta_hint]
    if suggested is not None:
        fixes.append(
            f"lower [saddle].eps_s (now {eps_s:g}; at {round_down(suggested):.2g} the region "
            f"covers at most {100 * TARGET_REGION_FRACTION:g} % and reaches no boundary)"
        )
    if not fixes:
        return (
            f"detection region {' and '.join(what)}: V is flat around the saddle, and no "
            "eps_s makes the region a small neighbourhood of it; move the obstacles or the "
            "goal, or use a smaller kappa if it stays certified (nfgen tune-kappa)"
        )
    return (
        f"detection region {' and '.join(what)}: the escape switches on where V is merely "
        f"flat, not near the saddle; {'; or '.join(fixes)}"
    )
