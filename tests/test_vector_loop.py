"""The vectorised obstacle loop, the packed parameters and the fixed-gain build (issue #13).

Every build is compared with the 50-digit reference of eqs. (4), (11), (24) at poses of
the closed free space, 30 % of them within 1e-12 ... 1e-1 m of a boundary (where the
vectorised pass hands over to the exact pass); the worlds have obstacle counts that are
not multiples of the lanes (the tail) and more obstacles than one renormalisation block.
"""

from __future__ import annotations

import numpy as np
import pytest

from nfgen.benchmarks.accuracy import float32_world, sample_poses
from nfgen.benchmarks.packed import PackedEval
from nfgen.derive.codegen.c.emit import printed_blocks
from nfgen.derive.codegen.c.render import render_c
from nfgen.derive.reference import evaluate, free_space_violation
from nfgen.runtime.bindings import NfLibrary
from nfgen.synthetic import synthetic_world
from nfgen.world import default_world

WORLDS = {
    "paper": default_world(),
    "syn37": synthetic_world(37, seed=2, gains={"kappa": 8.0}),
    "syn70": synthetic_world(70, seed=3),
}


def _library(world, precision: str, fixed_gains: bool) -> NfLibrary:
    lib = NfLibrary(world, precision)
    if fixed_gains:  # the same loader, the specialised source
        lib.__dict__["sources"] = render_c(
            world, precision, printed_blocks(precision), fixed_gains=True
        )
    return lib


def _rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def _poses(world, count: int) -> list:
    return sample_poses(world, count, seed=11, exclude=[world.goal], radius=0.05)


@pytest.mark.parametrize("fixed_gains", [False, True], ids=["runtime-gains", "fixed-gains"])
@pytest.mark.parametrize("world_key", list(WORLDS))
def test_double_builds_agree_with_the_reference(world_key, fixed_gains) -> None:
    world = WORLDS[world_key]
    lib = _library(world, "double", fixed_gains)
    for q in _poses(world, 30 if world.n_obstacles < 50 else 12):
        ref = evaluate(world, q)
        h = [[float(v) for v in row] for row in ref.hessian]
        for entry in (PackedEval(lib), lib):  # eval_packed (vector loop), eval (exact pass)
            code, out = entry.evaluate(q)
            assert code == 0, q
            assert _rel(out["grad"], [float(v) for v in ref.grad]) <= 1e-9, q  # eq. (11)
            assert _rel(out["hess"], h) <= 1e-7, q  # eq. (24)
            assert abs(out["V"] - float(ref.V)) <= 1e-12 * max(float(ref.V), 1e-300), q


@pytest.mark.parametrize("fixed_gains", [False, True], ids=["runtime-gains", "fixed-gains"])
@pytest.mark.parametrize("world_key", ["paper", "syn37"])
def test_float_builds_agree_with_the_reference(world_key, fixed_gains) -> None:
    world = WORLDS[world_key]
    lib = _library(world, "float", fixed_gains)
    packed = PackedEval(lib)
    fworld = float32_world(world)
    compared = 0
    for q in _poses(world, 40):
        qf = tuple(float(np.float32(v)) for v in q)
        code, out = packed.evaluate(qf)
        if code == 3 or free_space_violation(fworld, qf):
            continue  # rounding to float moved the pose across a boundary
        assert code == 0 and lib.evaluate(qf)[0] == 0, q
        gf = [float(v) for v in evaluate(fworld, qf).grad]
        if np.linalg.norm(gf) >= 1e-30:
            assert _rel(out["grad"], gf) <= 1e-4, q  # the float target for kappa <= 10
            assert _rel(lib.evaluate(qf)[1]["grad"], gf) <= 1e-4, q
            compared += 1
    assert compared >= 20


@pytest.mark.parametrize("precision", ["double", "float"])
def test_fixed_gain_build_refuses_other_gains(precision) -> None:
    world = WORLDS["paper"]
    lib = _library(world, precision, fixed_gains=True)
    assert lib.evaluate((2.0, 0.5, 0.1))[0] == 0
    p = lib.params()
    p.kappa = 6.0  # the code holds kappa = 5 as a constant
    for entry in (lib, PackedEval(lib)):
        code, out = entry.evaluate((2.0, 0.5, 0.1), p)
        assert code == 2 and out["V"] == 0.0  # ERR_PARAMS, outputs zeroed
    runtime = _library(world, precision, fixed_gains=False)  # takes the new kappa
    p = runtime.params()
    p.kappa = 6.0
    assert runtime.evaluate((2.0, 0.5, 0.1), p)[0] == 0


@pytest.mark.parametrize("precision", ["double", "float"])
@pytest.mark.parametrize("world_key", ["paper", "syn37"])
def test_the_packed_default_is_pack_of_the_default_and_both_entries_decide_alike(
    world_key, precision
) -> None:
    world = WORLDS[world_key]
    lib = NfLibrary(world, precision)
    packed = PackedEval(lib)
    default = packed.Packed.in_dll(lib.lib, lib.names.prefix + "packed_default")
    assert bytes(packed.packed()) == bytes(default)
    codes = set()
    for q in [*_poses(world, 60), (*world.obstacles[0].center, 0.0)]:
        code, _out = packed.evaluate(q)
        assert code == lib.evaluate(q)[0], q  # OK, or the same error (3: inside)
        codes.add(code)
    assert {0, 3} <= codes  # (4 where a float world leaves its domain, docs/numerics.md)


@pytest.mark.parametrize("precision", ["double", "float"])
@pytest.mark.parametrize("world_key", ["paper", "syn70"])
def test_near_the_wall_alone_the_vector_pass_keeps_the_targets(world_key, precision) -> None:
    """A pose 1e-12 ... 3e-2 m inside the workspace wall, away from every obstacle: the
    vectorised pass keeps the wall as the nearest factor itself (nf.c.jinja) instead of
    handing over to the exact pass; both entries meet the reference's targets there."""
    import math
    import random

    world = WORLDS[world_key]
    lib = NfLibrary(world, precision)
    packed = PackedEval(lib)
    real = np.float32 if precision == "float" else float
    fworld = float32_world(world) if precision == "float" else world
    (cx, cy), r0 = world.workspace.center, world.workspace.radius
    rng = random.Random(7)
    compared = 0
    while compared < 25:
        d, phi = 10 ** rng.uniform(-12, -1.5), rng.uniform(0, 2 * math.pi)
        q = tuple(float(real(v)) for v in (cx + (r0 - d) * math.cos(phi),
                                           cy + (r0 - d) * math.sin(phi),
                                           rng.uniform(-math.pi, math.pi)))  # fmt: skip
        clear = all(math.dist(q[:2], o.center) > 1.1 * o.rho for o in world.obstacles)
        if not clear or free_space_violation(fworld, q):
            continue  # near an obstacle too, or rounded out of the free space
        ref = evaluate(fworld, q)
        g = [float(v) for v in ref.grad]
        for entry in (packed, lib):
            code, out = entry.evaluate(q)
            assert code == 0, q
            if precision == "double":
                assert _rel(out["grad"], g) <= 1e-9, q  # eq. (11)
                h = [[float(v) for v in row] for row in ref.hessian]
                assert _rel(out["hess"], h) <= 1e-7, q  # eq. (24)
            elif np.linalg.norm(g) >= 1e-30:
                assert _rel(out["grad"], g) <= 1e-4, q
        compared += 1
