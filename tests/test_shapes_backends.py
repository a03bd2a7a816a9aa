"""The generated C (double, float) on mixed-shape worlds against the 50-digit reference
(issue #11; SHAPES.md sections 2, 3; targets of docs/numerics.md): random poses, 30 % within
1e-12 ... 1e-1 m of a boundary, poses on each kind of boundary, the box workspace's centre,
and the scaled box form against the plain formula."""

from __future__ import annotations

import math
from pathlib import Path

import mpmath
import numpy as np
import pytest
import sympy as sp
from shape_sampling import float32_world, ray_boundary, sample
from shape_worlds import mixed_box_world, mixed_world, polynomial_world

from nfgen.benchmarks.packed import PackedEval
from nfgen.derive import nf, reference, stable_shapes
from nfgen.derive.codegen import layout
from nfgen.derive.symbols import SHAPE, x, y
from nfgen.errors import ArgumentError
from nfgen.runtime.bindings import NfLibrary
from nfgen.world import free_space_violation, parse_world

DATA = Path(__file__).parent / "data"
WORLDS = {
    "mixed": mixed_world(),
    "mixed_box": mixed_box_world(),
    # The parser's shared test worlds (SHAPES.md section 6).
    "file_mixed": parse_world((DATA / "mixed.toml").read_bytes(), "mixed.toml", "mixed"),
    "file_mixed_box": parse_world(
        (DATA / "mixed_box.toml").read_bytes(), "mixed_box.toml", "mixed_box"
    ),
}


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def _packed_eval(lib: NfLibrary):
    """eval_packed through ctypes (benchmarks/packed.py: the packed struct is params, the
    circles' arrays and the shape groups' arrays)."""
    pe = PackedEval(lib)

    def run(q):
        code, out = pe.evaluate(q)
        return code, out["grad"], np.array(out["hess"], float)

    return run


@pytest.mark.parametrize("key", list(WORLDS))
def test_double_eval_and_eval_packed_match_the_reference(key) -> None:
    """double: grad V <= 1e-9, H(V) <= 1e-7 relative, at 90 poses (30 % near a boundary)."""
    world = WORLDS[key]
    lib = NfLibrary(world, "double")
    packed = _packed_eval(lib)
    worst = [0.0, 0.0]
    for q in sample(world, 90, seed=11, box=2.6):
        ref = reference.evaluate(world, q)
        g = [float(v) for v in ref.grad]
        h = [[float(v) for v in row] for row in ref.hessian]
        code, out = lib.evaluate(q)
        assert code == 0, q
        eg, eh = _rel(out["grad"], g), _rel(out["hess"], h)
        assert eg <= 1e-9 and eh <= 1e-7, (q, eg, eh)
        code, pg, ph = packed(q)
        assert code == 0 and _rel(pg, g) <= 1e-9 and _rel(ph, h) <= 1e-7, q
        worst = [max(worst[0], eg), max(worst[1], eh)]
    print(key, "worst double", worst)


@pytest.mark.parametrize("key", list(WORLDS))
def test_float_matches_the_reference_of_its_float32_world(key) -> None:
    """float: grad V <= 1e-4 relative (kappa = 4 here), against the reference of the world
    with every number rounded to float32 (the function the float code evaluates)."""
    world = WORLDS[key]
    assert world.gains.kappa <= 10
    fworld = float32_world(world)
    lib = NfLibrary(world, "float")
    for q in sample(world, 60, seed=5, box=2.6):
        qf = tuple(float(np.float32(v)) for v in q)
        code, out = lib.evaluate(qf)
        if code == 3 or free_space_violation(fworld, qf):
            continue  # rounding to float moved the pose across a boundary
        assert code == 0, qf
        gf = [float(v) for v in reference.evaluate(fworld, qf).grad]
        if np.linalg.norm(gf) >= 1e-30:
            assert _rel(out["grad"], gf) <= 1e-4, qf


@pytest.mark.parametrize("key", list(WORLDS))
def test_casadi_matches_the_reference(key) -> None:
    """CasADi (the same blocks unrolled, casadi/shapes.py): grad V <= 1e-9, H <= 1e-7."""
    from nfgen.derive.codegen.casadi.emit import casadi_functions

    world = WORLDS[key]
    fn = casadi_functions(world)[f"nf_{world.name}_eval_world"]
    for q in sample(world, 40, seed=7, box=2.6):
        ref = reference.evaluate(world, q)
        res = fn(q)
        assert _rel(np.asarray(res[1]).ravel(), [float(v) for v in ref.grad]) <= 1e-9, q
        assert _rel(np.asarray(res[2]), [[float(v) for v in r] for r in ref.hessian]) <= 1e-7, q


