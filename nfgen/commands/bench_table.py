"""The text output of ``nfgen bench``: tables in N order and the cost per obstacle, each
with its legend."""

from __future__ import annotations

from rich.text import Text

from nfgen.commands.bench import COST_LEGEND, FLOAT_LEGEND, REGEN_LEGEND, STEP_LEGEND
from nfgen.commands.output import render, table

COST_ROWS = (
    ("nfgen_c", "nfgen C"),
    ("nfgen_c_float", "float C"),
    ("nfgen_c_fixed", "fixed C"),
    ("nfgen_c_float_fixed", "fixed float"),
    ("nfgen_c_portable", "portable C"),
    ("nfgen_c_float_portable", "portable float"),
    ("indep_c", "indep C"),
    ("hand_c", "hand C"),
    ("casadi_c", "CasADi C"),
)


def _ns(t: dict, key: str) -> str:
    return f"{t[key]['median']:.1f}"


def _target(machine: dict) -> str:
    """Every library of the run is compiled for this target (runtime/build.py, host_isa)."""
    flags = " ".join(machine.get("target_flags", [])) or "the compiler's default target"
    march = f" = {machine['march']}" if "march" in machine else ""
    return f"; C at -O2, {flags}{march}"


def bench_text(results: dict, passes: int, payload: dict, world: str = "") -> str:
    rows = sorted(results.values(), key=lambda r: r["n"])
    timed = [r for r in rows if "timing" in r]
    step = table(
        "N",
        "nfgen C",
        "range",
        "CasADi C",
        "hand C",
        "indep C",
        "x CasADi",
        "x hand",
        "x indep",
        title=f"controller step [ns], median of {passes} passes over 1000 poses"
        + _target(payload.get("machine", {})),
    )
    precision = table(
        "N",
        "nfgen C",
        "float C",
        "float / C",
        "fixed C",
        "fixed float",
        "fixed float / C",
        "portable C",
        "portable float",
        "C / portable",
        title="float beside double, with fixed gains, for the default target [ns]",
    )
    for r in timed:
        t = r["timing"]
        step.add_row(
            str(r["n"]),
            _ns(t, "nfgen_c"),
            f"{t['nfgen_c']['min']:.0f}-{t['nfgen_c']['max']:.0f}",
            _ns(t, "casadi_c"),
            _ns(t, "hand_c"),
            _ns(t, "indep_c"),
            f"{r['ratio_to_casadi']:.3f}",
            f"{r['ratio_to_hand']:.3f}",
            f"{r['ratio_to_indep']:.3f}",
        )
        d = t["nfgen_c"]["median"]
        precision.add_row(
            str(r["n"]),
            _ns(t, "nfgen_c"),
            _ns(t, "nfgen_c_float"),
            f"{t['nfgen_c_float']['median'] / d:.3f}",
            _ns(t, "nfgen_c_fixed"),
            _ns(t, "nfgen_c_float_fixed"),
            f"{t['nfgen_c_float_fixed']['median'] / d:.3f}",
            _ns(t, "nfgen_c_portable"),
            _ns(t, "nfgen_c_float_portable"),
            f"{d / t['nfgen_c_portable']['median']:.3f}",
        )
    model = payload.get("cost_model") or {}
    cost = table(
        "backend",
        "per obstacle [ns]",
        "fixed [ns]",
        title="step cost, fit over N = " + ", ".join(str(n) for n in model.get("fit_n", [])),
    )
    for key, label in COST_ROWS:
        if key in model:
            m = model[key]
            cost.add_row(label, f"{m['ns_per_obstacle']:.2f}", f"{m['fixed_ns']:.0f}")
    regen = table(
        "N",
        "warm [s]",
        "cold [s]",
        "CasADi [s]",
        ".c [B]",
        ".text [B]",
        "sim [ms]",
        "sim CasADi [ms]",
        title="regeneration time, code size, closed-loop simulation time",
    )
    for r in rows:
        sim = r.get("simulation")
        regen.add_row(
            str(r["n"]),
            f"{r['regen_s']:.2f}",
            f"{r['derive_s']:.2f}",
            f"{r['casadi_derive_s']:.2f}",
            str(r["c_bytes"]),
            str(r["text_bytes"]),
            f"{sim['nfgen_ms']:.1f}" if sim else "-",
            f"{sim['casadi_ms']:.1f}" if sim else "-",
        )
    for t in (step, precision, cost, regen):
        for column in t.columns[1:]:
            column.justify = "right"
    parts: list = []
    if world:
        parts.append(
            Text(
                f"nfgen bench, world {world}: its gains everywhere, its obstacles where N is "
                "its number of obstacles and they are circles (the hand-written loops know "
                "no other shape), a synthetic lattice world elsewhere; shapes: the "
                "mixed-shape section"
            )
        )
    if timed:
        parts += [step, Text(STEP_LEGEND), Text("")]
        parts += [precision, Text(FLOAT_LEGEND), Text("")]
    if model:
        parts += [cost, Text(COST_LEGEND), Text("")]
    parts += [regen, Text(REGEN_LEGEND)]
    if "generate_peak_rss_mib_n256" in payload:
        parts.append(
            Text(
                "peak RSS of nfgen generate (N = 256): "
                f"{payload['generate_peak_rss_mib_n256']:.0f} MiB"
            )
        )
    return render(*parts)
