"""The generated sources and the runtime's C turn FMA contraction off themselves
(nf.c.jinja, runtime/c/nf_strict_fp.h). GCC contracts a * b + c into one rounding by
default outside the ISO modes (-std=gnu11, gnu17: what a firmware project usually
compiles with) on any target with FMA, the robot's Cortex-M4F included; that breaks the
error-free products of the exact passes (measured before the fix: float grad V 2.9e-4 off
the reference in the mixed worlds, target 1e-4; V 2.2e-4 off next to a boundary).

Both tests compare against what the same compiler does to code without the pragma, so that
they fail if the pragma stops working, not only if it is removed."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from build_variants import build_variant, output_rows
from shape_sampling import sample
from shape_worlds import mixed_box_world

from nfgen.benchmarks.packed import PackedEval
from nfgen.runtime.bindings import NfLibrary
from nfgen.runtime.build import compiler
from nfgen.runtime.sim import runtime_sources

GNU_MODE = ("-std=gnu11", "-ffp-contract=fast")  # GCC's default contraction, made explicit
ARM = ("-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard")
FUSED_ARM = ("vfma.", "vfms.", "vfnma.", "vfnms.")
# a * b + c in a function of its own: what the compiler does without the pragma.
PLAIN = "float nf_plain(float a, float b, float c) { return a * b + c; }\n"


def _contracts(cc: str, flags: tuple[str, ...], objdump: str, fused: tuple, tmp: Path) -> bool:
    src = tmp / "plain.c"
    src.write_text(PLAIN)
    subprocess.run([cc, *flags, "-O2", "-c", str(src), "-o", str(tmp / "plain.o")], check=True)
    asm = subprocess.run([objdump, "-d", str(tmp / "plain.o")], capture_output=True, text=True)
    return any(f in asm.stdout for f in fused)


@pytest.mark.parametrize("precision", ["double", "float"])
def test_a_gnu_mode_build_gives_the_bits_of_the_c99_build(precision, tmp_path) -> None:
    cc = compiler()
    macros = subprocess.run([cc, "-dM", "-E", "-x", "c", "/dev/null"], capture_output=True)
    if b"__clang__" in macros.stdout or b"__GNUC__" not in macros.stdout:
        pytest.skip(f"{cc} is not GCC (clang's -ffp-contract=fast overrides any pragma)")
    if not shutil.which("objdump") or not _contracts(
        cc, ("-march=native", *GNU_MODE), "objdump", ("vfmadd", "vfmsub", "vfnmadd"), tmp_path
    ):
        pytest.skip("this host's compiler does not contract (no FMA): nothing to compare")
    world = mixed_box_world()
    poses = sample(world, 60, seed=7, box=2.6)  # 30 % next to a boundary, every kind
    if precision == "float":
        poses = [tuple(float(np.float32(v)) for v in q) for q in poses]
    strict = build_variant(world, precision, "c99")
    gnu = build_variant(world, precision, "gnu-contract", GNU_MODE)
    for a_entry, b_entry in ((strict, gnu), (PackedEval(strict), PackedEval(gnu))):
        a, b = output_rows(a_entry, poses), output_rows(b_entry, poses)
        assert (a[:, 0] == 0).sum() >= len(poses) // 2  # mostly valid poses compared
        assert np.array_equal(a, b), np.argwhere(a != b)[:5]


def test_the_cortex_m4f_build_in_gnu_mode_has_no_fused_instruction(tmp_path) -> None:
    cc, objdump = shutil.which("arm-none-eabi-gcc"), shutil.which("arm-none-eabi-objdump")
    if not (cc and objdump):
        pytest.skip("arm-none-eabi-gcc not installed (tests/test_deploy_mcu.py needs it too)")
    flags = (*ARM, "-std=gnu17")
    assert _contracts(cc, flags, objdump, FUSED_ARM, tmp_path)  # so the check means something
    lib = NfLibrary(mixed_box_world(), "float")
    for name, text in {**lib.sources, **runtime_sources()}.items():
        (tmp_path / name).write_text(text)
    header = f'-DNF_WORLD_HEADER="{lib.names.stem}.h"'
    for src in (f"{lib.names.stem}.c", "nf_controller.c"):
        obj = tmp_path / (src + ".o")
        cmd = [cc, *flags, "-O2", "-Wall", "-Wextra", "-Werror", header, f"-I{tmp_path}"]
        subprocess.run([*cmd, "-c", str(tmp_path / src), "-o", str(obj)], check=True)
        asm = subprocess.run([objdump, "-d", str(obj)], capture_output=True, text=True).stdout
        fused = [ln for ln in asm.splitlines() if any(f in ln for f in FUSED_ARM)]
        assert not fused, (src, fused[:3])
