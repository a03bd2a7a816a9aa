"""The smallest kappa for which V is a certified navigation function (``nfgen tune-kappa``).

Koditschek and Rimon show that V = C / (C^kappa + beta)^(1/kappa) is a navigation function
for every kappa above some threshold; the theory gives no usable value. Here the threshold
is found by the certification itself (:func:`nfgen.analysis.validity.check_validity`):

1. Bracket: from the world's kappa, halve while it stays valid (down to KAPPA_MIN), or
   double while it is not (up to KAPPA_MAX); if no kappa above is valid, halve from the
   world's kappa until one is (a kappa near KAPPA_MAX can fail because V is flat to
   rounding there), then on while it stays valid.
2. Bisect (geometric mean) the bracket [invalid, valid] until their ratio is <= 1.01.
3. Check a few values above the certified one (x 1.5, x 2, x 4 within the allowed range):
   validity is not proven monotone in kappa, so they are certified too.
4. Recommend kappa x (1 + MARGIN) rounded up to two significant digits, certified as well
   (or the world's own kappa where that is certified and larger: it is kept):
   just above the threshold a spurious minimum and a saddle have just merged, so V is
   nearly flat there and a robot crawls through (docs/validity.md has the measured cost).

Every evaluation goes through the verdict cache, so a repeated run costs file reads.
"""

from __future__ import annotations

import dataclasses
import math
import re
import time
from dataclasses import dataclass, field

from nfgen.analysis.validity import Verdict, check_validity
from nfgen.errors import WorldError
from nfgen.progress import ProgressFn, report_fraction
from nfgen.world import KAPPA_MAX, KAPPA_MIN, World, parse_world

#: Bisection stops when kappa / kappa_lower <= 1 + TOLERANCE.
TOLERANCE = 0.01
#: The recommended kappa is the certified one times 1 + MARGIN (rounded up).
MARGIN = 0.25
#: Factors of the certified kappa that are checked to stay valid.
ABOVE = (1.5, 2.0, 4.0)


@dataclass
class Tuning:
    """The result of :func:`tune_kappa` (``--json`` keys: :meth:`as_json`)."""

    kappa: float | None
    kappa_lower: float | None
    spurious_minima_at_lower: list[list[float]]
    certified: bool
    evaluations: int
    seconds: float
    recommended: float | None = None
    recommended_certified: bool = False
    checks_above: list[dict] = field(default_factory=list)
    #: Every kappa tried, in order, with its verdict's summary.
    tried: list[dict] = field(default_factory=list)
    #: The largest value tried that is invalid for another reason than a spurious minimum
    #: (e.g. a failed certification next to the merge), if it is above kappa_lower.
    invalid_without_spurious: float | None = None
    sufficient_bound: dict = field(default_factory=dict)
    #: "margin": certified x (1 + MARGIN), rounded up; "world": the world's own kappa, kept
    #: because it is certified and larger.
    recommended_reason: str = "margin"

    def as_json(self) -> dict:
        return {
            "kappa": self.kappa,
            "kappa_lower": self.kappa_lower,
            "spurious_minima_at_lower": self.spurious_minima_at_lower,
            "certified": self.certified,
            "evaluations": self.evaluations,
            "seconds": self.seconds,
            "ratio": (self.kappa / self.kappa_lower if self.kappa and self.kappa_lower else None),
            "tolerance": TOLERANCE,
            "recommended": self.recommended,
            "recommended_margin": MARGIN,
            "recommended_certified": self.recommended_certified,
            "recommended_reason": self.recommended_reason,
            "checks_above": self.checks_above,
            "invalid_without_spurious": self.invalid_without_spurious,
            "sufficient_bound": self.sufficient_bound,
            "tried": self.tried,
        }


def with_kappa(world: World, kappa: float) -> World:
    return dataclasses.replace(world, gains=dataclasses.replace(world.gains, kappa=kappa))


