"""``nfgen sweep``: start poses, parallel runs (local pool and Dask) and the map.

The closed loop (1) with the controller of eq. (22) is deterministic, so a sweep gives
bit-identical outcomes whatever runs it: this process, a pool of processes, a Dask
cluster.
"""

from __future__ import annotations

import json
import math
import os
import stat
from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli

from nfgen.derive.reference import free_space_violation
from nfgen.errors import ArgumentError, UsageError
from nfgen.experiments.starts import grid_axes, grid_starts, random_starts
from nfgen.experiments.sweep import SweepResult, run_sweep
from nfgen.experiments.sweep_plot import plot_sweep
from nfgen.runtime.sim import SimOptions
from nfgen.world import World

SHORT = SimOptions(duration=12.0)  # long enough for the starts near the goal to converge


@pytest.fixture(scope="module")
def starts(paper_world: World) -> np.ndarray:
    return random_starts(paper_world, 120, seed=7)


@pytest.fixture(scope="module")
def local_one(paper_world: World, starts: np.ndarray) -> SweepResult:
    return run_sweep(paper_world, starts, SHORT, workers=1)


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    # processes=True: real worker processes, each loading its own compiled simulator.
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as c:
        yield c


# -- start poses ----------------------------------------------------------------------------


def test_grid_axes_are_cell_centres_and_headings_include_zero(paper_world: World) -> None:
    xs, ys, th = grid_axes(paper_world, 4, 2, 1)
    assert np.allclose(xs, [-3.75, -1.25, 1.25, 3.75]) and np.allclose(ys, [-2.5, 2.5])
    assert th.tolist() == [0.0]
    _, _, th4 = grid_axes(paper_world, 1, 1, 4)
    assert np.allclose(th4, [-math.pi, -math.pi / 2, 0.0, math.pi / 2])
    _, _, th3 = grid_axes(paper_world, 1, 1, 3)
    assert np.allclose(th3, [-2 * math.pi / 3, 0.0, 2 * math.pi / 3])


def test_grid_starts_keep_the_free_space(paper_world: World) -> None:
    poses = grid_starts(paper_world, 20, 20, 3)
    assert poses.shape[1] == 3 and len(poses) % 3 == 0
    assert all(free_space_violation(paper_world, p) is None for p in poses)
    xs, ys, _ = grid_axes(paper_world, 20, 20, 3)
    free = sum(free_space_violation(paper_world, (x, y, 0)) is None for x in xs for y in ys)
    assert len(poses) == 3 * free < 3 * 400  # the corners of the square are dropped


def test_random_starts_reproducible_uniform_and_free(paper_world: World) -> None:
    a = random_starts(paper_world, 3000, seed=1)
    assert np.array_equal(a, random_starts(paper_world, 3000, seed=1))
    assert np.array_equal(a[:10], random_starts(paper_world, 10, seed=1))  # a prefix
    assert not np.array_equal(a[:10], random_starts(paper_world, 10, seed=2))
    assert all(free_space_violation(paper_world, p) is None for p in a)
    assert np.all((a[:, 2] >= -math.pi) & (a[:, 2] < math.pi))
    # uniform in the disc of radius 5: half of the area lies outside radius 5/sqrt(2)
    r = np.hypot(a[:, 0], a[:, 1])
    assert 0.45 < np.mean(r > 5 / math.sqrt(2)) < 0.55
    assert 0.45 < np.mean(a[:, 2] > 0) < 0.55


# -- runs -----------------------------------------------------------------------------------


def test_one_and_two_local_workers_agree_exactly(
    paper_world: World, starts: np.ndarray, local_one: SweepResult
) -> None:
    two = run_sweep(paper_world, starts, SHORT, workers=2)
    assert (local_one.workers, local_one.backend) == (1, "local")
    assert (two.workers, two.backend) == (2, "local")
    assert two.poses == local_one.poses  # bit for bit
    assert [p.start for p in two.poses] == [tuple(s) for s in starts.tolist()]


def test_summary_statistics(local_one: SweepResult) -> None:
    s = local_one.summary()
    t = [p.t_converge for p in local_one.poses if p.converged]
    assert s["n"] == 120 and 0 < s["converged_fraction"] < 1  # some starts are too far
    assert s["converged_fraction"] == len(t) / 120
    assert s["t_converge_max"] == max(t) <= SHORT.duration
    assert s["t_converge_p10"] <= s["t_converge_median"] <= s["t_converge_p90"]
    assert s["t_converge_median"] == pytest.approx(float(np.median(t)))
    assert s["controller_errors"] == 0
    assert all(p.min_clearance > 0 for p in local_one.poses)  # never inside an obstacle
    assert all((p.t_converge is None) == (not p.converged) for p in local_one.poses)


def test_dask_cluster_gives_the_local_result(
    paper_world: World, starts: np.ndarray, local_one: SweepResult, cluster
) -> None:
    from distributed import Client

    with Client(cluster) as client:
        res = run_sweep(paper_world, starts, SHORT, client=client)
    assert (res.backend, res.workers) == ("dask", 2)
    assert res.poses == local_one.poses


