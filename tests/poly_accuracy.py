"""grad V accuracy on the discs written as polynomials (shape_worlds.polynomial_world),
sampled as test_ill_conditioned_polynomials_keep_the_targets samples them: the table of
docs/numerics.md, "Polynomials are evaluated about their centre". Run:
python tests/poly_accuracy.py [POSES]."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from shape_sampling import float32_world, sample
from shape_worlds import polynomial_world

from nfgen.derive import reference
from nfgen.runtime.bindings import NfLibrary


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def worst(k: int, precision: str, count: int) -> tuple[float, int]:
    """Worst relative grad V error of the C build and the number of poses compared."""
    world = polynomial_world(k)
    lib = NfLibrary(world, precision)
    ref_world = float32_world(world) if precision == "float" else world
    out_worst, n = 0.0, 0
    for q in sample(world, count, seed=3, box=3.5):
        if precision == "float":
            q = tuple(float(np.float32(v)) for v in q)
        code, out = lib.evaluate(q)
        if code == 3 or reference.shaped_violation(ref_world, q):
            continue
        g = [float(v) for v in reference.evaluate(ref_world, q).grad]
        out_worst, n = max(out_worst, _rel(out["grad"], g)), n + 1
    return out_worst, n


def main() -> None:
    count = int(sys.argv[1]) if len(sys.argv) > 1 else 80
    print("| disc | double ∇V | float ∇V |")
    print("|---|---:|---:|")
    for k in (3, 6):
        (d, nd), (f, nf) = worst(k, "double", count), worst(k, "float", count)
        print(f"| degree {2 * k} | {d:.1e} ({nd} poses) | {f:.1e} ({nf} poses) |", flush=True)


if __name__ == "__main__":
    main()
