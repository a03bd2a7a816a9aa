"""What a user reads: nfgen verify's table, the output rules (--json, NO_COLOR, pipes) and
progress on stderr (issue #14, items 2 and 3)."""

from __future__ import annotations

import argparse
import io
import json
import re

import pytest
from rich.text import Text

from nfgen import cli
from nfgen.analysis import checks
from nfgen.analysis.verdict import Verdict
from nfgen.commands.output import progress_bar, progress_enabled, render, table
from nfgen.commands.verify_table import equation_position, summary_line, verify_text

LONG = (
    "critical points: the goal (minimum) and one saddle per obstacle, nothing else, "
    "and a claim long enough to need two lines in any terminal"
)


def _v(key, equation, claim, holds, verdict, max_error=None, **kw) -> Verdict:
    # Keywords only: the field order of Verdict is not part of its interface.
    return Verdict(
        key=key,
        equation=equation,
        claim=claim,
        holds=holds,
        verdict=verdict,
        max_error=max_error,
        derivation_ok=True,
        test="t",
        **kw,
    )


def _verdicts() -> list[Verdict]:
    # Deliberately out of equation order, as run_all produces them.
    return [
        _v(
            "eq24",
            "(24)",
            "H(V) in terms of H(C)",
            False,
            "wrong as printed",
            0.22,
            corrected="third term symmetric: -(gradD^T gradC + gradC^T gradD)",
            detail="only the symmetric part of the printed matrix equals H(V)",
            error_kind=checks.REL_POSES,
        ),
        _v("crit", "Sec. 3", LONG, True, "true"),
        _v(
            "eq2",
            "(2)",
            "beta_i = ||r - p_i||^2 - rho_i^2",
            True,
            "correct",
            0.0,
            error_kind=checks.EXACT,
        ),
        _v("eq14", "(14)-(15)", "(14) is not differentiable", True, "true"),
        _v("eq11", "(11)", "grad V", True, "correct", 6e-50, error_kind=checks.REL_POSES),
        _v(
            "lam",
            "Sec. 4",
            "lambda_{2,3} (printed closed form)",
            False,
            "strict inequalities give asymptotic stability of lambda_2,3",
        ),
    ]


@pytest.fixture
def fake_run_all(monkeypatch):
    import nfgen.analysis.verify as verify

    def run_all(world, progress=None, thorough=False):
        if progress:
            progress(1, 2, "half")
        return _verdicts()

    monkeypatch.setattr(verify, "run_all", run_all)


def _words(text: str) -> list[str]:
    return text.split()


@pytest.mark.parametrize("columns", [60, 80, 132])
def test_verify_table_fits_the_width_and_cuts_nothing(
    fake_run_all, capsys, monkeypatch, columns
) -> None:
    monkeypatch.setenv("COLUMNS", str(columns))
    assert cli.main(["verify"]) == 0
    out = capsys.readouterr().out
    assert max(len(line) for line in out.splitlines()) <= columns
    tokens = set(_words(out))
    for v in _verdicts():  # every word of claim, verdict, correction and explanation
        for word in _words(v.claim + " " + v.verdict + " " + v.corrected + " " + v.detail):
            assert word in tokens, (word, columns)


def test_verify_rows_in_equation_order_with_a_computed_summary(fake_run_all, capsys) -> None:
    assert cli.main(["verify"]) == 0
    out = capsys.readouterr().out
    first = out.splitlines()[0]
    assert first.startswith("2 of 6 printed formulas or claims are wrong")
    order = [
        out.index(s)
        for s in (
            "beta_i =",
            "grad V",
            "critical points",
            "(14) is not",
            "lambda_{2,3}",
            "H(V) in terms",
        )
    ]
    assert order == sorted(order)
    # The corrected formula and the explanation stand under their claim, before the next row.
    assert out.index("H(V) in terms") < out.index("third term") < out.index("only the symm")


def test_verify_names_the_kind_of_error(fake_run_all, capsys) -> None:
    cli.main(["verify"])
    out = capsys.readouterr().out
    assert re.search(r"0\.22 \[(\w)\]", out)
    mark = re.search(r"0\.22 (\[\w\])", out).group(1)
    assert f"{mark} {checks.REL_POSES}" in " ".join(out.split())
    assert "max relative error" in out and "symbolic difference" in out


