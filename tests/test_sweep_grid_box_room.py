"""The sweep grid tiles the workspace's bounding box: a box room's exact axis-aligned box
(issue #11), not the square around its corner circle. A rotated 8 m x 5 m room on a
12 x 8 grid kept 40 starts before, 67 with the box (tests/data/workshop.toml)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from nfgen.experiments.starts import grid_axes, grid_starts
from nfgen.world import default_world, free_space_violation, parse_world
from nfgen.world.model import BoxWorkspace
from nfgen.world.shapes import workspace_beta, workspace_half_extent


def _sampled_half_extent(ws: BoxWorkspace) -> tuple[float, float]:
    """Largest |x - cx|, |y - cy| over 2e5 boundary points of the room, in its own
    frame's parametrisation u = sgn(cos t)|cos t|^(1/p), v = sgn(sin t)|sin t|^(1/p)."""
    t = np.linspace(0.0, 2.0 * np.pi, 200_001)
    p = ws.exponent
    u = np.sign(np.cos(t)) * np.abs(np.cos(t)) ** (1.0 / p)
    v = np.sign(np.sin(t)) * np.abs(np.sin(t)) ** (1.0 / p)
    (a, b), (c, s) = ws.half_size, ws.rotation
    dx, dy = a * u, b * v
    return float(np.abs(c * dx - s * dy).max()), float(np.abs(s * dx + c * dy).max())


@pytest.mark.parametrize("p", [1, 2, 3, 4, 8])
@pytest.mark.parametrize("angle", [0.0, 0.2, -0.9, math.pi / 4, 2.0])
def test_half_extent_is_the_support_function(p, angle):
    ws = BoxWorkspace((1.0, -0.5), (4.0, 2.5), p, angle)
    hx, hy = workspace_half_extent(ws)
    sx, sy = _sampled_half_extent(ws)
    # Samples lie inside the box and approach its edges (the maximum is attained).
    assert sx <= hx * (1 + 1e-12) and sy <= hy * (1 + 1e-12)
    assert sx == pytest.approx(hx, rel=1e-6) and sy == pytest.approx(hy, rel=1e-6)


def test_grid_cells_tile_the_box_and_keep_the_circle_grid():
    shop = parse_world(
        (Path(__file__).parent / "data" / "workshop.toml").read_bytes(), source="workshop.toml"
    )
    xs, ys, _ = grid_axes(shop, 12, 8)
    hx, hy = workspace_half_extent(shop.workspace)
    cx, cy = shop.workspace.center
    assert xs[0] - (xs[1] - xs[0]) / 2 == pytest.approx(cx - hx, rel=1e-12)
    assert ys[-1] + (ys[1] - ys[0]) / 2 == pytest.approx(cy + hy, rel=1e-12)
    kept = grid_starts(shop, 12, 8)
    assert np.all(workspace_beta(shop.workspace, kept[:, 0], kept[:, 1]) > 0)
    # The square around the room's corner circle, as the grid was: far fewer starts.
    r = shop.workspace.radius
    sq = [(cx - r + (i + 0.5) * 2 * r / 12, cy - r + (j + 0.5) * 2 * r / 8)
          for j in range(8) for i in range(12)]  # fmt: skip
    on_square = sum(free_space_violation(shop, (x, y, 0.0)) is None for x, y in sq)
    assert len(kept) >= 1.5 * on_square, (len(kept), on_square)
    # A circle world's grid is the one it always was, to the bit.
    w = default_world()
    (cx, cy), r = w.workspace.center, w.workspace.radius
    xs, ys, _ = grid_axes(w, 7, 5)
    assert np.array_equal(xs, cx - r + (np.arange(7) + 0.5) * (2.0 * r / 7))
    assert np.array_equal(ys, cy - r + (np.arange(5) + 0.5) * (2.0 * r / 5))
