"""The float controller on a Cortex-M4F (issue 12, item 3), cross-built and run under qemu.

arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -Werror
builds the float library (runtime/c/mcu/Makefile); the checks:
- no double-precision helper (__aeabi_d*) or libm double function in the float objects,
  and the same check finds them in the double library built for the same core;
- the worst-case stack of one controller step over its call tree (runtime/mcu.py:
  -fstack-usage/-fcallgraph-info frames, libm's from the disassembly) is <= 1 KiB and
  not below what stack painting measures on the emulated core;
- no .data or .bss (the library has no global state, only const defaults in .text);
- replay.elf on qemu-system-arm -M mps2-an386 replays a 20 s closed-loop run recorded
  on the host (2001 poses, the paper's world, the 7-obstacle tests/data/lab7.toml and the
  shaped tests/data/workshop.toml):
  same codes and saddle flags as the host float build; V, grad V (norm-wise) and the
  wheel speeds (relative to the wheel limit, eqs. (28)-(30)) within 1e-5 of the host
  float build (same code, only libm differs: newlib vs glibc) and within the float
  target of docs/numerics.md, 1e-4, of the double reference at the same poses; at least
  half of the rows bit-for-bit equal to the host's;
- instructions per controller step at N = 4, 16, 64 (synthetic worlds, 40 free poses
  each): the median at N = 64 within the 10 000 target (1 % of 100 Hz at 100 MHz).
Skipped without the tools, failed under NFGEN_REQUIRE_C_TOOLS=1 (as in .ci/run).
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest
from deploy_helpers import LAB7, LAB7_START, REPO, generate, need_tool

from nfgen.runtime import mcu

HOST_TOL = 1e-5  # MCU vs host float build
FLOAT_TARGET = 1e-4  # float vs double, docs/numerics.md ("float grad V <= 1e-4")
#: tests/data/workshop.toml: every shape kind, rotated ones and a rotated box room (whose
#: unit rotations, rounded to float, the double reference's params_check once refused).
WORKSHOP = Path(__file__).resolve().parent / "data" / "workshop.toml"
WORLDS = {
    "paper": (-2.0, -0.48, 1.5),
    "lab7": tuple(float(v) for v in LAB7_START),
    "workshop": (-2.5, -1.5, 0.0),
}


@pytest.fixture(scope="module")
def builds(tmp_path_factory: pytest.TempPathFactory) -> dict[str, mcu.McuBuild]:
    need_tool(mcu.missing_tools())
    out = tmp_path_factory.mktemp("mcu")
    gens = {
        "paper": REPO / "generated" / "paper",
        "lab7": generate(LAB7, Path("gen_lab7"), cwd=out),
        "workshop": generate(WORKSHOP, Path("gen_workshop"), cwd=out),
    }
    return {w: mcu.build(w, gens[w], out / "build", start=WORLDS[w]) for w in WORLDS}


@pytest.fixture(scope="module")
def replays(builds: dict[str, mcu.McuBuild]) -> dict[str, dict]:
    result = {}
    for w, b in builds.items():
        texts = {"mcu": mcu.run_qemu(b.elf)}
        for kind in ("host", "host_double"):
            proc = subprocess.run([str(b.dir / f"replay_{kind}")], capture_output=True, text=True)
            assert proc.returncode == 0, proc.stderr
            texts[kind] = proc.stdout
        result[w] = {k: mcu.parse_replay(t) for k, t in texts.items()}
    return result


@pytest.mark.parametrize("world", WORLDS)
def test_float_objects_call_no_double_code(builds: dict[str, mcu.McuBuild], world: str) -> None:
    b = builds[world]
    assert len(b.float_objects) == 2  # the generated source and nf_controller.c
    assert mcu.double_precision_calls(b.float_objects) == []
    used = {s for s in mcu.undefined_symbols(b.float_objects) if not s.startswith("nf_")}
    assert {"expf", "logf", "sqrtf"} <= used  # the float functions are what is called
    # and nothing else of the C library but memset/memcpy: no stdio, no malloc, no errno
    libm_float = {"ceilf", "cosf", "expf", "frexpf", "ldexpf", "log1pf", "logf", "sinf", "sqrtf"}
    libm_float.add("powf")  # a box's exact nearest factor and params_check (shaped worlds)
    assert used <= libm_float | {"sincosf", "fabsf", "memset", "memcpy"}, used


def test_the_double_check_finds_double_code(
    builds: dict[str, mcu.McuBuild], tmp_path: Path
) -> None:
    """The same check on the double library for the same core: it must find __aeabi_d*."""
    b = builds["paper"]
    args = [
        "make", "-s", "-f", str(REPO / "runtime" / "c" / "Makefile"), f"OUT={tmp_path}",
        f"CC={mcu.CROSS}gcc", "ARCH=-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard",
    ]  # fmt: skip
    subprocess.run([*args, "lib-double"], check=True, capture_output=True)
    lib_dir = Path(subprocess.run([*args, "where"], capture_output=True, text=True).stdout.strip())
    found = mcu.double_precision_calls(sorted((lib_dir / "double").glob("*.o")))
    assert any(s.startswith("__aeabi_d") for s in found) and "exp" in found, found
    assert b.world == "paper"


@pytest.mark.parametrize("world", WORLDS)
def test_stack_of_one_step(builds: dict[str, mcu.McuBuild], replays: dict, world: str) -> None:
    bound, path = mcu.stack_bound(builds[world])
    measured = replays[world]["mcu"][2]
    assert path[0] == f"nf_{world}_float_controller_step" and f"nf_{world}_float_eval" in path
    assert measured is not None and 128 < measured <= bound <= 1024, (measured, bound, path)


@pytest.mark.parametrize("world", WORLDS)
def test_no_global_state(builds: dict[str, mcu.McuBuild], world: str) -> None:
    b = builds[world]
    s = mcu.sizes(b.target_lib_dir / f"libnf_{world}_float.a")
    assert s["data"] == 0 and s["bss"] == 0 and 0 < s["text"] < 64 * 1024, s


def _arrays(replay: tuple) -> tuple[np.ndarray, list]:
    _, rows, _ = replay
    return np.array([r.values for r in rows]), rows


@pytest.mark.parametrize("world", WORLDS)
def test_replay_on_the_core_agrees(replays: dict, builds: dict, world: str) -> None:
    r = replays[world]
    assert r["mcu"][0] == "float" and r["host"][0] == "float" and r["host_double"][0] == "double"
    mcu_v, mcu_rows = _arrays(r["mcu"])
    host_v, host_rows = _arrays(r["host"])
    ref_v, _ = _arrays(r["host_double"])
    assert len(mcu_rows) == len(host_rows) == 2001
    assert all(
        m.error == 0 and m.error == h.error for m, h in zip(mcu_rows, host_rows, strict=True)
    )
    assert [m.saddle for m in mcu_rows] == [h.saddle for h in host_rows]
    limit = 12.0  # wheel_speed_max of both worlds [rad/s]

    def errors(a: np.ndarray, b: np.ndarray) -> dict[str, float]:
        grad = np.linalg.norm(a[:, 1:4] - b[:, 1:4], axis=1) / np.linalg.norm(b[:, 1:4], axis=1)
        return {
            "V": float(np.max(np.abs(a[:, 0] - b[:, 0]) / np.abs(b[:, 0]))),
            "grad": float(grad.max()),
            "wheels": float(np.max(np.abs(a[:, 6:8] - b[:, 6:8])) / limit),
        }

    to_host, to_ref = errors(mcu_v, host_v), errors(mcu_v, ref_v)
    assert max(to_host.values()) <= HOST_TOL, to_host
    assert max(to_ref.values()) <= FLOAT_TARGET, to_ref
    same = np.mean([m.bits == h.bits for m, h in zip(mcu_rows, host_rows, strict=True)])
    assert same >= 0.5, same


def test_instructions_per_step(tmp_path: Path) -> None:
    need_tool(mcu.missing_tools())
    rows = {r["n"]: r for r in mcu.bench([4, 16, 64], tmp_path)}
    medians = [rows[n]["instructions_median"] for n in (4, 16, 64)]
    assert all(rows[n]["steps"] == 40 for n in rows)
    assert 0 < medians[0] < medians[1] < medians[2]  # O(N): the count sees the obstacles
    assert medians[2] <= 10_000, rows
    assert all(rows[n]["stack_bound_bytes"] <= 1024 for n in rows), rows


def test_bench_section_is_left_out_without_the_toolchain(monkeypatch, capsys) -> None:
    from nfgen.commands import bench_mcu

    monkeypatch.setattr(mcu, "missing_tools", lambda: "qemu-system-arm not found")
    assert bench_mcu.measure() is None
    assert "Cortex-M4F section skipped: qemu-system-arm not found" in capsys.readouterr().err


def test_bench_section_text() -> None:
    from nfgen.commands import bench_mcu

    row = {
        "n": 64, "steps": 40, "instructions_median": 8174.0, "instructions_max": 12290,
        "stack_bound_bytes": 880, "text_bytes": 9536, "data_bytes": 0, "bss_bytes": 0,
        "libm_text_bytes": 5736,
    }  # fmt: skip
    text = bench_mcu.text([row])
    assert "   64 |          8174 | 12290 |       880 B |   9536 +  5736 B | 0/0 B" in text
