"""Section 4's claims (and eq. 27) against the derivation, one test per claim.

The paper's false claims are asserted false, with the counterexample the check found;
the derivation's own consistency (derived A vs finite differences, corrected forms) must
hold.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from nfgen.analysis import sec4
from nfgen.analysis.linear import linearize
from nfgen.derive import closed_loop as cl
from nfgen.derive.symbols import eps_e, eps_f

PAPER_SADDLES = [(0.0, 1.7366, 0.0), (0.0, -1.7366, 0.0), (1.7366, 0.0, 0.0), (-1.7366, 0.0, 0.0)]


@pytest.fixture(scope="module")
def verdicts(paper_world):
    from nfgen.analysis.critical import find_critical_points

    saddles = [tuple(c.q) for c in find_critical_points(paper_world) if c.kind == "saddle"]
    return {v.key: v for v in sec4.sec4_checks(paper_world, saddles)}


def test_eq22_prefactor(verdicts) -> None:
    v = verdicts["eq22_prefactor"]
    assert not v.holds and "printed 1000, derived at the goal 10" in v.detail
    lin = cl.linearise_abstract("new")
    assert sp.simplify(lin.prefactor - (cl.n0 + eps_e) / eps_f) == 0


def test_eq22_matrix(verdicts) -> None:
    v = verdicts["eq22_matrix"]
    assert not v.holds and v.derivation_ok  # the a-part is right, the b~-part is not
    m = cl.linearise_abstract("new").M
    bt = cl.b_tilde()
    want = sp.Matrix([[cl.V_xx * sp.Symbol("a", positive=True), 0, 0], [0, 0, 0], [0, 0, 0]])
    a = sp.Symbol("a", positive=True)
    want = sp.Matrix(
        [
            [a * cl.V_xx, a * cl.V_xy, a * cl.V_y + bt * cl.V_tt],
            [0, 0, 0],
            [-bt * cl.V_xx, -bt * cl.V_xy, a * cl.V_tt - bt * cl.V_y],
        ]
    )
    assert (m - want).applyfunc(sp.simplify) == sp.zeros(3, 3)


def test_eq23_b_tilde(verdicts) -> None:
    v = verdicts["eq23"]
    assert v.holds and v.derivation_ok


def test_eta_a(verdicts) -> None:
    assert verdicts["eta_a"].verdict == "correct up to the prefactor"


def test_eta_b(verdicts) -> None:
    assert verdicts["eta_b"].verdict == "correct up to the prefactor"


def test_lambda_1_zero(verdicts) -> None:
    assert verdicts["lambda_1"].holds


def test_lambda_23(verdicts) -> None:
    v = verdicts["lambda_23"]
    assert not v.holds and v.derivation_ok


def test_stability_conditions(verdicts) -> None:
    assert verdicts["stability"].holds


def test_real_eigenvalue_condition(verdicts) -> None:
    v = verdicts["real_condition"]
    assert not v.holds and v.derivation_ok


def test_sufficiency_claim_is_false(verdicts, paper_world) -> None:
    v = verdicts["real_sufficient"]
    assert not v.holds
    res = linearize(paper_world, v.extra["q0"], "new", epsilon=1e-3, fd_step=0)
    assert res.partials["V_xx"] > 0 and res.partials["V_yy"] > 0
    assert np.abs(res.eigenvalues.imag).max() > 1.0  # complex pair despite V_xx, V_yy >= 0


def test_coefficient_claim(verdicts, paper_world) -> None:
    v = verdicts["coefficient"]
    assert not v.holds and v.verdict.startswith("true, but")
    new = linearize(paper_world, paper_world.goal, "new")
    ref = linearize(paper_world, paper_world.goal, "reference")
    g = paper_world.gains
    assert np.allclose(new.eigenvalues, g.eps_e / g.eps_f * ref.eigenvalues, rtol=1e-12)
    # At the goal: lambda = -k0 a V_xx (double) and 0; V_xx = 2 beta(goal)^(-1/kappa).
    assert np.allclose(sorted(new.eigenvalues.real), [-5.760641427859, -5.760641427859, 0.0])


def test_eq21_lie_bracket(verdicts) -> None:
    assert verdicts["eq21"].holds


def test_eq19_20_orthogonal(verdicts) -> None:
    assert verdicts["eq19"].holds
    assert not verdicts["eq20"].holds and verdicts["eq20"].derivation_ok


def test_null_vector_tangent_to_h(verdicts) -> None:
    assert verdicts["null_vector"].holds


def test_finite_difference_jacobian(verdicts) -> None:
    v = verdicts["fd_A"]
    assert v.holds and v.max_error < 1e-8


def test_eq14_not_differentiable(verdicts) -> None:
    assert verdicts["eq14"].holds


def test_eq27_mean_drift(verdicts) -> None:
    v = verdicts["eq27"]
    assert v.holds and v.max_error < 0.01


def test_linearize_cli_json(paper_world) -> None:
    import json

    from conftest import run_cli

    for alg in ("new", "reference"):
        proc = run_cli("linearize", "--at", "goal", "--algorithm", alg, "--json")
        assert proc.returncode == 0, proc.stderr
        out = json.loads(proc.stdout)
        assert len(out["A"]) == 3 and len(out["eigenvalues"]) == 3
        assert all(len(p) == 2 for p in out["eigenvalues"])
        assert out["prefactor"] == pytest.approx(10.0 if alg == "new" else 1.0)
    bad = run_cli("linearize", "--at", "1,1,0")
    assert bad.returncode == 2 and "not an equilibrium" in bad.stderr
