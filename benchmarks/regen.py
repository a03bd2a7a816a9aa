"""One regeneration after a model change, as a fresh process: derive, generate, compile.

    python -m nfgen.benchmarks.regen nfgen|casadi WORLD.toml OUTDIR

Run by ``nfgen bench`` under a wall clock, so that the figure includes everything a
user waits for (interpreter and library start, derivation, code emission, gcc -O2).
Prints the compile time and the sizes as JSON on stdout.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path


def _compile(src: Path) -> tuple[float, int]:
    obj = src.with_suffix(".o")
    t0 = time.perf_counter()
    subprocess.run(["gcc", "-std=c99", "-O2", "-c", str(src), "-o", str(obj)], check=True)
    seconds = time.perf_counter() - t0
    text = subprocess.run(["size", "-A", str(obj)], capture_output=True, text=True, check=True)
    size = next(
        int(line.split()[1]) for line in text.stdout.splitlines() if line.startswith(".text")
    )
    return seconds, size


def main(argv: list[str]) -> None:
    backend, world_file, out = argv
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    from nfgen.world import parse_world

    world = parse_world(Path(world_file).read_bytes(), source=world_file, name="bench")
    if backend == "nfgen":
        # What `nfgen generate` does: printed blocks from the cache (derived when it is
        # cold or NFGEN_NO_CACHE=1), rendered without SymPy.
        from nfgen import blockcache
        from nfgen.derive.codegen.c.render import render_c

        files = render_c(world, "double", blockcache.printed_blocks("double"))
        for name, text in files.items():
            (out_dir / name).write_text(text)
        src = out_dir / "nf_bench.c"
    elif backend == "casadi":
        from nfgen.benchmarks.casadi_baseline import baseline_function, generate_c

        src = out_dir / "casadi_nf.c"
        src.write_text(generate_c(baseline_function(world)))
    else:
        raise SystemExit(f"unknown backend {backend!r}")
    compile_s, text_bytes = _compile(src)
    print(
        json.dumps(
            {"compile_s": compile_s, "c_bytes": src.stat().st_size, "text_bytes": text_bytes}
        )
    )


if __name__ == "__main__":
    main(sys.argv[1:])
