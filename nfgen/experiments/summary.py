"""What a closed-loop run reports beyond SimResult.summary(): the clearances split by
boundary, the eps_s actually used, and whether a world is the paper's."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from nfgen.runtime.sim import SimOptions, SimResult
from nfgen.world import World, default_world

#: ||q - q_goal|| (x, y in m, theta in rad, one norm) below which the pose must stay until
#: the end of the run for t_converge and t_converge_05 (SimResult.time_to_stay_below).
CONVERGENCE_TOLERANCE = {"t_converge": 0.01, "t_converge_05": 0.05}


def clearances(world: World, x: np.ndarray, y: np.ndarray) -> dict[str, float | None]:
    """Smallest distance [m] along the path to the inflated obstacles (radius + margin;
    shapes: to their inflated boundary, nfgen.analysis.boundary) and to the workspace
    edge; ``min_clearance`` is the smaller of the two (what the C simulator logs as
    ``clearance``). None for obstacle clearance in a world without any."""
    from nfgen.analysis.boundary import obstacle_clearance, workspace_clearance

    workspace = float(np.min(workspace_clearance(world.workspace, x, y)))
    obstacle = (
        min(float(np.min(obstacle_clearance(o, x, y))) for o in world.obstacles)
        if world.obstacles
        else None
    )
    both = [c for c in (obstacle, workspace) if c is not None]
    return {
        "obstacle_clearance": obstacle,
        "workspace_clearance": workspace,
        "min_clearance": min(both),
    }


def eps_s_used(world: World, options: SimOptions) -> float | None:
    """The saddle detection threshold the controller ran with (None: detection off)."""
    if not options.saddle_detection:
        return None
    return options.eps_s if options.eps_s is not None else world.saddle.eps_s


def escape_blocked(world: World, result: SimResult, eps_s: float | None) -> dict | None:
    """Why the robot stands still at the end of a run without an escape, if the clearance
    guard of docs/saddle.md is the reason: it stopped where ||grad V|| < eps_s, no escape
    was running, and the controller's clearance bound there is below the largest reach of
    one period of eq. (27), (a1 + b1) 2 pi / w (the guard compares with the reach of the
    amplitudes it would use, at most this). None otherwise."""
    log = result.log
    if eps_s is None or not len(log["t"]) or log["saddle_active"][-1]:
        return None
    q_end = np.array([log["x"][-1], log["y"][-1], log["theta"][-1]]) - np.asarray(world.goal)
    if float(np.linalg.norm(q_end)) < CONVERGENCE_TOLERANCE["t_converge"]:
        return None  # at the goal, where ||grad V|| < eps_s too
    s = world.saddle
    reach = (abs(s.a1) + abs(s.b1)) * 2.0 * np.pi / s.w
    clearance = float(log["clearance"][-1])
    if float(log["grad_norm"][-1]) < eps_s and clearance < reach:
        return {"clearance": clearance, "reach": float(reach)}
    return None


#: chattering(): the end of a run it looks at [s], the share of its control periods at
#: which v must change sign, and how little the robot may move in it [m].
CHATTER_WINDOW_S = 1.0
CHATTER_SHARE = 0.5
CHATTER_TRAVEL_M = 0.01


def chattering(world: World, result: SimResult) -> dict | None:
    """Whether the run ends chattering in place (docs/experiments.md, "Chattering in
    place"): away from the goal, and over its last CHATTER_WINDOW_S the forward speed v
    changed sign at more than CHATTER_SHARE of the control periods while the robot moved
    less than CHATTER_TRAVEL_M. None otherwise."""
    log = result.log
    t = np.asarray(log["t"])
    if t.size < 3:
        return None
    q_end = np.array([log["x"][-1], log["y"][-1], log["theta"][-1]]) - np.asarray(world.goal)
    if float(np.linalg.norm(q_end)) < CONVERGENCE_TOLERANCE["t_converge"]:
        return None
    end = t >= t[-1] - CHATTER_WINDOW_S
    v = np.asarray(log["v"])[end]
    if v.size < 3:
        return None
    share = float(np.mean(np.sign(v[1:]) != np.sign(v[:-1])))
    x, y = np.asarray(log["x"])[end], np.asarray(log["y"])[end]
    travel = float(np.hypot(np.ptp(x), np.ptp(y)))
    if share <= CHATTER_SHARE or travel >= CHATTER_TRAVEL_M:
        return None
    return {
        "window_s": CHATTER_WINDOW_S,
        "sign_change_share": share,
        "median_speed": float(np.median(np.abs(v))),
        "travel": travel,
        "grad_norm": float(log["grad_norm"][-1]),
        "rate": float(result.options.rate),
    }


def run_summary(world: World, result: SimResult, eps_s: float | None = None) -> dict:
    """SimResult.summary() with the clearances split, the tolerances stated and, with the
    run's eps_s, whether the clearance guard kept an escape from starting at its end, and
    whether the run ends chattering in place."""
    out = result.summary()
    out |= clearances(world, result.log["x"], result.log["y"])
    out["convergence_tolerance"] = dict(CONVERGENCE_TOLERANCE)
    out["escape_blocked"] = escape_blocked(world, result, eps_s)
    out["chattering"] = chattering(world, result)
    return out


def is_paper_world(world: World) -> bool:
    """Same workspace, goal, obstacles, gains, saddle constants and robot as the paper's
    (Sec. 6.2), whatever its name or file: the paper's figures apply to it."""
    paper = default_world()
    mine = replace(world, name=paper.name, source=paper.source, source_sha256=paper.source_sha256)
    return mine == paper
