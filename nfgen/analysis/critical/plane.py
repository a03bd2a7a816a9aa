"""Areas of the free space's shapes (the detection regions' fractions, issue #11)."""

from __future__ import annotations

import math

import numpy as np

from nfgen.world.model import Box, BoxWorkspace, Ellipse, Obstacle, Polynomial, Workspace


def _superellipse_area(a: float, b: float, p: int) -> float:
    """Area of |u/a|^(2p) + |v/b|^(2p) <= 1: 4 a b Gamma(1 + 1/(2p))^2 / Gamma(1 + 1/p)."""
    return 4.0 * a * b * math.gamma(1.0 + 0.5 / p) ** 2 / math.gamma(1.0 + 1.0 / p)


def shape_area(shape, grid: int = 600) -> float:
    """Area of an inflated obstacle or of the workspace [m^2] (a polynomial's by counting
    a lattice over its bounding disc: for the report's fractions only)."""
    if isinstance(shape, Obstacle):
        return math.pi * shape.rho**2
    if isinstance(shape, Workspace):
        return math.pi * shape.radius**2
    if isinstance(shape, Ellipse | Box | BoxWorkspace):
        return _superellipse_area(*shape.axes, shape.exponent)
    if isinstance(shape, Polynomial):
        from nfgen.world.shapes import obstacle_beta

        r = shape.bound if shape.bound > 0 else 1.0
        t = np.linspace(-r, r, grid)
        gx, gy = np.meshgrid(shape.center[0] + t, shape.center[1] + t)
        inside = obstacle_beta(shape, gx, gy) < 0
        return float(inside.sum()) * (t[1] - t[0]) ** 2
    raise TypeError(f"not a shape: {shape!r}")
