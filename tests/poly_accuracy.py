"""grad V accuracy on the discs written as polynomials (shape_worlds.polynomial_world),
sampled as test_ill_conditioned_polynomials_keep_the_targets samples them: the table of
docs/numerics.md, "Polynomials are evaluated about their centre"; then the float build
of a polynomial outside the float domain (a thin ellipse written out, "The domain of a
polynomial") against the double world's reference. Run:
python tests/poly_accuracy.py [POSES]."""

from __future__ import annotations

import math
import random
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from shape_sampling import float32_world, sample
from shape_worlds import polynomial_world

from nfgen.derive import reference
from nfgen.runtime.bindings import NfLibrary
from nfgen.world import free_space_violation, parse_world

THIN = "10001*(x + 1.5)**2 - 19998*(x + 1.5)*(y - 1.5) + 10001*(y - 1.5)**2 - 0.01"
ELLIPSE = "(x + 1.5)**2 + 4*(y - 1.5)**2 - 0.25"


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
        if code == 3 or free_space_violation(ref_world, q):
            continue
        g = [float(v) for v in reference.evaluate(ref_world, q).grad]
        out_worst, n = max(out_worst, _rel(out["grad"], g)), n + 1
    return out_worst, n


def worst_casadi(k: int, count: int) -> float:
    """Worst relative grad V error of the CasADi function (double) on the same poses."""
    from nfgen.derive.codegen.casadi.emit import casadi_functions

    world = polynomial_world(k)
    fn = casadi_functions(world)[f"nf_{world.name}_eval_world"]
    out = 0.0
    for q in sample(world, count, seed=3, box=3.5):
        g = [float(v) for v in reference.evaluate(world, q).grad]
        out = max(out, _rel(np.asarray(fn(q)[1]).ravel(), g))
    return out


def with_polynomial(beta: str):
    """tests/data/mixed.toml with its polynomial (#4, centre (-1.5, 1.5)) replaced."""
    text = (Path(__file__).parent / "data" / "mixed.toml").read_text()
    head, rest = text.split('beta = "', 1)
    return parse_world((head + f'beta = "{beta}"' + rest.split('"', 1)[1]).encode(), "w", "w")


def ring_vs_double(beta: str, count: int = 40) -> float:
    """Worst grad V error of the float build against the double world's reference at
    float32 poses 1.5 ... 3 bound from the polynomial's centre."""
    world = with_polynomial(beta)
    ref32 = float32_world(world)
    lib, o = NfLibrary(world, "float"), world.obstacles[3]
    rng, out, n = random.Random(1), 0.0, 0
    while n < count:
        r, phi = rng.uniform(1.5 * o.bound, 3 * o.bound), rng.uniform(0, 2 * math.pi)
        q = (o.center[0] + r * math.cos(phi), o.center[1] + r * math.sin(phi), 0.3)
        q = tuple(float(np.float32(v)) for v in q)
        if free_space_violation(world, q) or free_space_violation(ref32, q):
            continue
        code, res = lib.evaluate(q)
        if code:
            continue
        g = [float(v) for v in reference.evaluate(world, q).grad]
        out, n = max(out, _rel(res["grad"], g)), n + 1
    return out


def main() -> None:
    count = int(sys.argv[1]) if len(sys.argv) > 1 else 80
    print("| disc | double ∇V | float ∇V | CasADi ∇V |")
    print("|---|---:|---:|---:|")
    for k in (3, 6):
        (d, nd), (f, nf) = worst(k, "double", count), worst(k, "float", count)
        c = worst_casadi(k, count)
        print(f"| degree {2 * k} | {d:.1e} ({nd}) | {f:.1e} ({nf}) | {c:.1e} ({nd}) |", flush=True)
    from nfgen.float_domain import poly_condition

    for name, beta in (("thin ellipse", THIN), ("ellipse", ELLIPSE)):
        cond = poly_condition(with_polynomial(beta).obstacles[3])
        print(f"{name}: condition {cond:.3g}, float vs double world {ring_vs_double(beta):.1e}")


if __name__ == "__main__":
    main()
