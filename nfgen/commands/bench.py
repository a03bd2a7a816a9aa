"""``nfgen bench``: speed of the generated controller, side by side, in one run."""

from __future__ import annotations

import argparse
import sys

from nfgen.cli import add_world_argument, emit, load_world
from nfgen.errors import UsageError

STEP_LEGEND = (
    "N: number of obstacles (the world's own if it has N, all circles; else a synthetic "
    "lattice world). "
    "Times: ns per controller step (u, grad V, H(V) at one pose), median over the passes "
    "of 1000 poses, the range is min-max over the passes; nfgen C: generated double; "
    "CasADi C: CasADi's generated C of the same model; hand: a "
    "hand-written C loop; indep C: an independent hand-written loop (structure of arrays, "
    "omp simd, gains as constants: benchmarks/indep_nf.c). x CasADi, x hand, x indep: "
    "nfgen C time / that time (below 1: nfgen is faster). nfgen's C is timed through "
    "eval_packed (the packed parameters)."
)
FLOAT_LEGEND = (
    "nfgen C: as above; float C: generated single precision; float / C: float time / "
    "double time (under one: float is faster). fixed C, fixed float: the same code "
    "generated with the world's gains as constants (nfgen generate --fixed-gains); "
    "fixed float / C: that time / nfgen C's. portable C, portable float: the same code "
    "compiled for the compiler's default target (no -march: SSE2 on x86-64) instead of this "
    "machine's (-march=native, or NFGEN_MARCH); C / portable: nfgen C time / portable C time."
)
COST_LEGEND = (
    "per obstacle: ns that one more obstacle adds to a step, the slope of a least-squares "
    "line through the median times over N (the N >= 16 timed, or all if fewer than two); "
    "fixed: its intercept, the cost of a step without obstacles (the goal terms, the head, "
    "the checks)."
)
REGEN_LEGEND = (
    "warm, cold: wall time [s] of nfgen's derive + generate + gcc -O2 in a fresh process; "
    "warm: with nfgen's block cache filled (any model change), cold: empty cache (a change of "
    "nfgen itself); CasADi [s]: the same pipeline through CasADi. .c, .text: bytes of nfgen's "
    "generated C source and of its compiled code. sim, sim CasADi: wall time [ms], median of "
    "7 runs, of 30 s of closed loop at 1 kHz (RK4, one step per control period) in C, "
    "through nfgen's controller and through the same loop calling CasADi's C."
)


def setup(p: argparse.ArgumentParser):
    add_world_argument(p)
    p.add_argument(
        "--world",
        dest="world_option",
        default=None,
        help=argparse.SUPPRESS,  # deprecated alias of the positional WORLD
    )
    p.add_argument(
        "--n",
        default="4,16,64,256",
        help="numbers of obstacles to time, comma-separated (default 4,16,64,256)",
    )
    p.add_argument(
        "--regen-n",
        default="",
        help="further numbers of obstacles for regeneration time and code size only, "
        "e.g. 1024 (default: none)",
    )
    p.add_argument(
        "--passes", type=int, default=31, help="timed passes over 1000 poses (default 31)"
    )
    p.add_argument("--no-sim", action="store_true", help="skip the closed-loop timing")
    p.add_argument(
        "--no-mcu",
        action="store_true",
        help="skip the Cortex-M4F section (float step in qemu; it runs when "
        "arm-none-eabi-gcc and qemu-system-arm are installed)",
    )
    p.add_argument(
        "--rss", action="store_true", help="also measure peak RSS of nfgen generate, N = 256"
    )
    return run


def _counts(option: str, text: str) -> list[int]:
    try:
        ns = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UsageError(
            option, f"{text!r} is not a list of integers", "give e.g. 4,16,64"
        ) from None
    if any(n < 0 or n > 4096 for n in ns):
        raise UsageError(option, f"{text!r} out of range", "give numbers of obstacles in 0..4096")
    return ns


def _world_path(args: argparse.Namespace) -> str | None:
    if args.world_option is None:
        return args.world
    if args.world is not None:
        raise UsageError(
            "--world", "given together with the WORLD argument", "give the world once, as WORLD"
        )
    print(
        "nfgen bench: warning: --world is deprecated; give the world as the first argument: "
        f"nfgen bench {args.world_option}",
        file=sys.stderr,
    )
    return args.world_option


def run(args: argparse.Namespace) -> int:
    from nfgen.benchmarks.bench import cost_model, machine, peak_rss_generate
    from nfgen.benchmarks.bench import run as run_bench
    from nfgen.commands.bench_table import bench_text
    from nfgen.commands.output import progress_bar

    world = load_world(_world_path(args))
    ns = _counts("--n", args.n)
    if not ns:
        raise UsageError("--n", "no numbers of obstacles given", "give e.g. --n 4,16,64")
    if args.passes < 1:
        raise UsageError("--passes", f"{args.passes} is not positive", "give e.g. --passes 31")
    regen_only = tuple(n for n in _counts("--regen-n", args.regen_n) if n not in ns)
    # The library measures the regeneration-only N first, then the timed ones.
    order = [*regen_only, *ns]
    with progress_bar(args, "bench") as progress:
        done: list[int] = []

        def on_row(row: dict) -> None:
            done.append(row["n"])
            if progress:
                nxt = order[len(done)] if len(done) < len(order) else None
                progress(len(done), len(order), f"N = {nxt}" if nxt is not None else "done")

        if progress:
            progress(0, len(order), f"N = {order[0]}")
        results = run_bench(
            world,
            ns,
            passes=args.passes,
            with_sim=not args.no_sim,
            progress=on_row,
            regen_only=regen_only,
        )
    from nfgen.benchmarks.bench import circles_only

    payload: dict = dict(results)
    payload["world"] = world.name
    for row in results.values():  # which obstacles each N timed (module doc of bench)
        if isinstance(row, dict) and "n" in row:
            own = row["n"] == world.n_obstacles and circles_only(world)
            row["obstacles"] = "world" if own else "synthetic lattice of circles"
    if args.rss:
        import tempfile
        from pathlib import Path

        with tempfile.TemporaryDirectory() as tmp:
            payload["generate_peak_rss_mib_n256"] = peak_rss_generate(256, Path(tmp))
    payload["cost_model"] = cost_model(results)
    if not payload["cost_model"]:
        payload["cost_model_note"] = "needs two or more timed N (the fit uses N >= 16 if two are)"
    payload["machine"] = machine()  # before the text: its title names the compile target
    text = "" if args.json else bench_text(results, args.passes, payload, world.name)
    # Optional and separate (deploy, issue 12): the float step on an emulated Cortex-M4F.
    from nfgen.commands import bench_mcu

    if not args.no_mcu and (m4f := bench_mcu.measure()) is not None:
        payload["cortex_m4f"] = m4f
        text += "" if args.json else bench_mcu.text(m4f)
    # Separate (validity, issue 16): the certification's cost, cold and cached.
    from nfgen.benchmarks import certification

    if cert := certification.measure(world, ns):
        payload["certification"] = cert
        text += "" if args.json else certification.text(cert)
    # Separate (shapes, issue 11): a mixed 64-obstacle world's step beside the circles'.
    from nfgen.benchmarks import mixed

    if row := mixed.measure(world, 64, passes=args.passes):
        payload["mixed_world"] = row
        text += "" if args.json else mixed.text(row)
    emit(args, payload, text)
    return 0
