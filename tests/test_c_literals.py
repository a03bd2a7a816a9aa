"""C literals of the target precision (derive/codegen/c/literals.py): shortest round-trip
decimals, signed zeros, and values beyond float's range, which a schema-valid world can
produce in a packed column (a box of half-axes 1e-30 m: (1/a)^2 = 1e60): C's conversion
gives inf there, and so must the literal, or `nfgen generate` fails with a traceback."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

from nfgen.derive.codegen.c.literals import double_literal, float32_literal, to_float32

FLT_MAX = float(np.finfo(np.float32).max)


@pytest.mark.parametrize(
    ("value", "want"),
    [(1e60, "INFINITY"), (-1e60, "-INFINITY"), (math.inf, "INFINITY"), (0.5, "0.5f"),
     (-0.0, "-0.0f"), (3.0, "3.0f"), (0.1, "0.1f")],
)  # fmt: skip
def test_float_literals(value, want) -> None:
    assert float32_literal(value) == want


def test_to_float32_rounds_as_c_does_at_the_end_of_the_range() -> None:
    """Beyond FLT_MAX: inf where round-to-nearest gives inf, FLT_MAX just above it (what
    numpy's conversion, C's, gives)."""
    half_ulp = 2.0 ** (127 - 24)
    for v in (FLT_MAX, FLT_MAX + 0.5 * half_ulp, FLT_MAX + 1.5 * half_ulp, 1e39, -1e39):
        with np.errstate(over="ignore"):
            assert to_float32(v) == float(np.float32(v)), v
    assert math.isinf(to_float32(1e39)) and to_float32(FLT_MAX) == FLT_MAX
    (bits,) = struct.unpack("<I", struct.pack("<f", to_float32(-1e39)))
    assert bits == 0xFF800000  # -inf


def test_double_literals() -> None:
    assert double_literal(math.inf) == "(double)INFINITY"
    assert double_literal(-math.inf) == "-(double)INFINITY"
    assert double_literal(2.0) == "2.0" and double_literal(1e-300) == "1e-300"
