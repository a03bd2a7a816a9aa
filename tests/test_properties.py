"""Section 3's properties of V on the paper world."""

from __future__ import annotations

import pytest

from nfgen.analysis import properties


@pytest.fixture(scope="module")
def verdicts(paper_world) -> dict:
    return {v.key: v for v in properties.property_checks(paper_world)}


def test_v_positive_and_zero_at_goal(verdicts) -> None:
    assert verdicts["sec3_positive"].holds


def test_v_at_most_one_and_one_on_boundaries(verdicts) -> None:
    assert verdicts["sec3_vb"].holds and verdicts["sec3_vb"].derivation_ok


def test_theta_derivative_vanishes_only_at_theta_zero(verdicts) -> None:
    v = verdicts["sec3_theta"]
    assert v.holds
    assert v.derivation_ok  # the boundary caveat (V = 1 for all theta there) is proved


def test_vthetatheta_positive_on_axis_not_everywhere(verdicts, paper_world) -> None:
    from nfgen.derive.reference import evaluate

    v = verdicts["sec3_vtt"]
    assert not v.holds and v.derivation_ok
    assert evaluate(paper_world, properties.THETA_COUNTEREXAMPLE).hessian[2][2] < -0.5


def test_morse_at_goal(verdicts) -> None:
    assert verdicts["sec3_morse"].holds
