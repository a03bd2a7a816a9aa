"""Bounded libFuzzer runs of the generated evaluation and the controller (fuzz/).

The four targets (eval and controller_step, double and float; decoding and invariants in
fuzz/nf_fuzz.h) are built with clang-14 -fsanitize=fuzzer,address,undefined and each runs
for NFGEN_FUZZ_SECONDS (default 15) seconds, two at a time: about 30 s of wall time; then
the same on the bundled room world (NFGEN_FUZZ_SHAPED_SECONDS, default 8).
Every input in fuzz/regressions/<target>/ and fuzz/corpus/<target>/ is replayed and must
pass; every input in fuzz/regressions/known/<target>/ (findings F1-F3 of
docs/reliability.md in the generated code) must still fail with NF_FUZZ_STRICT=2.
A crash found here is reported with its input in hex; NFGEN_FUZZ_SAVE=1 also copies it to
fuzz/regressions/<target>/. Without clang-14 and libFuzzer the tests skip (fail under
NFGEN_REQUIRE_C_TOOLS=1, as in .ci/run). Longer runs: python fuzz/run.py fuzz --seconds 600.
"""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SECONDS = float(os.environ.get("NFGEN_FUZZ_SECONDS", "15"))
SHAPED_SECONDS = float(os.environ.get("NFGEN_FUZZ_SHAPED_SECONDS", "8"))

pytestmark = pytest.mark.fuzz


def _load_driver():
    spec = importlib.util.spec_from_file_location("nfgen_fuzz_run", REPO / "fuzz" / "run.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


run = _load_driver()


@pytest.fixture(scope="module")
def fuzz_bin(tmp_path_factory: pytest.TempPathFactory) -> Path:
    reason = run.have_libfuzzer()
    if reason and os.environ.get("NFGEN_REQUIRE_C_TOOLS") == "1":
        pytest.fail(f"NFGEN_REQUIRE_C_TOOLS=1 but {reason}")
    if reason:
        pytest.skip(reason)
    out = tmp_path_factory.mktemp("fuzz-bin")
    run.build(out, ("all",), jobs=max(2, os.cpu_count() or 1))
    return out


def test_seed_corpus_is_what_run_py_seeds_writes() -> None:
    for target in run.TARGETS:
        on_disk = {p.name: p.read_bytes() for p in run.inputs(REPO / "fuzz" / "corpus" / target)}
        assert on_disk == run.seed_inputs(target), f"rerun: python fuzz/run.py seeds ({target})"


def test_regressions_and_seeds_pass_and_known_findings_still_fail(fuzz_bin: Path) -> None:
    results = run.replay(fuzz_bin)
    kinds = {k: sum(r.kind == k for r in results) for k in ("regression", "corpus", "known")}
    assert kinds["regression"] >= 4 and kinds["corpus"] >= 100 and kinds["known"] >= 14, kinds
    bad = [r for r in results if not r.ok]
    message = "\n".join(
        f"{r.kind} {r.path}: "
        + (
            "no longer fails with NF_FUZZ_STRICT=2 - fixed? move it to fuzz/regressions/"
            if r.kind == "known"
            else f"fails:\n{r.output}"
        )
        for r in bad
    )
    assert not bad, message


def test_bounded_fuzz_run_on_a_shaped_world(fuzz_bin: Path, tmp_path: Path) -> None:
    """The bundled room (box room, boxes of exponent 4 and 6, an ellipse, two circles):
    the shape groups' code and the harness's shaped-world domain (fz_default_geometry).
    Its first 20 s run found F11 (eval_packed against eval with a negative half-axis) and
    two harness errors (docs/reliability.md)."""
    room = REPO / "nfgen" / "worlds" / "room.toml"
    runs = run.fuzz(SHAPED_SECONDS, 2, run.TARGETS, tmp_path, False, ["-seed=1"], world=room)
    failures = [f"{r.target}: exit {r.exit_code}\n{r.tail}" for r in runs if r.exit_code != 0]
    assert not failures, "\n\n".join(failures)
    assert all(r.execs > 1000 and r.cov > 100 for r in runs), runs


def test_bounded_fuzz_run(fuzz_bin: Path, tmp_path: Path) -> None:
    save = os.environ.get("NFGEN_FUZZ_SAVE") == "1"
    runs = run.fuzz(SECONDS, 2, run.TARGETS, tmp_path, save, ["-seed=1"], bin_dir=fuzz_bin)
    failures = []
    for r in runs:
        if r.exit_code != 0:
            found = [f"{p}: {Path(p).read_bytes().hex()}" for p in r.artifacts]
            failures.append(f"{r.target}: exit {r.exit_code}\n{found}\n{r.tail}")
    assert not failures, "\n\n".join(failures)
    for r in runs:
        print(f"{r.target}: {r.execs} execs, cov {r.cov}, ft {r.ft}, corpus {r.corpus}")
        assert r.execs > 1000 and r.cov > 100, r