def round_up(value: float, digits: int = 2) -> float:
    """``value`` rounded up to ``digits`` significant digits (7.31 -> 7.4)."""
    if value <= 0:
        return value
    exp = math.floor(math.log10(value)) - digits + 1
    return float(f"{math.ceil(value / 10.0**exp - 1e-9)}e{exp}")  # exact decimal digits


def sufficient_bound(world: World) -> dict:
    """The Filippidis-Kyriakopoulos sufficient kappa (position part), where established.

    Not computed (docs/validity.md, "Sufficient bound", says precisely why): the paper is
    not available here, and the only formula found, MATLAB in the nfsim toolbox, is a
    superseded variant with alternative steps (or, in its current form, depends on the
    robot's position), so it cannot be verified; a guessed bound would mislead. The key
    stays, so that the JSON contract holds.
    """
    return {
        "name": "Filippidis-Kyriakopoulos sufficient bound (position part)",
        "value": None,
        "note": "not computed: no verifiable source (the paper is not available here; "
        "nfsim's static formula, navigation_function/krnf/k_update/old/k_calc.m, is "
        "superseded and offers alternative steps; its k_update.m depends on the robot's "
        "position); see docs/validity.md",
    }


def tune_kappa(world: World, progress: ProgressFn | None = None) -> Tuning:
    """Bracket and bisect kappa on the certification (see the module docstring).

    ``progress(done, total, label)`` (nfgen.progress) is called before each certification,
    with the share of the search done as done of :data:`nfgen.progress.UNITS`."""
    t0 = time.perf_counter()
    verdicts: dict[float, Verdict] = {}
    tried: list[dict] = []

    def valid(kappa: float, stage: str, fraction: float) -> bool:
        if kappa not in verdicts:
            if progress is not None:
                report_fraction(progress, fraction, f"{stage}, kappa = {kappa:.4g}")
            v = check_validity(with_kappa(world, kappa))
            verdicts[kappa] = v
            tried.append(
                {
                    "kappa": kappa,
                    "certified": v.certified,
                    "spurious_minima": len(v.spurious_minima),
                    "cached": v.cached,
                    "seconds": v.seconds,
                }
            )
        return verdicts[kappa].certified

    k = float(world.gains.kappa)
    lo: float | None = None  # largest invalid value known
    hi: float | None = None  # smallest valid value known
    if valid(k, "bracketing", 0.0):
        hi = k
        while hi > KAPPA_MIN:
            nxt = max(KAPPA_MIN, hi / 2.0)
            if valid(nxt, "bracketing", 0.1):
                hi = nxt
            else:
                lo = nxt
                break
    else:
        lo = k
        while lo < KAPPA_MAX:
            nxt = min(KAPPA_MAX, lo * 2.0)
            if valid(nxt, "bracketing", 0.1):
                hi = nxt
                break
            lo = nxt
        if hi is None:  # nothing above: a kappa so large that V is flat to rounding?
            lo, below = None, k
            while below > KAPPA_MIN and hi is None:
                below = max(KAPPA_MIN, below / 2.0)
                if valid(below, "bracketing", 0.1):
                    hi = below
            while hi is not None and hi > KAPPA_MIN and lo is None:
                nxt = max(KAPPA_MIN, hi / 2.0)
                if valid(nxt, "bracketing", 0.1):
                    hi = nxt
                else:
                    lo = nxt
    if hi is not None and lo is not None:
        steps = max(1, math.ceil(math.log2(math.log(hi / lo) / math.log1p(TOLERANCE))))
        done = 0
        while hi / lo > 1.0 + TOLERANCE:
            mid = math.sqrt(lo * hi)
            done += 1
            if valid(mid, "bisecting", 0.15 + 0.65 * done / (steps + 1)):
                hi = mid
            else:
                lo = mid
    result = Tuning(
        kappa=hi,
        kappa_lower=None,
        spurious_minima_at_lower=[],
        certified=hi is not None,
        evaluations=0,
        seconds=0.0,
        tried=tried,
        sufficient_bound=sufficient_bound(world),
    )
    # below the certified value only (the downward search may have tried larger ones)
    spurious = [kk for kk, v in verdicts.items() if v.spurious_minima and (hi is None or kk < hi)]
    if spurious:
        result.kappa_lower = max(spurious)
        result.spurious_minima_at_lower = verdicts[result.kappa_lower].spurious_minima
    other = [kk for kk, v in verdicts.items() if not v.certified and not v.spurious_minima]
    if other and (result.kappa_lower is None or max(other) > result.kappa_lower):
        result.invalid_without_spurious = max(other)
    if hi is not None:
        for factor in ABOVE:
            kk = min(KAPPA_MAX, hi * factor)
            if kk > hi:
                result.checks_above.append(
                    {"kappa": kk, "certified": valid(kk, "checking above", 0.85)}
                )
        rec = min(KAPPA_MAX, round_up(hi * (1.0 + MARGIN)))
        if verdicts[k].certified and k > rec:
            # The world's own kappa is certified and larger: keep it. V flattens towards
            # the threshold, so the margin value can converge slower than what the user had
            # (a new user's world: 63 s at 4.1 against 38 s at 5).
            rec, result.recommended_reason = k, "world"
        result.recommended = rec
        result.recommended_certified = valid(rec, "checking the recommendation", 0.95)
    result.evaluations = len(tried)
    result.seconds = time.perf_counter() - t0
    if progress is not None:
        report_fraction(progress, 1.0, "done")
    return result


