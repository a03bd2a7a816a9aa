"""``nfgen tune-kappa``: the smallest kappa for which the world's V is certified valid."""

from __future__ import annotations

import argparse
from pathlib import Path

from nfgen.analysis.tune import (
    MARGIN,
    TOLERANCE,
    Tuning,
    round_up,
    tune_kappa,
    world_text_with_kappa,
)
from nfgen.cli import add_world_argument, emit, emit_failed, load_world, read_world_file
from nfgen.errors import EXIT_OK, CheckFailed, UsageError
from nfgen.world import default_world_bytes


def setup(p: argparse.ArgumentParser):
    add_world_argument(p)
    p.add_argument(
        "--write",
        metavar="FILE",
        help="write a copy of the world with the recommended kappa to FILE (atomically)",
    )
    p.add_argument("--name", help="world name (C prefix); default from the file name")
    return run


def run(args: argparse.Namespace) -> int:
    world = load_world(args.world, args.name)
    data = default_world_bytes() if args.world is None else read_world_file(args.world)
    target = Path(args.write) if args.write else None
    if target is not None and (target.is_dir() or not target.parent.is_dir()):
        raise UsageError(
            "--write",
            f"{target} is a directory"
            if target.is_dir()
            else f"{target.parent} is not a directory"
            if target.parent.exists()
            else f"{target.parent} does not exist",
            "give the path of a file in an existing directory",
        )
    from nfgen.commands.output import progress_bar

    with progress_bar(args, "tune-kappa", estimate=True) as progress:
        result = tune_kappa(world, progress=progress)
    payload = result.as_json() | {"world": world.name, "beta_scale_hint": None}
    if result.recommended is not None:
        # A kappa large enough to be valid may leave V flat over most of the room with a
        # fixed beta scale: the saddles' detection regions then fill it (critical-points).
        import dataclasses

        from nfgen.analysis.critical.region_advice import beta_scale_hint

        gains = dataclasses.replace(world.gains, kappa=float(result.recommended))
        payload["beta_scale_hint"] = beta_scale_hint(dataclasses.replace(world, gains=gains))
    if target is not None and result.recommended is not None and result.recommended_certified:
        from nfgen.fsio import write_file_atomically

        write_file_atomically(target, world_text_with_kappa(data, world.source, result.recommended))
        payload["written"] = {"path": str(target), "kappa": result.recommended}
    text = render_text(result, world.name, payload.get("written"), payload["beta_scale_hint"])
    if not result.certified:
        tried = sorted(t["kappa"] for t in result.tried)
        err = CheckFailed(
            world.source,
            f"none of the {len(tried)} kappa values tried ({tried[0]:g} .. {tried[-1]:g}) "
            "makes V a certified navigation function; nothing written",
            "see nfgen critical-points at one of them (docs/validity.md)",
        )
        return emit_failed(args, payload, text, err)
    emit(args, payload, text)
    return EXIT_OK


def render_text(r: Tuning, world: str, written: dict | None, hint: str | None = None) -> str:
    lines = []
    if r.kappa is None:
        lines.append(f"world {world}: no certified kappa found")
    else:
        lines.append(f"world {world}: certified kappa = {r.kappa:.6g}")
        if r.kappa_lower is not None:
            n = len(r.spurious_minima_at_lower)
            lines.append(
                f"  largest kappa with a spurious minimum: {r.kappa_lower:.6g} "
                f"({n} spurious minim{'um' if n == 1 else 'a'}; ratio "
                f"{r.kappa / r.kappa_lower:.4f}, bisection to {100 * TOLERANCE:g} %)"
            )
            for q in r.spurious_minima_at_lower:
                lines.append(f"    spurious minimum at ({q[0]:.6f}, {q[1]:.6f})")
        else:
            lines.append("  valid down to the smallest allowed kappa (1)")
        if r.invalid_without_spurious is not None:
            lines.append(
                f"  note: kappa = {r.invalid_without_spurious:.6g} is not certified for "
                "another reason (failed certification or a degenerate point)"
            )
        above = ", ".join(
            f"{c['kappa']:.4g} {'valid' if c['certified'] else 'NOT VALID'}" for c in r.checks_above
        )
        if above:
            lines.append(f"  checked above: {above}")
        why = (
            ": just above the threshold V is nearly flat where a minimum and a saddle merged"
            if r.kappa_lower is not None
            else ""
        )
        if r.recommended_reason == "world":
            margin = round_up(r.kappa * (1.0 + MARGIN))
            lines.append(
                f"  recommended kappa = {r.recommended:g}: the world's own, certified and above "
                f"the certified + {100 * MARGIN:g} % margin value {margin:g}, is kept (--write "
                f"never lowers a certified kappa; {margin:g} is certified too, to try by hand: "
                "closer to the threshold V is flatter, docs/validity.md)"
            )
        else:
            cert = "certified" if r.recommended_certified else "NOT certified"
            lines.append(
                f"  recommended kappa = {r.recommended:g} (certified + {100 * MARGIN:g} % "
                f"margin, rounded up; {cert}){why}"
            )
        if hint:
            lines.append(
                f"  at the recommended kappa V is flat over much of the free space: {hint}"
            )
    b = r.sufficient_bound
    if b.get("value") is None:  # the reason is in the JSON note and docs/validity.md
        lines.append(f"  {b.get('name', 'sufficient bound')}: not computed (docs/validity.md)")
    else:
        lines.append(f"  {b.get('name', 'sufficient bound')}: {b['value']:.6g}")
    lines.append(f"  {r.evaluations} evaluation(s), {r.seconds:.1f} s")
    if written:
        lines.append(f"wrote {written['path']} with kappa = {written['kappa']:g}")
    return "\n".join(lines)
