"""``nfgen simulate`` and ``nfgen experiment``: closed loop through the generated C."""

from __future__ import annotations

import argparse
from pathlib import Path

from nfgen.cli import add_world_argument, emit, load_world, parse_numbers
from nfgen.commands.gate import add_allow_invalid, require_valid
from nfgen.commands.output import fmt_pose, plot_directory
from nfgen.errors import UsageError

#: Text output of a run: JSON key, label, unit.
SUMMARY_ROWS = (
    ("converged", "converged", ""),
    ("t_converge", "t_converge (||q - goal|| stays < 0.01)", "s"),
    ("t_converge_05", "t_converge_05 (||q - goal|| stays < 0.05)", "s"),
    ("saturated_fraction", "wheel speeds saturated, fraction of steps", ""),
    ("saddle_active_time", "saddle procedure active", "s"),
    ("saddle_activations", "saddle procedure started", "times"),
    ("obstacle_clearance", "obstacle clearance (to radius + margin)", "m"),
    ("workspace_clearance", "workspace clearance (to its edge)", "m"),
    ("min_clearance", "min_clearance (smaller of the two)", "m"),
    ("final_pose", "final pose [x, y, theta]", "m, m, rad"),
)


def require_generated_shapes(world, what: str) -> None:
    """Refuse a shaped world (exit 2, nfgen.world.shapes.require_circles) while the
    generated code cannot hold its shapes (issue #11: shapes-codegen's part)."""
    from nfgen.world.shapes import is_circle_world, require_circles

    if is_circle_world(world):
        return
    from nfgen.derive.codegen.layout import param_values

    try:
        param_values(world)
    except (AttributeError, TypeError, KeyError, NotImplementedError):
        require_circles(world, what)


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return str(v)


def controller_error_lines(summary: dict, indent: str = "") -> list[str]:
    """A line when the generated controller refused steps (the robot then stands still)."""
    n = summary.get("controller_errors") or 0
    if not n:
        return []
    return [
        f"{indent}WARNING: the controller returned an error code at {n} step(s) (the robot "
        "stood still there; docs/deploy.md lists the codes)"
    ]


def escape_blocked_lines(summary: dict, indent: str = "") -> list[str]:
    """A line when the robot stopped at a flat point and the clearance guard kept the
    escape of eq. (27) from starting (experiments.summary.escape_blocked)."""
    b = summary.get("escape_blocked")
    if not b:
        return []
    return [
        f"{indent}WARNING: the robot stopped where ||grad V|| < eps_s, but no escape started: "
        f"the clearance guard (docs/saddle.md) needs up to {b['reach']:.3g} m, one period's "
        f"reach (a1 + b1) 2 pi / w, and the controller's clearance bound is {b['clearance']:.3g}"
        " m there; lower [saddle].a1 and b1, or raise w, to escape near this boundary"
    ]


def chattering_lines(summary: dict, indent: str = "") -> list[str]:
    """A line when the run ends chattering in place (experiments.summary.chattering)."""
    c = summary.get("chattering")
    if not c:
        return []
    return [
        f"{indent}WARNING: the robot ends chattering in place: over the last "
        f"{c['window_s']:g} s its forward speed changed sign at "
        f"{100 * c['sign_change_share']:.0f} % of the control periods (median |v| "
        f"{c['median_speed']:.3g} m/s) while it moved "
        f"{1000 * c['travel']:.1f} mm, ||grad V|| = {c['grad_norm']:.2g}: where V is this "
        f"flat the new law's gain is high and a {c['rate']:g} Hz loop overshoots "
        '(docs/experiments.md, "Chattering in place"); compare --rate 1000 or '
        "--algorithm reference"
    ]