_KAPPA_LINE = re.compile(r"^(\s*kappa\s*=\s*)([^#\s]+)(.*)$")
#: kappa inside a one-line inline table, ``gains = { kappa = 5.0, ... }`` (the form the
#: missing-table fix suggests): group 1 ends just before the number.
_INLINE_KAPPA = re.compile(r"^(\s*gains\s*=\s*\{\s*(?:[^}]*?,\s*)?kappa\s*=\s*)([^,}\s#]+)(.*)$")


def world_text_with_kappa(data: bytes, source: str, kappa: float) -> bytes:
    """The world file's bytes with [gains].kappa set to ``kappa`` (comments kept).

    kappa may be written as ``kappa = NUMBER`` on its own line in the [gains] table, or
    inside a one-line inline table ``gains = { kappa = NUMBER, ... }`` before any table.
    Raises WorldError if it is written otherwise, or if the copy does not parse back to
    the same world with the new kappa.
    """
    text = data.decode("utf-8-sig")
    lines = text.splitlines(keepends=True)
    table, hit, pattern = None, None, _KAPPA_LINE
    for i, line in enumerate(lines):
        stripped = line.strip()
        if stripped.startswith("["):
            table = stripped.split("#", 1)[0].strip()
        elif table == "[gains]" and _KAPPA_LINE.match(line.rstrip("\r\n")):
            hit, pattern = i, _KAPPA_LINE
        elif table is None and _INLINE_KAPPA.match(line.rstrip("\r\n")):
            hit, pattern = i, _INLINE_KAPPA
    by_hand = f"set kappa = {kappa!r} in [gains] by hand"
    if hit is None:
        raise WorldError(
            f"{source}: [gains].kappa",
            "cannot be rewritten: not written as `kappa = NUMBER` on its own line in [gains] "
            "or in a one-line `gains = { kappa = NUMBER, ... }`",
            by_hand,
        )
    body = lines[hit].rstrip("\r\n")
    ending = lines[hit][len(body) :]
    m = pattern.match(body)
    lines[hit] = f"{m.group(1)}{kappa!r}{m.group(3)}{ending}"
    out = "".join(lines).encode()
    before = parse_world(data, source=source, name="w")
    after = parse_world(out, source=source, name="w")
    if after.gains.kappa != kappa or with_kappa(before, kappa) != dataclasses.replace(
        after, source_sha256=before.source_sha256
    ):
        raise WorldError(
            f"{source}: [gains].kappa",
            "the rewritten copy does not parse back to the same world",
            by_hand,
        )
    return out
