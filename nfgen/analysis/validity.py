"""Is V a navigation function for this world? The certified verdict, cached on disk.

A world is *valid* when

1. the certification passes: the interval quadtree leaves no unresolved box and every
   root of F has a Krawczyk uniqueness box, so the critical points found are all of them;
2. the goal is the only minimum (no spurious minimum a robot could stop in for good);
3. every critical point is nondegenerate (no zero Hessian eigenvalue: a Morse function),
   and the Poincare-Hopf count minima - saddles + maxima = 1 - N holds.

The verdict of a world is cached under ``$NFGEN_CACHE/validity/`` in a file named by a
hash of everything it depends on (the world's numbers, not its name or file, and the
source of the analysis code), so that regenerating a certified world costs one file read.
``NFGEN_NO_CACHE=1`` turns the cache off. See docs/validity.md.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib.util
import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

from nfgen.errors import CheckFailed
from nfgen.progress import ProgressFn
from nfgen.world import World

#: Bumped when the layout of a cached verdict changes.
FORMAT = 1


class InvalidWorld(CheckFailed):
    """The world's V is not a navigation function (exit 1)."""


@dataclass
class Verdict:
    """What the validity check found (the manifest's ``validity`` entry)."""

    certified: bool
    kappa: float
    minima: int
    saddles: int
    maxima: int
    degenerate: int
    #: Minima other than the goal, [x, y, theta].
    spurious_minima: list[list[float]]
    degenerate_points: list[list[float]]
    #: The certification's figures (deterministic: no timings).
    certification: dict
    #: Why the world is not valid (empty when it is).
    reasons: list[str] = field(default_factory=list)
    seconds: float = 0.0
    cached: bool = False

    def as_json(self) -> dict:
        """Everything, for --json output (includes the time, which the manifest omits)."""
        return self.manifest_json() | {"seconds": self.seconds, "cached": self.cached}

    def manifest_json(self) -> dict:
        """The deterministic part: what ``manifest.json`` records."""
        return {
            "certified": self.certified,
            "kappa": self.kappa,
            "minima": self.minima,
            "saddles": self.saddles,
            "maxima": self.maxima,
            "degenerate": self.degenerate,
            "spurious_minima": self.spurious_minima,
            "degenerate_points": self.degenerate_points,
            "certification": self.certification,
            "reasons": self.reasons,
        }

    def problem(self) -> str:
        """One sentence: why V is not a navigation function."""
        return f"not a navigation function at kappa = {self.kappa:g}: " + "; ".join(self.reasons)

    def error(self, world: World, override: str = "--allow-invalid") -> InvalidWorld:
        where = "" if world.source.endswith("(bundled)") else f" {world.source}"
        # Spurious minima go with kappa too small; a degenerate point or a failed
        # certification may also come from a kappa so large that V is flat to rounding.
        verb = "raise" if self.spurious_minima else "change"
        return InvalidWorld(
            world.source,
            self.problem(),
            f"{verb} [gains].kappa: run `nfgen tune-kappa{where}` for the smallest certified "
            f"value (or pass {override} to go on with this world anyway)",
        )


def _point_text(q: list[float]) -> str:
    return f"({q[0]:.4f}, {q[1]:.4f})"


def verdict_of(world: World, analysis, seconds: float = 0.0) -> Verdict:
    """The verdict from a :class:`~nfgen.analysis.critical.CriticalAnalysis` of ``world``."""
    goal = (float(world.goal[0]), float(world.goal[1]))
    tol = 1e-9 * world.workspace.radius
    minima = [p for p in analysis.points if p.kind == "minimum"]
    spurious = [p for p in minima if math.dist(p.q[:2], goal) > tol]
    degenerate = [p for p in analysis.points if p.kind == "degenerate"]
    cert, morse = analysis.certification, analysis.morse
    reasons = []
    if spurious:
        where = ", ".join(_point_text(list(p.q)) for p in spurious[:6])
        more = f" and {len(spurious) - 6} more" if len(spurious) > 6 else ""
        reasons.append(
            f"{len(spurious)} spurious minim{'um' if len(spurious) == 1 else 'a'} "
            f"at {where}{more} (a robot stops there for good)"
        )
    if len(minima) == len(spurious):
        reasons.append("the goal is not found as a minimum")
    if degenerate:
        where = ", ".join(_point_text(list(p.q)) for p in degenerate[:6])
        reasons.append(f"{len(degenerate)} degenerate critical point(s) at {where}")
    if not cert.passed:
        reasons.append("certification failed: " + "; ".join(cert.failures))
    elif not morse.holds and not degenerate:
        reasons.append(
            f"the Poincare-Hopf count fails ({morse.index_sum} != {morse.euler_characteristic})"
        )
    figures = {k: v for k, v in cert.as_json().items() if k not in ("unresolved_boxes", "method")}
    return Verdict(
        certified=not reasons,
        kappa=float(world.gains.kappa),
        minima=morse.minima,
        saddles=morse.saddles,
        maxima=morse.maxima,
        degenerate=morse.degenerate,
        spurious_minima=[list(p.q) for p in spurious],
        degenerate_points=[list(p.q) for p in degenerate],
        certification=figures,
        reasons=reasons,
        seconds=seconds,
    )


