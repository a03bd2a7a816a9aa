"""Libraries are compiled for the host's instruction set (runtime/build.py: -march=native,
AVX lanes for the obstacle loop, issue #13). That may change speed only: the outputs must be
the same bits as the compiler's default target (SSE2 on x86-64), for the exact pass (eval)
and the vectorised one (eval_packed), double and float, at poses near every boundary."""

from __future__ import annotations

import numpy as np
import pytest
from build_variants import build_variant, output_rows
from shape_sampling import sample
from shape_worlds import mixed_box_world

from nfgen.benchmarks.accuracy import sample_poses
from nfgen.benchmarks.packed import PackedEval
from nfgen.runtime.build import compiler, host_isa
from nfgen.synthetic import synthetic_world

# syn70: full lanes, a tail and more than one renormalisation block of the vector pass;
# mixed_box: every shape kind and the box workspace.
WORLDS = {
    "syn70": synthetic_world(70, seed=3),
    "mixed_box": mixed_box_world(),
}


def test_native_differs_from_the_default_target_here() -> None:
    """Otherwise the comparison below compares a build with itself."""
    if host_isa(compiler(), "native")[1] == host_isa(compiler(), "")[1]:
        pytest.skip("-march=native adds nothing to the compiler's default on this machine")


@pytest.mark.parametrize("precision", ["double", "float"])
@pytest.mark.parametrize("world_key", list(WORLDS))
def test_native_build_gives_the_same_bits(world_key, precision) -> None:
    world = WORLDS[world_key]
    if not host_isa(compiler(), "native")[0]:
        pytest.skip("the compiler refuses -march=native")
    circles = all(o.kind == "circle" for o in world.obstacles) and world.workspace.kind == "circle"
    if circles:
        poses = sample_poses(world, 60, seed=5, exclude=[world.goal], radius=0.05)
    else:
        poses = sample(world, 60, seed=5, box=2.6)
    if precision == "float":
        poses = [tuple(float(np.float32(v)) for v in q) for q in poses]
    builds = {
        m: build_variant(world, precision, f"isa-{m or 'default'}", march=m) for m in ("", "native")
    }
    entries = {m: [lib] for m, lib in builds.items()}
    if circles:
        for m, lib in builds.items():
            entries[m].append(PackedEval(lib))
    for default, native in zip(entries[""], entries["native"], strict=True):
        a, b = output_rows(default, poses), output_rows(native, poses)
        assert (a[:, 0] == 0).sum() >= len(poses) // 2  # mostly valid poses compared
        # The same bits: equal as numbers (no tolerance) and NaN nowhere.
        assert np.array_equal(a, b), np.argwhere(a != b)[:5]


def test_a_target_the_compiler_refuses_is_an_error_naming_nfgen_march() -> None:
    from nfgen.runtime.build import CompileError

    with pytest.raises(CompileError, match="NFGEN_MARCH=no-such-cpu"):
        host_isa(compiler(), "no-such-cpu")
