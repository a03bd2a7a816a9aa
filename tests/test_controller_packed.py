"""The simulator steps the controller through ``controller_step_packed`` (the vectorised
obstacle loop of eval_packed, issue #13); the robot through ``controller_step``. At the
same poses both return the same codes and agree to rounding (tests/c/controller_packed.c),
for a world with more obstacles than one renormalisation block and a tail of lanes."""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np
import pytest

from nfgen.benchmarks.accuracy import sample_poses
from nfgen.runtime.bindings import FLOAT_FLAGS, generated_sources
from nfgen.runtime.build import build_shared, load
from nfgen.runtime.sim import Simulator, runtime_sources
from nfgen.synthetic import synthetic_world
from nfgen.world import default_world

CHECK = (Path(__file__).parent / "c" / "controller_packed.c").read_text()


@pytest.mark.parametrize("precision", ["double", "float"])
@pytest.mark.parametrize(
    "world", [default_world(), synthetic_world(70, seed=3)], ids=["paper", "syn70"]
)
def test_packed_and_plain_steps_agree(world, precision) -> None:
    sim = Simulator(world, precision)
    sources = generated_sources(world, precision) | runtime_sources()
    sources["controller_packed.c"] = CHECK
    flags = ("-O2", f'-DNF_WORLD_HEADER="{sim.names.stem}.h"')
    flags += FLOAT_FLAGS if precision == "float" else ()
    lib = load(build_shared(sources, flags=flags, tag="ctl-packed"))
    fn = lib.nf_check_packed
    fn.restype = ctypes.c_double
    poses = np.ascontiguousarray(
        sample_poses(world, 300, seed=3, exclude=[world.goal], radius=0.05), dtype=float
    )
    ok = ctypes.c_int()
    worst = fn(
        ctypes.byref(sim.params()),
        poses.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
        len(poses),
        ctypes.byref(ok),
    )
    assert worst >= 0.0, "a return code differs between the two entries"
    assert ok.value >= 150  # most poses compared (the rest: on or inside a boundary)
    # Rounding only: the lane sums and the exact pass differ in the order of additions.
    print(precision, world.name, worst, ok.value)
    assert worst <= (1e-3 if precision == "float" else 1e-9)
