"""``nfgen critical-points``: every critical point of V, classified, certified complete;
the validity verdict (is V a navigation function?) first."""

from __future__ import annotations

import argparse
import math
import sys
import time

from nfgen.analysis.critical import CriticalAnalysis, analyse_critical_points
from nfgen.analysis.validity import Verdict, remember, verdict_of
from nfgen.cli import add_world_argument, emit, emit_failed, load_world
from nfgen.errors import EXIT_OK, UsageError
from nfgen.world import World


def setup(p: argparse.ArgumentParser):
    add_world_argument(p)
    p.add_argument(
        "--eps-s",
        type=float,
        default=None,
        metavar="EPS",
        help="saddle detection threshold on ||grad V|| for the detection regions "
        "(default: [saddle].eps_s of the world)",
    )
    p.add_argument("--name", help="world name (C prefix); default from the file name")
    return run


def run(args: argparse.Namespace) -> int:
    if args.eps_s is not None and not (math.isfinite(args.eps_s) and args.eps_s > 0):
        raise UsageError(
            "--eps-s", f"must be a positive finite number, got {args.eps_s!r}", "e.g. --eps-s 0.05"
        )
    world = load_world(args.world, args.name)
    from nfgen.commands.output import progress_bar

    t = time.perf_counter()
    with progress_bar(args, "certifying", estimate=True) as progress:
        result = analyse_critical_points(world, eps_s=args.eps_s, progress=progress)
    verdict = verdict_of(world, result, seconds=time.perf_counter() - t)
    if args.eps_s is None:
        remember(world, verdict)
    payload = result.as_json() | {"valid": verdict.certified, "validity": verdict.as_json()}
    text = render_text(result, verdict, world)
    if not verdict.certified:  # with --json the error is in the one document
        for w in warnings(result):
            print(f"nfgen critical-points: warning: {w}", file=sys.stderr)
        return emit_failed(args, payload, text, verdict.error(world))
    emit(args, payload, text)
    for w in warnings(result):
        print(f"nfgen critical-points: warning: {w}", file=sys.stderr)
    return EXIT_OK


def warnings(result: CriticalAnalysis) -> list[str]:
    """One line per saddle whose detection region is large or reaches a boundary."""
    out = []
    for i, p in enumerate(result.points, start=1):
        r = p.detection_region
        if r is not None and r.warning:
            out.append(f"saddle #{i} at ({p.q[0]:.4f}, {p.q[1]:.4f}): {r.warning}")
    return out


def verdict_line(verdict: Verdict, world: str, source: str) -> str:
    """The report's first line: valid or not, and why."""
    if verdict.certified:
        return (
            f"world {world}: VALID navigation function at kappa = {verdict.kappa:g} "
            f"(certified: the goal is the only minimum, {verdict.saddles} saddle(s), "
            "all nondegenerate)"
        )
    where = "" if source.endswith("(bundled)") else f" {source}"
    return f"world {world}: INVALID: {verdict.problem()}; run `nfgen tune-kappa{where}`"


def _len(v: float, limit: float) -> str:
    # A linearised length beyond the workspace says nothing: do not print it.
    return f"{v:.4g}" if v <= limit else f">{limit:.3g}"


def render_text(result: CriticalAnalysis, verdict: Verdict, world: World) -> str:
    """The human-readable report: verdict, points, regions, Morse count, certification
    (tables sized to the terminal, nfgen.commands.output)."""
    from rich.text import Text

    from nfgen.commands.output import render, table

    pts = result.points
    points = table(
        "#",
        "kind",
        "x [m]",
        "y [m]",
        "theta",
        "V",
        "H(V) eigenvalues, ascending",
        title=f"world {result.world}: {len(pts)} critical point(s), all at theta = goal theta",
    )
    for i, p in enumerate(pts, start=1):
        lam = ", ".join(f"{v:.6g}" for v in p.hessian_eigenvalues)
        points.add_row(
            str(i), p.kind, _fixed(p.q[0]), _fixed(p.q[1]), f"{p.q[2]:.4g}", f"{p.V:.6g}", lam
        )
    for k in range(6):  # numbers never break; the eigenvalues wrap if they must
        points.columns[k].no_wrap = True
        points.columns[k].justify = "right" if k >= 2 else "left"
    parts: list = [points]
    saddles = [(i, p) for i, p in enumerate(pts, start=1) if p.detection_region]
    if saddles:
        regions = table(
            "#",
            "area [m^2]",
            "linearised",
            "% free",
            "x range [m]",
            "y range [m]",
            "semi-axes eps/|lambda|",
            title=f"saddle detection regions ||grad V|| < {result.eps_s:g} (Sec. 5.1), in the "
            "plane theta = goal theta",
        )
        for i, p in saddles:
            r = p.detection_region
            bb = r.bbox
            flag = "" if r.bounded else " (reaches the window edge: unbounded)"
            if r.shared_with:
                flag += f" (same region as {len(r.shared_with)} other critical point(s))"
            if r.reaches_boundary:
                flag += " (reaches a free-space boundary)"
            lin = "> free" if r.linearised_area is None else f"{r.linearised_area:.4g}"
            axes = ", ".join(_len(v, 2.0 * world.workspace.radius) for v in r.semi_axes)
            regions.add_row(
                str(i),
                f"{r.area:.4g}",
                lin,
                f"{100 * r.free_space_fraction:.3g}",
                f"[{bb[0]:.4f}, {bb[1]:.4f}]",
                f"[{bb[2]:.4f}, {bb[3]:.4f}]",
                f"[{axes}]{flag}",
            )
        for k in range(6):
            regions.columns[k].no_wrap = True
            regions.columns[k].justify = "right" if 1 <= k <= 3 else "left"
        parts += [Text(""), regions]
    m = result.morse
    c = result.certification
    lines = [
        f"Morse count (Poincare-Hopf): minima - saddles + maxima = {m.minima} - {m.saddles} "
        f"+ {m.maxima} = {m.index_sum}; 1 - N = {m.euler_characteristic}: "
        + ("holds" if m.holds else "DOES NOT HOLD")
        + (f" ({m.degenerate} degenerate)" if m.degenerate else ""),
        f"certification: {'passed' if c.passed else 'FAILED'}: {c.boxes_examined} boxes examined, "
        f"{c.excluded_outside} outside the free space, {c.excluded_interval} excluded by the "
        f"interval test, {c.certified_unique} inside uniqueness boxes, {c.unresolved} "
        f"unresolved; {c.roots_certified}/{c.roots} roots certified unique (Krawczyk)",
        *(f"  failure: {f}" for f in c.failures),
        f"time: {result.seconds['total']:.2f} s",
    ]
    parts += [Text(""), *(Text(line) for line in lines)]
    # The verdict line stays one line (scripts and tests read it whole): not wrapped.
    return verdict_line(verdict, result.world, world.source) + "\n\n" + render(*parts)


def _fixed(v: float) -> str:
    """15 decimals; values that round to zero print as 0 (no '-0.000...')."""
    text = f"{v:.15f}"
    return text.lstrip("-") if float(text) == 0 else text