def test_bad_input_is_an_argument_error_naming_the_parameter(paper_world: World) -> None:
    """The library names its own parameters, never a CLI flag (the CLI maps them)."""
    with pytest.raises(ArgumentError, match="inside obstacle") as err:
        run_sweep(paper_world, [(0.0, 1.0, 0.0)], SHORT, workers=1)
    assert err.value.place == "starts"
    with pytest.raises(ArgumentError, match=r"^workers: 0 is not") as err:
        run_sweep(paper_world, [(2.0, 2.0, 0.0)], SHORT, workers=0)
    with pytest.raises(ArgumentError, match=r"^SimOptions\.duration: duration = -1\.0") as err:
        run_sweep(paper_world, [(2.0, 2.0, 0.0)], SimOptions(duration=-1.0), workers=1)
    assert not isinstance(err.value, UsageError)


def test_grid_map_with_several_headings(paper_world: World, tmp_path: Path) -> None:
    poses = grid_starts(paper_world, 6, 6, 2)
    res = run_sweep(paper_world, poses, SimOptions(duration=4.0), workers=1)
    paths = plot_sweep(res, tmp_path, grid=(6, 6, 2), stem="grid")
    assert [p.name for p in paths] == ["grid.png", "grid.svg"]
    assert paths[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in paths[1].read_bytes()[:1000]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporaries
    umask = os.umask(0o022)
    os.umask(umask)
    assert all(stat.S_IMODE(p.stat().st_mode) == 0o666 & ~umask for p in paths)


# -- the command ----------------------------------------------------------------------------


def test_cli_json_shape_and_plot(tmp_path: Path) -> None:
    out_dir = tmp_path / "plots"
    proc = run_cli(
        "sweep", "--random", "40", "--seed", "3", "--duration", "8", "--workers", "1",
        "--json", "--plot", str(out_dir),
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert {"n", "converged_fraction", "t_converge_median", "wall_s", "poses_per_s"} <= set(out)
    assert (out["n"], out["workers"], out["backend"]) == (40, 1, "local")
    assert out["starts"] == {"kind": "random", "seed": 3} and out["world"] == "paper"
    assert len(out["poses"]) == 40
    for p in out["poses"]:
        assert {"start", "t_converge", "converged", "min_clearance"} <= set(p)
        assert len(p["start"]) == 3 and (p["t_converge"] is None) == (not p["converged"])
    expected = random_starts_list(40, 3)
    assert [p["start"] for p in out["poses"]] == expected
    assert out["converged_fraction"] == sum(p["converged"] for p in out["poses"]) / 40
    assert sorted(p.name for p in out_dir.iterdir()) == ["sweep.png", "sweep.svg"]
    assert out["plots"] == [str(out_dir / "sweep.png"), str(out_dir / "sweep.svg")]


def random_starts_list(n: int, seed: int) -> list[list[float]]:
    from nfgen.world import default_world

    return random_starts(default_world(), n, seed).tolist()


def test_cli_text_summary_on_a_grid() -> None:
    proc = run_cli("sweep", "--grid", "5,5", "--duration", "3", "--workers", "1")
    assert proc.returncode == 0, proc.stderr
    assert "converged" in proc.stdout and "poses/s on 1 worker (local)" in proc.stdout


def test_cli_on_a_dask_scheduler(local_one: SweepResult, cluster) -> None:
    proc = run_cli(
        "sweep", "--random", "120", "--seed", "7", "--duration", "12",
        "--scheduler", cluster.scheduler_address, "--json",
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert (out["backend"], out["workers"]) == ("dask", 2)
    assert out["poses"] == [p.to_json() for p in local_one.poses]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--grid", "3"), "expected 2 or 3"),
        (("--grid", "4,x"), "not comma-separated integers"),
        (("--grid", "0,4"), "below 1"),
        (("--random", "10", "--workers", "2", "--scheduler", "tcp://127.0.0.1:9"), "--workers"),
    ],
)
def test_cli_bad_input_exits_2(args: tuple[str, ...], message: str) -> None:
    proc = run_cli("sweep", *args)
    assert proc.returncode == 2 and message in proc.stderr
    assert "Traceback" not in proc.stderr


def test_cli_needs_grid_or_random() -> None:
    proc = run_cli("sweep", "--grid", "4,4", "--random", "5")
    assert proc.returncode == 2 and "not allowed with" in proc.stderr


def test_default_workers_run_a_small_sweep_in_this_process(paper_world: World) -> None:
    """A sweep of at most SERIAL_STEPS control steps does not start a process pool by
    default (spawning workers cost more than the runs); an explicit count is kept."""
    from nfgen.experiments.sweep import SERIAL_STEPS

    starts = random_starts(paper_world, 4, seed=5)
    assert 4 * round(SHORT.duration * SHORT.rate) <= SERIAL_STEPS
    assert run_sweep(paper_world, starts, SHORT).workers == 1
    assert run_sweep(paper_world, starts, SHORT, workers=2).workers == 2


def test_json_options_give_the_eps_s_used(paper_world: World) -> None:
    """As nfgen simulate does: the world's eps_s when the options leave it unset, None
    with detection off (a new user saw null beside simulate's 0.01)."""
    starts = random_starts(paper_world, 1, seed=2)
    assert run_sweep(paper_world, starts, SHORT).to_json()["options"]["eps_s"] == 0.01
    off = SimOptions(duration=SHORT.duration, saddle_detection=False)
    assert run_sweep(paper_world, starts, off).to_json()["options"]["eps_s"] is None
