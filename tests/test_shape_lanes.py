"""The shape lanes' blocks (derive/stable_lanes.py) against shape_block at 50 digits: the
log-derivative terms g = grad f / f, t = H(f) / f - g g^T and f, den, for every kind the
lanes hold, every root path (plain u, v with the exponent-bit start, or by square roots
under __NO_MATH_ERRNO__; fast_block's scaled variables), obstacles and the box room (a b
negated), the padding's exact factor 1; and the exponent-bit start's error bound over the
whole range it is used on."""

from __future__ import annotations

import random
import struct

import mpmath as mp
import numpy as np
import pytest
import sympy as sp
from mp_blocks import mp_evaluator

from nfgen.derive import stable_lanes, stable_shapes
from nfgen.derive.stable_lanes import (
    LANE_NAMES,
    ROOT_STEPS,
    lane_block,
    lane_columns,
    tree_sympy,
)
from nfgen.derive.symbols import x, y

#: lambdify's modules: root_start as the C helper computes it (its bits), then mpmath.
MODULES = (
    {"root_start": lambda s, p: mp.mpf(stable_lanes.root_start_value(float(s), int(p)))},
    "mpmath",
)


def _evaluator(block, args: list, pre: tuple):
    return mp_evaluator(block, args, pre, MODULES)


def _reference(key: str, role: str):
    ref = stable_shapes.shape_block(key, role)
    ev = _evaluator(ref, [*stable_shapes._params(role), x, y], ())

    def run(*vals) -> dict:
        o = ev(*vals)
        f = o["f"]
        gx, gy = o["f_x"] / f, o["f_y"] / f
        return {"f": f, "den": o["den"], "g_x": gx, "g_y": gy, "t_xx": o["f_xx"] / f - gx * gx,
                "t_xy": o["f_xy"] / f - gx * gy, "t_yy": o["f_yy"] / f - gy * gy}  # fmt: skip

    return run


def _lane(key: str, role: str, bits: int, hw_root: bool = False):
    """The lane block fed as pack feeds it: PACKED from the public parameters (a b negated
    for the room: its factor there is beta_0), then the lane columns from PACKED."""
    params = stable_shapes._params(role)
    packed = list(zip(stable_shapes.PACKED, stable_shapes.packed_values(role), strict=True))
    if role == "workspace":
        packed[-1] = (packed[-1][0], -packed[-1][1])
    cols = [
        (c, tree_sympy(t)) for c, t, _ in lane_columns(key, bits) if c not in stable_shapes.PACKED
    ]
    block = lane_block(key, bits, hw_root)
    return _evaluator(block, [*params, x, y], (*packed, *cols))


CASES = [("ellipse", "obstacle", 53, False), ("box2", "obstacle", 53, False),
         ("box4", "obstacle", 53, False), ("box2", "workspace", 53, False),
         ("box4", "workspace", 53, False), ("box3", "obstacle", 53, False),
         ("box8", "obstacle", 53, False), ("box2", "obstacle", 24, False),
         ("box4", "workspace", 24, False), ("box2", "obstacle", 53, True),
         ("box4", "obstacle", 53, True), ("box2", "workspace", 53, True),
         ("box4", "workspace", 53, True)]  # fmt: skip


@pytest.mark.parametrize(("key", "role", "bits", "hw_root"), CASES)
def test_lane_block_equals_the_log_derivatives_of_shape_block(key, role, bits, hw_root) -> None:
    """Relative to each quantity's size (|f| + den for f, den; the norm of g, t for them):
    below the root's error (the Newton root to 2^-(bits + 4): float's scaled root 1e-8,
    double's 1e-16; the ellipse and the square roots exact at 50 digits); a wrong formula
    shows as 1e-3 or more. The room's poses include its centre's neighbourhood (the plain
    root's clamp, module doc)."""
    lane, ref = _lane(key, role, bits, hw_root), _reference(key, role)
    rng = random.Random(11)
    mp.mp.dps = 50
    worst, flagged = 0.0, 0
    for k in range(40):
        ang = mp.mpf(rng.uniform(-3.1, 3.1))
        a, b = mp.mpf(rng.uniform(0.05, 1)), mp.mpf(rng.uniform(0.05, 1))
        cx, cy = mp.mpf(rng.uniform(-1, 1)), mp.mpf(rng.uniform(-1, 1))
        if role == "workspace" and k % 4 == 0:  # near and at the room's centre
            px = cx + (0 if k == 0 else mp.mpf(10) ** -rng.randint(1, 60))
            py = cy - (0 if k == 0 else mp.mpf(10) ** -rng.randint(1, 60))
        else:
            px, py = mp.mpf(rng.uniform(-3, 3)), mp.mpf(rng.uniform(-3, 3))
        vals = (cx, cy, mp.cos(ang), mp.sin(ang), a, b, px, py)
        want = ref(*vals)
        try:
            got = lane(*vals)
        except ZeroDivisionError:  # 1/(F sigma) at sigma = 0: the room's centre, flagged
            assert hw_root and (px, py) == (cx, cy)
            flagged += 1
            continue
        if abs(want["f"]) < mp.mpf(10) ** -6 * want["den"]:
            continue  # on a boundary: flagged to the exact pass in the lanes
        if "sigma" in got and got["sigma"] < stable_lanes.SIGMA_FLOOR:
            flagged += 1  # the room's centre: flagged to the exact pass
            continue
        size_f = abs(want["f"]) + want["den"]
        size_g = mp.sqrt(want["g_x"] ** 2 + want["g_y"] ** 2) + mp.mpf(10) ** -30
        size_t = mp.sqrt(want["t_xx"] ** 2 + 2 * want["t_xy"] ** 2 + want["t_yy"] ** 2)
        size_t += mp.mpf(10) ** -30
        for n, size in (("f", size_f), ("den", size_f), ("g_x", size_g), ("g_y", size_g),
                        ("t_xx", size_t), ("t_xy", size_t), ("t_yy", size_t)):  # fmt: skip
            worst = max(worst, float(abs(got[n] - want[n]) / size))
    bound = 1e-40 if key == "ellipse" or hw_root else (1e-15 if bits == 53 else 1e-6)
    assert worst < bound, worst
    if role == "workspace" and (bits, stable_lanes.key_degree(key)) in ROOT_STEPS:
        assert flagged > 0  # the sample reached the flagged ball


