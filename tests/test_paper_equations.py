"""One test per printed equation of Sec. 3 and 5.1: the paper's form against SymPy's.

Where the paper is wrong the test asserts that the printed form differs and that the
corrected form holds (see docs/verification.md).
"""

from __future__ import annotations

import pytest

from nfgen.analysis import checks


@pytest.fixture(scope="module")
def definitions() -> dict[str, checks.Verdict]:
    return {v.key: v for v in checks.check_definitions()}


@pytest.mark.parametrize("key", ["eq2", "eq3", "eq4", "eq5", "eq6"])
def test_definitions(definitions, key: str) -> None:
    v = definitions[key]
    assert v.holds and v.derivation_ok


def test_eq11_gradient_of_v() -> None:
    v = checks.check_eq11()
    assert v.holds, v
    assert v.max_error < 1e-40


def test_eq12_gradient_of_c() -> None:
    v = checks.check_eq12()
    assert v.holds and v.max_error < 1e-40


def test_eq13_gradient_of_beta() -> None:
    v = checks.check_eq13()
    assert v.holds and v.max_error < 1e-40


def test_eq24_hessian_of_v() -> None:
    """Printed (24) has the non-symmetric cross term 2 grad D^T grad C: wrong; the
    symmetrised form is H(V)."""
    v = checks.check_eq24()
    assert not v.holds
    assert v.max_error > 1e-3  # relative error of the printed matrix on the paper world
    assert v.derivation_ok and v.extra["symmetric_part_holds"]
    assert v.extra["corrected_error"] < 1e-40


def test_eq25_hessian_of_c() -> None:
    v = checks.check_eq25()
    assert v.holds and v.max_error < 1e-40


def test_eq26_hessian_of_beta() -> None:
    """Printed (26) lets the inner sum run over k = i: wrong; k != i holds."""
    v = checks.check_eq26()
    assert not v.holds
    assert v.max_error > 1e-3
    assert v.derivation_ok and v.extra["corrected_error"] < 1e-40


def test_eq24_printed_differs_only_off_the_diagonal() -> None:
    import sympy as sp

    from nfgen.derive import paper

    ing = checks._ingredients()
    args = (ing["c"], ing["b"], ing["dc"], ing["db"], ing["hc"], ing["hb"])
    diff = paper.hess_v_eq24(*args) - paper.corrected_hess_v_eq24(*args)
    assert all(sp.simplify(diff[i, i]) == 0 for i in range(3))
    assert sp.simplify(diff[0, 1] + diff[1, 0]) == 0 and sp.simplify(diff[0, 1]) != 0
