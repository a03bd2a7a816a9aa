"""``nfgen bench``: speed of the generated controller, side by side, in one run."""

from __future__ import annotations

import argparse

from nfgen.cli import command, emit, load_world
from nfgen.errors import UsageError


@command("bench", "time generated C against CasADi's C and a hand-written loop (one run)")
def setup(p: argparse.ArgumentParser):
    p.add_argument("--world", default=None, help="world whose gains are used (default: paper)")
    p.add_argument("--n", default="4,16,64,256", help="numbers of obstacles, comma-separated")
    p.add_argument(
        "--regen-n",
        default="1024",
        help="further numbers of obstacles for regeneration and code size only ('' for none)",
    )
    p.add_argument("--passes", type=int, default=31, help="timed passes over 1000 poses")
    p.add_argument("--no-sim", action="store_true", help="skip the closed-loop timing")
    p.add_argument(
        "--rss", action="store_true", help="also measure peak RSS of nfgen generate, N=256"
    )
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")
    return run


def _regen(r: dict) -> str:
    return (
        f"regen {r['regen_s']:.2f} (cold {r['derive_s']:.2f}) / {r['casadi_derive_s']:.2f} s | "
        f"{r['c_bytes']} B .c, {r['text_bytes']} B .text"
    )


def _row(r: dict) -> str:
    if "timing" not in r:
        return f"{r['n']:5d} | (regeneration and code size only) | {_regen(r)}"
    t = r["timing"]
    sim = r.get("simulation")
    sim_txt = f"  sim {sim['nfgen_ms']:.1f}/{sim['casadi_ms']:.1f} ms" if sim else ""
    return (
        f"{r['n']:5d} | nfgen {t['nfgen_c']['median']:8.1f} ({t['nfgen_c']['min']:.0f}-"
        f"{t['nfgen_c']['max']:.0f}) | float {t['nfgen_c_float']['median']:8.1f} | casadi "
        f"{t['casadi_c']['median']:9.1f} | hand {t['hand_c']['median']:8.1f} | "
        f"x casadi {r['ratio_to_casadi']:.3f} | x hand {r['ratio_to_hand']:.3f} | "
        f"{_regen(r)}{sim_txt}"
    )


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


def run(args: argparse.Namespace) -> int:
    from nfgen.benchmarks.bench import machine, peak_rss_generate
    from nfgen.benchmarks.bench import run as run_bench

    world = load_world(args.world)
    ns = _counts("--n", args.n)
    if not ns:
        raise UsageError("--n", "no numbers of obstacles given", "give e.g. --n 4,16,64")
    regen_only = tuple(n for n in _counts("--regen-n", args.regen_n) if n not in ns)
    if not args.json:
        print(
            "    N | ns per step, median (min-max) over passes of 1000 poses | ratios | "
            "regeneration nfgen/CasADi | code size",
            flush=True,
        )
    results = run_bench(
        world,
        ns,
        passes=args.passes,
        with_sim=not args.no_sim,
        progress=None if args.json else (lambda r: print(_row(r), flush=True)),
        regen_only=regen_only,
    )
    payload: dict = dict(results)
    if args.rss:
        import tempfile
        from pathlib import Path

        with tempfile.TemporaryDirectory() as tmp:
            payload["generate_peak_rss_mib_n256"] = peak_rss_generate(256, Path(tmp))
    payload["machine"] = machine()
    if args.json:
        emit(args, payload, "")
    elif args.rss:
        print(
            f"peak RSS of nfgen generate (N = 256): {payload['generate_peak_rss_mib_n256']:.0f} MiB"
        )
    return 0
