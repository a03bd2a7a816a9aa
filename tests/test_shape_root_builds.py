"""The boxes' lane roots in both builds (derive/stable_lanes.py, "By square roots"):
nfgen's own builds pass -fno-math-errno (runtime/build.py), under which eval_packed takes
the plain boxes' roots by sqrt; a build with the compilers' default -fmath-errno compiles
the exponent-bit start and Newton's steps instead. Both against the 50-digit reference,
and beside each other: the same codes, values to a few roundings, not the same bits (two
paths were compiled, and the lanes took the poses); and where sigma is beyond the square
roots' range, both flag the pose to the exact pass."""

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
        assert _rel(a["grad"], b["grad"]) < 1e-12 and _rel(a["hess"], b["hess"]) < 1e-12, q
        differ += a["grad"] != b["grad"] or a["hess"] != b["hess"]
    assert taken >= 60, taken
    for name, (eg, eh) in worst.items():  # measured 1.5e-13 / 2.7e-13 (sqrt), 2.6e-13 / 4.6e-13
        assert eg < 1e-12 and eh < 1e-12, (name, eg, eh)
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


def _far_from_a_tiny_box():
    """A box of exponent 4 with half-axes 1e-30 m (the schema's least) in a 200 m box room:
    50 m from it sigma = (d / a)^8 is near 2^850, where F sigma = sigma^(5/4) overflows."""
    import dataclasses

    from nfgen.world.model import Box, BoxWorkspace

    base = default_world()
    return dataclasses.replace(
        base,
        name="tiny_box",
        workspace=BoxWorkspace((0.0, 0.0), (100.0, 100.0), 2, 0.0),
        goal=(0.0, 0.0, 0.0),
        obstacles=(
            Box((-30.0, 10.0), (1e-30, 1e-30), 0.0, 4, 0.0),
            Box((20.0, -20.0), (2.0, 1.0), 0.3, 4, 0.0),
        ),
    )


def test_far_from_a_tiny_box_both_forms_equal_the_exact_pass() -> None:
    """Where sigma is beyond the sqrt form's range (1/(F sigma) overflows to 0 above about
    2^819 for p = 4), the lanes flag the pose (stable_lanes.SIGMA_CEIL) and eval_packed
    equals eval; without the flag the tiny box's terms were silently dropped."""
    world = _far_from_a_tiny_box()
    for flags in ((), ("-fmath-errno",)):
        lib = build_variant(world, "double", "tiny_box" + "".join(flags), flags)
        packed = PackedEval(lib)
        for q in ((20.0, 40.0, 0.3), (-80.0, -60.0, 1.0), (10.0, 15.0, -2.0)):
            code, out = packed.evaluate(q)
            code_s, out_s = lib.evaluate(q)
            assert code == code_s == 0, (flags, q, code, code_s)
            assert _rel(out["grad"], out_s["grad"]) < 1e-12, (flags, q)
            assert _rel(out["hess"], out_s["hess"]) < 1e-12, (flags, q)
