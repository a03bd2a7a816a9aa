"""``nfgen eval``: V, grad V and H(V) at one pose, through any backend."""

from __future__ import annotations

import argparse
import sys

from nfgen.cli import add_world_argument, emit, load_world, parse_numbers
from nfgen.errors import ArgumentError, UsageError

BACKENDS = ("sympy", "c", "c-float", "casadi")


#: Most digits --dps takes (paper world, this machine: 1000 digits 0.7 s, 10000 2.2 s;
#: 100000 ran over a minute without output).
MAX_DPS = 10_000


def _digits(ref, dps: int) -> dict:
    import mpmath

    with mpmath.workdps(dps):
        return {
            "V": mpmath.nstr(ref.V, dps),
            "grad": [mpmath.nstr(v, dps) for v in ref.grad],
            "hessian": [[mpmath.nstr(v, dps) for v in row] for row in ref.hessian],
        }


def evaluate_backend(world, pose: tuple[float, float, float], backend: str, dps: int = 50) -> dict:
    """Outputs at ``pose`` as plain floats (plus exact digits for the sympy reference)."""
    import mpmath

    from nfgen.derive.codegen.layout import RETURN_CODES

    if backend == "sympy":
        from nfgen.derive.reference import evaluate

        ref = evaluate(world, pose, dps=dps)
        with mpmath.workdps(dps):
            u = reference_controls(world, pose, ref.grad)
        # Digits of values like 1e-6000 (kappa = 1000 far from the goal): mpmath formats
        # them through Python ints longer than the default 4300-digit limit.
        limit = sys.get_int_max_str_digits()
        sys.set_int_max_str_digits(0)
        try:
            digits = _digits(ref, dps)
            with mpmath.workdps(dps):
                digits["u_new"] = [mpmath.nstr(v, dps) for v in u["new"]]
                digits["u_ref"] = [mpmath.nstr(v, dps) for v in u["reference"]]
        finally:
            sys.set_int_max_str_digits(limit)
        return {
            "V": float(ref.V),
            "grad": [float(v) for v in ref.grad],
            "hessian": [[float(v) for v in row] for row in ref.hessian],
            "grad_norm": float(mpmath.norm(mpmath.matrix(list(ref.grad)))),
            "u_new": [float(v) for v in u["new"]],
            "u_ref": [float(v) for v in u["reference"]],
            "dps": dps,
            "digits": digits,
        }
    from nfgen.world import free_space_violation

    # The same message for every backend (the generated code says only ERR_OUTSIDE).
    why = free_space_violation(world, pose)
    if why:
        raise ArgumentError(
            "pose", f"pose {list(pose)} is {why}", "choose a pose in the free space"
        )
    if backend in ("c", "c-float"):
        from nfgen.runtime.bindings import NfLibrary

        lib = NfLibrary(world, "float" if backend == "c-float" else "double")
        code, out = lib.evaluate(pose)
        if code != 0:
            name, _, doc = next(c for c in RETURN_CODES if c[1] == code)
            raise ArgumentError(
                "pose",
                f"pose {list(pose)}: {backend} returned {name} ({doc})",
                (
                    "the world is beyond this precision's range (docs/numerics.md, float "
                    "domain): use --backend c, raise kappa or scale beta"
                    if backend == "c-float"
                    else "the world or pose is beyond double's range (docs/numerics.md): "
                    "compare with --backend sympy"
                )
                if name == "ERR_NONFINITE"
                else "choose a pose in the free space",
            )
        return {
            "V": out["V"],
            "grad": out["grad"],
            "hessian": out["hess"],
            "grad_norm": out["grad_norm"],
            "u_new": out["u_new"],
            "u_ref": out["u_ref"],
        }
    from nfgen.derive.codegen.casadi.emit import casadi_functions

    fn = casadi_functions(world)[f"nf_{world.name}_eval_world"]
    res = fn(pose=list(pose))
    return {
        "V": float(res["V"]),
        "grad": [float(v) for v in res["grad"].full().ravel()],
        "hessian": res["hess"].full().tolist(),
        "grad_norm": float(res["grad_norm"]),
        "u_new": [float(v) for v in res["u_new"].full().ravel()],
        "u_ref": [float(v) for v in res["u_ref"].full().ravel()],
    }


