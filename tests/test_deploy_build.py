"""runtime/c/Makefile cannot ship a stale world (issue 12, item 1), and the demo obeys.

World A (the paper's, generated/paper) is built with gcc, then world B (tests/data/
lab7.toml, generated into a relative directory as docs/deploy.md says), then A again with
clang-14: every library holds exactly its own world's symbols (nm) and every demo drives
its own world (its output names the header and the obstacle count, and it reaches that
world's goal, eq. (4): V = 0 only there). The compiler and the flags are part of the
build's identity: a new compiler or new flags rebuild, unchanged ones do not; so is the
generated source: regenerating B with another goal rebuilds, and the demo reaches the new
goal. The bare-metal target builds the libraries only, and they use no stdio.
"""

from __future__ import annotations

import math
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from deploy_helpers import (
    LAB7,
    LAB7_START,
    build_dir,
    clang,
    defined_symbols,
    generate,
    make,
    need_tool,
    undefined_symbols,
)

# From (3, 3, 0) the goal (-0.5, 0, 0) lies where V is flat enough for saddle detection
# to start the slow escape of eq. (27); this start reaches it within 40 s.
MOVED_START = ("1.5", "-1", "0.5")
STDIO = {"printf", "fprintf", "puts", "putchar", "fputs", "fwrite", "fopen", "stdout", "stderr"}


def _only_world(archive: Path, prefix: str) -> set[str]:
    syms = defined_symbols(archive)
    assert syms, archive
    assert all(s.startswith(prefix) for s in syms), sorted(syms)
    assert f"{prefix}controller_step" in syms and f"{prefix}eval" in syms
    return syms


