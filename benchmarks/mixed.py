"""The step of a mixed-shape world beside an all-circle world of the same N (issue #11:
the mixed step may cost at most 1.5 times the circle step).

The circle world is ``bench_world(base, n)`` (the lattice world of the main table); the
mixed one replaces, of every five obstacles, four by a shape inscribed in the same circle
(so the worlds stay valid and alike): an ellipse, a box of exponent 2, a box of exponent 4
and a quadratic polynomial, in a box room (exponent 2) that holds the circular workspace.
Both are timed through each world's fastest entry point, ``nf_eval_packed`` of the
packed default parameters (the circles' and the shape groups' lanes; a C loop over the
poses, ``packed_batch.c``), on the same free-space poses, their passes interleaved.
``scalar`` adds the same through ``nf_eval`` (the exact scalar pass alone, as the regions'
batch evaluator calls it), and ``float`` the float build's ``eval_packed`` (the robot's
precision; poses rounded to float one at a time), reported beside it; ``newton`` the mixed
world built with ``-fmath-errno`` (the compilers' default; runtime/build.math_flags), whose
boxes of exponent 2 and 4 take Newton's roots instead of square roots, and the circle world
built with ``-fno-math-errno``, which nfgen's builds do not pass for it.

``parts`` splits the difference in the same passes, telescoping: the circle world in the
box room, then with the ellipses, then the boxes of exponent 2, of 4 and the polynomials
replaced in turn (the last is the mixed world). Each step's increase per obstacle of its
kind is what one such shape costs more than a circle with the earlier ones present (the
ellipses' step also pays for calling the shape lanes at all, and the boxes of exponent 2
take back the room's scalar cost: the room joins their lanes, render.room_lane_key); the
average excess per shape that the target would allow is printed beside the measured one.
"""

from __future__ import annotations

import ctypes
import dataclasses
import time
from importlib import resources

import numpy as np

from nfgen.world import World
from nfgen.world.model import Box, BoxWorkspace, Ellipse, Polynomial

#: The issue's target: mixed step / circle step.
TARGET_RATIO = 1.5


def _inscribed(i: int, o) -> object:
    """Obstacle i replaced by a shape inside its circle (centre c, radius rho)."""
    r, (cx, cy) = o.rho, o.center
    k = i % 5
    if k == 1:
        return Ellipse(o.center, (0.9 * r, 0.55 * r), 0.37 * i, 0.0)
    if k == 2:
        return Box(o.center, (0.6 * r, 0.45 * r), 0.21 * i, 2, 0.0)
    if k == 3:
        return Box(o.center, (0.55 * r, 0.5 * r), -0.13 * i, 4, 0.0)
    if k == 4:  # (x - cx)^2 + 2 (y - cy)^2 - (0.6 r)^2, expanded
        terms = (
            (2, 0, 1.0),
            (0, 2, 2.0),
            (1, 0, -2.0 * cx),
            (0, 1, -4.0 * cy),
            (0, 0, cx * cx + 2.0 * cy * cy - (0.6 * r) ** 2),
        )
        return Polynomial(o.center, "quadratic", terms, bound=0.6 * r)
    return o


#: The kinds of _inscribed, by i % 5 (0 stays a circle).
PART_KINDS = {1: "ellipse", 2: "box p=2", 3: "box p=4", 4: "polynomial (quadratic)"}


def mixed_world(circles: World, upto: int = 4) -> World:
    """The mixed counterpart of a circle world (module doc), in the box room; ``upto``:
    only the kinds 1..upto (i % 5, PART_KINDS) replaced, the others kept as circles."""
    ws = circles.workspace
    room = BoxWorkspace(ws.center, (ws.radius, ws.radius), 2, 0.0)  # holds the disc
    obstacles = tuple(
        _inscribed(i, o) if 0 < i % 5 <= upto else o for i, o in enumerate(circles.obstacles)
    )
    suffix = "_mixed" if upto >= 4 else f"_upto{upto}"
    return dataclasses.replace(
        circles, name=circles.name + suffix, workspace=room, obstacles=obstacles
    )


