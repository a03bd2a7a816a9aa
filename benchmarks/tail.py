"""The circle lanes' last step (docs/performance.md, "Lanes"): the step of the first N,
N + 1 and N + L circles of one lattice world (L: the lanes of the precision, N a multiple
of 8), through eval_packed over the same free poses, passes interleaved, fastest pass.
N + 1 pays the masked vector step of a tail of one circle, N + L a full vector step.

    python -m nfgen.benchmarks.tail [N]
"""

from __future__ import annotations

import dataclasses
import sys
import time

import numpy as np

from nfgen.derive.codegen.c.render import LANES


def measure(n: int = 16, passes: int = 41, poses: int = 1000) -> dict[str, dict[int, float]]:
    from nfgen.analysis.points import free_space_points
    from nfgen.benchmarks.bench import bench_world
    from nfgen.benchmarks.mixed import _batch
    from nfgen.world import default_world

    full = bench_world(default_world(), n + 8)
    counts = sorted({n, n + 1, n + 4, n + 8})
    worlds = {k: dataclasses.replace(full, obstacles=full.obstacles[:k]) for k in counts}
    pts = np.ascontiguousarray(free_space_points(full, poses, seed=n), dtype=float)
    runs = {(p, k): _batch(w, precision=p) for p in LANES for k, w in worlds.items()}
    res, codes = np.empty((pts.shape[0], 4)), np.empty(pts.shape[0], dtype=np.intc)
    best = dict.fromkeys(runs, np.inf)
    for _ in range(passes):
        for key, fn in runs.items():
            t = time.perf_counter()
            fn(pts, res, codes)
            best[key] = min(best[key], (time.perf_counter() - t) / pts.shape[0] * 1e9)
    return {p: {k: best[(p, k)] for k in counts} for p in LANES}


def main() -> int:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 16
    rows = measure(n)
    print("eval_packed [ns], fastest of 41 interleaved passes over 1000 poses, first k circles")
    for p, by_k in rows.items():
        cells = ", ".join(f"k = {k}: {v:.1f}" for k, v in by_k.items())
        print(f"{p:6s} (L = {LANES[p]}): {cells}; one circle past N: +{by_k[n + 1] - by_k[n]:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
