"""``nfgen bench``: nfgen's generated C beside CasADi's C and a hand-written loop.

For each N: one world (the given world if it has N obstacles, all of them circles in a
circular workspace - the hand-written loops and the CasADi baseline know no other shape;
else a synthetic lattice world of N obstacles in a 1.5 m workspace - small enough that
CasADi's plain product of obstacle functions stays finite; shaped worlds are timed in
benchmarks/mixed.py), 1000 random free-space poses, and one shared library
holding every backend's evaluation (control u, grad V and H(V) per pose). Every
backend is checked against the 50-digit reference before anything is timed
(benchmarks/agreement.py); then passes over the poses are timed in C, interleaved across
backends, and the median, min and max ns per step reported. Regeneration (derive +
generate + gcc -O2) is timed as a fresh process for nfgen and for CasADi.
"""

from __future__ import annotations

import ctypes
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from importlib import resources
from pathlib import Path

import numpy as np

from nfgen.analysis.checks import free_space_points
from nfgen.benchmarks import agreement
from nfgen.benchmarks.ctemplates import render
from nfgen.derive.codegen.c.emit import CNames, emit_c
from nfgen.runtime.build import build_shared, compiler, host_isa, load
from nfgen.synthetic import lattice_obstacles, world_toml
from nfgen.world import World, parse_world

# -fopenmp-simd enables the independent loop's `#pragma omp simd` (nfgen's C uses none).
BENCH_FLAGS = ("-O2", "-fopenmp-simd", "-D_POSIX_C_SOURCE=199309L")
BACKENDS = (
    "nfgen_c",
    "nfgen_c_float",
    "nfgen_c_fixed",
    "nfgen_c_float_fixed",
    "nfgen_c_portable",
    "nfgen_c_float_portable",
    "casadi_c",
    "hand_c",
    "indep_c",
)
#: Compiled for the compiler's default target (SSE2 on x86-64) rather than the host's
#: (runtime/build.py: host_isa): what a build without -march gets.
PORTABLE = ("nfgen_c_portable", "nfgen_c_float_portable")
#: World name (C prefix) of the fixed-gain build, so that it links beside the other.
FIXED_NAME = "benchfix"
#: The independent loop's gains are compile-time constants (indep_nf.c); the hand loop's
#: are in this order too (hand_nf_params, benchmarks/hand_nf.h).
INDEP_GAINS = ("kappa", "k_w", "a", "b_bar", "eps_g", "eps_e", "eps_f")
WORKSPACE_RADIUS = 1.5


def bench_world(base: World, n: int) -> World:
    """The world timed for N obstacles (see the module docstring)."""
    if n == base.n_obstacles and circles_only(base):
        return replace(base, name="bench")
    text = world_toml(
        lattice_obstacles(n, seed=n, workspace_radius=WORKSPACE_RADIUS),
        workspace=(0.0, 0.0, WORKSPACE_RADIUS),
        gains=base.gains.__dict__,
    )
    return parse_world(text.encode(), source=f"bench-{n}.toml", name="bench")


def circles_only(world: World) -> bool:
    """Whether the hand-written loops and the CasADi baseline can evaluate ``world``."""
    return world.workspace.kind == "circle" and all(o.kind == "circle" for o in world.obstacles)


def _src(name: str) -> str:
    return resources.files("nfgen.benchmarks").joinpath(name).read_text()


def _wrappers(world: World, casadi_sizes: tuple[int, int, int, int]) -> dict[str, str]:
    """C wrappers: a timing loop and a uniform ``bench_eval_<backend>(q, out[15])`` each."""
    from nfgen.benchmarks.casadi_baseline import param_vector

    g, ws = world.gains, world.workspace
    n_arg, n_res, n_iw, n_w = casadi_sizes
    obs = ", ".join(f"{{{o.center[0]!r}, {o.center[1]!r}, {o.rho!r}}}" for o in world.obstacles)
    return {
        "w_nfgen.c": render(
            "w_nfgen.c.jinja",
            names=CNames(world.name, "double"),
            real="double",
            name="nfgen_c",
        ),
        "w_nfgen_float.c": render(
            "w_nfgen.c.jinja",
            names=CNames(world.name, "float"),
            real="float",
            name="nfgen_c_float",
        ),
        "w_nfgen_fixed.c": render(
            "w_nfgen.c.jinja",
            names=CNames(FIXED_NAME, "double"),
            real="double",
            name="nfgen_c_fixed",
        ),
        "w_nfgen_float_fixed.c": render(
            "w_nfgen.c.jinja",
            names=CNames(FIXED_NAME, "float"),
            real="float",
            name="nfgen_c_float_fixed",
        ),
        "w_hand.c": render(
            "w_hand.c.jinja",
            n_obstacles=world.n_obstacles,
            goal=[repr(v) for v in world.goal],
            workspace=[repr(v) for v in (*ws.center, ws.radius)],
            obstacles=obs or "{0, 0, 0}",
            gains=[repr(getattr(g, k)) for k in INDEP_GAINS],
        ),
        "w_casadi.c": render(
            "w_casadi.c.jinja",
            pvec=[repr(v) for v in param_vector(world)],
            n_arg=max(n_arg, 2),
            n_res=max(n_res, 6),
            n_iw=max(n_iw, 1),
            n_w=max(n_w, 1),
        ),
    }