def _demo(build: Path, world: str, precision: str, *args: str) -> str:
    name = f"demo_{world}" + ("_float" if precision == "float" else "")
    proc = subprocess.run([str(build / name), *args], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    header = f'"nf_{world}{"_float" if precision == "float" else ""}.h"'
    assert f"world header {header}, {precision} precision" in proc.stdout, proc.stdout
    return proc.stdout


def _final_distance(text: str) -> float:
    m = re.search(r"final distance to goal (\S+) m", text)
    assert m, text
    return float(m.group(1))


def _compiled_by(obj: Path) -> str:
    out = subprocess.run(["readelf", "-p", ".comment", str(obj)], capture_output=True, text=True)
    return out.stdout


@pytest.fixture(scope="module")
def user_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A user's directory with lab7.toml generated into gen_lab7 (relative)."""
    d = tmp_path_factory.mktemp("user")
    shutil.copy(LAB7, d / "lab7.toml")
    generate(Path("lab7.toml"), Path("gen_lab7"), cwd=d)
    return d


def test_world_a_then_b_then_a_with_clang(user_dir: Path) -> None:
    need_tool(None if clang() else "clang-14 not found (apt-get install clang-14)")
    out = "out"  # relative to the user's directory, as GEN
    start = list(LAB7_START)

    a_gcc = build_dir("CC=gcc", f"OUT={out}", cwd=user_dir)
    make("CC=gcc", f"OUT={out}", "all", cwd=user_dir)
    _only_world(a_gcc / "libnf_paper.a", "nf_paper_")
    _only_world(a_gcc / "libnf_paper_float.a", "nf_paper_float_")
    paper = _demo(a_gcc, "paper", "double")
    assert "4 obstacle(s)" in paper and _final_distance(paper) < 0.01

    b_args = ("CC=gcc", "WORLD=lab7", "GEN=gen_lab7", f"OUT={out}")
    b = build_dir(*b_args, cwd=user_dir)
    make(*b_args, "all", cwd=user_dir)
    assert b != a_gcc and b.is_relative_to(user_dir / out)
    syms_b = _only_world(b / "libnf_lab7.a", "nf_lab7_")
    _only_world(b / "libnf_lab7_float.a", "nf_lab7_float_")
    assert not any("paper" in s for s in syms_b)
    for precision in ("double", "float"):
        text = _demo(b, "lab7", precision, *start, "40")
        assert "7 obstacle(s)" in text and f"start ({', '.join(start)})" in text
        assert _final_distance(text) < 0.01  # at lab7's goal (0.5, 0.5), not the paper's

    a_clang = build_dir("CC=clang-14", f"OUT={out}", cwd=user_dir)
    proc = make("CC=clang-14", f"OUT={out}", "all", cwd=user_dir)
    assert a_clang not in (a_gcc, b) and "clang-14" in proc.stdout  # compiled, not reused
    assert "clang" in _compiled_by(a_clang / "double" / "nf_paper.o")
    assert "clang" not in _compiled_by(a_gcc / "double" / "nf_paper.o")
    _only_world(a_clang / "libnf_paper.a", "nf_paper_")
    text = _demo(a_clang, "paper", "float")
    assert "4 obstacle(s)" in text and _final_distance(text) < 0.01


def test_flags_and_regenerated_sources_rebuild(user_dir: Path, tmp_path: Path) -> None:
    args = ("CC=gcc", "WORLD=lab7", "GEN=gen_lab7", f"OUT={tmp_path}")
    make(*args, "all", cwd=user_dir)
    again = make(*args, "all", cwd=user_dir)
    assert "gcc" not in again.stdout  # nothing recompiled or relinked
    o1 = make(*args, "CFLAGS=-O1", "all", cwd=user_dir)
    assert o1.stdout.count(" -O1 ") >= 3  # generated source, controller, demo: recompiled
    back = make(*args, "all", cwd=user_dir)
    assert back.stdout.count(" -O2 ") >= 3  # and back

    # Regenerate lab7 with another goal into the same directory: the objects follow.
    regen = tmp_path / "regen"
    shutil.copytree(user_dir / "gen_lab7", regen / "gen_lab7")
    shutil.copy(user_dir / "lab7.toml", regen / "lab7.toml")
    args = ("CC=gcc", "WORLD=lab7", "GEN=gen_lab7", "OUT=out")
    make(*args, "all", cwd=regen)
    b = build_dir(*args, cwd=regen)
    assert _goal_reached(_demo(b, "lab7", "double", "3", "3", "0", "40"), (0.5, 0.5))
    toml = regen / "lab7.toml"
    toml.write_text(toml.read_text().replace("pose = [0.5, 0.5, 0.3]", "pose = [-0.5, 0.0, 0.0]"))
    generate(Path("lab7.toml"), Path("gen_lab7"), cwd=regen)
    rebuilt = make(*args, "all", cwd=regen)
    assert "nf_lab7.c -o" in rebuilt.stdout and "nf_lab7_float.c -o" in rebuilt.stdout
    assert _goal_reached(_demo(b, "lab7", "double", *MOVED_START, "40"), (-0.5, 0.0))


def _goal_reached(text: str, goal: tuple[float, float]) -> bool:
    final = re.search(r"t= 40.00  x=\s*(\S+) y=\s*(\S+)", text)
    assert final, text
    return math.dist((float(final[1]), float(final[2])), goal) < 0.01


def test_same_out_two_generation_dirs_rebuild(user_dir: Path, tmp_path: Path) -> None:
    """One OUT, the same world name from two GEN directories: the stamp holds the
    absolute GEN, so switching directories recompiles instead of reusing objects."""
    other = tmp_path / "other"
    other.mkdir()
    (other / "lab7.toml").write_text(
        (user_dir / "lab7.toml")
        .read_text()
        .replace("pose = [0.5, 0.5, 0.3]", "pose = [-0.5, 0.0, 0.0]")
    )
    generate(Path("lab7.toml"), Path("gen"), cwd=other)
    out = f"OUT={tmp_path / 'shared'}"
    make("CC=gcc", "WORLD=lab7", f"GEN={user_dir / 'gen_lab7'}", out, "all", cwd=tmp_path)
    second = make("CC=gcc", "WORLD=lab7", f"GEN={other / 'gen'}", out, "all", cwd=tmp_path)
    assert f"{other / 'gen'}/nf_lab7.c" in second.stdout  # recompiled from the new GEN
    b = build_dir("CC=gcc", "WORLD=lab7", f"GEN={other / 'gen'}", out, cwd=tmp_path)
    assert _goal_reached(_demo(b, "lab7", "double", *MOVED_START, "40"), (-0.5, 0.0))


def test_run_labels_precisions_and_demo_refuses_bad_arguments(
    user_dir: Path, tmp_path: Path
) -> None:
    args = ("CC=gcc", "WORLD=lab7", "GEN=gen_lab7", f"OUT={tmp_path}")
    proc = make(*args, "run", "RUN_ARGS=3 3 0 40", cwd=user_dir)
    _, _, both = proc.stdout.partition("== double precision:")
    double, _, single = both.partition("== float precision:")
    assert "double precision, 7 obstacle(s)" in double
    assert "float precision, 7 obstacle(s)" in single
    b = build_dir(*args, cwd=user_dir)
    for bad in (["1", "2"], ["x", "0", "0"], ["0", "0", "0", "-1"], ["0", "0", "nan"]):
        p = subprocess.run([str(b / "demo_lab7"), *bad], capture_output=True, text=True)
        assert p.returncode == 2 and p.stderr and not p.stdout, bad


def test_library_only_target_has_no_demo_and_no_stdio(user_dir: Path, tmp_path: Path) -> None:
    args = ("CC=gcc", "WORLD=lab7", "GEN=gen_lab7", f"OUT={tmp_path}")
    make(*args, "lib", cwd=user_dir)
    b = build_dir(*args, cwd=user_dir)
    assert sorted(p.name for p in b.iterdir() if p.is_file() and p.suffix != ".stamp") == [
        "libnf_lab7.a",
        "libnf_lab7_float.a",
    ]
    for lib in ("libnf_lab7.a", "libnf_lab7_float.a"):
        assert not (undefined_symbols(b / lib) & STDIO), lib


def test_missing_generation_directory_is_one_clear_error(tmp_path: Path) -> None:
    proc = make("WORLD=nowhere", "GEN=gen_nowhere", f"OUT={tmp_path}", cwd=tmp_path, check=False)
    assert proc.returncode != 0
    assert f"resolves to {tmp_path / 'gen_nowhere'}, which has no nf_nowhere.h" in proc.stderr
    assert not any(tmp_path.iterdir())  # nothing half-written


def test_demo_counts_and_drives_a_shaped_world(tmp_path: Path) -> None:
    """The workshop (box room, ellipse, box, polynomial, two circles): the demo counts all
    five obstacles (it printed the circles' 2) and reaches the goal (3, 0.8) in both
    precisions, with beta_scale = "auto" (with c = 1 V is flat there, test_region_advice)."""
    text = (Path(__file__).parent / "data" / "workshop.toml").read_text()
    text = text.replace("kappa = 11.0", 'kappa = 11.0\nbeta_scale = "auto"')
    (tmp_path / "shop.toml").write_text(text)
    generate(Path("shop.toml"), Path("gen_shop"), cwd=tmp_path)
    args = ("CC=gcc", "WORLD=shop", "GEN=gen_shop", "OUT=out")
    make(*args, "all", cwd=tmp_path)
    build = build_dir(*args, cwd=tmp_path)
    for precision in ("double", "float"):
        out = _demo(build, "shop", precision, "0.5", "-1.8", "0", "40")
        assert "5 obstacle(s)" in out, out
        assert _final_distance(out) < 0.01 and "controller errors 0" in out, out


def test_demo_refuses_a_start_outside_the_world(user_dir: Path, tmp_path: Path) -> None:
    """A start outside the free space exits 2 before the loop (a new user's audit: the
    paper's default start, outside their room, ran 40 s of error codes and exited 1)."""
    args = ("CC=gcc", "WORLD=lab7", "GEN=gen_lab7", f"OUT={tmp_path}")
    make(*args, "all", cwd=user_dir)
    b = build_dir(*args, cwd=user_dir)
    for precision in ("double", "float"):
        name = "demo_lab7" + ("_float" if precision == "float" else "")
        proc = subprocess.run([str(b / name), "20", "0", "0", "1"], capture_output=True, text=True)
        assert proc.returncode == 2, proc.stdout + proc.stderr
        assert "outside the free space of this world" in proc.stderr
        assert "t=" not in proc.stdout  # no step was run
