"""Start poses for sweeps: a regular grid or uniform random poses in the free space."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from nfgen.errors import ArgumentError
from nfgen.world import World

MAX_POSES = 1_000_000
"""Most start poses in one sweep (about three hours of one core at 40 s, 100 Hz)."""

_RANDOM_BATCH = 4096  # candidates drawn at a time: N random poses are a prefix of N + 1


# -- start poses ----------------------------------------------------------------------------


def grid_bounds(world: World) -> tuple[float, float, float, float]:
    """The rectangle the grid tiles, (x_min, width, y_min, height): the workspace's
    bounding box (a circle's bounding square; a box room's exact axis-aligned box,
    nfgen.world.shapes.workspace_half_extent). As centre - half and 2 half, so that a
    circle's grid is the same to the bit as before box rooms had their own."""
    from nfgen.world.shapes import workspace_half_extent

    (cx, cy), (hx, hy) = world.workspace.center, workspace_half_extent(world.workspace)
    return cx - hx, 2.0 * hx, cy - hy, 2.0 * hy


def grid_axes(
    world: World, nx: int, ny: int, nth: int = 1
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The axes of an ``nx`` x ``ny`` x ``nth`` grid of start poses.

    Positions are the centres of the ``nx`` x ``ny`` equal cells that tile the
    workspace's bounding box (:func:`grid_bounds`); headings are ``nth`` values spaced
    ``2 pi / nth`` apart in [-pi, pi) that include theta = 0 (one heading: theta = 0; two:
    -pi and 0; four: -pi, -pi/2, 0, pi/2).

    Parameters
    ----------
    world : World
        The world whose workspace is covered.
    nx, ny : int
        Number of cells along x and y (at least 1).
    nth : int, optional
        Number of headings (at least 1), default 1.

    Returns
    -------
    xs, ys, headings : numpy.ndarray
        Cell centres along x (``nx``), along y (``ny``), and the headings (``nth``,
        ascending).
    """
    for value, place in ((nx, "nx"), (ny, "ny"), (nth, "nth")):
        if int(value) != value or value < 1:
            raise ArgumentError(
                place, f"{place} = {value} is not a positive integer", "give e.g. 40"
            )
    x0, wx, y0, wy = grid_bounds(world)
    xs = x0 + (np.arange(nx) + 0.5) * (wx / nx)
    ys = y0 + (np.arange(ny) + 0.5) * (wy / ny)
    headings = np.sort(np.mod(2.0 * np.pi * np.arange(nth) / nth + np.pi, 2.0 * np.pi) - np.pi)
    return xs, ys, headings


def grid_starts(world: World, nx: int, ny: int, nth: int = 1) -> np.ndarray:
    """Start poses on a regular grid over the workspace, kept where they are in the free space.

    Parameters
    ----------
    world : World
        The world.
    nx, ny, nth : int
        Grid size, see :func:`grid_axes`.

    Returns
    -------
    numpy.ndarray
        ``(n, 3)`` poses ``[x, y, theta]``, ordered by y, then x, then heading; only those
        for which :func:`nfgen.world.free_space_violation` finds nothing.
    """
    from nfgen.world import clear_of_boundaries, free_space_violation

    if nx * ny * nth > MAX_POSES * 4:  # the free space holds at most ~pi/4 of the square
        raise ArgumentError(
            "nx, ny, nth",
            f"{nx}x{ny}x{nth} is more than {MAX_POSES * 4:g} grid points",
            "give a coarser grid",
        )
    xs, ys, headings = grid_axes(world, nx, ny, nth)
    free = [(x, y) for y in ys for x in xs if free_space_violation(world, (x, y, 0.0)) is None]
    if free:  # and not on a boundary: the starts nfgen simulate accepts
        keep = clear_of_boundaries(world, *np.array(free).T)
        free = [p for p, k in zip(free, keep, strict=True) if k]
    poses = [(x, y, th) for x, y in free for th in headings]
    return np.array(poses, dtype=float).reshape(-1, 3)


def random_starts(world: World, n: int, seed: int = 0) -> np.ndarray:
    """``n`` start poses uniform in the free space, heading uniform in [-pi, pi).

    Candidates are drawn uniformly in the workspace's bounding square with
    ``numpy.random.default_rng(seed)`` and rejected outside the free space, so the poses are
    reproducible from ``seed``, and the first ``n`` poses of a seed are the same whatever
    the total number asked for.

    Parameters
    ----------
    world : World
        The world.
    n : int
        Number of poses (0 to :data:`MAX_POSES`).
    seed : int, optional
        Seed of the random generator, default 0.

    Returns
    -------
    numpy.ndarray
        ``(n, 3)`` poses ``[x, y, theta]``.
    """
    from nfgen.world import clear_of_boundaries, free_space_violation

    if not 0 <= n <= MAX_POSES:
        raise ArgumentError("n", f"{n} poses is not in 0..{MAX_POSES}", "give a smaller n")
    if not 0 <= seed < 2**64:
        raise ArgumentError("seed", f"seed {seed} is negative or too large", "give 0 .. 2^64 - 1")
    rng = np.random.default_rng(seed)
    (cx, cy), r = world.workspace.center, world.workspace.radius
    low, high = [cx - r, cy - r, -np.pi], [cx + r, cy + r, np.pi]
    out: list[np.ndarray] = []
    have, drawn = 0, 0
    while have < n:
        cand = rng.uniform(low, high, size=(_RANDOM_BATCH, 3))
        drawn += _RANDOM_BATCH
        keep = cand[[free_space_violation(world, c) is None for c in cand]]
        keep = keep[clear_of_boundaries(world, keep[:, 0], keep[:, 1])] if len(keep) else keep
        out.append(keep[: n - have])
        have += len(out[-1])
        if have == 0 and drawn >= 100 * _RANDOM_BATCH:
            raise ArgumentError(
                "world", "no random pose lands in the free space", "check the world's geometry"
            )
    return np.concatenate(out) if out else np.zeros((0, 3))


def check_starts(world: World, starts: Sequence[Sequence[float]] | np.ndarray) -> list:
    from nfgen.world import clear_of_boundaries, clearance_violation, free_space_violation

    arr = np.asarray(starts, dtype=float)
    if arr.size == 0:
        return []
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ArgumentError(
            "starts", f"shape {arr.shape} is not (n, 3)", "give poses [x, y, theta]"
        )
    if len(arr) > MAX_POSES:
        raise ArgumentError("starts", f"{len(arr)} poses, more than {MAX_POSES}", "split the sweep")
    if not np.all(np.isfinite(arr)):
        raise ArgumentError("starts", "a pose contains NaN or Inf", "give finite poses")
    out = [(float(x), float(y), float(th)) for x, y, th in arr]
    for pose in out:
        why = free_space_violation(world, pose)
        if why:
            raise ArgumentError(
                "starts", f"start pose {list(pose)} is {why}", "start in the free space"
            )
    clear = clear_of_boundaries(world, arr[:, 0], arr[:, 1])
    if not clear.all():
        pose = out[int(np.argmin(clear))]
        why = clearance_violation(world, pose)
        raise ArgumentError(
            "starts", f"start pose {list(pose)} is {why}", "start in the free space"
        )
    return out
