#!/usr/bin/env python3
"""Closed loops with saddle detection in random worlds: how often the robot leaves the free space.

    python fuzz/closed_loop_scan.py [--cases 200] [--seed 12345] [--controller PATH]

Draws worlds, gains, options and starts like tests/test_property_based.py (worlds of 1-12
obstacles, detection always on, eps_s in {world, 0.01, 0.05}, noise in {0, 1e-4, 1e-3,
5e-3}, 20 s at 100 Hz) and counts the runs whose clearance, at the control instants or
along the arcs in between, is not positive. ``--controller`` runs another
nf_controller.c, e.g. the one before the fix of finding F5 (docs/reliability.md):

    git show caf925e:runtime/c/nf_controller.c > /tmp/c.c
    git show caf925e:runtime/c/nf_controller.h > /tmp/c.h
    python fuzz/closed_loop_scan.py --controller /tmp/c.c
"""

from __future__ import annotations

import argparse
import math
import random
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=200)
    ap.add_argument("--seed", type=int, default=12345)
    ap.add_argument("--controller", type=Path, help="nf_controller.c (its .h next to it)")
    args = ap.parse_args()

    sys.path.insert(0, str(REPO / "tests"))
    from test_property_based import GAINS, arc_clearance, random_world

    import nfgen.runtime.sim as simmod
    from nfgen.benchmarks.accuracy import sample_poses

    if args.controller is not None:
        original = simmod.runtime_sources
        c_text = args.controller.read_text()
        h_text = args.controller.with_suffix(".h").read_text()

        def patched() -> dict[str, str]:
            return original() | {"nf_controller.c": c_text, "nf_controller.h": h_text}

        simmod.runtime_sources = patched

    rng = random.Random(args.seed)
    left, escaped = [], 0
    for case in range(args.cases):
        n = rng.randint(1, 12)
        ws = (rng.uniform(-10, 10), rng.uniform(-10, 10), rng.uniform(1, 20))
        gains = {
            k: 10 ** rng.uniform(math.log10(lo), math.log10(hi)) for k, (lo, hi) in GAINS.items()
        }
        world = random_world(n, rng.randrange(2**32), ws, gains)
        opts = simmod.SimOptions(
            algorithm=rng.choice(["new", "reference"]),
            saddle_detection=True,
            eps_s=rng.choice([None, 0.01, 0.05]),
            noise_sigma=rng.choice([0.0, 0.0, 1e-4, 1e-3, 5e-3]),
            seed=rng.randrange(2**32),
            duration=20.0,
        )
        start = sample_poses(world, 1, rng.randrange(2**32))[0]
        res = simmod.simulator(world, "double").run(start, opts)
        summ = res.summary()
        escaped += summ["saddle_activations"] > 0
        arc = arc_clearance(world, res.log, 1.0 / opts.rate)
        if not (summ["min_clearance"] > 0 and arc > 0 and summ["finite"]):
            left.append((case, n, start, summ["min_clearance"], summ["saddle_activations"]))
    print(f"{args.cases} runs, {escaped} with an escape, {len(left)} left the free space")
    for case, n, start, clearance, activations in left:
        print(
            f"  case {case}: {n} obstacles, start {start}, min clearance {clearance:.3g} m, "
            f"{activations} escape(s)"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
