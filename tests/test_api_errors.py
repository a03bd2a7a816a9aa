"""Bad input to the Python API raises nfgen's domain errors naming the parameter (a new
user's audit: KeyError, TypeError, ValueError, IndexError, a ZeroDivisionError from
mpmath, and simulate ran a start outside the world or at NaN without complaint)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import nfgen
from nfgen.errors import ArgumentError


@pytest.mark.parametrize(
    ("call", "place"),
    [
        (lambda: nfgen.simulate(None, (10.0, 0.0, 0.0), duration=1.0), "start"),
        (lambda: nfgen.simulate(None, (0.0, -1.0, 0.0), duration=1.0), "start"),  # in obstacle
        (lambda: nfgen.simulate(None, (math.nan, 0.0, 0.0), duration=1.0), "start"),
        (lambda: nfgen.simulate(None, (-2.0, -0.48), duration=1.0), "start"),
        (lambda: nfgen.simulate(None, (-2.0, -0.48, 1.5, 0.0), duration=1.0), "start"),
        (lambda: nfgen.simulate(None, (-2.0, -0.48, 1.5), precision="single"), "precision"),
        (lambda: nfgen.simulate(None, (-2.0, -0.48, 1.5), durration=1.0), "durration"),
        (lambda: nfgen.sweep(None, random=2, foo=1), "foo"),
        (lambda: nfgen.sweep(None, grid=(1,)), "grid"),
        (lambda: nfgen.linearize(None, algorithm="old"), "algorithm"),
        (lambda: nfgen.linearize(None, at="saddle"), "q0"),
        (lambda: nfgen.linearize(None, epsilon=0.0), "epsilon"),
        (lambda: nfgen.linearize(None, epsilon=-1.0), "epsilon"),
        (lambda: nfgen.evaluate(None, "0,0,0"), "pose"),
        (lambda: nfgen.evaluate(None, None), "pose"),
        (lambda: nfgen.evaluate(None, [[1.0], [0.5], [0.0]]), "pose"),
        (lambda: nfgen.evaluate(None, np.array([[1.0], [0.5], [0.0]])), "pose"),
        (lambda: nfgen.evaluate(None, (-2.0, -0.48), backend="c"), "pose"),
        (lambda: nfgen.evaluate(None, (10.0, 0.0, 0.0), backend="c"), "pose"),
        (lambda: nfgen.evaluate("nfgen/worlds/paper.toml", (1.0, 0.5, 0.0)), "world"),
    ],
)
def test_bad_api_input_is_an_argument_error(call, place) -> None:
    with pytest.raises(ArgumentError) as err:
        call()
    assert err.value.place == place and err.value.fix


def test_good_calls_still_run() -> None:
    res = nfgen.simulate(None, (-2.0, -0.48, 1.5), duration=1.0, precision="float")
    assert res.summary()["controller_errors"] == 0
    assert nfgen.linearize(None, at="goal", epsilon=1e-3).eigenvalues.shape == (3,)
