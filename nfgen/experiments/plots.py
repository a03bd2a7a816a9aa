"""Plots in the manner of the paper's Figs. 2-6 (matplotlib, headless).

Each run gives one figure of five panels: (a) the (x, y) path over the obstacles (dark:
the obstacle, light: its margin band, together the inflated obstacle of eq. (2)), labelled
V contours and the saddle detection regions {||grad V|| < eps_s, H(V) indefinite}; (b) x,
y, theta against time; (c) v, omega; (d) wheel speeds before and (e) after the scaling of
eqs. (28)-(30), with the saddle procedure's activity where it ran. Panel (a) shows every
obstacle (and the whole workspace where it is not much larger). Wheel-speed axes are
linear; rare peaks far beyond the wheel limit are left off scale and their size is
written in the panel. Written as PNG and SVG.
"""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from nfgen.fsio import write_file_atomically
from nfgen.runtime.bindings import NfLibrary
from nfgen.runtime.sim import SimResult
from nfgen.world import World
from nfgen.world.shapes import workspace_beta

#: V levels drawn and labelled in panel (a).
V_LEVELS = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)
#: Wheel-speed panels (linear axes) reach at least this multiple of the wheel limit, and
#: at least the WHEEL_PERCENTILE of |speed|: rarer peaks beyond that are off scale.
WHEEL_SCALE_LIMIT = 4.0
WHEEL_PERCENTILE = 98.0
OBSTACLE, MARGIN, DETECTION = "0.25", "0.6", "tab:orange"  # as draw_world draws them


def field_grid(world: World, extent: tuple[float, float, float, float], n: int = 160):
    """V and ||grad V|| at theta = goal theta on an n x n grid (NaN outside the free space).

    ||grad V|| is NaN where H(V) has no negative eigenvalue, so that its sublevel set is
    the saddle detection region of Sec. 5.1 (the goal's neighbourhood is not one).
    """
    lib = NfLibrary(world, "double")
    params = lib.params()
    xs = np.linspace(extent[0], extent[1], n)
    ys = np.linspace(extent[2], extent[3], n)
    v = np.full((n, n), np.nan)
    g = np.full((n, n), np.nan)
    for j, yy in enumerate(ys):
        for i, xx in enumerate(xs):
            code, out = lib.evaluate((xx, yy, world.goal[2]), params)
            if code == 0:
                v[j, i] = out["V"]
                if np.linalg.eigvalsh(np.array(out["hess"]))[0] < 0:
                    g[j, i] = out["grad_norm"]
    return xs, ys, v, g


def draw_world(ax, world: World, zorder: float | None = None) -> None:
    """Obstacles (dark) with their safety margins (light), the workspace rim, the goal (+).

    Every shape is drawn as it is (#11): the inflated boundary (margin included) light, the
    obstacle itself dark; a polynomial by its zero contour (it has no margin)."""
    from matplotlib.patches import Polygon

    from nfgen.analysis.boundary import bare, polylines

    z = {} if zorder is None else {"zorder": zorder}
    zt = {} if zorder is None else {"zorder": zorder + 1}
    for o in world.obstacles:
        if o.kind == "circle":
            ax.add_patch(plt.Circle(o.center, o.rho, color=MARGIN, alpha=0.8, lw=0, **z))
            ax.add_patch(plt.Circle(o.center, o.radius, color=OBSTACLE, lw=0, **z))
            continue
        margin = getattr(o, "margin", 0.0)
        for line in polylines(o):
            color, alpha = (MARGIN, 0.8) if margin > 0 else (OBSTACLE, 1.0)
            ax.add_patch(Polygon(line, closed=True, color=color, alpha=alpha, lw=0, **z))
        if margin > 0:
            for line in polylines(bare(o)):
                ax.add_patch(Polygon(line, closed=True, color=OBSTACLE, lw=0, **z))
    ws = world.workspace
    if ws.kind == "circle":
        ax.add_patch(plt.Circle(ws.center, ws.radius, fill=False, color="k", lw=1, **z))
    else:
        for line in polylines(ws):
            ax.add_patch(Polygon(line, closed=True, fill=False, color="k", lw=1, **z))
    ax.plot(world.goal[0], world.goal[1], "w+", ms=10, mew=2, **zt)
    ax.plot(world.goal[0], world.goal[1], "k+", ms=8, mew=1, **zt)