# -- the cache ---------------------------------------------------------------------------


def _code_sha256() -> str:
    """Hash of the code a verdict depends on (the analysis and the reference)."""
    here = Path(__file__).resolve().parent
    paths = [*sorted((here / "critical").glob("*.py")), here / "validity.py"]
    # Located, not imported: a cache hit must not pay for importing SymPy.
    spec = importlib.util.find_spec("nfgen.derive.reference")
    if spec is not None and spec.origin:
        paths.append(Path(spec.origin))
    h = hashlib.sha256()
    for p in paths:
        h.update(p.name.encode() + b"\0" + p.read_bytes())
    return h.hexdigest()


def world_key(world: World) -> str:
    """Hash of what V depends on: every number of the world, not its name or file."""
    doc = dataclasses.asdict(world)
    for k in ("name", "source", "source_sha256"):
        doc.pop(k, None)
    # beta_scale moves no critical point and changes no kind (V_c^kappa is an increasing
    # function of V^kappa: tests/test_beta_scale_invariance.py): one verdict for every c.
    doc["gains"].pop("beta_scale", None)
    # The shape kinds are class variables, not fields (#11): an ellipse and a circle, or
    # two workspaces, must not share a key.
    doc["kinds"] = [world.workspace.kind, *(o.kind for o in world.obstacles)]
    blob = json.dumps({"format": FORMAT, "world": doc, "code": _code_sha256()}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:32]


def cache_dir() -> Path:
    root = os.environ.get("NFGEN_CACHE") or os.path.join(Path.home(), ".cache", "nfgen")
    return Path(root) / "validity"


def _load(key: str) -> Verdict | None:
    if os.environ.get("NFGEN_NO_CACHE") == "1":
        return None
    try:
        doc = json.loads((cache_dir() / f"{key}.json").read_text())
        names = {f.name for f in dataclasses.fields(Verdict)}
        if not isinstance(doc, dict) or set(doc) - names:
            return None
        return dataclasses.replace(Verdict(**doc), cached=True)
    except (OSError, ValueError, TypeError):
        return None


def _store(key: str, verdict: Verdict) -> None:
    if os.environ.get("NFGEN_NO_CACHE") == "1":
        return
    from nfgen.fsio import write_file_atomically

    doc = verdict.manifest_json() | {"seconds": verdict.seconds}
    try:
        cache_dir().mkdir(parents=True, exist_ok=True)
        # Key order kept: the manifest must not depend on whether the verdict was cached.
        write_file_atomically(cache_dir() / f"{key}.json", json.dumps(doc))
    except OSError:
        pass  # a read-only cache: check every time


def remember(world: World, verdict: Verdict) -> None:
    """Cache a verdict computed elsewhere (e.g. by ``nfgen critical-points``)."""
    _store(world_key(world), verdict)


def check_validity(world: World, progress: ProgressFn | None = None) -> Verdict:
    """The certified verdict for ``world`` (from the cache when it has been checked).

    Parameters
    ----------
    world
        The world.
    progress
        ``progress(done, total, label)`` (nfgen.progress), called now and then while the
        certification runs (not on a cache hit).
    """
    key = world_key(world)
    cached = _load(key)
    if cached is not None:
        return cached
    from nfgen.analysis.critical import analyse_critical_points

    t = time.perf_counter()
    analysis = analyse_critical_points(world, regions=False, progress=progress, reference=False)
    verdict = verdict_of(world, analysis, seconds=time.perf_counter() - t)
    _store(key, verdict)
    return verdict
