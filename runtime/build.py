"""Compile C sources into shared libraries, cached by content.

The simulator, ``nfgen eval --backend c`` and the tests all load generated C through
ctypes. Libraries are cached under ``$NFGEN_CACHE`` (default ``~/.cache/nfgen``), keyed
by a hash of the sources, compiler, flags and target instruction set, and written
atomically (compiled to a temporary name, then renamed), so that concurrent processes
never load half a file.

Libraries built here run on this machine, so they are compiled for its instruction set
(``-march=native``: AVX2 or AVX-512 lanes for the obstacle loop instead of SSE2's two
doubles). That changes speed only, never a bit of the results: the generated loop fixes
the order of every sum in its lanes, and ``-std=c99`` keeps FMA contraction off
(tests/test_host_isa.py compares the bits). ``NFGEN_MARCH`` overrides the target (say
``x86-64`` for a cache shared by different machines; empty for the compiler's default).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from collections.abc import Mapping, Sequence
from functools import cache
from pathlib import Path

from nfgen.cache import cache_dir
from nfgen.errors import NfgenError

STRICT_FLAGS = ("-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror")
FLOAT_FLAGS = ("-Wdouble-promotion", "-Wfloat-conversion")
#: For sources that test __NO_MATH_ERRNO__ (the double lanes of boxes of exponent 2 and 4,
#: derive/stable_lanes.py): sqrt need not set errno, so compilers vectorise it and those
#: lanes take their roots by it (7-9 % of the bench's mixed world). Not for the others:
#: it made the circle worlds' step up to 4-7 % slower (docs/performance.md, "Square
#: roots"). It changes no other value: sqrt is correctly rounded either way.
MATH_FLAGS = ("-fno-math-errno",)


def math_flags(sources: Mapping[str, str]) -> tuple[str, ...]:
    """MATH_FLAGS where a source selects code by ``__NO_MATH_ERRNO__``, else none."""
    return MATH_FLAGS if any("__NO_MATH_ERRNO__" in t for t in sources.values()) else ()


class CompileError(NfgenError):
    """The system C compiler failed or is missing."""


def compiler() -> str:
    cc = os.environ.get("CC", "cc")
    if shutil.which(cc) is None:
        raise CompileError(
            f"C compiler {cc!r}", "not found", "install gcc (apt-get install gcc) or set CC"
        )
    return cc


@cache
def host_isa(cc: str, march: str | None = None) -> tuple[tuple[str, ...], str]:
    """The target flags for libraries built on this machine, and a key for the cache: the
    compiler's predefined macros under those flags (its instruction-set features), so that
    a cache shared by different machines never hands one a library for another. Where
    the compiler refuses -march=native, no flag; a target it refuses in NFGEN_MARCH is an
    error."""
    chosen = os.environ.get("NFGEN_MARCH") if march is None else march
    target = "native" if chosen is None else chosen
    flags = (f"-march={target}",) if target else ()
    proc = subprocess.run(
        [cc, *flags, "-dM", "-E", "-x", "c", os.devnull],
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode != 0 and flags:
        if chosen is not None:
            raise CompileError(
                f"NFGEN_MARCH={chosen}",
                f"{cc} refuses -march={chosen}",
                "give a target the compiler knows (e.g. native, x86-64-v3), or unset it",
            )
        return host_isa(cc, "")
    macros = "\n".join(sorted(proc.stdout.splitlines()))
    return flags, hashlib.sha256(macros.encode()).hexdigest()


def build_shared(
    sources: Mapping[str, str],
    flags: Sequence[str] = ("-O2",),
    libs: Sequence[str] = ("-lm",),
    tag: str = "lib",
    march: str | None = None,
) -> Path:
    """Compile ``{file name: text}`` (``.c`` and ``.h``) into a shared library; return its
    path. ``march``: the target instruction set (None: ``host_isa``'s, $NFGEN_MARCH or native).
    ``math_flags(sources)`` come before ``flags``, which can override them."""
    cc = compiler()
    isa_flags, isa_key = host_isa(cc, march)
    all_flags = [*STRICT_FLAGS, *math_flags(sources), *isa_flags, *flags, "-fPIC", "-shared"]
    key = hashlib.sha256()
    for part in (cc, isa_key, *all_flags, *libs):
        key.update(part.encode() + b"\0")
    for name in sorted(sources):
        key.update(name.encode() + b"\0" + sources[name].encode() + b"\0")
    out = cache_dir() / f"{tag}-{key.hexdigest()[:24]}.so"
    if out.exists():
        return out
    with tempfile.TemporaryDirectory(prefix="nfgen-build-") as tmp:
        for name, text in sources.items():
            Path(tmp, name).write_text(text)
        c_files = [str(Path(tmp, n)) for n in sorted(sources) if n.endswith(".c")]
        partial = out.with_suffix(f".{os.getpid()}.tmp")
        cmd = [cc, *all_flags, f"-I{tmp}", *c_files, "-o", str(partial), *libs]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            partial.unlink(missing_ok=True)
            raise CompileError(
                f"compiling {', '.join(Path(c).name for c in c_files)}",
                f"{cc} failed:\n{proc.stderr.strip()}",
                "this is a bug in nfgen if the code was generated; please report it",
            )
        os.replace(partial, out)
    return out


def load(path: Path) -> ctypes.CDLL:
    return ctypes.CDLL(str(path))
