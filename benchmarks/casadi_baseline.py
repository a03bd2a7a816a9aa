"""The CasADi way, for comparison: V of eq. (4) in SX, gradient and Hessian by CasADi's AD.

What a CasADi user would write: the navigation function with the plain product of
obstacle functions (translated from the same SymPy definition), ``casadi.hessian`` for
H(V) and grad V, the controls from that gradient, then ``Function.generate`` for C. The
parameters are an input vector, as in nfgen's struct. The product overflows double for
large N at metre scale, so the benchmark's worlds are small enough (docs/performance.md).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import casadi as ca
import sympy as sp

from nfgen.derive import closed_loop, nf
from nfgen.derive.codegen.casadi.translate import SXTranslator
from nfgen.derive.symbols import POSE, WORKSPACE, ParamLayout, obstacle_symbols, theta
from nfgen.world import World


def baseline_function(world: World, name: str = "casadi_nf") -> ca.Function:
    """``name(q[3], p[n_p]) -> (V, grad, hess, grad_norm, u_new, u_ref)`` by CasADi AD."""
    n = world.n_obstacles
    layout = ParamLayout(n)
    beta = nf.workspace_function(*WORKSPACE) * sp.Mul(
        *[nf.obstacle_function(*obstacle_symbols(i)) for i in range(1, n + 1)]
    )
    v_expr = nf.navigation_function(nf.attraction(), beta)
    q = ca.SX.sym("q", 3)
    p = ca.SX.sym("p", len(layout.symbols))
    env = {s: q[i] for i, s in enumerate(POSE)} | {s: p[i] for i, s in enumerate(layout.symbols)}
    v = SXTranslator(env)(v_expr)
    hess, grad = ca.hessian(v, q)
    # Controls of eqs. (7)-(10) and (31) from CasADi's gradient.
    gsym = sp.Matrix(sp.symbols("G0 G1 G2", real=True))
    nq = sp.sqrt(sum((POSE[i] - layout.symbols[i]) ** 2 for i in range(3)))
    env2 = env | {gsym[i]: grad[i] for i in range(3)}
    tr = SXTranslator(env2)
    u_new = [tr(e) for e in closed_loop.control(gsym, theta, nq, "new")]
    u_ref = [tr(e) for e in closed_loop.control(gsym, theta, nq, "reference")]
    outs = [v, grad, hess, ca.norm_2(grad), ca.vertcat(*u_new), ca.vertcat(*u_ref)]
    return ca.Function(
        name, [q, p], outs, ["q", "p"], ["V", "grad", "hess", "grad_norm", "u_new", "u_ref"]
    )


def generate_c(fn: ca.Function) -> str:
    """CasADi's C for ``fn`` (Function.generate), as text."""
    with tempfile.TemporaryDirectory(prefix="nfgen-casadi-gen-") as tmp:
        cg = ca.CodeGenerator(f"{fn.name()}.c", {"with_header": False, "casadi_real": "double"})
        cg.add(fn)
        path = cg.generate(str(Path(tmp)) + "/")
        return Path(path).read_text()


def param_vector(world: World) -> list[float]:
    return list(ParamLayout(world.n_obstacles).values(world))
