"""Accuracy of every backend on mixed-shape worlds against the 50-digit reference: the
mixed-shape rows of docs/numerics.md, through ``eval`` (the exact pass) and ``eval_packed``
(the circle and shape lanes; a flagged pose goes to the exact pass there too). Run:
python tests/shape_accuracy.py [POSES]."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from shape_sampling import float32_world, sample
from shape_worlds import mixed_box_world, mixed_world

from nfgen.api import load_world
from nfgen.benchmarks.packed import PackedEval
from nfgen.derive import reference
from nfgen.derive.codegen.casadi.emit import casadi_functions
from nfgen.runtime.bindings import NfLibrary
from nfgen.world import default_world, free_space_violation, parse_world

DATA = Path(__file__).parent / "data"
ROOM = Path(__file__).parents[1] / "nfgen" / "worlds" / "room.toml"


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def measure(world, count: int) -> list:
    dbl, flt = NfLibrary(world, "double"), NfLibrary(world, "float")
    pdbl, pflt = PackedEval(dbl), PackedEval(flt)
    cas = casadi_functions(world)[f"nf_{world.name}_eval_world"]
    fworld = float32_world(world)
    worst = [0.0] * 8
    for q in sample(world, count, seed=1, box=3.0):
        ref = reference.evaluate(world, q)
        g = [float(v) for v in ref.grad]
        h = [[float(v) for v in r] for r in ref.hessian]
        _, out = dbl.evaluate(q)
        _, pout = pdbl.evaluate(q)
        res = cas(q)
        errs = [
            _rel(out["grad"], g),
            _rel(out["hess"], h),
            0.0,
            _rel(np.asarray(res[1]).ravel(), g),
            _rel(np.asarray(res[2]), h),
            _rel(pout["grad"], g),
            _rel(pout["hess"], h),
            0.0,
        ]
        qf = tuple(float(np.float32(v)) for v in q)
        code, fout = flt.evaluate(qf)
        pcode, pfout = pflt.evaluate(qf)
        if code == 0 and pcode == 0 and free_space_violation(fworld, qf) is None:
            try:
                gf = [float(v) for v in reference.evaluate(fworld, qf).grad]
                if np.linalg.norm(gf) >= 1e-30:
                    errs[2] = _rel(fout["grad"], gf)
                    errs[7] = _rel(pfout["grad"], gf)
            except Exception:  # on the float world's boundary exactly
                pass
        worst = [max(a, b) for a, b in zip(worst, errs, strict=True)]
    return worst


def _bench_mixed():
    from nfgen.benchmarks.bench import bench_world
    from nfgen.benchmarks.mixed import mixed_world as bench_mixed

    return bench_mixed(bench_world(default_world(), 64))


def main() -> None:
    count = int(sys.argv[1]) if len(sys.argv) > 1 else 300
    worlds = [
        ("mixed.toml", parse_world((DATA / "mixed.toml").read_bytes(), "mixed.toml", "mixed")),
        (
            "mixed_box.toml",
            parse_world((DATA / "mixed_box.toml").read_bytes(), "mixed_box.toml", "mixed_box"),
        ),
        ("shape_worlds.mixed_world", mixed_world()),
        ("shape_worlds.mixed_box_world", mixed_box_world()),
        ("nfgen/worlds/room.toml (bundled)", load_world(ROOM)),
        ("the bench's mixed world (benchmarks/mixed.py)", _bench_mixed()),
    ]
    print(
        "| world | N | κ | poses | double ∇V | double H | float ∇V | CasADi ∇V | CasADi H "
        "| packed double ∇V | packed double H | packed float ∇V |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name, w in worlds:
        e = measure(w, count)
        cells = " | ".join(f"{v:.1e}" for v in e)
        print(f"| {name} | {w.n_obstacles} | {w.gains.kappa:g} | {count} | {cells} |", flush=True)


if __name__ == "__main__":
    main()