class BenchLibs:
    """The bench's libraries as one: each symbol from the first that has it (the
    portable build's wrappers have names of their own)."""

    def __init__(self, *libs: ctypes.CDLL) -> None:
        self._libs = libs

    def __getattr__(self, name: str):
        for lib in self._libs:
            try:
                return getattr(lib, name)
            except AttributeError:
                continue
        raise AttributeError(name)


def _portable(world: World) -> ctypes.CDLL:
    """nfgen's double and float C for the compiler's default target (PORTABLE)."""
    sources = emit_c(world, "double") | emit_c(world, "float")
    for name, precision in zip(PORTABLE, ("double", "float"), strict=True):
        sources[f"w_{name}.c"] = render(
            "w_nfgen.c.jinja", names=CNames(world.name, precision), real=precision, name=name
        )
    sources["bench_loop.inc"] = _src("bench_loop.c")
    return load(build_shared(sources, flags=BENCH_FLAGS, tag="bench-portable", march=""))


def build(world: World) -> BenchLibs:
    from nfgen.benchmarks.casadi_baseline import baseline_function, generate_c

    fn = baseline_function(world)
    sizes = (fn.sz_arg(), fn.sz_res(), fn.sz_iw(), fn.sz_w())
    sources = emit_c(world, "double") | emit_c(world, "float") | _wrappers(world, sizes)
    fixed = replace(world, name=FIXED_NAME)
    sources |= emit_c(fixed, "double", fixed_gains=True) | emit_c(fixed, "float", fixed_gains=True)
    sources |= {"hand_nf.c": _src("hand_nf.c"), "hand_nf.h": _src("hand_nf.h")}
    sources |= {n: _src(n) for n in ("indep_nf.c", "indep_nf.h", "bench_indep.c")}
    sources["bench_loop.inc"] = _src("bench_loop.c")  # included by every wrapper
    sources["casadi_nf.c"] = generate_c(fn)
    gains = tuple(f"-DINDEP_{k.upper()}={getattr(world.gains, k)!r}" for k in INDEP_GAINS)
    # CasADi's generated C is not written for -pedantic -Werror; compile it leniently.
    flags = (*BENCH_FLAGS, *gains, "-Wno-error", "-w")
    lib = load(build_shared(sources, flags=flags, tag="bench"))
    set_independent_world(lib, world)
    return BenchLibs(lib, _portable(world))


def set_independent_world(lib: ctypes.CDLL, world: World) -> None:
    """Hand the world's geometry to the independent loop (bench_indep.c)."""
    ws = world.workspace
    goal = np.array(world.goal, dtype=float)
    wsa = np.array([*ws.center, ws.radius], dtype=float)
    obs = np.array([[*o.center, o.rho] for o in world.obstacles] or [[0.0, 0.0, 0.0]])
    obs = np.ascontiguousarray(obs, dtype=float)
    lib.bench_indep_set.restype = ctypes.c_int
    if lib.bench_indep_set(world.n_obstacles, _ptr(goal), _ptr(wsa), _ptr(obs)) != 0:
        raise ValueError(f"{world.n_obstacles} obstacles: too many for the independent loop")


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


def check_agreement(lib: BenchLibs, world: World, poses: np.ndarray) -> dict:
    """Every backend against the 50-digit reference (nfgen.benchmarks.agreement)."""
    return agreement.check_agreement(lib, world, poses, BACKENDS)


