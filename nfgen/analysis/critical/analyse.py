"""The analysis: find, classify and certify every critical point of V."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np

from nfgen.analysis.critical.certify import _certify_root, _subdivide
from nfgen.analysis.critical.logform import Factors, classify_root
from nfgen.analysis.critical.regions import detection_region
from nfgen.analysis.critical.results import (
    Certification,
    CriticalAnalysis,
    CriticalPoint,
    MorseCount,
)
from nfgen.analysis.critical.roots import _classify, _newton, _refine, _seeds, float_point
from nfgen.analysis.critical.system import _Geometry
from nfgen.progress import ProgressFn, report_fraction
from nfgen.world import World

# -- the analysis ------------------------------------------------------------------------


#: Depths at which the subdivision pauses and runs Newton from the surviving boxes, and
#: the finest depth (box side 2 rho_0 / 2^30, about 1e-8 m for the paper world).
CHECKPOINTS = (10, 14, 18, 22, 26, 30)


def analyse_critical_points(
    world: World,
    eps_s: float | None = None,
    regions: bool = True,
    progress: ProgressFn | None = None,
    reference: bool = True,
) -> CriticalAnalysis:
    """Find, classify and certify all critical points of V in the free space.

    Parameters
    ----------
    world
        The world.
    eps_s
        Saddle detection threshold for the detection regions (default: the world's).
    regions
        Measure the detection region of every saddle.
    progress
        ``progress(done, total, "certify")`` (nfgen.progress), called as the certification
        advances: done of total = :data:`nfgen.progress.UNITS` is the share of the
        workspace's bounding box resolved, 0 when the subdivision starts.
    reference
        Refine and classify every point with the 50-digit reference (the full report).
        False: the kinds are certified by interval arithmetic on the Jacobian of F / beta
        over each root's Krawczyk box, V and the Hessian are float64 (the validity check:
        much faster, and every decision it makes is certified).

    Returns
    -------
    CriticalAnalysis
        Points sorted by V, the Poincare-Hopf count and the certification counts.

    Notes
    -----
    The subdivision pauses at the depths in :data:`CHECKPOINTS`; Newton from the centres of
    the boxes still alive there finds any root the first seeds missed, and its uniqueness
    box then absorbs them. Boxes alive at the last depth are unresolved: certification
    fails.
    """
    eps = float(world.saddle.eps_s if eps_s is None else eps_s)
    geo = _Geometry.of(world)
    if reference and not geo.circles and not reference_supports(world):
        reference = False  # kinds certified by intervals, values in float64 (#11)
    factors = Factors.of(geo)
    r0 = geo.ws[2]
    seconds = {"newton": 0.0, "refine": 0.0, "certify": 0.0}
    t_start = time.perf_counter()
    points: list[CriticalPoint] = []
    unique_boxes: list[tuple[float, float, float, float]] = []

    def known(xy: Sequence[float], tol: float) -> bool:
        # A candidate inside a proven uniqueness box is that box's root.
        return any(b[0] <= xy[0] <= b[1] and b[2] <= xy[1] <= b[3] for b in unique_boxes) or any(
            math.hypot(xy[0] - p.q[0], xy[1] - p.q[1]) <= tol for p in points
        )

    def add_roots(seeds: np.ndarray) -> None:
        t = time.perf_counter()
        roots = _newton(geo, seeds)
        seconds["newton"] += time.perf_counter() - t
        for xy in roots:
            if known(xy, 1e-9 * r0):
                continue
            if reference:
                t = time.perf_counter()
                q, ref = _refine(world, xy)
                seconds["refine"] += time.perf_counter() - t
                if known(q, 1e-12 * r0):
                    continue
                point = _classify(world, q, ref)
            t = time.perf_counter()
            m = (float(xy[0]), float(xy[1])) if not reference else (q[0], q[1])
            bound, unique = _certify_root(geo, m)
            seconds["certify"] += time.perf_counter() - t
            if not reference:
                # The kind certified on the Krawczyk box that holds the root.
                kind, index = classify_root(geo, factors, m, bound) if bound else ("degenerate", -1)
                point = float_point(geo, world, m, kind, index)
                q = point.q
            point.error_bound, point.uniqueness_radius = bound, unique
            points.append(point)
            if point.uniqueness_radius is not None:
                w = point.uniqueness_radius
                unique_boxes.append((q[0] - w, q[0] + w, q[1] - w, q[1] + w))

    add_roots(_seeds(geo))
    cert = Certification()
    cx, cy = geo.ws[0], geo.ws[1]
    pad = r0 * (1.0 + 1e-9)  # the root box must cover the disc despite rounding
    boxes, depth = np.array([[cx - pad, cx + pad, cy - pad, cy + pad]]), 0
    cert.root_area = (2.0 * pad) ** 2
    if progress is not None:
        report_fraction(progress, 0.0, "certify")  # the time-left estimate starts here
    for rnd, stop in enumerate(CHECKPOINTS, start=1):
        cert.rounds = rnd
        t = time.perf_counter()
        if rnd > 1:  # the survivors of the last round are examined again: count them once
            cert.boxes_examined -= boxes.shape[0]
        boxes, depth = _subdivide(geo, boxes, depth, stop, unique_boxes, cert, progress)
        seconds["certify"] += time.perf_counter() - t
        if not boxes.size or stop == CHECKPOINTS[-1]:
            break
        add_roots(np.column_stack([boxes[:, :2].mean(axis=1), boxes[:, 2:].mean(axis=1)]))
    cert.unresolved = int(boxes.shape[0])
    cert.unresolved_boxes = [tuple(float(v) for v in b) for b in boxes[:20]]
    cert.roots = len(points)
    cert.roots_certified = sum(p.uniqueness_radius is not None for p in points)
    for p in points:
        if p.uniqueness_radius is None:
            cert.failures.append(f"critical point at {list(p.q)}: Krawczyk uniqueness test failed")
    if cert.unresolved:
        cert.failures.append(
            f"{cert.unresolved} box(es) of side {cert.finest_box:.3g} could not be excluded "
            "and lie in no certified uniqueness box"
        )
    points.sort(key=lambda p: (p.V, p.q))
    t = time.perf_counter()
    if regions:
        measured: list = []  # saddles in one region share its lattice
        for p in points:
            if p.kind == "saddle":
                p.detection_region = detection_region(
                    world, p, eps, others=points, measured=measured
                )
    seconds["regions"] = time.perf_counter() - t
    seconds["total"] = time.perf_counter() - t_start
    return CriticalAnalysis(
        world=world.name,
        eps_s=eps,
        points=points,
        morse=morse_count(world, points),
        certification=cert,
        seconds=seconds,
    )


def reference_supports(world: World) -> bool:
    """Whether the 50-digit reference evaluates this world (shaped worlds need the
    shapes of nfgen.derive, issue #11); tried once at the goal."""
    from nfgen.derive.reference import evaluate

    try:
        evaluate(world, world.goal, dps=20)
    except (AttributeError, TypeError, NotImplementedError, KeyError, IndexError):
        return False
    except Exception:  # e.g. the goal on a boundary: a question for the world validation
        return True
    return True


def morse_count(world: World, points: Sequence[CriticalPoint]) -> MorseCount:
    """Poincare-Hopf: minima - saddles + maxima of V(x, y, g_theta) must equal 1 - N.

    Parameters
    ----------
    world
        The world (N = its number of obstacles).
    points
        All critical points, classified.

    Returns
    -------
    MorseCount
        Counts by the (x, y) block of the Hessian (at theta = g_theta the 3x3 Hessian is
        block diagonal with d2V/dtheta2 > 0, so a 3-D 'saddle' of index 2 is a maximum of
        the plane); ``holds`` if none is degenerate and the index sum is 1 - N.
    """
    nondeg = [p for p in points if p.kind != "degenerate"]
    by_index = [sum(sum(v < 0 for v in p.xy_eigenvalues) == k for p in nondeg) for k in range(3)]
    return MorseCount(
        minima=by_index[0],
        saddles=by_index[1],
        maxima=by_index[2],
        degenerate=len(points) - len(nondeg),
        index_sum=by_index[0] - by_index[1] + by_index[2],
        euler_characteristic=1 - world.n_obstacles,
    )


def find_critical_points(
    world: World, eps_s: float | None = None, regions: bool = True
) -> list[CriticalPoint]:
    """All critical points of V in the free space (see :func:`analyse_critical_points`).

    Parameters
    ----------
    world
        The world.
    eps_s
        Threshold for the saddles' detection regions (default: the world's eps_s).
    regions
        Measure the detection regions.

    Returns
    -------
    list of CriticalPoint
        Sorted by V: the goal (V = 0) first.
    """
    return analyse_critical_points(world, eps_s=eps_s, regions=regions).points
