"""The convergence-time map of a sweep (matplotlib, headless)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from nfgen.experiments.plots import draw_world, save_figure
from nfgen.experiments.starts import grid_axes, grid_bounds
from nfgen.experiments.sweep import TOL, SweepResult


def plot_sweep(
    result: SweepResult,
    out_dir: Path,
    grid: tuple[int, int, int] | None = None,
    stem: str = "sweep",
    title: str | None = None,
) -> list[Path]:
    """Draw the convergence-time map and write ``stem.png`` and ``stem.svg`` atomically.

    The (x, y) plane with the workspace and the obstacles (dark: the obstacle, light: its
    safety margin) and the goal (+); each start is coloured by its convergence time, the
    starts that did not converge within the duration in red. For a grid the cells are
    filled (with several headings: the worst heading of each cell); otherwise each start is
    a dot, the non-converged ones red crosses.

    Parameters
    ----------
    result : SweepResult
        The sweep.
    out_dir : pathlib.Path
        Directory to write into (created if needed).
    grid : tuple of int, optional
        ``(nx, ny, nth)`` if the starts are :func:`grid_starts` of that size.
    stem : str, optional
        File name without extension, default ``"sweep"``.
    title : str, optional
        Figure title; default: world, algorithm, number of starts.

    Returns
    -------
    list of pathlib.Path
        The PNG and the SVG.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    world = result.world
    t = np.array([np.nan if p.t_converge is None else p.t_converge for p in result.poses])
    failed = np.array([not p.converged for p in result.poses], dtype=bool)
    xy = np.array([p.start[:2] for p in result.poses], dtype=float).reshape(-1, 2)
    finite_t = t[np.isfinite(t)]
    vmin, vmax = (0.0, float(finite_t.max())) if finite_t.size else (0.0, 1.0)
    big = result.n > 5000  # rasterise the data layer in the SVG, keep it small

    fig, ax = plt.subplots(figsize=(8, 7), layout="constrained")
    cmap = plt.get_cmap("viridis")
    if grid is not None and result.n:
        nx, ny, nth = grid
        _, _, headings = grid_axes(world, nx, ny, nth)
        (cx, cy), r = world.workspace.center, world.workspace.radius
        x0, wx, y0, wy = grid_bounds(world)
        ix = np.clip(np.round((xy[:, 0] - x0) / (wx / nx) - 0.5).astype(int), 0, nx - 1)
        iy = np.clip(np.round((xy[:, 1] - y0) / (wy / ny) - 0.5).astype(int), 0, ny - 1)
        worst = np.full((ny, nx), -np.inf)
        bad = np.zeros((ny, nx), dtype=bool)
        seen = np.zeros((ny, nx), dtype=bool)
        np.maximum.at(worst, (iy, ix), np.where(failed, -np.inf, np.nan_to_num(t)))
        np.logical_or.at(bad, (iy, ix), failed)
        seen[iy, ix] = True
        good = np.where(seen & ~bad, worst, np.nan)
        xe = np.linspace(x0, x0 + wx, nx + 1)
        ye = np.linspace(y0, y0 + wy, ny + 1)
        mesh = ax.pcolormesh(
            xe, ye, np.ma.masked_invalid(good), cmap=cmap, vmin=vmin, vmax=vmax, rasterized=big
        )
        layers = [mesh]
        if bad.any():
            red = ax.pcolormesh(
                xe,
                ye,
                np.ma.masked_where(~bad, bad.astype(float)),
                cmap=ListedColormap(["tab:red"]),
                vmin=0,
                vmax=1,
                rasterized=big,
            )
            layers.append(red)
        if world.workspace.kind == "circle":
            disc = plt.Circle((cx, cy), r, transform=ax.transData)
        else:  # a box room (#11): clip to its outline
            from matplotlib.patches import Polygon

            from nfgen.analysis.boundary import polylines

            disc = Polygon(polylines(world.workspace)[0], closed=True, transform=ax.transData)
        for layer in layers:  # the cells along the rim stop at the workspace boundary
            layer.set_clip_path(disc)
        what = f"worst of {nth} headings" if nth > 1 else f"theta = {float(headings[0]):g}"
        handles = [Patch(color="tab:red", label=f"not converged in {result.options.duration:g} s")]
        subtitle = f"{nx} x {ny} grid, {what}"
    else:
        size = float(np.clip(20000 / max(result.n, 1), 2, 30))
        ok = ~failed
        mesh = ax.scatter(
            xy[ok, 0], xy[ok, 1], c=t[ok], s=size, cmap=cmap, vmin=vmin, vmax=vmax,
            lw=0, rasterized=big,
        )  # fmt: skip
        ax.scatter(
            xy[failed, 0], xy[failed, 1], s=max(size * 1.5, 12), c="tab:red", marker="x",
            lw=1, zorder=2, rasterized=big,
        )  # fmt: skip
        handles = [
            Line2D([], [], color="tab:red", marker="x", ls="",
                   label=f"not converged in {result.options.duration:g} s"),
        ]  # fmt: skip
        subtitle = f"{result.n} starts, heading uniform in [-pi, pi)"
    draw_world(ax, world, zorder=3)
    (cx, cy), r = world.workspace.center, world.workspace.radius
    pad = 0.03 * r
    ax.set_xlim(cx - r - pad, cx + r + pad)
    ax.set_ylim(cy - r - pad, cy + r + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    cb = fig.colorbar(mesh, ax=ax, shrink=0.85)
    cb.set_label(f"t_converge [s]  (||q - goal|| < {TOL:g} until the end)")
    conv = result.converged_fraction
    frac = "" if conv is None else f", {100 * conv:.4g} % converged"
    if failed.any():
        ax.legend(handles=handles, loc="upper right", fontsize=8)
    ax.set_title(
        title
        or f"{world.name}: convergence time, algorithm {result.options.algorithm}\n{subtitle}{frac}"
    )
    return save_figure(fig, out_dir, stem, dpi=120)
