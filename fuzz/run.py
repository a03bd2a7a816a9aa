#!/usr/bin/env python3
"""Build and run the libFuzzer targets of fuzz/, replay regressions, write seed corpora.

    python fuzz/run.py fuzz [--seconds 30] [--jobs 2] [--targets eval_double,...] [--json]
                            [--world WORLD.toml]
    python fuzz/run.py replay [--json]
    python fuzz/run.py seeds            # rewrite fuzz/corpus/<target>/ (deterministic)

``fuzz`` builds the four targets with clang-14 (``make -C fuzz``), then runs each (at the
strictness NF_FUZZ_STRICT of the environment, default 1; see nf_fuzz.h) for
``--seconds`` (``-max_total_time``), ``--jobs`` at a time, from its seed corpus into a
scratch corpus directory (the checked-in corpus is only read), and prints executions,
coverage (``cov``: edges, ``ft``: features, from libFuzzer's final ``DONE`` line) and
findings. A crashing
input is copied to ``fuzz/regressions/<target>/`` unless ``--no-save``; exit status 1.

``replay`` runs every input of ``fuzz/regressions/<target>/`` and ``fuzz/corpus/<target>/``
through the target (each must pass) and every input of ``fuzz/regressions/known/<target>/``
with NF_FUZZ_STRICT=2 in the environment, where each must still fail (the findings F1-F3 of
docs/reliability.md in the generated code; when one passes, the bug is fixed: move the
input to ``fuzz/regressions/<target>/``).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path

FUZZ = Path(__file__).resolve().parent
TARGETS = ("eval_double", "eval_float", "controller_double", "controller_float")
CLANG = os.environ.get("CLANG", "clang-14")

_DONE = re.compile(r"#(\d+)\s+DONE\s+cov: (\d+) ft: (\d+) corp: (\d+)/")
_STAT = re.compile(r"stat::number_of_executed_units: (\d+)")
_ANY = re.compile(r"#(\d+)\s+\w+\s+cov: (\d+) ft: (\d+) corp: (\d+)/")
_ARTIFACT = re.compile(r"Test unit written to (\S+)")


def have_libfuzzer() -> str | None:
    """None if clang-14 with libFuzzer can build a target, else the reason it cannot."""
    if shutil.which(CLANG) is None:
        return f"{CLANG} not found (apt-get install clang-14 libclang-rt-14-dev)"
    with tempfile.TemporaryDirectory() as tmp:
        src = FUZZ / "probe_libfuzzer.c"
        proc = subprocess.run(
            [CLANG, "-fsanitize=fuzzer,address,undefined", str(src), "-o", str(Path(tmp, "t"))],
            capture_output=True,
            text=True,
            check=False,
        )
        if proc.returncode != 0:
            return f"{CLANG} cannot link libFuzzer (libclang-rt-14-dev?): {proc.stderr[-300:]}"
    return None


def build(
    out: Path, what: tuple[str, ...] = ("all",), jobs: int = 2, gen: Path | None = None
) -> None:
    """``make -C fuzz OUT=out what...`` (of the generated code in ``gen``, default
    generated/paper); raises CalledProcessError with the output."""
    world = []
    if gen is not None:
        name = next(gen.glob("nf_*_float.h")).name[len("nf_") : -len("_float.h")]
        world = [f"WORLD={name}", f"GEN={gen.resolve()}"]
    subprocess.run(
        ["make", "-s", "-C", str(FUZZ), f"-j{jobs}", f"OUT={out}", f"CLANG={CLANG}", *world, *what],
        check=True,
        capture_output=True,
        text=True,
    )


def generate(world: Path, work: Path) -> Path:
    """The C of another world file (``nfgen generate``), for the targets to be built on."""
    gen = work / "gen"
    subprocess.run(
        [sys.executable, "-m", "nfgen", "generate", str(world), "--out", str(gen), "--no-casadi"],
        check=True,
        capture_output=True,
        text=True,
    )
    return gen


@dataclass
class FuzzRun:
    target: str
    seconds: float
    exit_code: int
    execs: int = 0
    cov: int = 0
    ft: int = 0
    corpus: int = 0
    wall: float = 0.0
    artifacts: list[str] = field(default_factory=list)
    tail: str = ""


def parse_log(text: str) -> tuple[int, int, int, int]:
    """(executions, cov, ft, corpus size) from a libFuzzer log."""
    execs = cov = ft = corp = 0
    done = _DONE.findall(text) or _ANY.findall(text)
    if done:
        execs, cov, ft, corp = (int(v) for v in done[-1])
    stat = _STAT.findall(text)
    if stat:
        execs = int(stat[-1])
    return execs, cov, ft, corp


def fuzz_one(
    binary: Path, target: str, seconds: float, work: Path, save: bool, extra: list[str]
) -> FuzzRun:
    corpus = work / f"corpus_{target}"
    artifacts = work / f"artifacts_{target}"
    corpus.mkdir(parents=True, exist_ok=True)
    artifacts.mkdir(parents=True, exist_ok=True)
    seeds = FUZZ / "corpus" / target
    cmd = [
        str(binary),
        f"-max_total_time={int(seconds)}",
        "-print_final_stats=1",
        "-timeout=10",
        "-rss_limit_mb=2048",
        "-max_len=4096",
        f"-artifact_prefix={artifacts}/",
        *extra,
        str(corpus),
    ]
    if seeds.is_dir():
        cmd.append(str(seeds))
    t0 = time.perf_counter()
    proc = subprocess.run(
        cmd, capture_output=True, text=True, timeout=seconds * 3 + 120, check=False
    )
    run = FuzzRun(target, seconds, proc.returncode, wall=time.perf_counter() - t0)
    run.execs, run.cov, run.ft, run.corpus = parse_log(proc.stderr)
    found = sorted(p for p in artifacts.iterdir() if p.is_file())
    if save and found:
        dest = FUZZ / "regressions" / target
        dest.mkdir(parents=True, exist_ok=True)
        for p in found:
            shutil.copy(p, dest / p.name)
    run.artifacts = [str(p) for p in found]
    if proc.returncode != 0:
        run.tail = proc.stderr[-4000:]
    return run


def fuzz(
    seconds: float,
    jobs: int,
    targets: tuple[str, ...] = TARGETS,
    out: Path | None = None,
    save: bool = True,
    extra: list[str] | None = None,
    bin_dir: Path | None = None,
    world: Path | None = None,
) -> list[FuzzRun]:
    """Fuzz each target for ``seconds``, ``jobs`` targets at a time; build first unless
    ``bin_dir`` holds the binaries (``make -C fuzz OUT=bin_dir``), of the bundled paper
    world or of the world file ``world``. Inputs decode relative to the world's defaults,
    so a finding in another world is kept in ``out`` only, not in fuzz/regressions/."""
    with tempfile.TemporaryDirectory(prefix="nfgen-fuzz-") as tmp:
        work = Path(tmp) if out is None else out
        work.mkdir(parents=True, exist_ok=True)
        if world is not None:
            save = False
        if bin_dir is None:
            bin_dir = work / "bin"
            build(bin_dir, ("all",), jobs, None if world is None else generate(world, work))
        with ThreadPoolExecutor(max_workers=jobs) as pool:
            futures = [
                pool.submit(
                    fuzz_one, bin_dir / f"fuzz_{t}", t, seconds, work, save, list(extra or [])
                )
                for t in targets
            ]
            return [f.result() for f in futures]


@dataclass
class Replay:
    target: str
    kind: str  # "regression", "corpus" (must pass) or "known" (must fail at strictness 2)
    path: str
    ok: bool
    output: str = ""


def inputs(directory: Path) -> list[Path]:
    if not directory.is_dir():
        return []
    return sorted(p for p in directory.iterdir() if p.is_file() and not p.name.startswith("."))


def replay(bin_dir: Path | None = None, targets: tuple[str, ...] = TARGETS) -> list[Replay]:
    """Replay regressions and seeds (must pass) and known findings (must still fail);
    build first unless ``bin_dir`` holds the binaries of ``make -C fuzz``."""
    results: list[Replay] = []
    strict1 = {**os.environ, "NF_FUZZ_STRICT": "1"}
    with tempfile.TemporaryDirectory(prefix="nfgen-replay-") as tmp:
        work = Path(tmp) if bin_dir is None else bin_dir
        if bin_dir is None:
            build(work, ("all",), os.cpu_count() or 1)
        for t in targets:
            must_pass = [("regression", p) for p in inputs(FUZZ / "regressions" / t)]
            must_pass += [("corpus", p) for p in inputs(FUZZ / "corpus" / t)]
            if must_pass:
                # One process for all (libFuzzer runs each file once and stops at a crash).
                proc = subprocess.run(
                    [str(work / f"fuzz_{t}"), *(str(p) for _, p in must_pass)],
                    capture_output=True,
                    text=True,
                    check=False,
                    env=strict1,
                )
                if proc.returncode == 0:
                    results += [Replay(t, k, str(p), True) for k, p in must_pass]
                else:  # find the failing ones one by one
                    for kind, p in must_pass:
                        one = subprocess.run(
                            [str(work / f"fuzz_{t}"), str(p)],
                            capture_output=True,
                            text=True,
                            check=False,
                            env=strict1,
                        )
                        results.append(
                            Replay(t, kind, str(p), one.returncode == 0, one.stderr[-3000:])
                        )
            for p in inputs(FUZZ / "regressions" / "known" / t):
                one = subprocess.run(
                    [str(work / f"fuzz_{t}"), str(p)],
                    capture_output=True,
                    text=True,
                    check=False,
                    env={**os.environ, "NF_FUZZ_STRICT": "2"},
                )
                fails = one.returncode != 0 and "INVARIANT VIOLATED" in one.stderr
                results.append(Replay(t, "known", str(p), fails, one.stderr[-3000:]))
    return results


# ---- seed corpora -------------------------------------------------------------------------

# Byte layouts follow the decoders of nf_fuzz.h: params (mode byte ...), then for eval a
# pose count and poses, for the controller config, state, step count and steps. A pose is
# [mode, obstacle index, mode's bytes..., replace byte (0: keep)].
_PARAMS = {
    "default": b"\x00",
    "kappa-1000": bytes([1, 0, 18, 1, 26]),  # one field (18) := special 26
    "eps_s-nan": bytes([1, 0, 25, 1, 0]),
    "wheel_speed_max-tiny": bytes([1, 0, 32, 1, 9]),
    "beta-scale-e^-5": bytes([1, 0, 33, 7, 0, 0, 0, 0x40]),  # ln c := -5 (uniform draw)
    "beta-scale-huge": bytes([1, 0, 33, 1, 23]),  # ln c := 1e30 (float), 1e300 (double)
    "obstacle-radius-nudged": bytes([1, 1, 8, 3, 40, 11, 3, 20]),  # two fields, +-ulps
    "rescaled-2^-20": bytes([4, 128 - 20, 0, 0]),
    "rescaled-2^10": bytes([4, 128 + 10, 0, 0]),
    "rescaled-2^-512": bytes([4, 64, 7, 0]),
    "all-near-default": bytes([5, *range(100, 133)]),
    "all-decoded": bytes([6]),
    "raw-zero": bytes([7]),
}


def _poses(real_bytes: int) -> list[bytes]:
    uniform = bytes([7, 0x12, 0x34, 0x56, 0x78, 7, 0x9A, 0xBC, 0xDE, 0x70, 0])
    return [
        bytes([0, 0]) + uniform + b"\x00",  # arbitrary: two uniform draws, goal heading
        bytes([1, 0, 0, 64, 4, 4, 0]),  # on obstacle 0's boundary at pi/2
        bytes([1, 3, 0, 128, 5, 3, 0]),  # obstacle 3's boundary, 1 ulp off
        bytes([2, 1, 1, 1, 2, 0]),  # obstacle 1's axis point, exact
        bytes([2, 2, 0, 0, 3, 0]),  # obstacle 2's axis point, 1 ulp off
        bytes([3, 0, 0, 32, 4, 4, 0]),  # workspace boundary
        bytes([4, 0, 1, 2, 0]),  # workspace axis point, exact
        bytes([5, 0, 0]),  # the goal, exactly
        bytes([6, 0, 129, 0, 127, 1, 130, 0, 0]),  # the goal plus tiny offsets
        bytes([7, 0, 4, 1, 1, 2, 0, 0]),  # saddle (+S, 0)
        bytes([7, 0, 5, 0, 0, 2, 0, 0]),  # saddle (0, -S), 1 ulp off
        bytes([8, 0, 0, 16, 0, 128, 0, 0]),  # uniform in the workspace
        bytes([9, 1, 0]),  # an obstacle's centre
        bytes([10, 0, 0, 64, 20, 0]),  # 2^-20 relative outside obstacle 0
        bytes([11, 2, 0]),  # between two obstacles
        bytes([12, 0, 1, 0, 0]),  # heading -1e12
        bytes([13, 0]) + bytes(3 * real_bytes) + b"\x00",  # raw bits (zeros)
        bytes([14, 0, 130, 126, 128, 0]),  # near the previous pose
        bytes([8, 0, 0, 16, 0, 128, 0, 7, 2, 0]),  # heading replaced by NaN
    ]


def seed_inputs(target: str) -> dict[str, bytes]:
    """The structured seeds of one target (deterministic)."""
    real_bytes = 4 if target.endswith("float") else 8
    poses = _poses(real_bytes)
    seeds: dict[str, bytes] = {}
    if target.startswith("eval"):
        for name, prm in _PARAMS.items():
            seeds[f"params-{name}"] = prm + b"\x00" + poses[11]
        for k, pose in enumerate(poses):
            seeds[f"pose-{k:02d}"] = b"\x00\x00" + pose
        seeds["pose-many"] = b"\x00\x07" + b"".join(poses[1:9])
        return seeds
    # Controller: params, config byte, eps_s selector, state mode (+ its bytes), steps - 1,
    # then per step: 'how' (0: keep the plant's pose; the first step always decodes one),
    # the pose if decoded, the time (0: 10 ms after the previous step).
    fresh = bytes([0, 0, 0, 0])  # config new/detection/scaling, eps_s from params, fresh
    for name, prm in _PARAMS.items():
        seeds[f"params-{name}"] = prm + fresh + b"\x00\x00" + poses[11] + b"\x00"
    for k, pose in enumerate(poses):
        seeds[f"pose-{k:02d}"] = b"\x00" + fresh + b"\x00\x00" + pose + b"\x00"
    configs = {  # config byte and what it reads next
        "reference": (1, b""),
        "no-detection": (2, b""),
        "no-scaling": (4, b""),
        "scaling-int-7": (12, bytes([7, 0, 0, 0])),
        "algorithm-int-2": (0x70, bytes([2, 0, 0, 0])),
    }
    for name, (b, extra) in configs.items():
        seeds[f"config-{name}"] = bytes([0, b]) + extra + bytes([0, 0, 0, 0]) + poses[11] + b"\x00"
    wide = bytes([0, 0, 1])  # params, config 0, eps_s selector -> 0.05 (wide region)
    seeds["config-eps_s-wide"] = wide + bytes([0, 0, 0]) + poses[9] + b"\x00"
    states = {
        1: bytes(7),  # escaping, decoded times and amplitudes at their hints
        2: bytes([1, 23, 1, 2, 0, 0, 0, 0, 1]),  # t_start 1e300, t_end +Inf, have_dir
        3: bytes([1, 0, 0, 0]) + bytes(6 * real_bytes) + bytes(24),  # raw, escaping = 1
        4: bytes([4]),  # last error 4
        5: b"",
    }
    for mode, payload in states.items():
        seeds[f"state-{mode}"] = wide + bytes([mode]) + payload + b"\x00\x00" + poses[9] + b"\x00"
    # From a saddle, 64 steps of the closed loop with a wide detection region: the escape
    # of eq. (27) starts and runs.
    seeds["escape-64-steps"] = wide + bytes([0, 63, 0]) + poses[9] + b"\x00" * 130
    # Four steps at NaN, +Inf, 10 ms later (still +Inf) and a huge time.
    seeds["time-special"] = bytes([0, 0, 0, 0, 3, 0]) + poses[11] + bytes([4, 0, 0, 4, 2, 0, 0])
    seeds["time-special"] += bytes([0, 4, 23])
    uniform = [
        bytes([7, k, 2 * k % 256, 3 * k % 256, 4 * k % 256]) for k in (11, 23, 37, 41, 53, 67)
    ]
    seeds["sym3-eig"] = bytes([0xE7, 1, 127]) + b"".join(uniform)
    seeds["sym3-eig-huge"] = bytes([0xE7, 1, 250]) + b"".join(uniform)
    seeds["wheel-speeds"] = bytes([0xE7, 0, 0, 0, 0, 0, 0, 2, 0])
    seeds["wheel-speeds-saturated"] = bytes([0xE7, 0, 5, 134, 0, 0, 0, 0, 2, 0])
    return seeds


def write_seeds(targets: tuple[str, ...] = TARGETS) -> int:
    n = 0
    for t in targets:
        d = FUZZ / "corpus" / t
        if d.is_dir():
            shutil.rmtree(d)
        d.mkdir(parents=True)
        for name, data in seed_inputs(t).items():
            (d / name).write_bytes(data)
            n += 1
    return n


# ---- command line -------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    f = sub.add_parser("fuzz", help="build and run every target for a bounded time")
    f.add_argument("--seconds", type=float, default=float(os.environ.get("NFGEN_FUZZ_SECONDS", 30)))
    f.add_argument("--jobs", type=int, default=2)
    f.add_argument("--targets", default=",".join(TARGETS))
    f.add_argument("--out", type=Path, help="keep binaries, corpora and artifacts here")
    f.add_argument("--no-save", action="store_true", help="do not copy crashes to regressions/")
    f.add_argument("--world", type=Path, help="fuzz the code of this world file (default: paper)")
    f.add_argument("--json", action="store_true")
    f.add_argument("libfuzzer_args", nargs="*", help="passed on, e.g. -seed=1 (after --)")
    r = sub.add_parser("replay", help="replay regressions, seeds and known findings")
    r.add_argument("--json", action="store_true")
    sub.add_parser("seeds", help="rewrite fuzz/corpus/<target>/")
    args = ap.parse_args(argv)

    if args.command == "seeds":
        print(f"wrote {write_seeds()} seed inputs under {FUZZ / 'corpus'}")
        return 0
    reason = have_libfuzzer()
    if reason:
        print(f"cannot fuzz: {reason}", file=sys.stderr)
        return 2
    if args.command == "replay":
        res = replay()
        bad = [x for x in res if not x.ok]
        if args.json:
            print(json.dumps([asdict(x) for x in res], indent=2))
        else:
            for x in bad:
                print(f"FAIL {x.kind} {x.path}\n{x.output}")
            kinds = {k: sum(x.kind == k for x in res) for k in ("regression", "corpus", "known")}
            print(f"replayed {len(res)} inputs {kinds}: {len(bad)} failed")
        return 1 if bad else 0
    targets = tuple(t for t in args.targets.split(",") if t)
    unknown = set(targets) - set(TARGETS)
    if unknown:
        ap.error(f"unknown target(s) {sorted(unknown)}; choose from {', '.join(TARGETS)}")
    runs = fuzz(
        args.seconds, args.jobs, targets, args.out, not args.no_save, args.libfuzzer_args,
        world=args.world,
    )  # fmt: skip
    if args.json:
        print(json.dumps([asdict(x) for x in runs], indent=2))
    else:
        head = ("target", "execs", "exec/s", "cov", "ft", "corpus")
        print("{:<18} {:>10} {:>7} {:>5} {:>6} {:>6}  result".format(*head))
        for x in runs:
            rate = x.execs / max(x.wall, 1e-9)
            res = "ok" if x.exit_code == 0 else f"FAILED ({len(x.artifacts)} input(s))"
            row = (x.target, x.execs, round(rate), x.cov, x.ft, x.corpus, res)
            print("{:<18} {:>10} {:>7} {:>5} {:>6} {:>6}  {}".format(*row))
        for x in runs:
            if x.exit_code != 0:
                print(f"\n--- {x.target} ---\n{x.tail}")
    return 0 if all(x.exit_code == 0 for x in runs) else 1


if __name__ == "__main__":
    sys.exit(main())
