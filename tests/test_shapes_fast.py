"""The shape groups' fast form (issue #11, "mixed step <= 1.5 x all-circle"): the
division- and libm-free inverse root, stable_shapes.fast_block against shape_block at 50
digits, the packed struct's shape arrays (padding, packed_default = pack(params_default))
and eval_packed deciding as eval on a mixed world in both precisions."""

from __future__ import annotations

import ctypes
import math
import random

import mpmath as mp
import numpy as np
import pytest
import sympy as sp
from mp_blocks import mp_evaluator
from shape_sampling import float32_world, sample
from shape_worlds import mixed_box_world
from shaped_worlds import room_world

from nfgen.benchmarks.mixed import mixed_world
from nfgen.benchmarks.packed import PackedEval
from nfgen.derive import stable_shapes
from nfgen.derive.codegen import layout
from nfgen.derive.codegen.c import render
from nfgen.derive.stable_shapes import INVERSE_ROOT_STEPS, PACKED, fast_block, inverse_root
from nfgen.derive.symbols import x, y
from nfgen.runtime.bindings import NfLibrary
from nfgen.world import default_world


@pytest.mark.parametrize("bits", sorted(INVERSE_ROOT_STEPS))
@pytest.mark.parametrize("p", range(2, 9))
def test_the_inverse_root_converges_to_below_the_precision_on_1_2(p, bits) -> None:
    """The algorithm's own error (exact arithmetic, 40 digits) is below 2^-(bits + 4) of
    sigma^(-1/p) over [1, 2] and a few ulps beyond (U = u / m rounds |U| to 1 +- ulp)."""
    sigma, out = sp.Symbol("sigma", positive=True), sp.Symbol("y_r")
    locs = inverse_root(sigma, p, bits, out)
    fns = [(s, sp.lambdify([sigma, *[t for t, _ in locs[:k]]], e, "mpmath"))
           for k, (s, e) in enumerate(locs)]  # fmt: skip
    mp.mp.dps = 40
    worst = mp.mpf(0)
    ulp = mp.mpf(2) ** (1 - bits)
    for sv in [*mp.linspace(1, 2, 201), 1 - 4 * ulp, 2 + 8 * ulp]:
        vals = []
        for _s, fn in fns:
            vals.append(fn(sv, *vals))
        worst = max(worst, abs(vals[-1] * sv ** (mp.mpf(1) / p) - 1))
    assert worst < mp.mpf(2) ** -(bits + 4), float(worst)


def _fast_vs_shape(key: str, role: str, trials: int, scalar: bool = False) -> float:
    params = stable_shapes._params(role)
    args = [*params, x, y]
    packed = tuple(zip(PACKED, stable_shapes.packed_values(role), strict=True))
    f_fast = mp_evaluator(fast_block(key, role, 53, scalar), args, packed)
    f_ref = mp_evaluator(stable_shapes.shape_block(key, role), args)
    rng = random.Random(5)
    mp.mp.dps = 50
    worst = 0.0
    for _ in range(trials):
        ang = mp.mpf(rng.uniform(-3.1, 3.1))
        a, b = mp.mpf(rng.uniform(0.05, 1)), mp.mpf(rng.uniform(0.05, 1))
        cx, cy = mp.mpf(rng.uniform(-1, 1)), mp.mpf(rng.uniform(-1, 1))
        px, py = mp.mpf(rng.uniform(-3, 3)), mp.mpf(rng.uniform(-3, 3))
        vals = (cx, cy, mp.cos(ang), mp.sin(ang), a, b, px, py)
        got, want = f_fast(*vals), f_ref(*vals)
        scale = abs(want["den"])  # the factor's size: a b (t + 1)
        for n in got:
            worst = max(worst, float(abs(got[n] - want[n]) / scale))
    return worst


@pytest.mark.parametrize(
    ("key", "role", "scalar"),
    [("ellipse", "obstacle", False), ("box2", "obstacle", False), ("box3", "obstacle", False),
     ("box4", "obstacle", False), ("box2", "workspace", False), ("box4", "obstacle", True),
     ("box2", "workspace", True)],
)  # fmt: skip
def test_fast_block_equals_shape_block_to_the_inverse_roots_error(key, role, scalar) -> None:
    """f, its derivatives and den of the fast form minus shape_block's, relative to the
    factor's size a b (t + 1), at 50 digits: 0 for an ellipse and the scalar pass's
    square roots, the double Newton root's < 1e-16 for the lanes' boxes (an error in the
    formulas would show as 1e-3 or more)."""
    worst = _fast_vs_shape(key, role, 40, scalar)
    assert worst < (1e-40 if key == "ellipse" or scalar else 1e-16), worst


def test_packed_width_and_padding() -> None:
    assert [render.padded_count(n, "double") for n in (1, 4, 5, 13)] == [4, 4, 8, 16]
    assert [render.padded_count(n, "float") for n in (1, 8, 9)] == [8, 8, 16]


WORLDS = {
    "bench_mixed": lambda: mixed_world(_bench_circles()),  # the box room in the box2 lanes
    "mixed_box": mixed_box_world,  # a room of exponent 2, boxes of 3: the room scalar
    "room": room_world,  # the room of exponent 4 in the box4 lanes, beside a box6 group
}


def test_the_box_room_joins_the_lanes_of_its_exponent_only() -> None:
    """render.room_lane_key: the box group of the room's exponent takes the room as one
    more entry (its lanes' length grows by one, its padding by none here)."""
    bench, box, room = (WORLDS[k]() for k in WORLDS)
    assert [render.room_lane_key(w) for w in (bench, box, room)] == ["box2", None, "box4"]
    assert render.room_lane_key(default_world()) is None
    groups = {g.key: g for g in layout.groups(room)}
    assert render.lane_count(room, groups["box4"]) == groups["box4"].count + 1
    assert render.lane_count(room, groups["box6"]) == groups["box6"].count


