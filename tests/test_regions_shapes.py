"""Saddle detection regions {||grad V|| < eps_s} (Sec. 5.1) in shaped worlds (issue #11).

Their evaluator is the world's generated C (nfgen.analysis.critical.regions). It and an
independent float64 evaluation from the factor terms (tests/plane_oracle.py) are checked
against each other on circle and shaped worlds, both against an mpmath V of the shapes'
functions (tests/shaped_worlds.py) on mixed worlds, and the measured region of a small
eps_s against its linearisation pi eps_s^2 / |lambda_1 lambda_2|.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from plane_oracle import plane_evaluator
from shaped_worlds import lone_ellipse_world, mixed_world, v_plane_mp

from nfgen.analysis.critical import analyse_critical_points
from nfgen.analysis.critical.plane import shape_area
from nfgen.analysis.critical.regions import _batch_evaluator, detection_region
from nfgen.world.model import Box
from nfgen.world.shapes import obstacle_beta


def test_plane_evaluator_equals_the_generated_code_on_circles(paper_world) -> None:
    rng = np.random.default_rng(1)
    poses = np.column_stack([rng.uniform(-4.5, 4.5, (2, 1500)).T, np.zeros(1500)])
    c1, o1 = _batch_evaluator(paper_world)(poses)
    c2, o2 = plane_evaluator(paper_world)(poses)
    ok = (c1 == 0) & (c2 == 0)
    assert ok.sum() > 1000
    scale = np.abs(o1[ok]).max(axis=0)
    assert np.all(np.abs(o1[ok] - o2[ok]) <= 1e-9 * (np.abs(o1[ok]) + 1e-6 * scale))


@pytest.mark.parametrize("evaluator", ["generated C", "oracle"])
@pytest.mark.parametrize("box_workspace", [False, True])
def test_evaluators_equal_mpmath_on_shaped_worlds(box_workspace: bool, evaluator: str) -> None:
    world = mixed_world(box_workspace)
    run = _batch_evaluator(world) if evaluator == "generated C" else plane_evaluator(world)
    rng = np.random.default_rng(7)
    mpmath.mp.dps = 40
    checked = 0
    while checked < 12:
        x, y = rng.uniform(-3.8, 3.8), rng.uniform(-3.0, 3.0)
        codes, out = run(np.array([[x, y, world.goal[2]]]))
        if codes[0]:
            continue
        xm, ym = mpmath.mpf(x), mpmath.mpf(y)

        def v(a, b):
            return v_plane_mp(world, a, b)

        vx, vy = mpmath.diff(v, (xm, ym), (1, 0)), mpmath.diff(v, (xm, ym), (0, 1))
        hxx = mpmath.diff(v, (xm, ym), (2, 0))
        hxy = mpmath.diff(v, (xm, ym), (1, 1))
        hyy = mpmath.diff(v, (xm, ym), (0, 2))
        exact = [float(mpmath.sqrt(vx**2 + vy**2)), float(hxx), float(hxy), float(hyy)]
        big = max(abs(e) for e in exact[1:])
        assert abs(out[0, 0] - exact[0]) <= 1e-9 * exact[0], (x, y)
        for got, e in zip(out[0, 1:], exact[1:], strict=True):
            assert abs(got - e) <= 1e-9 * big, (x, y, got, e)
        checked += 1


def test_box_area_counts() -> None:
    box = Box((0.3, -0.2), (0.5, 0.25), 0.7, 8, 0.0)
    t = np.linspace(-0.6, 0.6, 1201)
    gx, gy = np.meshgrid(0.3 + t, -0.2 + t)
    counted = float((obstacle_beta(box, gx, gy) < 0).sum()) * (t[1] - t[0]) ** 2
    assert abs(shape_area(box) - counted) < 2e-3 * counted
    assert shape_area(box) < 4 * 0.5 * 0.25  # inside its bounding rectangle


def test_small_region_matches_its_linearisation() -> None:
    world = lone_ellipse_world(kappa=8.0)
    result = analyse_critical_points(world, regions=False)
    saddle = next(p for p in result.points if p.kind == "saddle")
    l1, l2 = saddle.xy_eigenvalues
    eps = 1e-3 * min(abs(l1), abs(l2))  # semi-axes 1e-3 m: the linear regime
    region = detection_region(world, saddle, eps)
    assert region.bounded and not region.reaches_boundary
    lin = math.pi * eps**2 / abs(l1 * l2)
    assert region.area_bounds[0] <= lin * 1.02 and lin * 0.98 <= region.area_bounds[1]
    assert abs(region.area - lin) < 0.05 * lin


@pytest.mark.parametrize("box_workspace", [False, True])
def test_plane_evaluator_equals_the_generated_code_on_shapes(box_workspace: bool) -> None:
    # Two independent implementations of the shaped V (nfgen.derive's generated C, the
    # factor terms here): they agree where the generated code holds shapes (#11).
    from nfgen.benchmarks.mixed import _batch
    from nfgen.derive.codegen.layout import param_values

    world = mixed_world(box_workspace)
    try:
        param_values(world)
    except (AttributeError, TypeError, KeyError, NotImplementedError):
        pytest.skip("the generated code does not hold shapes yet")
    rng = np.random.default_rng(4)
    poses = np.column_stack([rng.uniform(-3.9, 3.9, 3000), rng.uniform(-3.1, 3.1, 3000),
                             np.full(3000, world.goal[2])])  # fmt: skip
    c2, o2 = plane_evaluator(world)(poses)
    free = np.ascontiguousarray(poses[c2 == 0])
    o1, codes = np.empty((free.shape[0], 4)), np.empty(free.shape[0], dtype=np.intc)
    _batch(world)(free, o1, codes)
    ok = codes == 0
    assert ok.sum() > 0.95 * free.shape[0]
    a, b = o1[ok], o2[c2 == 0][ok]
    scale = np.abs(a).max(axis=0)
    assert np.all(np.abs(a - b) <= 1e-8 * (np.abs(a) + 1e-6 * scale))
