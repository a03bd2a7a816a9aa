"""The headline figures of docs/experiments.md, computed by the simulator (generated C
controller, RK4 plant, 100 Hz) and held here so that a change that moves them fails CI.

Tolerance: 0.05 s on times (5 control periods: compiler and libm differences move a
threshold crossing by a step or two; a change of the controller or the plant moves more),
0.02 s on the escape's active time (it runs whole 1 s periods). Against the paper the
figures are compared within 15 % where docs/experiments.md says they agree.
"""

from __future__ import annotations

import numpy as np
import pytest

from nfgen.experiments.experiments import EXPERIMENTS, run_experiment, saddle_start
from nfgen.runtime.sim import SimOptions, simulator

T = 0.05  # [s]


@pytest.fixture(scope="module")
def ours(paper_world) -> dict:
    return {n: run_experiment(paper_world, n)[1] for n in EXPERIMENTS}


def test_experiment_1_new_algorithm(ours) -> None:
    e = ours[1]
    assert e["t_converge"] == pytest.approx(13.69, abs=T)
    assert e["saturated_until"] == pytest.approx(13.63, abs=T)
    assert e["t_converge"] == pytest.approx(15.0, rel=0.15)  # paper: 15 s


def test_experiment_1_saturation_ends_where_verify_says(paper_world, ours) -> None:
    """nfgen experiment and nfgen verify report the same end of the saturation (the end
    of the last saturated control period; they once differed by one step)."""
    from nfgen.analysis.sec6_behaviour import check_saturation

    verdict = next(v for v in check_saturation(paper_world) if v.key == "sec62_saturation")
    assert verdict.extra["intervals"][-1][1] == ours[1]["saturated_until"]


def test_experiment_2_reference_algorithm(ours) -> None:
    e = ours[2]
    assert e["t_converge"] == pytest.approx(29.54, abs=T)
    assert e["t_converge"] == pytest.approx(30.0, rel=0.15)  # paper: 30 s
    assert ours[2]["t_converge"] / ours[1]["t_converge"] == pytest.approx(2.16, abs=0.01)


def test_experiment_3_saddle_eps_s_001(ours) -> None:
    e = ours[3]
    assert e["t_converge"] == pytest.approx(16.80, abs=T)  # or 16.91: docs/experiments.md
    assert e["saddle_active_time"] == pytest.approx(2.0, abs=0.02)  # paper: 0.5 s
    assert e["saddle_activations"] == 1
    assert e["t_converge"] == pytest.approx(17.0, rel=0.15)  # paper: 17 s


def test_experiment_4_saddle_eps_s_005(ours) -> None:
    e = ours[4]
    assert e["t_converge"] == pytest.approx(18.86, abs=T)
    assert e["saddle_active_time"] == pytest.approx(6.0, abs=0.02)
    assert e["saddle_activations_first_4s"] == 1  # paper: 4
    assert e["t_converge"] - ours[3]["t_converge"] == pytest.approx(2.0, abs=0.1)  # "2 s more"


def test_experiment_4_with_noise_still_one_activation(paper_world) -> None:
    """Experiment 4 with experiment 5's pose noise (sigma = 1e-5, and 1e-4), seeds 1-3: still
    one activation in the first 4 s. Noise does not explain the paper's four: our escape
    runs whole periods until the robot is out of the region, so it does not fall back in."""
    sim = simulator(paper_world)
    start = saddle_start(paper_world)
    for sigma in (1e-5, 1e-4):
        for seed in (1, 2, 3):
            res = sim.run(
                start, SimOptions(eps_s=0.05, noise_sigma=sigma, seed=seed, duration=40.0)
            )
            log = res.log
            act = np.diff(log["saddle_active"][log["t"] <= 4.0], prepend=0)
            assert int(np.sum(act == 1)) == 1
            assert res.summary()["saddle_active_time"] == pytest.approx(6.0, abs=0.02)
    t = sim.run(start, SimOptions(eps_s=0.05, noise_sigma=1e-5, seed=1, duration=40.0))
    assert t.time_to_stay_below(0.01) == pytest.approx(18.86, abs=T)


def test_experiment_5_detection_off_with_noise(ours) -> None:
    e = ours[5]
    assert e["leaves_saddle_after"] == pytest.approx(6.56, abs=T)  # paper: 16 s
    assert e["t_converge"] == pytest.approx(20.27, abs=T)
    assert e["saddle_active_time"] == 0.0


def test_experiment_5_needs_the_noise(paper_world) -> None:
    """Without noise the saddle is an exact equilibrium: the robot stays for 60 s."""
    res = simulator(paper_world).run(
        saddle_start(paper_world), SimOptions(saddle_detection=False, duration=60.0)
    )
    assert res.time_to_stay_below(0.01) is None
    assert np.hypot(res.log["x"] - res.start[0], res.log["y"] - res.start[1]).max() < 1e-6