def _bench_circles():
    from nfgen.benchmarks.bench import bench_world

    return bench_world(default_world(), 21)  # 16 + 5: groups of 4 and 5 obstacles (padding)


@pytest.mark.parametrize("precision", ["double", "float"])
@pytest.mark.parametrize("world_key", list(WORLDS))
def test_packed_default_is_pack_of_the_default_and_eval_packed_agrees_with_eval(
    world_key, precision
) -> None:
    """Bytes of packed_default = pack(params_default), pads included; eval_packed gives
    eval's code everywhere and eval's values to a few roundings amplified by at most
    2^13 (double; float 2^6) where the lanes take the pose."""
    world = WORLDS[world_key]()
    if precision == "float":
        world = float32_world(world)
    lib = NfLibrary(world, precision)
    packed = PackedEval(lib)
    default = packed.Packed.in_dll(lib.lib, lib.names.prefix + "packed_default")
    assert bytes(packed.packed()) == bytes(default)
    tol = 1e-11 if precision == "double" else 1e-3
    codes = set()
    for q in sample(world, 60, seed=3, box=2.6):
        code, out = packed.evaluate(q)
        code_s, out_s = lib.evaluate(q)
        assert code == code_s, q
        codes.add(code)
        if code == 0:
            g, gs = np.array(out["grad"]), np.array(out_s["grad"])
            assert np.linalg.norm(g - gs) <= tol * np.linalg.norm(gs), q
            h, hs = np.array(out["hess"]), np.array(out_s["hess"])
            assert np.linalg.norm(h - hs) <= tol * 100 * np.linalg.norm(hs), q
    assert 0 in codes


@pytest.mark.parametrize("precision", ["double", "float"])
@pytest.mark.parametrize(
    ("field", "index", "value"),
    [("workspace_box", 3, -math.inf), ("workspace_box", 3, -2.0), ("ellipse", 5, -0.3),
     ("box4", 4, -math.inf)],
)  # fmt: skip
def test_eval_packed_decides_as_eval_with_half_axes_params_check_refuses(
    precision, field, index, value
) -> None:
    """A half-axis < 0 or -inf (params_check: ERR_PARAM_*): the fast pass's nearness test
    f >= NEAR den held for a negative f where den < 0, so that eval_packed returned
    ERR_NONFINITE where eval said ERR_OUTSIDE (fuzz finding F11 on the room world,
    docs/reliability.md); den has |a b| since. Both must give the same code."""
    room = room_world()
    lib = NfLibrary(room, precision)
    packed = PackedEval(lib)
    p = lib.params()
    row = getattr(p, field) if field == "workspace_box" else getattr(p, field)[0]
    row[index] = value
    check = getattr(lib.lib, lib.names.prefix + "params_check")
    assert check(ctypes.byref(p)) != 0
    rng = np.random.default_rng(11)
    pts = [(2.0, 2.0, 0.0), (0.4, 0.8, 0.0)] + [
        (float(a), float(b), 0.0) for a, b in rng.uniform(-3.5, 3.5, (200, 2))
    ]
    codes = [(lib.evaluate(q, p)[0], packed.evaluate(q, p)[0]) for q in pts]
    assert all(a == b or {a, b} <= {0, 4} for a, b in codes), codes
    assert any(a == 3 for a, _ in codes)  # the cases reach the outside verdict


def _room_free_centre():
    """The bundled room with its room's centre moved to (-0.5, 0), which is free (the
    table's centre sits at the bundled room's)."""
    import dataclasses

    room = room_world()
    ws = dataclasses.replace(room.workspace, center=(-0.5, 0.0))
    return dataclasses.replace(room, name="room_free_centre", workspace=ws)


@pytest.mark.parametrize("world_key", ["bench_mixed", "room_free_centre"])
def test_eval_packed_agrees_with_eval_at_and_near_the_room_centre(world_key) -> None:
    """The plain root's flagged ball (stable_lanes.SIGMA_FLOOR: sigma < 2^-500 within
    2^-125 (p = 2), 2^-62 (p = 4) half-axes of the room's centre) and just outside it:
    eval_packed (the lanes, or the exact pass where flagged) gives eval's code and values,
    finite, from the centre itself to 1e-3 off it."""
    world = _room_free_centre() if world_key == "room_free_centre" else WORLDS[world_key]()
    assert world.workspace.kind == "box" and render.room_lane_key(world) is not None
    lib = NfLibrary(world, "double")
    packed = PackedEval(lib)
    cx, cy = world.workspace.center
    done = 0
    for d in (0.0, 1e-60, 1e-45, 1e-39, 1e-30, 1e-19, 1e-12, 1e-3):
        for q in ((cx + d, cy, 0.4), (cx, cy - d, 0.4), (cx + d, cy + 0.7 * d, 0.4)):
            code_s, out_s = lib.evaluate(q)
            code, out = packed.evaluate(q)
            assert code == code_s, q
            if code != 0:
                continue
            done += 1
            g, gs = np.array(out["grad"]), np.array(out_s["grad"])
            assert np.all(np.isfinite(g)) and np.all(np.isfinite(out["hess"])), q
            assert np.linalg.norm(g - gs) <= 1e-11 * np.linalg.norm(gs), q
            h, hs = np.array(out["hess"]), np.array(out_s["hess"])
            assert np.linalg.norm(h - hs) <= 1e-9 * np.linalg.norm(hs), q
    assert done == 24, done  # the centre is in the free space of both worlds
