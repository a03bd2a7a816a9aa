"""A world's generated library built with other compiler flags, and its outputs at poses
as rows to compare bit for bit (tests/test_host_isa.py, tests/test_fp_contract.py)."""

from __future__ import annotations

import numpy as np

from nfgen.runtime.bindings import FLOAT_FLAGS, NfLibrary
from nfgen.runtime.build import build_shared, load


def build_variant(
    world, precision: str, tag: str, extra: tuple[str, ...] = (), march: str | None = None
) -> NfLibrary:
    """NfLibrary of ``world`` compiled with ``extra`` flags (and ``march``), cached by tag."""
    lib = NfLibrary(world, precision)
    flags = ("-O2", f'-DNF_WORLD_HEADER="{lib.names.stem}.h"', *extra)
    flags += FLOAT_FLAGS if precision == "float" else ()
    lib.__dict__["lib"] = load(build_shared(lib.sources, flags=flags, tag=tag, march=march))
    return lib


def output_rows(entry, poses) -> np.ndarray:
    """Return code, V, grad V, H(V) and u of ``entry.evaluate`` at each pose, one row each."""
    rows = []
    for q in poses:
        code, out = entry.evaluate(q)
        rows.append([code, out["V"], *out["grad"], *np.ravel(out["hess"]), *out["u_new"]])
    return np.array(rows)
