"""Human-readable output of the commands: tables and progress bars (rich).

Text goes to stdout, progress to stderr. The rules, in one place:
- ``--json``: no tables, no progress (stdout holds the JSON document only);
- stdout not a terminal (a pipe, a file): tables in plain ASCII, no colour, 100 columns
  wide unless ``COLUMNS`` says otherwise; stderr not a terminal: no progress;
- ``NO_COLOR`` set: no colour (rich honours it).
Libraries never import this module: they take a ``progress`` callback (nfgen.progress).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from rich import box
from rich.console import Console, RenderableType
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
)
from rich.table import Table

from nfgen.progress import Estimate, ProgressFn

#: Width used when stdout is not a terminal (and COLUMNS is not set).
PLAIN_WIDTH = 100

#: rich's SIMPLE_HEAD in ASCII: a dashed line under the header, nothing else.
ASCII_HEAD = box.Box("    \n    \n -- \n    \n    \n    \n    \n    \n", ascii=True)


def _isatty(stream: IO[str]) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


def _width(stream: IO[str]) -> int:
    columns = os.environ.get("COLUMNS", "")
    if columns.isdigit() and int(columns) >= 40:
        return int(columns)
    if _isatty(stream):
        return Console(file=stream).width
    return PLAIN_WIDTH


def fmt_pose(pose) -> str:
    """A pose to 4 decimals, without round-off residue: [-1.7366, 0, 0], not 3.805e-65."""
    parts = []
    for v in pose:
        r = round(float(v), 4)
        parts.append("0" if r == 0 else f"{r:.4f}".rstrip("0").rstrip("."))
    return "[" + ", ".join(parts) + "]"


def console_width(stream: IO[str] | None = None) -> int:
    """The width text for ``stream`` (default stdout) is laid out to."""
    return _width(stream or sys.stdout)


def table(*columns: str, title: str | None = None, stream: IO[str] | None = None) -> Table:
    """A table with these column headers, boxed for a terminal, plain ASCII otherwise."""
    tty = _isatty(stream or sys.stdout)
    t = Table(
        *columns,
        title=title,
        box=box.SIMPLE_HEAD if tty else ASCII_HEAD,
        show_edge=False,
        pad_edge=False,
        header_style="bold" if tty else "",
        title_justify="left",
        title_style="bold" if tty else "",
    )
    for column in t.columns:
        column.overflow = "fold"  # a word wider than its column breaks; never "…"
    return t


def render(*items: RenderableType, stream: IO[str] | None = None) -> str:
    """``items`` as text for ``stream`` (default stdout): sized to its width, coloured only
    on a terminal without NO_COLOR. Long cells wrap; nothing is cut."""
    stream = stream or sys.stdout
    tty = _isatty(stream)
    buf = io.StringIO()
    console = Console(
        file=buf,
        width=_width(stream),
        force_terminal=tty,
        color_system="auto" if tty else None,
        no_color=bool(os.environ.get("NO_COLOR")) or not tty,
        highlight=False,
        emoji=False,
        markup=False,
        legacy_windows=False,
        safe_box=not tty,
    )
    for item in items:
        console.print(item)
    return "\n".join(line.rstrip() for line in buf.getvalue().rstrip("\n").split("\n"))


def progress_enabled(args: argparse.Namespace, stream: IO[str] | None = None) -> bool:
    """Progress is drawn only on a terminal (stderr) and never with --json."""
    return not getattr(args, "json", False) and _isatty(stream or sys.stderr)


@contextlib.contextmanager
def progress_bar(
    args: argparse.Namespace, what: str, stream: IO[str] | None = None, estimate: bool = False
) -> Iterator[ProgressFn | None]:
    """A ``progress(done, total, label)`` callback drawing a bar on stderr, or None where
    progress is off (see :func:`progress_enabled`). The bar disappears when done.

    ``estimate``: add "about N s left" at the rate so far (:class:`nfgen.progress.Estimate`),
    for work whose units cost about the same."""
    stream = stream or sys.stderr
    if not progress_enabled(args, stream):
        yield None
        return
    console = Console(file=stream, no_color=bool(os.environ.get("NO_COLOR")), highlight=False)
    eta = Estimate() if estimate else None
    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        transient=True,
    ) as bar:
        task = bar.add_task(what, total=None)

        def update(done: int, total: int, label: str) -> None:
            left = eta(done, total) if eta is not None else None
            tail = "" if left is None else f", about {left:.0f} s left"
            bar.update(task, completed=done, total=total, description=f"{what}: {label}{tail}")

        yield update


#: Suffixes that say a --plot argument was meant as a file, not the directory it names.
_FIGURE_SUFFIXES = (".png", ".svg", ".pdf", ".jpg", ".jpeg")


def plot_directory(arg: str | None, files: str) -> Path | None:
    """The --plot directory (checked before any work), or None without --plot. A name
    ending like a figure file is refused: it would become a directory of that name.
    ``files``: what goes into the directory, for the message."""
    if not arg:
        return None
    from nfgen.errors import UsageError
    from nfgen.fsio import check_output_directory

    path = Path(arg)
    if path.suffix.lower() in _FIGURE_SUFFIXES and not path.is_dir():
        raise UsageError(
            "--plot",
            f"takes a directory, and {arg!r} looks like a file name",
            f"give a directory, e.g. --plot {path.with_suffix('') or 'plots'}: {files} go into it",
        )
    return check_output_directory(path, "--plot")
