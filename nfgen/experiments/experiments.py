"""The paper's five experiments (Sec. 6.2-6.3), as the paper describes them.

1. new algorithm from [-2, -0.48, 1.5];  2. the reference algorithm (eq. 31) from there;
3. from the saddle point near [-1.73, 0, 0] with detection, eps_s = 0.01;  4. the same with
eps_s = 0.05;  5. from the saddle with detection off. In simulation the saddle is an exact
equilibrium: without a perturbation the robot stays there forever. The real robot left it
because of measurement noise, so experiment 5 adds Gaussian pose noise (EXP5_NOISE).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from nfgen.analysis.runs import saturation_intervals
from nfgen.errors import ArgumentError
from nfgen.runtime.sim import SimOptions, SimResult, simulator
from nfgen.world import World, start_violation

PAPER_START = (-2.0, -0.48, 1.5)
#: [m, rad] measurement noise of experiment 5 (docs/experiments.md discusses the choice).
EXP5_NOISE = 1e-5
DURATION = 40.0


@dataclass(frozen=True)
class Experiment:
    number: int
    title: str
    options: SimOptions
    start: str  # "paper" or "saddle"
    paper: dict  # the paper's figures
    duration: float = DURATION


EXPERIMENTS = {
    1: Experiment(
        1,
        "new algorithm, eqs. (7)-(10)",
        SimOptions(algorithm="new"),
        "paper",
        {"t_converge": 15.0, "saturated_until": 12.5, "figure": "Fig. 2"},
    ),
    2: Experiment(
        2,
        "reference algorithm, eq. (31)",
        SimOptions(algorithm="reference"),
        "paper",
        {"t_converge": 30.0, "figure": "Fig. 3", "note": "control saturated a few times, briefly"},
    ),
    3: Experiment(
        3,
        "from the saddle, detection eps_s = 0.01",
        SimOptions(eps_s=0.01),
        "saddle",
        {"t_converge": 17.0, "saddle_active_time": 0.5, "figure": "Fig. 4"},
    ),
    4: Experiment(
        4,
        "from the saddle, detection eps_s = 0.05",
        SimOptions(eps_s=0.05),
        "saddle",
        {
            "t_converge": 19.0,
            "saddle_activations_first_4s": 4,
            "figure": "Fig. 5",
            "note": "about 2 s slower than experiment 3",
        },
    ),
    5: Experiment(
        5,
        "from the saddle, detection off",
        SimOptions(saddle_detection=False, noise_sigma=EXP5_NOISE, seed=1),
        "saddle",
        {"leaves_saddle_after": 16.0, "theta_oscillation": 0.25, "figure": "Fig. 6"},
        60.0,
    ),
}


def saddle_start(world: World) -> tuple[float, float, float]:
    """The saddle nearest [-1.73, 0] (the paper's start for experiments 3-5)."""
    from nfgen.analysis.critical import find_critical_points

    saddles = [c.q for c in find_critical_points(world) if c.kind == "saddle"]
    if not saddles:
        raise ArgumentError(
            "world",
            f"world {world.name} has no saddle point, where experiments 3-5 start",
            "run experiments 1 and 2, or add an obstacle",
        )
    best = min(saddles, key=lambda q: (q[0] + 1.73) ** 2 + q[1] ** 2)
    return (float(best[0]), float(best[1]), float(world.goal[2]))


def experiment_start(
    world: World, number: int, start: Sequence[float] | None = None
) -> tuple[float, float, float]:
    """Where experiment ``number`` starts: ``start`` or the paper's pose for 1 and 2 (the
    paper's pose must then lie in this world's free space), the saddle for 3-5."""
    if EXPERIMENTS[number].start == "saddle":
        return saddle_start(world)
    q = PAPER_START if start is None else tuple(float(v) for v in start)
    why = start_violation(world, q)
    if why:
        whose = "the paper's start" if start is None else "the start"
        raise ArgumentError(
            "start",
            f"experiment {number} starts at {whose} {list(q)}, which in world {world.name} "
            f"is {why}",
            "give a start pose in this world's free space",
        )
    return q  # type: ignore[return-value]


def run_experiment(
    world: World, number: int, precision: str = "double", start: Sequence[float] | None = None
) -> tuple[SimResult, dict]:
    """Experiment ``number`` in ``world``; ``start`` replaces the paper's start pose of
    experiments 1 and 2 (:func:`experiment_start`)."""
    exp = EXPERIMENTS[number]
    start = experiment_start(world, number, start)
    opts = SimOptions(**{**exp.options.__dict__, "duration": exp.duration})
    res = simulator(world, precision).run(start, opts)
    ours = res.summary()
    import numpy as np

    log = res.log
    dist = np.hypot(log["x"] - start[0], log["y"] - start[1])
    away = np.nonzero(dist > 0.1)[0]
    ours["leaves_saddle_after"] = (
        float(log["t"][away[0]]) if exp.start == "saddle" and away.size else None
    )
    # The end of the last saturated control period, as nfgen verify reads Sec. 6.2.
    sat = saturation_intervals(res)
    ours["saturated_until"] = sat[-1][1] if sat else None
    act = np.diff(log["saddle_active"][log["t"] <= 4.0], prepend=0)
    ours["saddle_activations_first_4s"] = int(np.sum(act == 1))
    ours["theta_oscillation"] = float(np.abs(log["theta"][log["t"] <= 10.0] - start[2]).max())
    ours["start"] = list(start)
    return res, ours
