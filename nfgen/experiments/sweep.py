"""Convergence-time sweeps: the closed loop from many start poses, in parallel.

The start poses are a regular grid or uniform random poses in the free space
(:mod:`nfgen.experiments.starts`). :func:`run_sweep` simulates the closed loop
(:mod:`nfgen.runtime.sim`, the whole run in C) from each of them, either in a local pool
of worker processes or on a Dask cluster, and returns a :class:`SweepResult`;
:func:`nfgen.experiments.sweep_plot.plot_sweep` draws the convergence-time map.

Work is sent in chunks of start poses. Every worker process builds (or loads from the
disk cache) its own compiled simulator once, on its first chunk, and keeps it: ctypes
objects cannot be pickled, so what travels is the :class:`~nfgen.world.World` (a frozen
dataclass), the :class:`~nfgen.runtime.sim.SimOptions` and the poses. The simulation is
deterministic, so the result does not depend on the backend or the number of workers.
"""

from __future__ import annotations

import math
import os
import signal
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from nfgen.errors import ArgumentError
from nfgen.experiments.starts import check_starts
from nfgen.progress import ProgressFn, no_progress, report
from nfgen.runtime.sim import ALGORITHMS, SimOptions, check_options, simulator
from nfgen.world import World

if TYPE_CHECKING:
    from distributed import Client

_CHUNK_STEPS = 250_000  # at most this many control steps in one chunk (~0.5 s of work)
#: At most this many control steps in all (starts x duration x rate), a sweep with the
#: default workers runs in this process: a spawned worker imports nfgen for ~0.5-1 s, and
#: one process simulates ~1e6 steps/s (paper world, 2 cores: 100 random starts x 4000
#: steps took 0.36 s with --workers 1, 0.55 s with 2).
SERIAL_STEPS = 1_000_000
TOL = 0.01  # the convergence tolerance of SimResult.summary()["t_converge"]


# -- results --------------------------------------------------------------------------------


@dataclass(frozen=True)
class PoseOutcome:
    """The closed loop from one start pose.

    ``t_converge`` is the first time after which ||q - goal|| < 0.01 until the end of the
    run (None: not converged within the duration); ``min_clearance`` [m] is the C
    simulator's smallest clearance along the run (:attr:`SweepResult.min_clearance_kind`);
    ``code`` is the first non-zero controller error code of the run (0: none).
    """

    start: tuple[float, float, float]
    t_converge: float | None
    converged: bool
    min_clearance: float
    saddle_active_time: float
    code: int = 0

    def to_json(self) -> dict[str, Any]:
        """The outcome as JSON-ready values (non-finite numbers as None)."""
        return {
            "start": list(self.start),
            "t_converge": self.t_converge,
            "converged": self.converged,
            "min_clearance": _finite(self.min_clearance),
            "saddle_active_time": _finite(self.saddle_active_time),
            "code": self.code,
        }