@pytest.mark.parametrize("key", list(WORLDS))
@pytest.mark.parametrize("precision", ["double", "float"])
def test_on_every_boundary_outputs_are_finite_and_v_is_one(key, precision) -> None:
    """On each kind of boundary (the last double on the free side): code OK (or OUTSIDE
    where rounding put it inside), every output finite, V = 1 to the precision."""
    world = WORLDS[key]
    lib = NfLibrary(world, precision)
    fworld = float32_world(world)
    hits = 0
    for k in range(world.n_obstacles + 1):
        for phi in np.linspace(0, 2 * math.pi, 24, endpoint=False):
            q = (*ray_boundary(world, k, float(phi))[:2], 0.4)
            code, out = lib.evaluate(q)
            if code == 3:
                continue
            assert code == 0, (k, phi)
            vals = [out["V"], *out["grad"], *np.ravel(out["hess"]), *out["u_new"], *out["u_ref"]]
            assert all(math.isfinite(v) for v in vals), (k, phi)
            if precision == "double":
                assert abs(out["V"] - 1.0) <= 1e-9, (k, phi, out["V"])
            else:  # rounding the pose to float moved it ~1e-7 m off the boundary
                qf = tuple(float(np.float32(v)) for v in q)
                try:
                    ref = float(reference.evaluate(fworld, qf).V)
                except ArgumentError:  # exactly on (or across) the float world's boundary
                    ref = 1.0
                assert abs(out["V"] - ref) <= 1e-5, (k, phi, out["V"], ref)
            hits += 1
    assert hits >= 12 * (world.n_obstacles + 1)


@pytest.mark.parametrize("precision", ["double", "float"])
def test_box_workspace_centre_is_finite_and_continuous(precision) -> None:
    """At the box workspace's centre s = 0 and s^(1/p - 1) is infinite; the scaled form
    gives finite values, and V, grad V there equal the reference 1e-7 m away (C^1)."""
    world = mixed_box_world()
    cx, cy = world.workspace.center
    lib = NfLibrary(world, precision)
    code, out = lib.evaluate((cx, cy, 0.3))
    assert code == 0
    vals = [out["V"], *out["grad"], *np.ravel(out["hess"])]
    assert all(math.isfinite(v) for v in vals)
    ref = reference.evaluate(world, (cx + 3e-8, cy + 2e-8, 0.3))
    tol = 1e-4 if precision == "float" else 1e-6
    assert _rel(out["grad"], [float(v) for v in ref.grad]) <= tol
    assert abs(out["V"] - float(ref.V)) <= tol


@pytest.mark.parametrize("p", [2, 3, 8])
def test_scaled_box_derivatives_equal_the_plain_formula(p) -> None:
    """The scaled t = m^2 sigma^(1/p) and its derivatives (stable_shapes) are SymPy's
    derivatives of (u^(2p) + v^(2p))^(1/p), identically."""
    assert all(r == 0 for r in stable_shapes.scaled_box_residual(p).values())


@pytest.mark.parametrize("p", [1, 2, 5])
def test_box_block_equals_the_derivatives_of_nf(p) -> None:
    """The printed box factor (rotation, scaling, chain rule) equals SymPy's derivatives of
    nf.box_function at points away from the axes (a numeric identity at 30 digits).

    Both sides are evaluated in 60-digit mpmath arithmetic through lambdify (the rounding
    error is below 1e-55 here); ``evalf(30, subs=...)`` on the expanded block gave the same
    digits but took about a minute per shape (SymPy's adaptive evalf re-walks the tree)."""
    block = stable_shapes.shape_block("ellipse" if p == 1 else f"box{p}")
    ours = block.expanded()
    plain = nf.box_function(*SHAPE, p)
    want = {
        "f": plain,
        "f_x": sp.diff(plain, x),
        "f_y": sp.diff(plain, y),
        "f_xx": sp.diff(plain, x, 2),
        "f_xy": sp.diff(plain, x, y),
        "f_yy": sp.diff(plain, y, 2),
    }
    ang = 0.37
    pt = {x: 0.9, y: -0.4, SHAPE[0]: 0.2, SHAPE[1]: 0.1, SHAPE[2]: math.cos(ang)}
    pt |= {SHAPE[3]: math.sin(ang), SHAPE[4]: 0.5, SHAPE[5]: 0.3}
    symbols = list(pt)
    args = [mpmath.mpf(pt[s]) for s in symbols]
    for name, expr in want.items():
        with mpmath.workdps(60):
            a = sp.lambdify(symbols, ours[name], "mpmath")(*args)
            b = sp.lambdify(symbols, expr, "mpmath")(*args)
        assert abs(a - b) <= 1e-20 * (1 + abs(b)), name


