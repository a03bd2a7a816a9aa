"""``nfgen generate``: C (double, float), CasADi functions and manifest, written atomically."""

from __future__ import annotations

import argparse
import difflib
from pathlib import Path

from nfgen.cli import add_world_argument, emit, emit_failed, load_world
from nfgen.commands.gate import add_allow_invalid, require_valid
from nfgen.errors import CheckFailed, UsageError
from nfgen.fsio import check_output_directory, check_replaceable, replace_directory


def _text(data: str | bytes) -> list[str] | None:
    try:
        return (data if isinstance(data, str) else data.decode()).splitlines(keepends=True)
    except UnicodeDecodeError:
        return None


def compare_tree(expected: dict[str, str | bytes], directory: Path) -> list[str]:
    """Differences between generated files and a directory (a unified diff per text file)."""
    problems: list[str] = []
    present = {p.name for p in directory.iterdir() if p.is_file()} if directory.is_dir() else set()
    for name in sorted(set(expected) | present):
        path = directory / name
        if name not in present:
            problems.append(f"missing: {path}")
            continue
        if name not in expected:
            problems.append(f"not generated (stale file): {path}")
            continue
        want = expected[name]
        want_bytes = want.encode() if isinstance(want, str) else want
        have = path.read_bytes()
        if have == want_bytes:
            continue
        a, b = _text(have), _text(want_bytes)
        if a is None or b is None:
            problems.append(f"differs (binary): {path}")
        else:
            diff = difflib.unified_diff(
                a, b, fromfile=str(path), tofile=f"{name} (regenerated)", n=2
            )
            problems.append("".join(list(diff)[:200]))
    return problems


def _c_only(directory: Path) -> bool:
    """Whether the tree's own manifest lists no CasADi file (written with --no-casadi)."""
    import json

    try:
        files = json.loads((directory / "manifest.json").read_text())["files"]
    except (OSError, ValueError, KeyError, TypeError):
        return False
    return isinstance(files, dict) and not any(str(f).endswith(".casadi") for f in files)


def setup(p: argparse.ArgumentParser):
    add_world_argument(p)
    p.add_argument("--out", metavar="DIR", help="output directory (default: generated/NAME)")
    p.add_argument("--name", help="world name, used as C prefix nf_NAME_ (default: file name)")
    p.add_argument(
        "--check",
        action="store_true",
        help="regenerate in memory and compare with DIR; exit 1 with a diff if stale",
    )
    p.add_argument(
        "--fixed-gains",
        action="store_true",
        help="specialise the C for the world's gains (constants folded in; eval refuses a "
        "params struct with other gains, ERR_PARAMS); the default takes them at run time",
    )
    p.add_argument(
        "--no-casadi",
        action="store_true",
        help="C and manifest only (skips SymPy when the C blocks are cached: fastest "
        "regeneration); with --check, checks such a tree",
    )
    add_allow_invalid(p)
    return run


def run(args: argparse.Namespace) -> int:
    world = load_world(args.world, args.name)  # before the heavy imports: bad input fails fast
    out = Path(args.out) if args.out else Path("generated") / world.name
    if not args.check:
        out = check_output_directory(out, "--out")
        check_replaceable(out, "--out")
    from nfgen import blockcache
    from nfgen.derive.codegen.bundle import generate_files

    # Shaped worlds too (#11): the certification handles every obstacle kind.
    verdict = require_valid(world, args)  # cached by the world's content: cheap on repeat
    validity = verdict.manifest_json()
    # The printed C blocks do not depend on the world: cached across runs (blockcache).
    # --check is the authority on staleness, so it derives afresh.
    printed = None if args.check else {p: blockcache.printed_blocks(p) for p in ("double", "float")}
    files = generate_files(
        world,
        with_casadi=not args.no_casadi,
        printed=printed,
        validity=validity,
        fixed_gains=args.fixed_gains,
    )
    if args.check:
        problems = compare_tree(files, out)
        payload = {
            "world": world.name,
            "directory": str(out),
            "up_to_date": not problems,
            "problems": problems,
        }
        if problems:
            # The fix regenerates the tree as it was asked for: the same flags. A C-only
            # tree (docs/deploy.md writes one) checked without --no-casadi lacks the
            # CasADi files: say how to check it instead.
            c_only = not args.no_casadi and _c_only(out)
            flags = "".join(
                f" {f}" for f, on in (("--no-casadi", args.no_casadi or c_only),
                                      ("--fixed-gains", args.fixed_gains)) if on
            )  # fmt: skip
            cmd = f"nfgen generate {args.world or ''} --out {out}".replace("  ", " ")
            fix = f"run: {cmd}{flags}"
            if c_only:
                fix = f"it was written with --no-casadi; check it with: {cmd} --check{flags}"
            what = (
                "does not exist: nothing has been generated there"
                if not out.exists()
                else f"{len(problems)} generated file(s) are stale"
            )
            err = CheckFailed(str(out), what, fix)
            return emit_failed(args, payload, "\n".join(problems), err)
        emit(args, payload, f"{out}: up to date ({len(files)} files)")
        return 0
    try:
        replace_directory(out, files)
    except OSError as exc:  # e.g. the disk filled up, or the path changed meanwhile
        raise UsageError(
            "--out",
            f"cannot write {out} ({exc.strerror or exc})",
            "check the path and the free space; nothing was changed there",
        ) from None
    payload = {"world": world.name, "directory": str(out), "files": sorted(files)}
    emit(args, payload, f"wrote {len(files)} files to {out}: " + ", ".join(sorted(files)))
    return 0