def test_verify_json_is_unchanged_by_the_table(fake_run_all, capsys) -> None:
    cli.main(["verify", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert [c["key"] for c in data["checks"]] == [v.key for v in _verdicts()]
    assert data["checks"][0]["error_kind"] == checks.REL_POSES


def test_equation_positions() -> None:
    assert (
        equation_position("(2)")
        < equation_position("(4), stable form")
        < equation_position("(11)")
        < equation_position("Sec. 3")
        < equation_position("(14)-(15)")
        < (equation_position("Sec. 4"))
        < equation_position("(24)")
        < equation_position("Sec. 5")
    )
    assert summary_line(_verdicts()[2:3]).startswith("0 of 1 ")


def test_plain_output_when_not_a_terminal_and_with_no_color(monkeypatch) -> None:
    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    t = table("a", "b")
    t.add_row("x", "y")
    plain = render(t, stream=io.StringIO())
    assert "\x1b[" not in plain and plain.isascii()
    green = Text("ok", style="green")
    monkeypatch.delenv("NO_COLOR", raising=False)
    assert "\x1b[32m" in render(green, stream=Tty())
    monkeypatch.setenv("NO_COLOR", "1")
    assert "\x1b[32m" not in render(green, stream=Tty())


def test_progress_only_on_a_terminal_and_never_with_json() -> None:
    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    on, off = argparse.Namespace(json=False), argparse.Namespace(json=True)
    assert progress_enabled(on, Tty())
    assert not progress_enabled(off, Tty())
    assert not progress_enabled(on, io.StringIO())
    with progress_bar(on, "work", io.StringIO()) as cb:
        assert cb is None
    stream = Tty()
    with progress_bar(on, "work", stream) as cb:
        cb(1, 3, "step one")
        cb(3, 3, "done")
    assert "work" in stream.getvalue()


def test_verify_progress_goes_to_stderr_only_on_a_terminal(fake_run_all, capsys) -> None:
    cli.main(["verify"])
    captured = capsys.readouterr()
    assert captured.err == ""  # pytest's stderr is not a terminal


def test_readme_cites_the_paper_and_shows_the_table_and_a_plot() -> None:
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    readme = (root / "README.md").read_text()
    assert "../shared" not in readme  # a clone of the project has no such folder
    assert "Rapid Navigation Function Control for" in readme and "Kowalczyk" in readme
    assert "printed formulas or claims are wrong" in readme  # the verify table
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", readme)
    assert images and all((root / img).is_file() for img in images)


def test_sweep_reports_progress_up_to_the_number_of_poses() -> None:
    from nfgen.experiments.starts import random_starts
    from nfgen.experiments.sweep import run_sweep
    from nfgen.runtime.sim import SimOptions
    from nfgen.world import default_world

    world = default_world()
    calls: list[tuple[int, int, str]] = []
    starts = random_starts(world, 5, 0)
    run_sweep(
        world, starts, SimOptions(duration=1.0), workers=1, progress=lambda *a: calls.append(a)
    )
    assert calls[0][:2] == (0, 5) and calls[-1][:2] == (5, 5)
    assert [c[0] for c in calls] == sorted(c[0] for c in calls)


def test_reading_order_kind_printed_and_paper_rows_when_the_verdict_has_them() -> None:
    from dataclasses import dataclass

    @dataclass
    class Rich:  # the fields nfgen.analysis.verdict.Verdict adds to the plain one
        key: str
        equation: str
        claim: str
        holds: bool
        verdict: str
        order: tuple
        kind: str = "none"
        printed: str = ""
        paper_specific: bool = False
        corrected: str = ""
        detail: str = ""
        max_error: float | None = None
        error_kind: str = ""
        derivation_ok: bool = True

    rows = [
        Rich(
            "b",
            "(22) prefactor",
            "A carries eps_e/eps_f^2",
            False,
            "wrong",
            (4, 2),
            kind="wrong constant",
            printed="eps_e/eps_f^2",
            corrected="(||q0|| + eps_e)/eps_f",
        ),
        Rich("a", "(20)", "J_bar", False, "wrong as printed", (4, 1), kind="misprint"),
        Rich("c", "Sec. 6.2", "converges in 15 s", True, "true", (6.2, 1), paper_specific=True),
    ]
    out = verify_text("w", rows)
    assert out.index("J_bar") < out.index("A carries") < out.index("converges")
    assert out.splitlines()[0].startswith("2 of 3 ") and "1 misprint, 1 wrong constant" in out
    assert "printed: eps_e/eps_f^2" in out and "(wrong constant)" in out
    assert "Sec. 6.2 *" in out and "* about the paper's own world" in out


def test_critical_points_tables_fit_the_terminal(capsys, monkeypatch) -> None:
    monkeypatch.setenv("COLUMNS", "80")
    assert cli.main(["critical-points"]) == 0
    out = capsys.readouterr().out
    # The tables fit; the verdict line above them stays whole (scripts read it).
    assert max(len(line) for line in out.splitlines()[1:]) <= 80
    assert out.splitlines()[0].startswith("world paper: VALID")
    # The four saddles of the paper world at +-1.7366 on the axes (Sec. 6.3), digits whole.
    assert out.count("1.736648994506670") == 4 and out.count(" saddle ") == 4
    assert "certification: passed" in out


def test_headline_in_another_world_leaves_out_the_paper_experiment_rows() -> None:
    """A user's world re-enacts Sec. 6's experiments; their claims are not counted in the
    headline there (the audit's world showed 18 of 50, the paper's 17 of 50)."""
    import dataclasses

    rows = _verdicts()
    paper_row = dataclasses.replace(rows[0], key="sec62", paper_specific=True)
    rows = [paper_row, *rows[1:]]
    wrong_elsewhere = sum(not v.holds for v in rows[1:])
    here = summary_line(rows)
    there = summary_line(rows, paper_world=False)
    assert here.startswith(f"{wrong_elsewhere + 1} of {len(rows)} ")
    assert there.startswith(f"{wrong_elsewhere} of {len(rows) - 1} ")
    assert "Not counted: 1 claim about the paper's own experiments" in there
    assert "1 does not hold here" in there
