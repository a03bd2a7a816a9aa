"""``nfgen sweep``: convergence times from many start poses, in parallel, and their map."""

from __future__ import annotations

import argparse
import math

from nfgen.cli import add_world_argument, emit, load_world
from nfgen.commands.gate import add_allow_invalid, require_valid
from nfgen.commands.simulate import saddle_option
from nfgen.errors import UsageError

GRID_HELP = "NX,NY[,NTH]"


def setup_sweep(p: argparse.ArgumentParser):
    add_world_argument(p)
    starts = p.add_mutually_exclusive_group(required=True)
    starts.add_argument(
        "--grid",
        metavar=GRID_HELP,
        help="starts at the centres of an NX x NY grid over the workspace's bounding box "
        "(those in the free space), each with NTH headings 2 pi k / NTH in [-pi, pi) "
        "(default 1: theta = 0)",
    )
    starts.add_argument(
        "--random",
        type=int,
        metavar="N",
        help="N starts uniform in the free space, heading uniform in [-pi, pi) (see --seed)",
    )
    p.add_argument(
        "--workers",
        type=int,
        metavar="K",
        help="local worker processes (default: os.cpu_count(), or 1 for a sweep of at most "
        "1e6 control steps; 1 runs in this process)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on the Dask cluster at ADDRESS (e.g. tcp://host:8786) instead of locally",
    )
    p.add_argument(
        "--algorithm",
        choices=("new", "reference"),
        default="new",
        help="new: the paper's eqs. (7)-(10); reference: Urakubo's eq. (31) (default new)",
    )
    p.add_argument("--duration", type=float, default=40.0, help="of each run [s] (default 40)")
    p.add_argument(
        "--saddle",
        default=None,
        metavar="EPS|off",
        help="saddle detection threshold eps_s, or off (default: the world's eps_s)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the --random starts (default 0)")
    p.add_argument("--plot", metavar="DIR", help="write the map DIR/sweep.png and DIR/sweep.svg")
    p.add_argument("--name", help="world name (C prefix)")
    add_allow_invalid(p)
    return run_sweep_cmd


def parse_grid(text: str) -> tuple[int, int, int]:
    """``NX,NY[,NTH]`` as three positive integers (NTH defaults to 1)."""
    fix = "give NX,NY or NX,NY,NTH as positive integers, e.g. --grid 40,40 or --grid 20,20,8"
    parts = text.split(",")
    if len(parts) not in (2, 3):
        raise UsageError("--grid", f"{text!r} has {len(parts)} numbers, expected 2 or 3", fix)
    try:
        values = [int(v) for v in parts]
    except ValueError:
        raise UsageError("--grid", f"{text!r} is not comma-separated integers", fix) from None
    if any(v < 1 for v in values):
        raise UsageError("--grid", f"{text!r} has a number below 1", fix)
    nx, ny, *rest = values
    return nx, ny, rest[0] if rest else 1


def _fmt(v: float | None, unit: str = "") -> str:
    return "-" if v is None else f"{v:.4g}{unit}"


def run_sweep_cmd(args: argparse.Namespace) -> int:
    grid = parse_grid(args.grid) if args.grid is not None else None
    if args.random is not None and args.random < 1:
        raise UsageError("--random", f"{args.random} is below 1", "give N >= 1")
    if args.workers is not None and args.workers < 1:
        raise UsageError("--workers", f"{args.workers} is below 1", "give K >= 1")
    if args.workers is not None and args.scheduler:
        raise UsageError(
            "--workers",
            "cannot be combined with --scheduler: the cluster's workers run the sweep",
            "drop --workers, or drop --scheduler to run locally",
        )
    if not math.isfinite(args.duration) or args.duration <= 0:
        raise UsageError("--duration", f"{args.duration} is not positive", "give e.g. 40")
    detect, eps = saddle_option(args.saddle)
    world = load_world(args.world, args.name)
    from nfgen.commands.simulate import require_generated_shapes

    require_generated_shapes(world, "nfgen sweep")
    require_valid(world, args)

    from nfgen.commands.output import plot_directory, progress_bar
    from nfgen.experiments.starts import grid_starts, random_starts
    from nfgen.experiments.sweep import run_sweep
    from nfgen.experiments.sweep_plot import plot_sweep
    from nfgen.runtime.sim import SimOptions

    options = SimOptions(
        algorithm=args.algorithm, saddle_detection=detect, eps_s=eps, duration=args.duration
    )
    if grid is not None:
        starts = grid_starts(world, *grid)
        how = {"kind": "grid", "grid": list(grid)}
        if len(starts) == 0:
            raise UsageError("--grid", f"no point of the {args.grid} grid is free", "refine it")
    else:
        starts = random_starts(world, args.random, args.seed)
        how = {"kind": "random", "seed": args.seed}

    plot_dir = plot_directory(args.plot, "sweep.png and sweep.svg")
    if args.scheduler:
        client = _connect(args.scheduler)
        try:
            result = run_sweep(world, starts, options, client=client)
        finally:
            client.close()
    else:
        with progress_bar(args, "sweep") as progress:
            result = run_sweep(world, starts, options, workers=args.workers, progress=progress)

    payload = {"starts": how} | result.to_json()
    s = result.summary()
    frac = s["converged_fraction"]
    lines = [
        f"sweep of {world.name}: {s['n']} starts ({how['kind']}), algorithm {args.algorithm}, "
        f"{args.duration:g} s each",
        f"converged          {round(frac * s['n'])} of {s['n']} ({100 * frac:.4g} %)",
        f"t_converge [s]     median {_fmt(s['t_converge_median'])}, "
        f"p10 {_fmt(s['t_converge_p10'])}, p90 {_fmt(s['t_converge_p90'])}, "
        f"max {_fmt(s['t_converge_max'])}",
        f"wall time          {s['wall_s']:.2f} s, {_fmt(s['poses_per_s'])} poses/s on "
        f"{s['workers']} worker{'s' if s['workers'] != 1 else ''} ({s['backend']})",
    ]
    if s["min_clearance"] is not None:
        kind = (
            ""
            if s["min_clearance_kind"] == "exact"
            else " (for shapes a lower bound, see min_clearance_kind in --json; nfgen "
            "simulate gives the exact clearance)"
        )
        lines.append(f"min clearance [m]  {s['min_clearance']:.4g} over all runs{kind}")
    if s["controller_errors"]:
        lines.append(f"controller errors  in {s['controller_errors']} runs (see --json)")
    if args.plot:
        paths = plot_sweep(result, plot_dir, grid=grid)
        payload["plots"] = [str(p) for p in paths]
        lines.append(f"plots              {', '.join(str(p) for p in paths)}")
    emit(args, payload, "\n".join(lines))
    return 0


def _connect(address: str):
    try:
        from distributed import Client
    except ModuleNotFoundError:
        raise UsageError(
            "--scheduler",
            "Dask is not installed",
            "pip install 'nfgen[dask]', or run locally without --scheduler",
        ) from None
    try:
        return Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise UsageError(
            "--scheduler",
            f"cannot connect to the Dask scheduler at {address!r} ({exc})",
            "give the address of a running scheduler, e.g. tcp://127.0.0.1:8786",
        ) from None