def _batch(
    world: World, packed: bool = True, precision: str = "double", flags: tuple[str, ...] = ()
):
    from nfgen.runtime.bindings import NfLibrary

    if packed:
        name = "packed_batch"
        src = resources.files("nfgen.benchmarks").joinpath("packed_batch.c").read_text()
    else:
        name = "critical_batch"
        src = resources.files("nfgen.analysis").joinpath("c/critical_batch.c").read_text()
    lib = NfLibrary(world, precision, extra_sources=((f"nfgen_{name}.c", src),), extra_flags=flags)
    fn = getattr(lib.lib, lib.names.prefix + name)
    dptr = ctypes.POINTER(ctypes.c_double)
    fn.argtypes = [ctypes.POINTER(lib.Params), ctypes.c_int, dptr, dptr,
                   ctypes.POINTER(ctypes.c_int)]  # fmt: skip
    fn.restype = ctypes.c_int
    params = lib.params()

    def run(poses: np.ndarray, out: np.ndarray, codes: np.ndarray) -> None:
        iptr = codes.ctypes.data_as(ctypes.POINTER(ctypes.c_int))
        fn(ctypes.byref(params), poses.shape[0], poses.ctypes.data_as(dptr),
           out.ctypes.data_as(dptr), iptr)  # fmt: skip

    return run


def measure(
    base: World, n: int = 64, passes: int = 31, poses: int = 1000, parts: bool = True
) -> dict:
    """ns per evaluation of V, grad V and H(V) for both worlds, and their ratio; a
    ``skipped`` reason where the generated code cannot hold the shapes yet; ``parts``: the
    breakdown by kind (module doc)."""
    from nfgen.analysis.points import free_space_points
    from nfgen.benchmarks.bench import bench_world

    circles = bench_world(base, n)
    mixed = mixed_world(circles)
    kinds = sorted({o.kind for o in mixed.obstacles} | {"box workspace"})
    out: dict = {"n": n, "target_ratio": TARGET_RATIO, "kinds": kinds}
    try:
        runs = {
            "circles": _batch(circles),
            "mixed": _batch(mixed),
            # Built as with the compilers' default flags: the boxes' Newton roots; and the
            # circles with the flag their sources do not get (it slowed their head).
            "mixed_newton": _batch(mixed, flags=("-fmath-errno",)),
            "circles_no_errno": _batch(circles, flags=("-fno-math-errno",)),
            "circles_scalar": _batch(circles, packed=False),
            "mixed_scalar": _batch(mixed, packed=False),
            "circles_float": _batch(circles, precision="float"),
            "mixed_float": _batch(mixed, precision="float"),
        }
        if parts:
            runs |= {f"part{k}": _batch(mixed_world(circles, k)) for k in range(4)}
    except Exception as exc:  # e.g. no shapes in the generated code yet (#11)
        return out | {"skipped": f"{type(exc).__name__}: {exc}"[:200]}
    pts = np.array(free_space_points(circles, poses, seed=n), dtype=float)
    from nfgen.world.shapes import in_free_space

    keep = in_free_space(mixed, pts[:, 0], pts[:, 1])
    pts = np.ascontiguousarray(pts[keep])  # free in both worlds (the shapes are inside)
    res = np.empty((pts.shape[0], 4))
    codes = np.empty(pts.shape[0], dtype=np.intc)
    fcodes = np.zeros(pts.shape[0], dtype=np.intc)
    for k, fn in runs.items():
        fn(pts, res, codes)  # warm up
        if not k.endswith("_float") and codes.any():
            return out | {"skipped": f"{k}: the generated code refused a free-space pose"}
        fcodes |= codes if k.endswith("_float") else 0
    # The float runs time the poses both float builds accept: rounding to float may move a
    # pose within ~1e-7 of a boundary out of the free space (docs/numerics.md).
    fpts = np.ascontiguousarray(pts[fcodes == 0])
    times = {k: np.zeros(passes) for k in runs}
    for p in range(passes):
        for k, fn in runs.items():
            q = fpts if k.endswith("_float") else pts
            t = time.perf_counter()
            fn(q, res, codes)
            times[k][p] = (time.perf_counter() - t) / q.shape[0] * 1e9
    med = {k: float(np.median(v)) for k, v in times.items()}
    ratio = med["mixed"] / med["circles"]
    if parts:  # telescoping (module doc): part0 the room, part k kinds 1..k, then mixed
        med["part4"] = med["mixed"]
        counts = {k: sum(1 for i in range(n) if i % 5 == k) for k in PART_KINDS}
        shapes = sum(counts.values())
        room = med["part0"] - med["circles"]
        out["parts"] = {
            "room_excess_ns": room,
            "excess_per_obstacle_ns": {
                PART_KINDS[k]: (med[f"part{k}"] - med[f"part{k - 1}"]) / counts[k]
                for k in PART_KINDS
            },
            "counts": {PART_KINDS[k]: c for k, c in counts.items()},
            # The average excess per shape over a circle the target allows, after the room's.
            "allowed_per_shape_ns": ((TARGET_RATIO - 1.0) * med["circles"] - room) / shapes,
            "measured_per_shape_ns": (med["mixed"] - med["part0"]) / shapes,
        }
    return out | {
        "entry_point": "eval_packed",
        "circles_ns": med["circles"],
        "mixed_ns": med["mixed"],
        "ratio": ratio,
        "newton_mixed_ns": med["mixed_newton"],
        "newton_ratio": med["mixed_newton"] / med["circles"],
        "circles_no_errno_ns": med["circles_no_errno"],
        "scalar_circles_ns": med["circles_scalar"],
        "scalar_mixed_ns": med["mixed_scalar"],
        "scalar_ratio": med["mixed_scalar"] / med["circles_scalar"],
        "float_circles_ns": med["circles_float"],
        "float_mixed_ns": med["mixed_float"],
        "float_ratio": med["mixed_float"] / med["circles_float"],
        "float_poses": int(fpts.shape[0]),
        "within_target": ratio <= TARGET_RATIO,
        "poses": int(pts.shape[0]),
        "passes": passes,
    }


