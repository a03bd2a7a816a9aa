"""What critical-points advises when a saddle's detection region is large (Sec. 5.1):
a measured eps_s that shrinks it, and the beta scale where a flat V is the cause.

The world is tests/data/workshop.toml (a shaped room, not the paper's). Its regions at
eps_s = 0.01 cover ~60 % of the free space with c = 1; the earlier advice, eps_s scaled
by the linearisation (0.0013) and "raise kappa", left them at 58 % and larger."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from nfgen.analysis.critical.analyse import analyse_critical_points
from nfgen.analysis.critical.region_advice import (
    MAX_REGION_FRACTION,
    TARGET_REGION_FRACTION,
    round_down,
    suggest_eps_s,
)
from nfgen.analysis.critical.regions import detection_region
from nfgen.world import parse_world

WORKSHOP = Path(__file__).parent / "data" / "workshop.toml"


def workshop(beta_scale: float | str = 1.0):
    w = parse_world(WORKSHOP.read_bytes(), source="workshop.toml")
    return dataclasses.replace(w, gains=dataclasses.replace(w.gains, beta_scale=beta_scale))


def saddles(analysis):
    return [p for p in analysis.points if p.kind == "saddle"]


@pytest.fixture(scope="module")
def flat():
    return analyse_critical_points(workshop(1.0))


@pytest.fixture(scope="module")
def scaled():
    return analyse_critical_points(workshop("auto"))


def test_flat_world_is_told_to_use_the_beta_scale_not_a_larger_kappa(flat):
    warned = [p.detection_region for p in saddles(flat) if p.detection_region.warning]
    assert len(warned) == len(saddles(flat)) == 5
    for r in warned:
        assert r.free_space_fraction > 0.3  # the case this advice is for
        assert 'beta_scale = "auto"' in r.warning
        assert "raise [gains].kappa" not in r.warning


def test_auto_world_gets_no_beta_advice(scaled):
    for p in saddles(scaled):
        w = p.detection_region.warning
        assert w is None or "beta_scale" not in w


def test_suggested_eps_s_gives_a_small_region(scaled):
    """Measured anew at the suggestion (a window and lattice fitted to the smaller
    region): within the warning limit and off every boundary."""
    world = workshop("auto")
    suggested = [(p, p.detection_region.suggested_eps_s) for p in saddles(scaled)]
    suggested = [(p, e) for p, e in suggested if e is not None]
    assert len(suggested) >= 2  # the two saddles near the far walls
    for p, eps in suggested:
        assert eps < scaled.eps_s
        r = detection_region(world, p, eps, others=scaled.points)
        assert r.free_space_fraction <= MAX_REGION_FRACTION, (p.q, eps)
        assert not r.reaches_boundary, (p.q, eps)
        assert r.warning is None


def test_suggest_eps_s_on_a_cone_matches_its_area():
    """||grad V|| = r on a lattice (a cone around the saddle at the centre) inside a disc
    of radius 1: the region {r < eps} is a disc, 1 % of the free space at eps = 0.1."""
    n = 801
    t = np.linspace(-1.2, 1.2, n)
    gx, gy = np.meshgrid(t, t)
    r = np.hypot(gx, gy)
    outside = r >= 1.0
    grad = np.where(outside, np.inf, r)
    cell = (t[1] - t[0]) ** 2
    free = math.pi
    ij = (n // 2, n // 2)
    # The curvature passed is wrong on purpose (a linearised guess would give 0.2): the
    # region measured on the lattice decides.
    eps = suggest_eps_s(grad, outside, ij, cell, free, 0.9, -4.0)
    assert eps == pytest.approx(math.sqrt(TARGET_REGION_FRACTION), rel=0.02)
    # Bounded by the rim: with the disc's edge at r = 0.05 no region may reach it.
    rim = r >= 0.05
    eps = suggest_eps_s(np.where(rim, np.inf, r), rim, ij, cell, free, 0.9, -1.0)
    assert eps is not None and eps < 0.05
    # A plateau around the saddle (its whole disc below every eps): nothing helps.
    assert suggest_eps_s(np.where(outside, np.inf, 0.0), outside, ij, cell, free, 0.9, -1.0) is None


@pytest.mark.parametrize(("v", "want"), [(0.00278, 0.0027), (3.0, 3.0), (1.1e-11, 1.1e-11)])
def test_round_down_to_two_digits(v, want):
    assert round_down(v) == pytest.approx(want, rel=1e-12)
    assert round_down(v) <= v


def test_tune_kappa_tells_a_flat_world_about_the_beta_scale(tmp_path):
    """The recommended kappa of the workshop (11) leaves V flat with c = 1 (the case
    above); the paper's world gets no such note."""
    import json

    from conftest import run_cli

    res = run_cli("tune-kappa", str(WORKSHOP), "--json")
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["recommended"] == 11
    assert 'beta_scale = "auto"' in doc["beta_scale_hint"]
    res = run_cli("tune-kappa", "--json")
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["beta_scale_hint"] is None
