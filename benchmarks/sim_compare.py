"""The simulator's C loop (runtime/c/nf_sim.c + nf_controller.c) with two evaluators:
nfgen's generated function and CasADi's generated C behind the same interface."""

from __future__ import annotations

import ctypes
import statistics
import time

from nfgen.benchmarks.casadi_baseline import baseline_function, generate_c, param_vector
from nfgen.derive.codegen.c.emit import CNames, emit_c
from nfgen.runtime.bindings import fill_params
from nfgen.runtime.build import build_shared, load
from nfgen.runtime.sim import Simulator, _SimConfig, _SimLog, runtime_sources
from nfgen.world import World

_SHIM_HEADER = """/* casadi_world.h - CasADi's generated function behind nfgen's evaluation API. */
#ifndef CASADI_WORLD_H
#define CASADI_WORLD_H
#undef NF_USE_GENERIC_NAMES
#include "{stem}.h"
#define NF_USE_GENERIC_NAMES
typedef double nf_real;
typedef {prefix}params nf_params;
typedef {prefix}eval_out nf_eval_out;
#define NF_API(name) cas_{world}_##name
#define NF_N_OBSTACLES {macro}N_OBSTACLES
#define NF_IS_FLOAT 0
int cas_{world}_eval(const nf_params *prm, const double pose[3], nf_eval_out *out);
#define nf_eval cas_{world}_eval
#define nf_params_check {prefix}params_check
#define nf_params_default {prefix}params_default
#define NF_OK 0
#define NF_ERR_INPUT 1
#define NF_ERR_PARAMS 2
#define NF_ERR_OUTSIDE 3
#define NF_ERR_NONFINITE 4
#endif
"""

_SHIM_SOURCE = """#include "casadi_world.h"
#define casadi_real double
#define casadi_int long long int
int casadi_nf(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
static const double CP[] = {{ {pvec} }};
int cas_{world}_eval(const nf_params *prm, const double pose[3], nf_eval_out *out)
{{
    const double* arg[{n_arg}];
    double* res[{n_res}];
    casadi_int iw[{n_iw}];
    double w[{n_w}];
    (void)prm; /* the world's parameters, as in CP */
    arg[0] = pose;
    arg[1] = CP;
    res[0] = &out->V;
    res[1] = out->grad;
    res[2] = out->hess;
    res[3] = &out->grad_norm;
    res[4] = out->u_new;
    res[5] = out->u_ref;
    return casadi_nf(arg, res, iw, w, 0);
}}
"""


def _libraries(world: World) -> tuple[ctypes.CDLL, ctypes.CDLL]:
    names = CNames(world.name, "double")
    gen = emit_c(world, "double")
    common = gen | runtime_sources()
    nfgen_lib = load(
        build_shared(common, flags=("-O2", f'-DNF_WORLD_HEADER="{names.stem}.h"'), tag="sim_nfgen")
    )
    fn = baseline_function(world)
    fmt = {
        "stem": names.stem,
        "prefix": names.prefix,
        "macro": names.macro,
        "world": world.name,
        "pvec": ", ".join(repr(v) for v in param_vector(world)),
        "n_arg": max(fn.sz_arg(), 2),
        "n_res": max(fn.sz_res(), 6),
        "n_iw": max(fn.sz_iw(), 1),
        "n_w": max(fn.sz_w(), 1),
    }
    sources = common | {
        "casadi_world.h": _SHIM_HEADER.format(**fmt),
        "casadi_shim.c": _SHIM_SOURCE.format(**fmt),
        "casadi_nf.c": generate_c(fn),
    }
    cas_lib = load(
        build_shared(
            sources,
            flags=("-O2", '-DNF_WORLD_HEADER="casadi_world.h"', "-w", "-Wno-error"),
            tag="sim_casadi",
        )
    )
    return nfgen_lib, cas_lib


def time_simulations(
    world: World, seconds: float = 30.0, rate: float = 1000.0, repeats: int = 7
) -> dict[str, float]:
    """Median wall time [ms] of one 30 s run at 1 kHz from the paper's start, per backend."""
    nfgen_lib, cas_lib = _libraries(world)
    sim = Simulator(world)
    params = sim.Params()
    fill_params(params, world)
    config = sim.Config(0, 1, 1, 0.0)
    cfg = _SimConfig(1.0 / rate, 1, round(seconds * rate), 0.0, 0, 0.0)
    rec = _SimLog()  # no logging: NULL arrays
    ws = world.workspace
    start = (ctypes.c_double * 3)(
        ws.center[0] - 0.7 * ws.radius, ws.center[1] - 0.1 * ws.radius, 1.5
    )
    out = {}
    for key, lib, fname in (
        ("nfgen_ms", nfgen_lib, f"nf_{world.name}_simulate"),
        ("casadi_ms", cas_lib, f"cas_{world.name}_simulate"),
    ):
        fn = getattr(lib, fname)
        fn.restype = ctypes.c_int
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            fn(
                ctypes.byref(params),
                ctypes.byref(config),
                ctypes.byref(cfg),
                start,
                ctypes.byref(rec),
            )
            times.append((time.perf_counter() - t0) * 1e3)
        out[key] = statistics.median(times)
    out["ratio"] = out["nfgen_ms"] / out["casadi_ms"]
    return out