@pytest.mark.parametrize(
    ("key", "bits", "hw_root"),
    [(k, b, False) for k in ("ellipse", "box2", "box4", "box3") for b in (53, 24)]
    + [("box2", 53, True), ("box4", 53, True)],  # square roots: double plain boxes only
)
def test_the_padding_is_the_factor_1_with_zero_derivatives(key, bits, hw_root) -> None:
    """PACKED's padding (J = 0, a b = -1) through lane_columns and the block: f = 1 and
    zero derivatives, exactly."""
    env = {c: p for c, _, p in lane_columns(key, bits)}
    block = lane_block(key, bits, hw_root)
    # In double (as C computes; float's padding takes the scaled path, whose t = m^2 rt
    # is 0 whatever the root): the plain root's Newton steps end on y = 1, a fixed point.
    mods = [{"root_start": lambda s, p: stable_lanes.root_start_value(float(s), int(p))}, "math"]
    vals = {**{c: float(v) for c, v in env.items()}, x: 0.3, y: -1.7}
    for sym, e in block.locals:
        vals[sym] = sp.lambdify(list(vals), e, mods)(*vals.values())
    out = {n: sp.lambdify(list(vals), e, mods)(*vals.values()) for n, e in block.outputs}
    # den: 1, or 2 on the plain root's path (t = 1 there): either way not flagged.
    assert out["f"] == 1 and out["den"] in (1, 2), out
    assert all(out[n] == 0 for n in LANE_NAMES[2:]), out
    assert out.get("sigma", 1) >= stable_lanes.SIGMA_FLOOR  # not flagged


@pytest.mark.parametrize("p", sorted({p for _, p in ROOT_STEPS}))
def test_the_exponent_bit_start_is_within_3_5_percent_and_the_steps_reach_the_precision(
    p,
) -> None:
    """Over sigma from the clamp 2^-500 to 2^1000 (every binade's start, ends and a dense
    sample): |start sigma^(1/p) - 1| < 0.035; from that error ROOT_STEPS Newton steps in
    exact arithmetic end below 2^-57 (y (p + 1 - sigma y^p) / p: e -> (p + 1) e^2 / 2)."""
    sig = np.concatenate([
        np.exp(np.linspace(np.log(stable_lanes.SIGMA_FLOOR), np.log(2.0**1000), 200_001)),
        2.0 ** np.arange(-500, 1000), np.nextafter(2.0 ** np.arange(-499, 1000), 0)])  # fmt: skip
    bits = sig.view(np.int64)
    start = (np.int64(stable_lanes.root_start_constant(p)) - (bits >> {2: 1, 4: 2}[p])).view(
        np.float64
    )
    err = np.max(np.abs(start * sig ** (1 / p) - 1))
    assert err < 0.035, err
    # The C helper and its Python mirror agree on a few values.
    for s in (1e-150, 0.3, 1.0, 7.5, 1e200):
        (sbits,) = struct.unpack("<q", struct.pack("<d", s))
        k = stable_lanes.root_start_constant(p) - (sbits >> {2: 1, 4: 2}[p])
        assert stable_lanes.root_start_value(s, p) == struct.unpack("<d", struct.pack("<q", k))[0]
    mp.mp.dps = 40
    for e0 in (mp.mpf("0.035"), mp.mpf("-0.035")):
        yv, s = 1 + e0, mp.mpf(1)  # sigma = 1: the error's recursion is scale-free
        for _ in range(ROOT_STEPS[(53, p)]):
            yv = yv * (p + 1 - s * yv**p) / p
        assert abs(yv - 1) < mp.mpf(2) ** -57, (e0, yv)