def time_backends(lib: BenchLibs, poses: np.ndarray, passes: int = 31) -> dict[str, dict]:
    flat = np.ascontiguousarray(poses, dtype=float).ravel()
    times = {b: np.zeros(passes) for b in BACKENDS}
    one = np.zeros(1)
    fns = {}
    for b in BACKENDS:
        fns[b] = getattr(lib, "bench_" + b)
        fns[b].restype = ctypes.c_int
        fns[b](_ptr(flat), len(poses), 1, _ptr(one))  # warm up
    for p in range(passes):
        for b in BACKENDS:
            fns[b](_ptr(flat), len(poses), 1, _ptr(one))
            times[b][p] = one[0]
    return {
        b: {"median": float(np.median(t)), "min": float(t.min()), "max": float(t.max())}
        for b, t in times.items()
    }


def regeneration(world: World, workdir: Path) -> dict[str, float]:
    """Wall time of derive + generate + compile in a fresh process, both toolchains."""
    workdir.mkdir(parents=True, exist_ok=True)
    path = workdir / "world.toml"
    from nfgen.synthetic import world_toml as _toml

    obs = [(o.center[0], o.center[1], o.radius, o.margin) for o in world.obstacles]
    path.write_text(
        _toml(
            obs,
            workspace=(*world.workspace.center, world.workspace.radius),
            gains=world.gains.__dict__,
        )
    )
    out = {}
    # nfgen twice with an empty block cache: "cold" derives (as the first run after a
    # change of nfgen itself), "warm" finds the printed blocks (any later model change).
    env = {**os.environ, "NFGEN_CACHE": str(workdir / "cache")}
    env.pop("NFGEN_NO_CACHE", None)
    for key, backend in (("nfgen_cold", "nfgen"), ("nfgen", "nfgen"), ("casadi", "casadi")):
        t0 = time.perf_counter()
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "nfgen.benchmarks.regen",
                backend,
                str(path),
                str(workdir / key),
            ],
            capture_output=True,
            text=True,
            check=True,
            env=env,
        )
        out[key] = {"wall_s": time.perf_counter() - t0} | json.loads(proc.stdout)
    return out


def lambdify_ns(world: World, poses: np.ndarray) -> float | None:
    """SymPy's lambdify (NumPy, one pose at a time) of the reference form, for context."""
    if world.n_obstacles > 64:
        return None
    import sympy as sp

    from nfgen.derive.reference import OUTPUT_NAMES, reference_expressions
    from nfgen.derive.symbols import POSE, ParamLayout

    layout = ParamLayout(world.n_obstacles)
    exprs = reference_expressions(world.n_obstacles)
    fn = sp.lambdify(
        [*POSE, *layout.symbols], [exprs[k] for k in OUTPUT_NAMES], modules="math", cse=True
    )
    params = layout.values(world)
    t0 = time.perf_counter()
    for q in poses[:200]:
        fn(*q, *params)
    return (time.perf_counter() - t0) / min(200, len(poses)) * 1e9


def simulation(world: World) -> dict[str, float]:
    """30 s of closed loop at 1 kHz (RK4, one step per control period) in C, through
    nfgen's controller and through the same loop calling CasADi's C."""
    from nfgen.benchmarks.sim_compare import time_simulations

    return time_simulations(world)