def test_reference_factors_equal_the_model_layer_betas() -> None:
    """nf.py's functions with the canonical doubles are nfgen.world.shapes' numeric betas."""
    from nfgen.world import shapes

    world = mixed_box_world()
    lay = layout  # noqa: F841 - the C layout is checked by the evaluations above
    prog_layout = reference.ParamLayout.of(world)
    funcs = reference.factor_functions(prog_layout)
    subs = dict(zip(prog_layout.symbols, prog_layout.values(world), strict=True))
    for px_, py_ in [(0.3, -0.2), (1.1, 1.9), (-2.0, 0.5)]:
        got = [float(f.subs(subs | {x: px_, y: py_})) for f in funcs]
        want = [float(shapes.workspace_beta(world.workspace, px_, py_))]
        want += [float(shapes.obstacle_beta(o, px_, py_)) for o in world.obstacles]
        assert np.allclose(got, want, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize(
    ("k", "precision", "target"), [(6, "double", 1e-9), (3, "float", 1e-4), (6, "float", 1e-4)]
)
def test_ill_conditioned_polynomials_keep_the_targets(k, precision, target) -> None:
    """A disc written as a polynomial of degree 2k in absolute coordinates about (1.5, 1):
    evaluated as written, the sums lose log2(sum |c_ij x^i y^j| / |beta|) bits (float grad
    V 3.0e-4 at degree 12 even with the double-word re-evaluation nf_poly_dw). Generated
    code evaluates it in the offsets from its centre (Polynomial.centred), where it is well
    conditioned: every target is met, degree 12 in float included (docs/numerics.md)."""
    world = polynomial_world(k)
    lib = NfLibrary(world, precision)
    ref_world = float32_world(world) if precision == "float" else world
    checked = 0
    for q in sample(world, 50, seed=3, box=3.5):
        if precision == "float":
            q = tuple(float(np.float32(v)) for v in q)
        code, out = lib.evaluate(q)
        if code == 3 or free_space_violation(ref_world, q):
            continue
        assert code == 0
        g = [float(v) for v in reference.evaluate(ref_world, q).grad]
        assert _rel(out["grad"], g) <= target, q
        checked += 1
    assert checked >= 40


def test_casadi_ill_conditioned_polynomial_keeps_the_target() -> None:
    """CasADi on the degree-12 disc: the same double-word re-evaluation (9.7e-7 without)."""
    from nfgen.derive.codegen.casadi.emit import casadi_functions

    world = polynomial_world(6)
    fn = casadi_functions(world)[f"nf_{world.name}_eval_world"]
    for q in sample(world, 30, seed=3, box=3.5):
        g = [float(v) for v in reference.evaluate(world, q).grad]
        assert _rel(np.asarray(fn(q)[1]).ravel(), g) <= 1e-9, q


def test_reference_at_the_box_workspace_centre() -> None:
    """The 50-digit reference is defined at the box room's centre itself (free space: a
    goal at the room's centre is the natural choice), equals its value 1e-9 m away (grad
    V is continuous there), and equals the C double build at the centre."""
    world = mixed_box_world()
    cx, cy = world.workspace.center
    at = reference.evaluate(world, (cx, cy, 0.3))
    near = reference.evaluate(world, (cx + 1e-9, cy, 0.3))
    grad, grad_near = [float(v) for v in at.grad], [float(v) for v in near.grad]
    assert all(math.isfinite(v) for v in grad)
    assert _rel(grad, grad_near) <= 1e-7
    code, out = NfLibrary(world, "double").evaluate((cx, cy, 0.3))
    assert code == 0
    assert _rel(out["grad"], grad) <= 1e-12
    assert abs(out["V"] - float(at.V)) <= 1e-14


def test_critical_points_with_the_goal_at_the_box_room_centre(tmp_path) -> None:
    """tests/data/mixed_box.toml has its goal at the room's centre, where beta_0 of a box
    (p >= 2) is not C^2: the analysis evaluates the goal with the reference and must give
    a verdict (here: invalid at kappa = 5, exit 1), not refuse the pose (exit 2)."""
    import subprocess
    import sys

    proc = subprocess.run(
        [sys.executable, "-m", "nfgen", "critical-points", str(DATA / "mixed_box.toml")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 1, proc.stderr
    assert "spurious minimum" in proc.stderr + proc.stdout
    assert "Traceback" not in proc.stderr