def reference_controls(world, pose, grad) -> dict[str, list]:
    """u = [v, omega] of eq. (7) for both algorithms (new: gamma of eq. (9); reference:
    eq. (31)) from the SymPy expressions of nfgen.derive.closed_loop, in mpmath at the
    current precision, with the world's gains; ``grad`` is the reference grad V."""
    import mpmath
    import sympy as sp

    from nfgen.derive import closed_loop as cl
    from nfgen.derive.symbols import a, b_bar, eps_e, eps_f, eps_g, theta

    g = world.gains
    gains = {a: g.a, b_bar: g.b_bar, eps_e: g.eps_e, eps_f: g.eps_f, eps_g: g.eps_g}
    nq = mpmath.sqrt(
        sum((mpmath.mpf(q) - mpmath.mpf(r)) ** 2 for q, r in zip(pose, world.goal, strict=True))
    )
    grad_m = sp.Matrix([cl.VX, cl.VY, cl.VT])
    if all(v == 0 for v in grad):  # an equilibrium: u = 0 (b's 0/0 does not matter there)
        return {"new": [mpmath.mpf(0)] * 2, "reference": [mpmath.mpf(0)] * 2}
    out = {}
    for algorithm in ("new", "reference"):
        u = cl.control(grad_m, theta, cl.NQ, algorithm).subs(
            {k: sp.Float(v, max(30, mpmath.mp.dps)) for k, v in gains.items()}
        )
        fn = sp.lambdify([cl.VX, cl.VY, cl.VT, theta, cl.NQ], list(u), modules="mpmath")
        out[algorithm] = fn(*grad, mpmath.mpf(pose[2]), nq)
    return out


def setup(p: argparse.ArgumentParser):
    add_world_argument(p)
    p.add_argument("--pose", required=True, metavar="X,Y,TH", help="pose [m, m, rad]")
    p.add_argument(
        "--backend",
        choices=BACKENDS,
        default="sympy",
        help="sympy: high-precision reference (default); c, c-float: generated C "
        "compiled on the fly; casadi: generated CasADi function",
    )
    p.add_argument(
        "--dps", type=int, default=50, help=f"decimal digits of the reference (30 to {MAX_DPS})"
    )
    p.add_argument("--name", help="world name (C prefix); default from the file name")
    return run


def run(args: argparse.Namespace) -> int:
    world = load_world(args.world, args.name)
    pose = parse_numbers(args.pose, 3, "--pose", "X,Y,THETA, e.g. --pose -2,-0.48,1.5")
    if not 30 <= args.dps <= MAX_DPS:
        raise UsageError(
            "--dps",
            f"{args.dps} digits is {'too few for a reference' if args.dps < 30 else 'too many'}",
            f"use --dps from 30 to {MAX_DPS}",
        )
    result = {"pose": list(pose), "backend": args.backend, "world": world.name}
    result |= evaluate_backend(world, pose, args.backend, args.dps)
    lines = [f"world {world.name}, pose {list(pose)}, backend {args.backend}"]
    lines.append(f"V      = {result['V']!r}")
    lines.append("grad V = [" + ", ".join(repr(v) for v in result["grad"]) + "]")
    lines.append(
        "H(V)   = ["
        + ",\n          ".join(
            "[" + ", ".join(f"{v: .17g}" for v in row) + "]" for row in result["hessian"]
        )
        + "]"
    )
    for key in ("u_new", "u_ref"):
        if key in result:
            lines.append(f"{key}  = [v, omega] = {result[key]} [m/s, rad/s]")
    emit(args, result, "\n".join(lines))
    return 0