@dataclass(frozen=True)
class SweepResult:
    """The outcomes of a sweep, in the order of the start poses, and how it was run.

    ``wall_s`` is the wall time of :func:`run_sweep` from the first chunk sent (including
    starting the worker processes) to the last result; ``workers`` is the number of
    processes of the local pool, or of worker threads of the Dask cluster; ``backend`` is
    ``"local"`` or ``"dask"``.
    """

    world: World
    options: SimOptions
    precision: str
    poses: tuple[PoseOutcome, ...]
    wall_s: float
    workers: int
    backend: str

    @property
    def n(self) -> int:
        """Number of start poses."""
        return len(self.poses)

    @property
    def converged_fraction(self) -> float | None:
        """Fraction of the poses that converged (None for an empty sweep)."""
        return sum(p.converged for p in self.poses) / self.n if self.n else None

    @property
    def poses_per_s(self) -> float | None:
        """Poses simulated per second of wall time."""
        return self.n / self.wall_s if self.wall_s > 0 else None

    def t_converge_stats(self) -> dict[str, float | None]:
        """Median, 10th and 90th percentile and maximum of t_converge over converged poses.

        Returns
        -------
        dict
            Keys ``t_converge_median``, ``t_converge_p10``, ``t_converge_p90``,
            ``t_converge_max`` [s]; None where no pose converged.
        """
        t = np.array([p.t_converge for p in self.poses if p.t_converge is not None])
        if t.size == 0:
            return dict.fromkeys(
                ("t_converge_median", "t_converge_p10", "t_converge_p90", "t_converge_max")
            )
        p10, med, p90 = np.percentile(t, [10, 50, 90])
        return {
            "t_converge_median": float(med),
            "t_converge_p10": float(p10),
            "t_converge_p90": float(p90),
            "t_converge_max": float(t.max()),
        }

    def summary(self) -> dict[str, Any]:
        """The summary: n, converged fraction, t_converge statistics, wall time, speed, backend.

        Returns
        -------
        dict
            JSON-ready values.
        """
        return {
            "n": self.n,
            "converged_fraction": self.converged_fraction,
            **self.t_converge_stats(),
            "wall_s": self.wall_s,
            "poses_per_s": self.poses_per_s,
            "workers": self.workers,
            "backend": self.backend,
            "controller_errors": sum(p.code != 0 for p in self.poses),
            "min_clearance": min(
                (p.min_clearance for p in self.poses if math.isfinite(p.min_clearance)),
                default=None,
            ),
            "min_clearance_kind": self.min_clearance_kind,
        }

    @property
    def min_clearance_kind(self) -> str:
        """What the poses' ``min_clearance`` is: the C simulator's clearance, exact for
        circles, a lower bound for other shapes (nfgen simulate reports the exact one)."""
        from nfgen.world.shapes import is_circle_world

        if is_circle_world(self.world):
            return "exact"
        return (
            "lower bound: a box or ellipse by the larger of its circumscribed circle's and a "
            "norm bound (exact beside a side's middle), a polynomial by its disc, a box room "
            "by its inscribed ellipse (nfgen simulate gives the exact clearance)"
        )

    def to_json(self) -> dict[str, Any]:
        """The summary at the top level, the options, and the per-pose list under ``poses``."""
        from nfgen.experiments.summary import eps_s_used

        # eps_s as used (the world's unless the options gave one), as nfgen simulate says
        options = asdict(self.options) | {"eps_s": eps_s_used(self.world, self.options)}
        return {
            "world": self.world.name,
            "options": options,
            "precision": self.precision,
            **self.summary(),
            "poses": [p.to_json() for p in self.poses],
        }


def _finite(v: float) -> float | None:
    return v if math.isfinite(v) else None


# -- running --------------------------------------------------------------------------------


def _outcomes(
    world: World, precision: str, options: SimOptions, starts: list[tuple[float, float, float]]
) -> list[PoseOutcome]:
    """Simulate a chunk of start poses with this process's simulator (built on first use)."""
    sim = simulator(world, precision)  # lru_cached: one Simulator per process and world
    params = sim.params()
    out = []
    for start in starts:
        res = sim.run(start, options, params)
        s = res.summary()
        out.append(
            PoseOutcome(
                start=res.start,
                t_converge=s["t_converge"],
                converged=s["converged"],
                min_clearance=s["min_clearance"],
                saddle_active_time=s["saddle_active_time"],
                code=int(res.code),
            )
        )
    return out


