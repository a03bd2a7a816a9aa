"""Vector instructions per lane step of each obstacle kind in the bench's mixed world
(issue #11; docs/performance.md): the generated double source compiled as nfgen's host
libraries are (-O2 -march=native, and -fno-math-errno for its boxes' square roots:
runtime/build.math_flags), disassembled with source lines, and the instructions
of each group's loops counted (the circles' full-lane loop; each shape group from its
comment to the next). A lane step evaluates one obstacle per lane (4 doubles on AVX2).
Static counts: what one step issues, not a timing.

    python -m nfgen.benchmarks.lane_ops
"""

from __future__ import annotations

import re
import subprocess
import sys
import tempfile
from pathlib import Path

# Arithmetic on vectors or scalars (compares, selections and sign masks included).
_FP = re.compile(
    r"^v(add|sub|mul|div|fn?m(add|sub)\d*|max|min|sqrt|cmp|and|andn|or|xor|blendv)"
    r"[a-z]*(pd|ps|sd|ss)$"
)


def regions(src: str) -> dict[str, tuple[int, int]]:
    """Source line ranges (1-based, inclusive) of the circle lanes' full-lane loop and of
    each shape group's loops in nf_shape_lanes."""
    lines = src.splitlines()
    out: dict[str, tuple[int, int]] = {}
    start = next(i for i, t in enumerate(lines) if "for (lb = 0; lb < NF_FULL;" in t)
    end = next(i for i in range(start, len(lines)) if "in one vector step over the padded"
               in lines[i] or "folded in halves" in lines[i])  # fmt: skip
    out["circle"] = (start + 1, end)
    heads = [
        (i, m.group(1))
        for i, t in enumerate(lines)
        if (m := re.match(r"\s+/\* \d+ (\w+) obstacle\(s\).*\(padded to", t))
    ]
    stop = next(i for i in range(heads[-1][0], len(lines)) if "folded in halves" in lines[i])
    for (i, key), nxt in zip(heads, [h for h, _ in heads[1:]] + [stop], strict=True):
        out[key] = (i + 1, nxt)
    return out


def count(obj: Path, source_name: str, spans: dict[str, tuple[int, int]]) -> dict[str, dict]:
    dis = subprocess.run(
        ["objdump", "-dl", "--no-show-raw-insn", str(obj)],
        capture_output=True, text=True, check=True,
    ).stdout  # fmt: skip
    counts = {k: {"instructions": 0, "arithmetic": 0, "div_sqrt": 0} for k in spans}
    line = None
    for text in dis.splitlines():
        if m := re.match(r"^(\S+):(\d+)", text):
            line = int(m.group(2)) if m.group(1).endswith(source_name) else None
        elif (m := re.match(r"^\s+[0-9a-f]+:\s+(\S+)", text)) and line is not None:
            for key, (a, b) in spans.items():
                if a <= line <= b:
                    op = m.group(1)
                    counts[key]["instructions"] += 1
                    counts[key]["arithmetic"] += bool(_FP.match(op))
                    counts[key]["div_sqrt"] += op.startswith(("vdiv", "vsqrt"))
    return counts


def measure(cc: str = "cc", march: str = "native") -> dict[str, dict]:
    from nfgen.benchmarks.bench import bench_world
    from nfgen.benchmarks.mixed import mixed_world
    from nfgen.runtime.bindings import generated_sources
    from nfgen.runtime.build import math_flags
    from nfgen.world import default_world

    world = mixed_world(bench_world(default_world(), 64))
    sources = generated_sources(world, "double")
    name = next(k for k in sources if k.endswith(".c"))
    with tempfile.TemporaryDirectory() as tmp:
        for k, text in sources.items():
            Path(tmp, k).write_text(text)
        obj = Path(tmp, "lanes.o")
        flags = ["-std=c99", *math_flags(sources), "-O2", "-g", f"-march={march}", f"-I{tmp}"]
        subprocess.run([cc, *flags, "-c", str(Path(tmp, name)), "-o", str(obj)], check=True)
        return count(obj, name, regions(sources[name]))


def main() -> int:
    rows = measure(*sys.argv[1:2])
    print(
        "per lane step (one obstacle per lane), bench mixed world, double, -O2 -march=native"
        " (and the host builds' math flags)"
    )
    print(f"{'kind':14s} {'instructions':>12s} {'arithmetic':>10s} {'div/sqrt':>8s}")
    for k, c in rows.items():
        print(f"{k:14s} {c['instructions']:12d} {c['arithmetic']:10d} {c['div_sqrt']:8d}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