def peak_rss_generate(n: int, workdir: Path) -> float:
    """Peak resident memory [MiB] of ``nfgen generate`` on a synthetic N-obstacle world."""
    path = workdir / f"rss{n}.toml"
    path.write_text(world_toml(lattice_obstacles(n, seed=n)))
    script = (
        "import resource, subprocess, sys; subprocess.run(sys.argv[1:], check=True, "
        "capture_output=True); print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)"
    )
    proc = subprocess.run(
        [
            sys.executable,
            "-c",
            script,
            sys.executable,
            "-m",
            "nfgen",
            "generate",
            str(path),
            "--out",
            str(workdir / f"rss{n}"),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    return int(proc.stdout.strip()) / 1024.0


def _regen_row(regen: dict) -> dict:
    # derive + generate + gcc -O2 in a fresh process: without the block cache (derive_s)
    # and with it (regen_s: any regeneration after a model change, since the printed
    # blocks do not depend on the world).
    return {
        "derive_s": regen["nfgen_cold"]["wall_s"],
        "regen_s": regen["nfgen"]["wall_s"],
        "casadi_derive_s": regen["casadi"]["wall_s"],
        "compile_s": regen["nfgen"]["compile_s"],
        "casadi_compile_s": regen["casadi"]["compile_s"],
        "c_bytes": regen["nfgen"]["c_bytes"],
        "text_bytes": regen["nfgen"]["text_bytes"],
        "casadi_c_bytes": regen["casadi"]["c_bytes"],
        "casadi_text_bytes": regen["casadi"]["text_bytes"],
    }


def run(
    base: World,
    ns: list[int],
    passes: int = 31,
    poses: int = 1000,
    with_sim: bool = True,
    progress=None,
    regen_only: tuple[int, ...] = (),
) -> dict:
    """Timing, regeneration and sizes per N of ``ns``; regeneration and sizes only for
    the N of ``regen_only`` (the controller step is not timed there)."""
    results: dict = {}
    with tempfile.TemporaryDirectory(prefix="nfgen-bench-") as tmp:
        for n in regen_only:
            regen = regeneration(bench_world(base, n), Path(tmp) / f"r{n}")
            row = {"n": n} | _regen_row(regen)
            results[str(n)] = row
            if progress:
                progress(row)
        for n in ns:
            world = bench_world(base, n)
            pts = np.array(free_space_points(world, poses, seed=n), dtype=float)
            lib = build(world)
            agree = check_agreement(lib, world, pts[:100])
            timing = time_backends(lib, pts, passes)
            regen = regeneration(world, Path(tmp) / f"n{n}")
            row = {
                "n": n,
                "nfgen_c_ns": timing["nfgen_c"]["median"],
                "nfgen_c_float_ns": timing["nfgen_c_float"]["median"],
                "casadi_c_ns": timing["casadi_c"]["median"],
                "hand_c_ns": timing["hand_c"]["median"],
                "indep_c_ns": timing["indep_c"]["median"],
                "timing": timing,
                "ratio_to_casadi": timing["nfgen_c"]["median"] / timing["casadi_c"]["median"],
                "ratio_to_hand": timing["nfgen_c"]["median"] / timing["hand_c"]["median"],
                "ratio_to_indep": timing["nfgen_c"]["median"] / timing["indep_c"]["median"],
                "ratio_float_to_double": timing["nfgen_c_float"]["median"]
                / timing["nfgen_c"]["median"],
                "ratio_to_portable": timing["nfgen_c"]["median"]
                / timing["nfgen_c_portable"]["median"],
                **_regen_row(regen),
                "lambdify_ns": lambdify_ns(world, pts),
                "agreement": agree,
            }
            if with_sim:
                row["simulation"] = simulation(world)
            results[str(n)] = row
            if progress:
                progress(row)
    return results


def cost_model(results: dict, n_min: int = 16) -> dict:
    """Per backend: the cost of one more obstacle and the fixed cost of a step [ns], the
    slope and intercept of a least-squares line through the median step times of the
    timed N >= ``n_min`` (all timed N if fewer than two are that large)."""
    rows = sorted((r for r in results.values() if "timing" in r), key=lambda r: r["n"])
    fit = [r for r in rows if r["n"] >= n_min]
    if len(fit) < 2:
        fit = rows
    if len(fit) < 2 or len({r["n"] for r in fit}) < 2:
        return {}
    ns = np.array([r["n"] for r in fit], dtype=float)
    out: dict = {"fit_n": [r["n"] for r in fit]}
    for b in BACKENDS:
        t = np.array([r["timing"][b]["median"] for r in fit])
        slope, intercept = np.polyfit(ns, t, 1)
        out[b] = {"ns_per_obstacle": float(slope), "fixed_ns": float(intercept)}
    return out


def machine() -> dict:
    info = {"cpus": os.cpu_count()}
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                info["cpu"] = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    cc = subprocess.run(["gcc", "--version"], capture_output=True, text=True, check=False)
    info["gcc"] = cc.stdout.splitlines()[0] if cc.stdout else "unknown"
    info["load_average"] = os.getloadavg()
    # The target every library of the run was compiled for (runtime/build.py: host_isa).
    flags = host_isa(compiler())[0]
    info["target_flags"] = list(flags)
    resolved = subprocess.run(
        ["gcc", *flags, "-Q", "--help=target"], capture_output=True, text=True, check=False
    )
    for line in resolved.stdout.splitlines():
        if line.strip().startswith("-march="):
            info["march"] = line.split()[-1]
            break
    return info


__all__ = ["bench_world", "cost_model", "machine", "peak_rss_generate", "resource", "run"]
