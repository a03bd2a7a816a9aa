"""``nfgen linearize`` on a shaped world (issue #11): A(q0) is derived in terms of V's
partials (nfgen.derive.closed_loop), so nothing in it is circle-specific; the partials
come from the 50-digit reference. Not the paper's world.

Oracle at the goal, independent of nfgen's V: there grad C = 0 and C = 0, so
H(V) = H(C) beta(g)^(-1/kappa) with H(C) = diag(2, 2, 2) (eq. (5): C = |d|^2 +
k_w d_theta^2 / (|d|^2 + k_w)) and beta(g) the product of the issue's obstacle functions
(tests/shaped_worlds.beta_product_mp, mpmath)."""

from __future__ import annotations

import json
from pathlib import Path

import mpmath
import numpy as np
import pytest
from conftest import run_cli
from shaped_worlds import beta_product_mp, mixed_world

from nfgen.analysis.linear import linearize

ROOM = str(Path(__file__).parents[1] / "nfgen" / "worlds" / "room.toml")


def test_goal_partials_match_the_product_of_the_shape_functions():
    world = mixed_world(box_workspace=True)
    gx, gy, _ = world.goal
    want = float(2 * beta_product_mp(world, gx, gy) ** (-1 / mpmath.mpf(world.gains.kappa)))
    res = {a: linearize(world, world.goal, a) for a in ("new", "reference")}
    for r in res.values():
        for key in ("V_xx", "V_yy", "V_thetatheta"):
            assert r.partials[key] == pytest.approx(want, rel=1e-12), key
        assert abs(r.partials["V_xy"]) < 1e-12 * want
        assert r.residual == 0.0
        # A(q0) agrees with finite differences of the closed loop (15) itself.
        assert r.fd_error < 1e-8
    # The paper's rate claim at the goal: the new algorithm's A is the reference's times
    # its prefactor (eq. (31) has gamma = 1), whatever the obstacles.
    new, ref = res["new"], res["reference"]
    assert np.allclose(new.A, new.prefactor * ref.A, rtol=1e-9, atol=1e-15)


def test_cli_linearize_runs_on_the_bundled_room():
    res = run_cli("linearize", ROOM, "--json")
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["finite_difference_error"] < 1e-8
    assert doc["equilibrium_residual"] == 0.0
    assert "Traceback" not in res.stderr


def test_time_constants_follow_the_eigenvalues() -> None:
    """One time constant per printed eigenvalue, in its order (-1/Re, '-' for Re ~ 0):
    a new user saw 'eig -451, -0.36, ~0; tau 0.0022, -, 2.77' at a saddle of their world."""
    from nfgen.analysis.critical import find_critical_points
    from nfgen.world import default_world

    world = default_world()
    saddle = next(c.q for c in find_critical_points(world) if c.kind == "saddle")
    for q0 in (world.goal, (float(saddle[0]), float(saddle[1]), float(world.goal[2]))):
        res = linearize(world, q0, fd_step=0.0)
        assert len(res.time_constants) == len(res.eigenvalues) == 3
        # the JSON's per-eigenvalue lists align (poles, damping, frequency, tau)
        assert np.allclose(res.poles, res.eigenvalues, rtol=1e-9, atol=1e-12)
        assert np.allclose(res.natural_frequency, np.abs(res.eigenvalues), rtol=1e-9)
        for z, tau in zip(res.eigenvalues, res.time_constants, strict=True):
            if z.real < -1e-12:
                assert tau == pytest.approx(-1.0 / z.real, rel=1e-12)
            else:
                assert tau is None