def summary_lines(summary: dict, eps_s: float | None) -> list[str]:
    rows = []
    for key, label, unit in SUMMARY_ROWS:
        value = summary.get(key)
        text = fmt_pose(value) if key == "final_pose" else _fmt(value)
        if unit and value is not None:
            text += f" {unit}"
        rows.append((label, text))
    rows.append(("saddle detection eps_s", "off" if eps_s is None else f"{eps_s:g}"))
    width = max(len(label) for label, _ in rows)
    return [f"{label:<{width}}  {text}" for label, text in rows]


def setup_simulate(p: argparse.ArgumentParser):
    add_world_argument(p)
    p.add_argument("--start", required=True, metavar="X,Y,TH", help="start pose [m, m, rad]")
    p.add_argument(
        "--algorithm",
        choices=("new", "reference"),
        default="new",
        help="new: the paper's eqs. (7)-(10); reference: Urakubo's eq. (31) (default new)",
    )
    p.add_argument(
        "--saddle",
        default=None,
        metavar="EPS|off",
        help="saddle detection threshold eps_s, or off (default: the world's eps_s)",
    )
    p.add_argument("--rate", type=float, default=100.0, help="controller rate [Hz] (default 100)")
    p.add_argument("--substeps", type=int, default=10, help="RK4 steps per control period")
    p.add_argument("--duration", type=float, default=40.0, help="[s] (default 40)")
    p.add_argument(
        "--noise",
        type=float,
        default=0.0,
        metavar="SIGMA",
        help="std. dev. of the measured pose [m, rad]",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the --noise generator (default 0)")
    p.add_argument("--quantum", type=float, default=0.0, help="pose quantisation step [m, rad]")
    p.add_argument("--no-scaling", action="store_true", help="turn wheel-speed scaling off")
    p.add_argument(
        "--precision",
        choices=("double", "float"),
        default="double",
        help="precision of the generated controller (default double)",
    )
    p.add_argument(
        "--bundle",
        metavar="DIR",
        help="compile the C of this directory written by 'nfgen generate' (its manifest's "
        "hashes are checked), e.g. what you deploy; default: the world's cached bundle",
    )
    p.add_argument("--plot", metavar="DIR", help="write plots (PNG and SVG) into DIR")
    p.add_argument("--name", help="world name (C prefix)")
    add_allow_invalid(p)
    return run_simulate


def saddle_option(text: str | None) -> tuple[bool, float | None]:
    if text is None:
        return True, None
    if text == "off":
        return False, None
    try:
        eps = float(text)
    except ValueError:
        raise UsageError(
            "--saddle", f"{text!r} is neither a number nor 'off'", "give e.g. 0.01 or off"
        ) from None
    if not eps > 0:
        raise UsageError("--saddle", f"{text} is not positive", "give a positive eps_s or off")
    return True, eps


def run_simulate(args: argparse.Namespace) -> int:
    from nfgen.experiments.summary import eps_s_used, run_summary
    from nfgen.runtime.sim import SimOptions, simulator
    from nfgen.world import start_violation

    world = load_world(args.world, args.name)
    require_generated_shapes(world, "nfgen simulate")
    plot_dir = plot_directory(args.plot, "simulate.png and simulate.svg")
    start = parse_numbers(args.start, 3, "--start", "X,Y,THETA, e.g. --start -2,-0.48,1.5")
    why = start_violation(world, start)
    if why:
        raise UsageError("--start", f"start pose {list(start)} is {why}", "start in the free space")
    detect, eps = saddle_option(args.saddle)
    require_valid(world, args)
    opts = SimOptions(
        algorithm=args.algorithm,
        saddle_detection=detect,
        eps_s=eps,
        wheel_scaling=not args.no_scaling,
        rate=args.rate,
        substeps=args.substeps,
        duration=args.duration,
        noise_sigma=args.noise,
        seed=args.seed,
        quantum=args.quantum,
    )
    res = simulator(world, args.precision, args.bundle and Path(args.bundle)).run(start, opts)
    used = eps_s_used(world, opts)
    summary = run_summary(world, res, used)
    options = opts.__dict__ | {"eps_s": used}  # as used: the world's unless --saddle gave one
    payload = {"world": world.name, "start": list(start), "options": options} | summary
    lines = [f"world {world.name}, algorithm {args.algorithm}, start {fmt_pose(start)}"]
    lines += summary_lines(summary, used)
    lines += controller_error_lines(summary) + escape_blocked_lines(summary)
    lines += chattering_lines(summary)
    if plot_dir is not None:
        from nfgen.experiments.plots import run_figure

        paths = run_figure(
            world,
            res,
            f"{world.name}: {args.algorithm} from {fmt_pose(start)}",
            used,
            plot_dir,
            "simulate",
        )
        payload["plots"] = [str(p) for p in paths]
        lines.append(f"plots: {', '.join(str(p) for p in paths)}")
    emit(args, payload, "\n".join(lines))
    return 0


def setup_experiment(p: argparse.ArgumentParser):
    add_world_argument(p)
    p.add_argument(
        "numbers",
        nargs="+",
        metavar="N",
        help="experiment numbers 1..5 (before or after the world file)",
    )
    p.add_argument(
        "--start",
        metavar="X,Y,TH",
        help="start pose of experiments 1 and 2 [m, m, rad] (default the paper's "
        "-2,-0.48,1.5); 3-5 start at the saddle nearest (-1.73, 0)",
    )
    p.add_argument("--plot", metavar="DIR", help="write plots (PNG and SVG) into DIR")
    p.add_argument(
        "--precision",
        choices=("double", "float"),
        default="double",
        help="precision of the generated controller (default double)",
    )
    p.add_argument("--name", help="world name (C prefix)")
    add_allow_invalid(p)
    return run_experiment_cmd


#: Units of the experiment figures compared with the paper's.
EXPERIMENT_UNITS = {
    "t_converge": "s",
    "saturated_until": "s",
    "saddle_active_time": "s",
    "leaves_saddle_after": "s",
    "theta_oscillation": "rad",
}


def _with_unit(value, key: str) -> str:
    unit = EXPERIMENT_UNITS.get(key, "")
    return _fmt(value) + (f" {unit}" if unit and value is not None else "")


def _expand_range(token: str) -> list[str]:
    """ "2..4" -> ["2", "3", "4"]; any other token unchanged."""
    import re

    m = re.fullmatch(r"(\d+)\.\.(\d+)", token)
    if not m or int(m.group(1)) > int(m.group(2)):
        return [token]
    return [str(n) for n in range(int(m.group(1)), int(m.group(2)) + 1)]


def run_experiment_cmd(args: argparse.Namespace) -> int:
    from nfgen.commands.output import progress_bar
    from nfgen.experiments.experiments import EXPERIMENTS, experiment_start, run_experiment
    from nfgen.experiments.summary import (
        chattering,
        clearances,
        eps_s_used,
        escape_blocked,
        is_paper_world,
    )

    # The world file may come before or after the numbers ("nfgen experiment 1 2" parses
    # "1" as the world, "nfgen experiment 1 my.toml" puts the file among the numbers).
    tokens = ([] if args.world is None else [args.world]) + list(args.numbers)
    tokens = [n for t in tokens for n in _expand_range(t)]  # "1..5", as the README writes it
    files = [t for t in tokens if not t.isdigit()]
    if len(files) > 1:
        raise UsageError(
            "N", f"experiments are numbered 1-5, got {', '.join(files)}", "give numbers 1..5"
        )
    world_arg = files[0] if files else None
    numbers = [int(t) for t in tokens if t.isdigit()]
    if not numbers or any(n not in EXPERIMENTS for n in numbers):
        raise UsageError("N", f"experiments are numbered 1-5, got {numbers}", "give numbers 1..5")
    world = load_world(world_arg, args.name)
    require_generated_shapes(world, "nfgen experiment")
    start = None
    if args.start is not None:
        start = parse_numbers(args.start, 3, "--start", "X,Y,THETA, e.g. --start -2,-0.48,1.5")
    for n in numbers:  # before anything runs: a start outside this world, no saddle
        experiment_start(world, n, start) if EXPERIMENTS[n].start == "paper" else None
    require_valid(world, args)
    plot_dir = plot_directory(args.plot, "the experiments' PNG and SVG figures")
    paper_world = is_paper_world(world)
    results, lines = {}, []
    if not paper_world:
        lines.append(
            f"world {world.name} is not the paper's: the paper's figures (Sec. 6) do not apply "
            "and are not shown"
        )
    elif start is not None and any(EXPERIMENTS[n].start == "paper" for n in numbers):
        lines.append("--start is not the paper's: its figures are not shown for experiments 1, 2")
    with progress_bar(args, "experiment") as progress:
        runs = {}
        for i, n in enumerate(numbers):
            if progress:
                progress(i, len(numbers), f"experiment {n}")
            runs[n] = run_experiment(world, n, args.precision, start)
    for n in numbers:
        exp = EXPERIMENTS[n]
        res, ours = runs[n]
        ours |= clearances(world, res.log["x"], res.log["y"])
        used = eps_s_used(world, exp.options)
        ours["eps_s"] = used
        ours["escape_blocked"] = escape_blocked(world, res, used)
        ours["chattering"] = chattering(world, res)
        # "paper" stays in the JSON (a public key), null where the paper's figures do not
        # apply: another world, or another start (--start, experiments 1 and 2).
        applies = paper_world and (start is None or exp.start == "saddle")
        entry = {"title": exp.title, "ours": ours, "paper": exp.paper if applies else None}
        figure = f" ({exp.paper['figure']})" if applies else ""
        why = " (the saddle nearest the paper's (-1.73, 0))" if exp.start == "saddle" else ""
        lines.append(f"experiment {n}: {exp.title}{figure}, start {fmt_pose(ours['start'])}{why}")
        for key in (k for k in exp.paper if k not in ("figure", "note")):
            value = _with_unit(ours.get(key), key)
            if key == "t_converge" and ours.get(key) is None:  # say for how long it ran
                value = f"> {float(res.log['t'][-1]):g} s"
            row = f"  {key:28s} ours {value:>12s}"
            if applies:
                row += f"   paper {_with_unit(exp.paper[key], key)}"
            lines.append(row)
        if applies and "note" in exp.paper:
            lines.append(f"  paper: {exp.paper['note']}")
        for key in ("obstacle_clearance", "workspace_clearance"):
            lines.append(f"  {key:28s} ours {_with_unit(ours[key], 'x') + ' m':>12s}")
        lines.append(
            f"  never outside the free space {'yes' if ours['min_clearance'] > 0 else 'NO'}"
        )
        lines += controller_error_lines(ours, "  ") + escape_blocked_lines(ours, "  ")
        lines += chattering_lines(ours, "  ")
        if plot_dir is not None:
            from nfgen.experiments.plots import run_figure

            title = f"Experiment {n}: {exp.title}"
            if not applies:  # not the paper's figure: say whose world and start it is
                title = f"{world.name}, experiment {n}: {exp.title}, from {fmt_pose(ours['start'])}"
            paths = run_figure(world, res, title, used, plot_dir, f"experiment{n}")
            entry["plots"] = [str(p) for p in paths]
            lines.append(f"  plots: {', '.join(str(p) for p in paths)}")
        results[str(n)] = entry
    payload = {"world": world.name, "paper_world": paper_world, "experiments": results}
    t1 = results.get("1", {}).get("ours", {}).get("t_converge")
    t2 = results.get("2", {}).get("ours", {}).get("t_converge")
    if t1 and t2:
        payload["ratio_reference_to_new"] = t2 / t1
        paper = " (paper: 15 s, 30 s, ratio 2.0)" if paper_world and start is None else ""
        lines.append(
            f"convergence: new {t1:.2f} s, reference {t2:.2f} s, ratio {t2 / t1:.2f}{paper}"
        )
    emit(args, payload, "\n".join(lines))
    return 0
