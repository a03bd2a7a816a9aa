"""``nfgen bench``'s closed-loop comparison builds and runs both loops (benchmarks/
sim_compare.py): the simulator's C around nfgen's controller and around CasADi's function
behind the same API (the shim must offer what runtime/c calls, e.g. the packed step)."""

from __future__ import annotations

from nfgen.benchmarks.sim_compare import time_simulations
from nfgen.world import default_world


def test_both_closed_loops_build_and_run() -> None:
    t = time_simulations(default_world(), seconds=0.2, rate=100.0, repeats=1)
    assert t["nfgen_ms"] > 0.0 and t["casadi_ms"] > 0.0