def save_figure(fig, out_dir: Path, stem: str, dpi: int) -> list[Path]:
    """Write ``stem.png`` and ``stem.svg`` into ``out_dir`` atomically (nfgen.fsio); close
    the figure; return the paths."""
    paths = []
    for ext in ("png", "svg"):
        buf = io.BytesIO()
        fig.savefig(buf, format=ext, dpi=dpi)
        path = Path(out_dir) / f"{stem}.{ext}"
        write_file_atomically(path, buf.getvalue())
        paths.append(path)
    plt.close(fig)
    return paths


def view_extent(world: World, x: np.ndarray, y: np.ndarray) -> tuple[float, float, float, float]:
    """A square (xmin, xmax, ymin, ymax) holding every inflated obstacle, the path and the
    goal; the whole workspace if that is at most 1.6 times wider."""
    from nfgen.analysis.boundary import extent_points

    corners = [pt for o in world.obstacles for pt in extent_points(o)]
    xs = [*x, world.goal[0]] + [pt[0] for pt in corners]
    ys = [*y, world.goal[1]] + [pt[1] for pt in corners]
    pad = 0.15 * max(max(xs) - min(xs), max(ys) - min(ys), 0.5)
    lo_x, hi_x, lo_y, hi_y = min(xs) - pad, max(xs) + pad, min(ys) - pad, max(ys) + pad
    span = max(hi_x - lo_x, hi_y - lo_y)
    ws = world.workspace
    if 2 * ws.radius <= 1.6 * span:
        r = 1.03 * ws.radius
        return (ws.center[0] - r, ws.center[0] + r, ws.center[1] - r, ws.center[1] + r)
    cx, cy = (lo_x + hi_x) / 2, (lo_y + hi_y) / 2
    return (cx - span / 2, cx + span / 2, cy - span / 2, cy + span / 2)


def _panel_path(ax, world: World, log: dict, eps_s: float | None) -> None:
    extent = view_extent(world, log["x"], log["y"])
    xs, ys, v, g = field_grid(world, extent)
    cs = ax.contour(xs, ys, v, levels=V_LEVELS, colors="0.6", linewidths=0.6)
    ax.clabel(cs, fmt="%.1f", fontsize=6, inline_spacing=2)
    # V and the region are functions of the heading too: this is the goal's slice
    slice_ = f"at theta = goal's {world.goal[2]:g} rad"
    handles = [Line2D([], [], color="0.6", lw=0.6, label=f"V contours {slice_}")]
    if eps_s is not None and np.any(g < eps_s):
        ax.contourf(xs, ys, g, levels=[0, eps_s], colors=[DETECTION], alpha=0.5)
        ax.contour(xs, ys, g, levels=[eps_s], colors=[DETECTION], linewidths=0.8)
        handles.append(
            Patch(color=DETECTION, alpha=0.5, label=f"detection, ||grad V|| < {eps_s:g}, {slice_}")
        )
    draw_world(ax, world)
    ws = world.workspace
    handles += [Patch(color=OBSTACLE, label="obstacle"), Patch(color=MARGIN, label="margin band")]
    corners = [(px, py) for px in extent[:2] for py in extent[2:]]
    if any(workspace_beta(ws, px, py) < 0 for px, py in corners):
        handles.append(Line2D([], [], color="k", lw=1, label="workspace edge"))
    ax.plot(log["x"], log["y"], "b-", lw=1.2)
    ax.plot(log["x"][0], log["y"][0], "o", color="tab:green", ms=6, mec="k", mew=0.5)
    handles += [
        Line2D([], [], color="b", lw=1.2, label="path"),
        Line2D([], [], ls="", marker="o", color="tab:green", mec="k", label="start"),
        Line2D([], [], ls="", marker="+", color="k", ms=8, mew=1, label="goal"),
    ]
    active = log["saddle_active"].astype(bool)
    if active.any():
        ax.plot(log["x"][active], log["y"][active], "r.", ms=2)
        handles.append(Line2D([], [], ls="", marker=".", color="r", label="saddle procedure"))
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("(a) path in the (x, y) plane")
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)


