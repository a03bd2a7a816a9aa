"""ctypes bindings of the generated C API, built from the same layout as the header."""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from nfgen.derive.codegen import layout
from nfgen.derive.codegen.c.render import CNames
from nfgen.runtime.build import FLOAT_FLAGS, build_shared, load
from nfgen.runtime.bundles import bundle_for
from nfgen.world import World


def struct_type(fields: tuple[layout.Field, ...], capacity: int, real: type, name: str) -> type:
    """A ctypes.Structure mirroring a generated C struct."""
    members = []
    for fld in fields:
        ctype = real
        for dim in reversed(fld.shape):
            ctype = ctype * (capacity if dim == "N" else int(dim))
        members.append((fld.name, ctype))
    return type(name, (ctypes.Structure,), {"_fields_": members})


def fill_params(params: ctypes.Structure, world: World) -> None:
    for name, value in layout.param_values(world).items():
        field = getattr(params, name)
        if isinstance(value, list):
            flat = np.asarray(value, dtype=float).ravel()
            target = np.ctypeslib.as_array(field).reshape(-1)
            target[: flat.size] = flat
        else:
            setattr(params, name, value)


def generated_sources(world: World, precision: str, bundle: Path | None = None) -> dict[str, str]:
    """The world's generated C source and header of ``precision``, from the bundle in
    ``bundle`` or the world's cached bundle (both checked against their manifest): what
    the simulator and the bindings compile."""
    return bundle_for(world, bundle).c_sources(precision)


@dataclass
class NfLibrary:
    """The generated evaluation function of one world and precision, loaded via ctypes.

    ``bundle`` is a directory written by ``nfgen generate`` whose C is compiled (checked
    against its manifest); None: the world's bundle in the cache (generated if missing).
    ``extra_flags`` come last on the compiler's command line (e.g. ``-fmath-errno``: the
    boxes' Newton roots where nfgen's builds take square roots, runtime/build.math_flags).
    """

    world: World
    precision: str = "double"
    extra_sources: tuple[tuple[str, str], ...] = ()
    bundle: Path | None = None
    extra_flags: tuple[str, ...] = ()

    @cached_property
    def names(self) -> CNames:
        return CNames(self.world.name, self.precision)

    @cached_property
    def real(self) -> type:
        return ctypes.c_float if self.precision == "float" else ctypes.c_double

    @cached_property
    def sources(self) -> dict[str, str]:
        return generated_sources(self.world, self.precision, self.bundle) | dict(self.extra_sources)

    @cached_property
    def lib(self) -> ctypes.CDLL:
        # Extra sources name the world through NF_WORLD_HEADER, as the C runtime does.
        flags = ("-O2", f'-DNF_WORLD_HEADER="{self.names.stem}.h"')
        if self.precision == "float":
            flags += FLOAT_FLAGS
        flags += self.extra_flags
        return load(build_shared(self.sources, flags=flags, tag=self.names.stem))

    @cached_property
    def Params(self) -> type:
        cap = layout.capacity(layout.n_circles(self.world))
        return struct_type(layout.param_fields(self.world), cap, self.real, "Params")

    @cached_property
    def EvalOut(self) -> type:
        return struct_type(layout.OUT_FIELDS, 1, self.real, "EvalOut")

    def params(self) -> ctypes.Structure:
        p = self.Params()
        fill_params(p, self.world)
        return p

    @cached_property
    def _eval(self):
        fn = getattr(self.lib, self.names.prefix + "eval")
        fn.argtypes = [
            ctypes.POINTER(self.Params),
            ctypes.POINTER(self.real),
            ctypes.POINTER(self.EvalOut),
        ]
        fn.restype = ctypes.c_int
        return fn

    @cached_property
    def default_params(self) -> ctypes.Structure:
        return self.params()

    def evaluate(self, pose, params: ctypes.Structure | None = None) -> tuple[int, dict]:
        """Return code and outputs (V, grad, hess 3x3, grad_norm, u_new, u_ref) at ``pose``."""
        p = params if params is not None else self.default_params
        q = (self.real * 3)(*pose)
        out = self.EvalOut()
        code = self._eval(ctypes.byref(p), q, ctypes.byref(out))
        return code, {
            "V": float(out.V),
            "grad": [float(v) for v in out.grad],
            "hess": np.array(out.hess, dtype=float).reshape(3, 3).tolist(),
            "grad_norm": float(out.grad_norm),
            "u_new": [float(v) for v in out.u_new],
            "u_ref": [float(v) for v in out.u_ref],
        }
