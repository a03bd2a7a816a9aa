"""The text table of ``nfgen verify``: one row per formula or claim, in the paper's reading
order, the printed and corrected formulas and the explanation under the claim, a computed
summary line on top and a legend of the error kinds below.

It reads only the verdict's fields; the optional ones (``order``, ``printed``, ``kind``,
``paper_specific``) are used where the verdict has them.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

from rich.text import Text

from nfgen.commands.output import console_width, render, table

#: Where the rows that cite a section rather than an equation sort: after the section's
#: last equation (Sec. 3 of the paper holds eqs. (7)-(13), Sec. 4 (14)-(23), Sec. 5 (24)-(27)).
SECTION_POSITION = {"2": 6.5, "3": 13.5, "4": 23.5, "5": 27.5, "6": 30.5}
#: The mark of rows about the paper's own world and experiments.
PAPER_MARK = "*"


def equation_position(equation: str) -> float:
    """Sort key of a row's ``equation`` text: "(24)" -> 24, "(14)-(15)" -> 14,
    "Sec. 4" -> 23.5; anything else last."""
    m = re.match(r"\s*\((\d+)\)", equation)
    if m:
        return float(m.group(1))
    m = re.match(r"\s*Sec\.\s*(\d+)", equation)
    if m:
        return SECTION_POSITION.get(m.group(1), 100.0)
    return 1000.0


def _section_of(position: float) -> float:
    """The paper's section of an equation number (Sec. 2 ends with (6), 3 with (13), ...)."""
    return next((float(sec) for sec, end in SECTION_POSITION.items() if position <= end), 7.0)


def reading_key(v: Any) -> tuple[float, float]:
    """(section, position): the verdict's own ``order`` where it has one, else derived
    from its equation number."""
    order = tuple(getattr(v, "order", ()) or ())
    if any(order):
        return (float(order[0]), float(order[1]))
    pos = equation_position(v.equation)
    return (_section_of(pos), pos)


def in_equation_order(verdicts: Sequence[Any]) -> list[Any]:
    """In the paper's reading order; stable for ties."""
    return sorted(verdicts, key=reading_key)


def summary_line(verdicts: Sequence[Any], paper_world: bool = True) -> str:
    """The headline; in another world than the paper's, the count leaves out the rows
    about the paper's own experiments (Sec. 6), which that world can only re-enact."""
    if not paper_world:
        own = [v for v in verdicts if getattr(v, "paper_specific", False)]
        rest = [v for v in verdicts if not getattr(v, "paper_specific", False)]
        misses = sum(not v.holds for v in own)
        claims = f"{len(own)} claim{'s' if len(own) != 1 else ''}"
        verb = "does" if misses == 1 else "do"
        return (
            summary_line(rest)
            + f" (Not counted: {claims} about the paper's own experiments, re-enacted in "
            f"this world: {misses} {verb} not hold here.)"
        )
    wrong = [v for v in verdicts if not v.holds]
    broken = sum(1 for v in verdicts if not v.derivation_ok)
    kinds: dict[str, int] = {}
    for v in wrong:
        kind = getattr(v, "kind", "none")
        if kind != "none":
            kinds[kind] = kinds.get(kind, 0) + 1
    by_kind = f" ({', '.join(f'{n} {k}' for k, n in kinds.items())})" if kinds else ""
    nfgen = "nfgen's own checks pass" if broken == 0 else f"{broken} nfgen check(s) FAILED"
    return (
        f"{len(wrong)} of {len(verdicts)} printed formulas or claims are wrong or hold only "
        f"in part{by_kind}; {nfgen}."
    )


def _claim_cell(v: Any) -> Text:
    cell = Text(v.claim)
    for label, value in (("printed", getattr(v, "printed", "")), ("corrected", v.corrected)):
        if value:
            cell.append(f"\n{label}: ", style="bold")
            cell.append(value)
    if v.detail:
        cell.append("\n" + v.detail, style="dim")
    return cell


def _verdict_cell(v: Any) -> Text:
    cell = Text(v.verdict, style="green" if v.holds else "red")
    kind = getattr(v, "kind", "none")
    if kind != "none":
        cell.append(f"\n({kind})", style="dim")
    if not v.derivation_ok:
        cell.append("\nDERIVATION CHECK FAILED", style="bold red")
    return cell


def verify_text(world_name: str, verdicts: Sequence[Any], paper_world: bool = True) -> str:
    rows = in_equation_order(verdicts)
    kinds: dict[str, str] = {}  # error kind -> footnote mark
    t = table(
        "eq.", "formula or claim", "verdict", "error", title=f"nfgen verify: world {world_name}"
    )
    t.show_lines = True  # a blank line between rows (both boxes draw row lines as spaces)
    paper_rows = False
    for v in rows:
        if v.max_error is None:
            err = ""
        else:
            kind = v.error_kind or "max error (kind not stated)"
            mark = kinds.setdefault(kind, f"[{chr(ord('a') + len(kinds))}]")
            err = f"{v.max_error:.2g} {mark}"
        eq = v.equation
        if getattr(v, "paper_specific", False):
            eq, paper_rows = f"{eq} {PAPER_MARK}", True
        t.add_row(eq, _claim_cell(v), _verdict_cell(v), err)
    # Fixed widths from the terminal's: eq. and error never wrap, the rest is shared
    # about 3:1 by the claim and the verdict (rich's own ratios let the verdict shrink
    # to a few letters in 60 columns).
    eq_w = max(len(c) for c in t.columns[0]._cells)
    err_w = max((len(c) for c in t.columns[3]._cells), default=0) or 5
    rest = max(24, console_width() - eq_w - err_w - 3 * 3)
    verdict_w = min(32, max(16, rest // 4))
    for column, w in zip(t.columns, (eq_w, rest - verdict_w, verdict_w, err_w), strict=True):
        column.width = w
    notes = []
    if kinds:
        notes.append("error: " + "; ".join(f"{m} {k}" for k, m in kinds.items()))
    if paper_rows:
        notes.append(f"{PAPER_MARK} about the paper's own world and experiments (Sec. 6)")
    return render(Text(summary_line(rows, paper_world), style="bold"), t, *(Text(n) for n in notes))