def _worker_init(world: World, precision: str) -> None:
    """Pool initializer: leave Ctrl-C to the parent, build or load the simulator now."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _ = simulator(world, precision).lib


def _chunks(
    starts: list[tuple[float, float, float]], workers: int, steps: int
) -> list[list[tuple[float, float, float]]]:
    """Split into about 4 chunks per worker, each at most ``_CHUNK_STEPS`` control steps."""
    size = max(1, min(math.ceil(len(starts) / (4 * workers)), _CHUNK_STEPS // max(steps, 1)))
    return [starts[i : i + size] for i in range(0, len(starts), size)]


def run_sweep(
    world: World,
    starts: Sequence[Sequence[float]] | np.ndarray,
    options: SimOptions | None = None,
    workers: int | None = None,
    client: Client | None = None,
    precision: str = "double",
    progress: ProgressFn | None = None,
) -> SweepResult:
    """Run the closed loop from every start pose, in parallel.

    Parameters
    ----------
    world : World
        The world (its compiled simulator is built or loaded once per worker process).
    starts : array_like
        ``(n, 3)`` start poses ``[x, y, theta]`` in the free space.
    options : SimOptions, optional
        Options of every run (the same for all poses); default ``SimOptions()``.
    workers : int, optional
        Size of the local process pool; default ``os.cpu_count()``, or 1 for a sweep of at
        most :data:`SERIAL_STEPS` control steps in all. With 1 the poses run in this
        process. Not used with ``client``.
    client : distributed.Client, optional
        A Dask client: the chunks run on its cluster instead of a local pool. The workers
        need ``nfgen`` installed (and a C compiler, or the compiled library in their
        ``NFGEN_CACHE``). The client is not closed.
    precision : {"double", "float"}, optional
        Precision of the generated controller, default double.
    progress : callable, optional
        ``progress(done, total, label)`` with the number of poses done (nfgen.progress).

    Returns
    -------
    SweepResult
        One :class:`PoseOutcome` per start pose, in the order of ``starts``.

    Raises
    ------
    nfgen.errors.ArgumentError
        Bad options, poses outside the free space, ``workers`` < 1, a cluster without
        workers.
    """
    options = SimOptions() if options is None else options
    check_options(options)
    if options.algorithm not in ALGORITHMS:
        raise ArgumentError(
            "SimOptions.algorithm",
            f"unknown algorithm {options.algorithm!r}",
            f"use one of {', '.join(ALGORITHMS)}",
        )
    if precision not in ("double", "float"):
        raise ArgumentError("precision", f"unknown precision {precision!r}", "use double or float")
    poses = check_starts(world, starts)
    steps = round(options.duration * options.rate)
    if client is not None:
        outcomes, n_workers, wall = _run_dask(client, world, precision, options, poses, steps)
        backend = "dask"
    else:
        n_workers = (os.cpu_count() or 1) if workers is None else int(workers)
        if workers is None and len(poses) * steps <= SERIAL_STEPS:
            n_workers = 1  # starting worker processes would cost more than the runs
        if n_workers < 1:
            raise ArgumentError("workers", f"{workers} is not a positive number", "give 1 or more")
        outcomes, n_workers, wall = _run_local(
            world, precision, options, poses, steps, n_workers, report(progress)
        )
        backend = "local"
    return SweepResult(world, options, precision, tuple(outcomes), wall, n_workers, backend)


def _run_local(
    world: World,
    precision: str,
    options: SimOptions,
    poses: list,
    steps: int,
    workers: int,
    progress: ProgressFn = no_progress,
) -> tuple[list[PoseOutcome], int, float]:
    # Built (or loaded from the cache) here first, so that the workers do not all compile.
    _ = simulator(world, precision).lib
    chunks = _chunks(poses, workers, steps)
    workers = max(1, min(workers, len(chunks)))
    t0 = time.perf_counter()
    label = f"{len(poses)} poses on {workers} worker(s)"
    progress(0, len(poses), label)
    if workers == 1:
        outcomes = []
        for chunk in chunks:
            outcomes += _outcomes(world, precision, options, chunk)
            progress(len(outcomes), len(poses), label)
        return outcomes, 1, time.perf_counter() - t0
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    # spawn, not fork: the caller may have threads (a Dask client, a GUI), and a forked
    # child of a threaded process can deadlock; the workers import nfgen afresh (~1 s).
    pool = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_worker_init,
        initargs=(world, precision),
    )
    try:
        futures = [pool.submit(_outcomes, world, precision, options, c) for c in chunks]
        outcomes = []
        for f in futures:  # in order: the count lags a little behind the workers
            outcomes += f.result()
            progress(len(outcomes), len(poses), label)
    except BaseException:  # Ctrl-C, SIGTERM (the CLI's KeyboardInterrupt) or a worker error
        # Chunks already handed to a worker cannot be cancelled: end the workers (the pool
        # has no public way to; without this, shutdown waits for a few chunks to finish).
        for proc in list((getattr(pool, "_processes", None) or {}).values()):
            proc.terminate()
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
    return outcomes, workers, time.perf_counter() - t0


def _run_dask(
    client: Client,
    world: World,
    precision: str,
    options: SimOptions,
    poses: list,
    steps: int,
) -> tuple[list[PoseOutcome], int, float]:
    threads = sum(client.nthreads().values())
    if threads == 0:
        try:
            client.wait_for_workers(1, timeout=30)
        except (TimeoutError, OSError):
            raise ArgumentError(
                "client",
                f"the cluster at {client.scheduler.address} has no workers",
                "start workers with: dask worker ADDRESS",
            ) from None
        threads = sum(client.nthreads().values())
    chunks = _chunks(poses, threads, steps)
    t0 = time.perf_counter()
    futures = [client.submit(_outcomes, world, precision, options, c, pure=False) for c in chunks]
    try:
        results = client.gather(futures)
    except BaseException:
        client.cancel(futures)
        raise
    outcomes = [o for chunk in results for o in chunk]
    return outcomes, threads, time.perf_counter() - t0
