"""docs/experiments.md, "Wheel reversals in the final approach": at the robot's 100 Hz the
new algorithm's wheel command jumps by more than 10 rad/s within one control period
during experiment 1's final approach; the reference algorithm and a 1 kHz loop do not.
Held here so that the figures stay true (a change of the controller or of the scaling
that removes or worsens them shows up)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from nfgen.api import load_world, simulate
from nfgen.world import default_world

EXP1 = (-2.0, -0.48, 1.5)
YARD = Path(__file__).parent / "data" / "yard.toml"


def _jumps(log: dict) -> np.ndarray:
    d = np.maximum(np.abs(np.diff(log["omega_r"])), np.abs(np.diff(log["omega_l"])))
    return d


def test_experiment_1_reverses_the_wheels_at_100_hz_only_with_the_new_algorithm() -> None:
    log = simulate(None, EXP1).log
    d = _jumps(log)
    big = np.flatnonzero(d > 10.0)
    assert 6 <= big.size <= 10, big.size  # 8 in the doc (a step or two: compiler, libm)
    assert 17.0 < d.max() <= 24.0  # never more than a full reversal of the 12 rad/s limit
    dist = np.hypot(log["x"][big + 1], log["y"][big + 1])
    assert dist.max() < 0.3 and dist.min() > 0.01  # the final approach, not at the goal
    # v changes sign across most such steps (7 of the 8 in the doc)
    v = np.asarray(log["v"])
    assert np.sum(np.sign(v[big]) != np.sign(v[big + 1])) >= big.size - 2
    assert _jumps(simulate(None, EXP1, algorithm="reference").log).max() < 2.0
    assert _jumps(simulate(None, EXP1, rate=1000).log).max() < 10.0


@pytest.mark.parametrize("start", [(-3.5, 3.0, 0.0)])
def test_the_yard_world_reverses_them_for_seconds(start) -> None:
    """Their count and kind, not their duration: that depends on rounding (docs: a
    6e-18 m difference at step 487 of this run turned 8 s of them into 1.2 s)."""
    log = simulate(load_world(YARD), start).log
    big = np.flatnonzero(_jumps(log) > 10.0)
    assert big.size >= 50, big.size  # 71 in the doc
    v = np.asarray(log["v"])
    assert np.sum(np.sign(v[big]) != np.sign(v[big + 1])) >= 0.9 * big.size  # 68 of 71


FLAT_LAB = Path(__file__).parent / "data" / "flat_lab.toml"


def test_in_a_flat_region_the_new_algorithm_chatters_in_place_at_100_hz() -> None:
    """docs/experiments.md, "Chattering in place": from (3, 1.5, 3) in the flat lab the
    robot ends at (2.19, 0.99) with v changing sign at every period of the last 12 s and
    the wheels saturated, |grad V| ~ 1.4e-3 (the gain gamma ~ 360 there); a 1 kHz loop
    converges from the same start."""
    world = load_world(FLAT_LAB)
    log = simulate(world, (3.0, 1.5, 3.0), duration=60.0).log
    last = slice(int(0.8 * len(log["t"])), None)
    v = np.asarray(log["v"])[last]
    assert np.mean(np.sign(v[1:]) != np.sign(v[:-1])) > 0.95  # 1.00 in the doc
    assert np.median(np.abs(v)) > 0.2  # m/s, held for 10 ms each way
    x, y = np.asarray(log["x"])[last], np.asarray(log["y"])[last]
    assert np.ptp(x) < 0.01 and np.ptp(y) < 0.01 and abs(x[-1] - 2.19) < 0.02
    assert 5e-4 < log["grad_norm"][-1] < 5e-3
    fast = simulate(world, (3.0, 1.5, 3.0), duration=60.0, rate=1000)
    assert fast.summary()["converged"]


def test_simulate_says_when_a_run_ends_chattering_in_place() -> None:
    """experiments.summary.chattering: the flat lab's run above, in text and JSON
    (`chattering`); not for the 1 kHz run, not for the paper's experiment 1 (its wheel
    reversals are in the approach, and it converges)."""
    import json

    from conftest import run_cli

    from nfgen.experiments.summary import chattering

    world = load_world(FLAT_LAB)
    c = chattering(world, simulate(world, (3.0, 1.5, 3.0), duration=60.0))
    assert c is not None and c["sign_change_share"] > 0.95 and c["travel"] < 0.005, c
    assert c["rate"] == 100.0 and 5e-4 < c["grad_norm"] < 5e-3
    assert chattering(world, simulate(world, (3.0, 1.5, 3.0), duration=60.0, rate=1000)) is None
    assert chattering(default_world(), simulate(None, EXP1)) is None
    args = ("simulate", str(FLAT_LAB), "--start", "3,1.5,3", "--duration", "60")
    proc = run_cli(*args)
    assert proc.returncode == 0, proc.stderr
    assert "WARNING: the robot ends chattering in place" in proc.stdout
    assert "compare --rate 1000" in proc.stdout
    doc = json.loads(run_cli(*args, "--json").stdout)
    assert doc["chattering"]["sign_change_share"] == c["sign_change_share"]
