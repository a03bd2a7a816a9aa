"""The simulator: the unicycle (1) closed around the generated C controller, via ctypes.

The whole run happens in C (``runtime/c/nf_sim.c``), which calls the robot's controller
through ``controller_step_packed`` (the same step with the vectorised obstacle loop;
tests/test_controller_packed.py); Python only allocates the log arrays and summarises them.
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from importlib import resources
from pathlib import Path

import numpy as np

from nfgen.derive.codegen.c.render import CNames
from nfgen.errors import ArgumentError
from nfgen.runtime.bindings import fill_params, generated_sources, struct_type
from nfgen.runtime.build import FLOAT_FLAGS, build_shared, load
from nfgen.world import World

RUNTIME_SOURCES = ("nf_controller.c", "nf_controller.h", "nf_sim.c", "nf_sim.h", "nf_strict_fp.h")
ALGORITHMS = {"new": 0, "reference": 1}
LOG_DOUBLE = (
    "t",
    "x",
    "y",
    "theta",
    "v",
    "omega",
    "omega_r_raw",
    "omega_l_raw",
    "omega_r",
    "omega_l",
    "V",
    "grad_norm",
    "clearance",
)
LOG_INT = ("saddle_active", "saturated", "error")


def runtime_sources() -> dict[str, str]:
    root = resources.files("nfgen.runtime").joinpath("c")
    return {name: root.joinpath(name).read_text() for name in RUNTIME_SOURCES}


class _SimConfig(ctypes.Structure):
    _fields_ = [
        ("control_period", ctypes.c_double),
        ("substeps", ctypes.c_int),
        ("n_control_steps", ctypes.c_long),
        ("noise_sigma", ctypes.c_double),
        ("seed", ctypes.c_ulonglong),
        ("quantum", ctypes.c_double),
    ]


class _SimLog(ctypes.Structure):
    _fields_ = [(n, ctypes.POINTER(ctypes.c_double)) for n in LOG_DOUBLE] + [
        (n, ctypes.POINTER(ctypes.c_int)) for n in LOG_INT
    ]


@dataclass(frozen=True)
class SimOptions:
    algorithm: str = "new"
    saddle_detection: bool = True
    eps_s: float | None = None  # None: the world's
    wheel_scaling: bool = True
    rate: float = 100.0  # controller rate [Hz]
    substeps: int = 10  # RK4 steps per control period
    duration: float = 40.0  # [s]
    noise_sigma: float = 0.0
    seed: int = 0
    quantum: float = 0.0


@dataclass
class SimResult:
    options: SimOptions
    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    log: dict[str, np.ndarray] = field(repr=False)
    code: int = 0

    def time_to_stay_below(self, tol: float) -> float | None:
        """First time after which ||q - goal|| stays below tol until the end (None: never)."""
        err = np.sqrt(
            (self.log["x"] - self.goal[0]) ** 2
            + (self.log["y"] - self.goal[1]) ** 2
            + (self.log["theta"] - self.goal[2]) ** 2
        )
        above = np.nonzero(err >= tol)[0]
        if above.size == 0:
            return float(self.log["t"][0])
        if above[-1] == err.size - 1:
            return None
        return float(self.log["t"][above[-1] + 1])

    def summary(self) -> dict:
        dt = 1.0 / self.options.rate
        t_conv = self.time_to_stay_below(0.01)
        errors = self.log["error"]
        return {
            "converged": t_conv is not None,
            "t_converge": t_conv,
            "t_converge_05": self.time_to_stay_below(0.05),
            "saturated_fraction": float(np.mean(self.log["saturated"])),
            "saddle_active_time": float(np.sum(self.log["saddle_active"]) * dt),
            "saddle_activations": int(np.sum(np.diff(self.log["saddle_active"], prepend=0) == 1)),
            "min_clearance": float(np.min(self.log["clearance"])),
            "final_pose": [float(self.log[k][-1]) for k in ("x", "y", "theta")],
            "controller_errors": int(np.count_nonzero(errors)),
            "finite": bool(all(np.all(np.isfinite(self.log[k])) for k in LOG_DOUBLE)),
        }


@dataclass
class Simulator:
    """Compiled controller + plant for one world and precision."""

    world: World
    precision: str = "double"
    #: A directory written by ``nfgen generate`` (None: the world's cached bundle).
    bundle: Path | None = None

    @cached_property
    def names(self) -> CNames:
        return CNames(self.world.name, self.precision)

    @cached_property
    def real(self) -> type:
        return ctypes.c_float if self.precision == "float" else ctypes.c_double

    @cached_property
    def lib(self) -> ctypes.CDLL:
        sources = generated_sources(self.world, self.precision, self.bundle) | runtime_sources()
        header = self.names.stem + ".h"
        flags = ["-O2", f'-DNF_WORLD_HEADER="{header}"']
        if self.precision == "float":
            flags += list(FLOAT_FLAGS)
        return load(build_shared(sources, flags=tuple(flags), tag=self.names.stem + "_sim"))

    @cached_property
    def Params(self) -> type:
        from nfgen.derive.codegen import layout

        return struct_type(
            layout.param_fields(self.world),
            layout.capacity(layout.n_circles(self.world)),
            self.real,
            "Params",
        )

    @cached_property
    def Config(self) -> type:
        return type(
            "Config",
            (ctypes.Structure,),
            {
                "_fields_": [
                    ("algorithm", ctypes.c_int),
                    ("saddle_detection", ctypes.c_int),
                    ("wheel_scaling", ctypes.c_int),
                    ("eps_s", self.real),
                ]
            },
        )

    def params(self) -> ctypes.Structure:
        p = self.Params()
        fill_params(p, self.world)
        return p

    @cached_property
    def State(self) -> type:
        r = self.real
        return type(
            "State",
            (ctypes.Structure,),
            {
                "_fields_": [
                    ("escaping", ctypes.c_int),
                    ("t_start", r),
                    ("t_end", r),
                    ("b1", r),
                    ("a1", r),
                    ("dir", r * 2),
                    ("have_dir", ctypes.c_int),
                    ("steps", ctypes.c_ulong),
                    ("escape_steps", ctypes.c_ulong),
                    ("last_error", ctypes.c_int),
                ]
            },
        )

    @cached_property
    def Out(self) -> type:
        r = self.real
        names = (
            "v",
            "omega",
            "omega_r",
            "omega_l",
            "v_raw",
            "omega_raw",
            "omega_r_raw",
            "omega_l_raw",
            "scale",
        )
        fields = [(n, r) for n in names] + [
            ("saturated", ctypes.c_int),
            ("saddle_active", ctypes.c_int),
        ]
        fields += [(n, r) for n in ("V", "grad_norm", "min_eig")] + [("error", ctypes.c_int)]
        return type("Out", (ctypes.Structure,), {"_fields_": fields})

    def controller(
        self, opts: SimOptions = SimOptions(), params: ctypes.Structure | None = None
    ) -> Controller:
        return Controller(self, self.config(opts), params or self.params())

    def config(self, opts: SimOptions) -> ctypes.Structure:
        if opts.algorithm not in ALGORITHMS:
            raise ArgumentError(
                "SimOptions.algorithm",
                f"unknown algorithm {opts.algorithm!r}",
                f"use one of {', '.join(ALGORITHMS)}",
            )
        return self.Config(
            ALGORITHMS[opts.algorithm],
            int(opts.saddle_detection),
            int(opts.wheel_scaling),
            opts.eps_s or 0.0,
        )

    def run(
        self, start, opts: SimOptions = SimOptions(), params: ctypes.Structure | None = None
    ) -> SimResult:
        check_options(opts)
        steps = round(opts.duration * opts.rate)
        cfg = _SimConfig(
            1.0 / opts.rate, opts.substeps, steps, opts.noise_sigma, opts.seed, opts.quantum
        )
        arrays = {n: np.zeros(steps + 1) for n in LOG_DOUBLE}
        arrays |= {n: np.zeros(steps + 1, dtype=np.intc) for n in LOG_INT}
        rec = _SimLog(
            **{
                n: a.ctypes.data_as(
                    ctypes.POINTER(ctypes.c_double if a.dtype == np.float64 else ctypes.c_int)
                )
                for n, a in arrays.items()
            }
        )
        fn = getattr(self.lib, self.names.prefix + "simulate")
        fn.restype = ctypes.c_int
        start_arr = (ctypes.c_double * 3)(*start)
        code = fn(
            ctypes.byref(params or self.params()),
            ctypes.byref(self.config(opts)),
            ctypes.byref(cfg),
            start_arr,
            ctypes.byref(rec),
        )
        return SimResult(opts, tuple(float(v) for v in start), self.world.goal, arrays, code)


class Controller:
    """One controller instance (state + configuration) for step-by-step use from Python."""

    def __init__(self, sim: Simulator, config: ctypes.Structure, params: ctypes.Structure) -> None:
        self.sim, self.config, self.params = sim, config, params
        self.state = sim.State()
        lib, prefix = sim.lib, sim.names.prefix
        self._step = getattr(lib, prefix + "controller_step")
        self._step.restype = ctypes.c_int
        getattr(lib, prefix + "controller_init")(ctypes.byref(self.state))

    def step(self, pose, t: float) -> dict:
        out = self.sim.Out()
        q = (self.sim.real * 3)(*pose)
        code = self._step(
            ctypes.byref(self.state),
            ctypes.byref(self.params),
            ctypes.byref(self.config),
            q,
            self.sim.real(t),
            ctypes.byref(out),
        )
        res = {name: getattr(out, name) for name, _ in out._fields_}
        res["code"] = code
        return res


def check_options(opts: SimOptions) -> None:
    """Raise :class:`~nfgen.errors.ArgumentError` naming the first field out of range."""
    checks = [
        ("rate", opts.rate > 0 and math.isfinite(opts.rate), "give a positive rate in Hz"),
        (
            "duration",
            opts.duration > 0 and opts.duration * opts.rate <= 5e7,
            "give a positive duration (at most 5e7 control steps)",
        ),
        (
            "noise_sigma",
            opts.noise_sigma >= 0 and math.isfinite(opts.noise_sigma),
            "give sigma >= 0",
        ),
        ("quantum", opts.quantum >= 0 and math.isfinite(opts.quantum), "give a step >= 0"),
        (
            "eps_s",
            opts.eps_s is None or opts.eps_s > 0,
            "give a positive eps_s, or turn saddle detection off",
        ),
        ("substeps", opts.substeps >= 1, "give at least 1"),
        ("seed", 0 <= opts.seed < 2**64, "give a seed in 0 .. 2^64 - 1"),
    ]
    for name, ok, fix in checks:
        if not ok:
            value = getattr(opts, name)
            raise ArgumentError(f"SimOptions.{name}", f"{name} = {value!r} is out of range", fix)


@lru_cache(maxsize=8)
def simulator(world: World, precision: str = "double", bundle: Path | None = None) -> Simulator:
    """The (per-process cached) simulator of ``world``, compiled from ``bundle`` (a directory
    written by ``nfgen generate``) or from the world's cached bundle."""
    return Simulator(world, precision, None if bundle is None else Path(bundle))
