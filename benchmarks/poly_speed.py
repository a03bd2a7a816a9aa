"""The cost of a polynomial obstacle evaluated about its centre, beside the same
polynomial evaluated in absolute coordinates (docs/numerics.md, "Polynomials are
evaluated about their centre"). Run: python -m nfgen.benchmarks.poly_speed.

The world: a circle and a disc of degree 2k about (1.5, 1) written as a polynomial in
absolute x, y (as tests/shape_worlds.polynomial_world). "absolute" is the same world with
the polynomial's centre set to the origin, so that generated code holds the absolute
coefficients and evaluates them as it did before the centring (its plain sums are
ill-conditioned, and the double-word re-evaluation runs at most poses). Both are timed
through the generated double C on the same free-space poses, passes interleaved.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from nfgen.world import default_world
from nfgen.world.model import Obstacle, Polynomial


def disc_world(k: int):
    """A circle and ((x - 1.5)^2 + (y - 1)^2)^k - 0.4^(2k), expanded in absolute x, y."""
    cx, cy, r = 1.5, 1.0, 0.4
    terms: dict[tuple[int, int], float] = {}
    for m in range(k + 1):
        for i in range(2 * m + 1):
            for j in range(2 * (k - m) + 1):
                c = math.comb(k, m) * math.comb(2 * m, i) * (-cx) ** (2 * m - i)
                c *= math.comb(2 * (k - m), j) * (-cy) ** (2 * (k - m) - j)
                terms[(i, j)] = terms.get((i, j), 0.0) + c
    terms[(0, 0)] -= r ** (2 * k)
    poly = Polynomial(
        center=(cx, cy),
        beta=f"disc of degree {2 * k}",
        terms=tuple((i, j, c) for (i, j), c in terms.items()),
        bound=r,
    )
    circle = Obstacle(center=(0.0, -1.0), radius=0.13, margin=0.2)
    return dataclasses.replace(default_world(), name=f"disc{2 * k}", obstacles=(circle, poly))


def measure(k: int, poses: int = 1000, passes: int = 31) -> dict:
    """Median ns per evaluation of V, grad V and H(V), centred and absolute."""
    from nfgen.analysis.points import free_space_points
    from nfgen.benchmarks.mixed import _batch

    world = disc_world(k)
    poly = world.obstacles[1]
    absolute = dataclasses.replace(
        world,
        name=world.name + "_abs",
        obstacles=(world.obstacles[0], dataclasses.replace(poly, center=(0.0, 0.0))),
    )
    runs = {"centred": _batch(world), "absolute": _batch(absolute)}
    pts = np.array(free_space_points(world, poses, seed=k), dtype=float)
    from nfgen.world.shapes import obstacle_beta

    pts = np.ascontiguousarray(pts[obstacle_beta(poly, pts[:, 0], pts[:, 1]) > 0])
    res = np.empty((pts.shape[0], 4))
    codes = np.empty(pts.shape[0], dtype=np.intc)
    times: dict[str, list[float]] = {n: [] for n in runs}
    for n, fn in runs.items():
        fn(pts, res, codes)  # warm up
        if codes.any():
            raise RuntimeError(f"{n}: the generated code refused a free-space pose")
    for _ in range(passes):
        for n, fn in runs.items():
            t = time.perf_counter()
            fn(pts, res, codes)
            times[n].append((time.perf_counter() - t) / pts.shape[0] * 1e9)
    med = {n: float(np.median(v)) for n, v in times.items()}
    return {"degree": 2 * k, "poses": int(pts.shape[0]), "passes": passes} | med


def main() -> None:
    for k in (3, 6):
        row = measure(k)
        print(
            f"degree {row['degree']:2d}: centred {row['centred']:.0f} ns, absolute "
            f"{row['absolute']:.0f} ns per eval ({row['poses']} poses, {row['passes']} "
            "interleaved passes)",
            flush=True,
        )


if __name__ == "__main__":
    main()