def text(row: dict) -> str:
    head = f"\nmixed-shape world (issue 11), N = {row['n']} ({', '.join(row['kinds'])}):"
    if "skipped" in row:
        return head + f" not timed: {row['skipped']}\n"
    verdict = "within" if row["within_target"] else "ABOVE"
    return (
        head
        + f"\n  step (V, grad V, H, double C, eval_packed): circles {row['circles_ns']:.0f} ns, "
        + f"mixed {row['mixed_ns']:.0f} ns: ratio {row['ratio']:.2f} ({verdict} the target "
        + f"{row['target_ratio']:g}; median of {row['passes']} passes over {row['poses']} poses)\n"
        + (
            "  without -fno-math-errno (the boxes' Newton roots): mixed "
            + f"{row['newton_mixed_ns']:.0f} ns: ratio {row['newton_ratio']:.2f}; circles "
            + f"with it {row['circles_no_errno_ns']:.0f} ns\n"
            if "newton_ratio" in row
            else ""
        )
        + (
            f"  scalar eval: circles {row['scalar_circles_ns']:.0f} ns, mixed "
            + f"{row['scalar_mixed_ns']:.0f} ns: ratio {row['scalar_ratio']:.2f}\n"
            if "scalar_ratio" in row
            else ""
        )
        + (
            f"  float eval_packed: circles {row['float_circles_ns']:.0f} ns, mixed "
            + f"{row['float_mixed_ns']:.0f} ns: ratio {row['float_ratio']:.2f} "
            + f"({row['float_poses']} poses)\n"
            if "float_ratio" in row
            else ""
        )
        + (_parts_text(row["parts"]) if "parts" in row else "")
    )


def _parts_text(p: dict) -> str:
    kinds = ", ".join(
        f"{k} {v:+.1f} ns (x{p['counts'][k]})" for k, v in p["excess_per_obstacle_ns"].items()
    )
    return (
        "  parts (same passes, replaced in turn): the box room "
        + f"{p['room_excess_ns']:+.0f} ns; then per obstacle over a circle: {kinds}\n"
        + f"  the target allows {p['allowed_per_shape_ns']:.1f} ns per shape over a circle (after "
        + f"the room's); the shapes take {p['measured_per_shape_ns']:.1f} ns\n"
    )
