"""--plot takes a directory: a name ending like a figure file (``--plot out.png``) is
refused before any work, with exit 2 and nothing created; it used to become a directory
named out.png holding simulate.png and simulate.svg."""

from __future__ import annotations

from pathlib import Path

import pytest

from nfgen import cli


@pytest.mark.parametrize(
    ("command", "inside"),
    [
        (["simulate", "--start=-2,-0.48,1.5", "--duration", "1"], "simulate.png and simulate.svg"),
        (["experiment", "1"], "figures"),
        (["sweep", "--grid", "2,2", "--duration", "1"], "sweep.png and sweep.svg"),
        (["verify"], "figures"),
    ],
)
def test_a_file_name_is_refused(
    command: list[str], inside: str, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    plot = tmp_path / "out.PNG"
    assert cli.main([*command, "--plot", str(plot)]) == 2
    err = capsys.readouterr().err
    assert f"--plot: takes a directory, and '{plot}' looks like a file name" in err
    assert f"e.g. --plot {tmp_path / 'out'}: " in err and inside in err
    assert list(tmp_path.iterdir()) == []


def test_an_existing_directory_of_that_name_is_taken(tmp_path: Path, capsys) -> None:
    plot = tmp_path / "run.png"
    plot.mkdir()
    assert (
        cli.main(["simulate", "--start=-2,-0.48,1.5", "--duration", "1", "--plot", str(plot)]) == 0
    )
    assert sorted(p.name for p in plot.iterdir()) == ["simulate.png", "simulate.svg"]