def _wheel_panel(ax, t, right, left, limit: float, title: str) -> None:
    ax.plot(t, right, label="omega_r")
    ax.plot(t, left, "--", label="omega_l")
    for sign in (-1, 1):
        ax.axhline(sign * limit, color="0.4", lw=0.7, ls=":")
    both = np.abs(np.concatenate([right, left]))
    peak = float(max(both.max(), limit))
    bound = max(WHEEL_SCALE_LIMIT * limit, 1.1 * float(np.percentile(both, WHEEL_PERCENTILE)))
    if peak > bound:  # a linear axis that the rare huge peaks would flatten: clip them
        ax.set_ylim(-1.05 * bound, 1.05 * bound)
        ax.text(
            0.99,
            0.03,
            f"off scale: peaks up to {peak:.3g} rad/s",
            transform=ax.transAxes,
            ha="right",
            fontsize=7,
            color="0.3",
        )
    ax.set_title(title)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("wheel speed [rad/s]")
    ax.grid(alpha=0.3)


def run_figure(
    world: World, result: SimResult, title: str, eps_s: float | None, out_dir: Path, stem: str
) -> list[Path]:
    """Write ``stem.png`` and ``stem.svg``; return their paths. ``eps_s``: the detection
    threshold the run used, None if detection was off."""
    return save_figure(build_figure(world, result, title, eps_s), out_dir, stem, dpi=110)


def build_figure(world: World, result: SimResult, title: str, eps_s: float | None):
    """The five-panel matplotlib Figure of one run (see the module docstring)."""
    log = result.log
    t = log["t"]
    limit = world.robot.wheel_speed_max
    fig = plt.figure(figsize=(13, 9.5), layout="constrained")
    grid = fig.add_gridspec(3, 2, width_ratios=(1.25, 1))
    _panel_path(fig.add_subplot(grid[:2, 0]), world, log, eps_s)

    ax = fig.add_subplot(grid[0, 1])
    for key, label in (("x", "x [m]"), ("y", "y [m]"), ("theta", "theta [rad]")):
        ax.plot(t, log[key], label=label)
    ax.set_title("(b) position and orientation")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("[m], [rad]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)

    ax = fig.add_subplot(grid[1, 1])
    ax.plot(t, log["v"], label="v [m/s]")
    ax.plot(t, log["omega"], "--", label="omega [rad/s]")
    ax.set_title("(c) platform controls (after scaling)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("[m/s], [rad/s]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)

    ax = fig.add_subplot(grid[2, 0])
    _wheel_panel(
        ax, t, log["omega_r_raw"], log["omega_l_raw"], limit, "(d) wheel speeds before scaling"
    )
    ax.legend(fontsize=8, loc="upper right")

    ax = fig.add_subplot(grid[2, 1])
    ran = bool(np.any(log["saddle_active"]))
    _wheel_panel(
        ax,
        t,
        log["omega_r"],
        log["omega_l"],
        limit,
        "(e) wheel speeds after scaling" + (", saddle procedure" if ran else ""),
    )
    if ran:  # the activity axis only where the procedure ran
        ax2 = ax.twinx()
        ax2.fill_between(t, 0, log["saddle_active"], color="tab:red", alpha=0.2, step="post")
        ax2.set_ylim(0, 4)
        ax2.set_yticks([0, 1])
        ax2.set_ylabel("saddle procedure active")
    ax.legend(fontsize=8, loc="upper right")

    fig.suptitle(title)
    return fig
