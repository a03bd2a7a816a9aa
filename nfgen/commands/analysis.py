"""``nfgen linearize`` and ``nfgen verify``."""

from __future__ import annotations

import argparse
from pathlib import Path

from nfgen.cli import add_world_argument, emit, emit_failed, load_world, parse_numbers
from nfgen.commands.output import fmt_pose, plot_directory
from nfgen.errors import CheckFailed, UsageError


def setup_linearize(p: argparse.ArgumentParser):
    add_world_argument(p)
    p.add_argument(
        "--at",
        default="goal",
        metavar="goal|X,Y,TH",
        help="the equilibrium q0 (in H = {B^T grad V = 0}); default: the goal",
    )
    p.add_argument(
        "--algorithm",
        choices=("new", "reference"),
        default="new",
        help="new: the paper's eqs. (7)-(10); reference: Urakubo's eq. (31) (default new)",
    )
    p.add_argument(
        "--epsilon",
        type=float,
        default=1e-3,
        help="smoothing of eq. (15); matters only where dV/dy != 0 (default 1e-3)",
    )
    p.add_argument("--name", help="world name (C prefix)")
    return run_linearize


def parse_at(world, text: str) -> tuple[float, float, float]:
    """``--at``: "goal" or X,Y,THETA."""
    if text == "goal":
        return world.goal
    return parse_numbers(text, 3, "--at", "goal or X,Y,THETA of an equilibrium")


def run_linearize(args: argparse.Namespace) -> int:
    from nfgen.analysis.linear import linearize

    world = load_world(args.world, args.name)
    if not (args.epsilon > 0):
        raise UsageError(
            "--epsilon", f"{args.epsilon} is not positive", "give a small positive number"
        )
    q0 = parse_at(world, args.at)
    res = linearize(world, q0, args.algorithm, args.epsilon)
    payload = {"world": world.name} | res.as_json()
    lines = [
        f"world {world.name}, algorithm {args.algorithm}, q0 = {fmt_pose(q0)} [m, m, rad] "
        f"(|B^T grad V| = {res.residual:.2g})",
        f"prefactor (||q0 - goal|| + eps_e)/eps_f = {res.prefactor:.6g}"
        if args.algorithm == "new"
        else "prefactor 1 (gamma = B^T grad V, eq. 31)",
        "A(q0) = " + "\n         ".join(" ".join(f"{v: .6e}" for v in row) for row in res.A),
        "eigenvalues: " + ", ".join(f"{z.real:.6g}{z.imag:+.6g}j" for z in res.eigenvalues),
        "time constants [s]: "
        + ", ".join("-" if t is None else f"{t:.4g}" for t in res.time_constants),
        f"finite-difference check of (15): max relative difference {res.fd_error:.2g}",
    ]
    emit(args, payload, "\n".join(lines))
    return 0


def setup_verify(p: argparse.ArgumentParser):
    add_world_argument(p)
    p.add_argument("--name", help="world name")
    p.add_argument(
        "--thorough",
        action="store_true",
        help="wider sweeps (6 starts instead of 3, 8 kappa values instead of 4); "
        "docs/verification.md's figures come from this",
    )
    p.add_argument("--plot", metavar="DIR", help="write the sweeps' figures (PNG, SVG) into DIR")
    return run_verify


def run_verify(args: argparse.Namespace) -> int:
    from nfgen.analysis.verdict import summary
    from nfgen.analysis.verify import run_all
    from nfgen.commands.output import progress_bar
    from nfgen.commands.verify_table import summary_line, verify_text

    world = load_world(args.world, args.name)
    from nfgen.world.shapes import require_circles

    require_circles(
        world,
        "nfgen verify",
        " (it checks the paper's formulas and claims, which are about circles: eqs. (2), (3);"
        " critical-points, linearize, simulate and sweep take every shape)",
    )
    plot_directory(args.plot, "the sweeps' PNG and SVG figures")
    with progress_bar(args, "verify") as progress:
        verdicts = run_all(world, progress, thorough=args.thorough)
    failed = [v for v in verdicts if not v.derivation_ok]
    payload = {
        "world": world.name,
        "checks": [v.as_json() for v in verdicts],
        "summary": summary(verdicts),
        "thorough": args.thorough,
        "derivation_ok": not failed,
    }
    if args.plot:
        from nfgen.experiments.claim_plots import plot_verdicts

        payload["plots"] = [str(p) for p in plot_verdicts(verdicts, Path(args.plot))]
    from nfgen.experiments.summary import is_paper_world

    paper_world = is_paper_world(world)
    payload["paper_world"] = paper_world
    payload["summary"]["line"] = summary_line(verdicts, paper_world)  # the text's headline
    text = "" if args.json else verify_text(world.name, verdicts, paper_world)
    if failed:
        err = CheckFailed(
            "nfgen verify",
            f"{len(failed)} derivation check(s) failed: " + ", ".join(v.key for v in failed),
            "this is a bug in nfgen; report it",
        )
        return emit_failed(args, payload, text, err)
    emit(args, payload, text)
    return 0
