"""The boxes' lane roots in both builds (derive/stable_lanes.py, "By square roots"):
nfgen's own builds pass -fno-math-errno (runtime/build.py), under which eval_packed takes
the plain boxes' roots by sqrt; a build with the compilers' default -fmath-errno compiles
the exponent-bit start and Newton's steps instead. Both against the 50-digit reference,
and beside each other: the same codes, values to a few roundings, not the same bits (two
paths were compiled, and the lanes took the poses)."""

from __future__ import annotations

import numpy as np
from build_variants import build_variant
from shape_sampling import sample

from nfgen.benchmarks.bench import bench_world
from nfgen.benchmarks.mixed import mixed_world
from nfgen.benchmarks.packed import PackedEval
from nfgen.derive import reference
from nfgen.runtime.bindings import NfLibrary
from nfgen.runtime.build import MATH_FLAGS
from nfgen.world import default_world


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def test_sqrt_and_newton_roots_both_meet_the_reference_and_differ_in_bits() -> None:
    assert MATH_FLAGS == ("-fno-math-errno",)  # what nfgen's builds pass for such sources
    # 4 ellipses, boxes of exponent 2 (with the box room) and 4, quadratics, 5 circles.
    world = mixed_world(bench_world(default_world(), 21))
    kinds = {o.kind for o in world.obstacles}
    assert {"box", "ellipse", "circle", "polynomial"} <= kinds
    sqrt_root = PackedEval(NfLibrary(world, "double"))
    newton = PackedEval(build_variant(world, "double", "newton_root", ("-fmath-errno",)))
    worst = {"sqrt": [0.0, 0.0], "newton": [0.0, 0.0]}
    differ = taken = 0
    for q in sample(world, 80, seed=7, box=2.6):
        code_a, a = sqrt_root.evaluate(q)
        code_b, b = newton.evaluate(q)
        assert code_a == code_b, q
        if code_a != 0:
            continue
        taken += 1
        ref = reference.evaluate(world, q)
        g = [float(v) for v in ref.grad]
        h = [[float(v) for v in r] for r in ref.hessian]
        for name, out in (("sqrt", a), ("newton", b)):
            worst[name][0] = max(worst[name][0], _rel(out["grad"], g))
            worst[name][1] = max(worst[name][1], _rel(out["hess"], h))
        assert _rel(a["grad"], b["grad"]) < 1e-12, q
        differ += a["grad"] != b["grad"] or a["hess"] != b["hess"]
    assert taken >= 60, taken
    for name, (eg, eh) in worst.items():  # docs/numerics.md's double targets, with margin
        assert eg < 1e-11 and eh < 1e-9, (name, eg, eh)
    assert differ > 0  # a root differing in its last bit moves some output's


def test_only_sources_that_select_by_the_macro_get_the_flag() -> None:
    """runtime/build.math_flags: the circle worlds' C does not test __NO_MATH_ERRNO__ and is
    built without the flag (it slowed their head); a world with boxes of exponent 2 or 4
    gets it in double, not in float (whose lanes keep the scaled root)."""
    from nfgen.runtime.bindings import generated_sources
    from nfgen.runtime.build import math_flags

    circles = bench_world(default_world(), 21)
    mixed = mixed_world(circles)
    assert math_flags(generated_sources(circles, "double")) == ()
    assert math_flags(generated_sources(mixed, "double")) == MATH_FLAGS
    assert math_flags(generated_sources(mixed, "float")) == ()
