"""Evaluation through ``nf_<world>_eval_packed`` (the vectorised obstacle loop) via ctypes,
with the same ``evaluate`` as :class:`nfgen.runtime.bindings.NfLibrary`, for the accuracy
run and the tests (issue #13)."""

from __future__ import annotations

import ctypes
from functools import cached_property

import numpy as np

from nfgen.derive.codegen.c.render import circle_lane_capacity, packed_shape_arrays
from nfgen.runtime.bindings import NfLibrary


class PackedEval:
    """``lib``'s eval_packed of its default parameters (or of ``params`` when given)."""

    def __init__(self, lib: NfLibrary) -> None:
        self.lib = lib

    @cached_property
    def Packed(self) -> type:
        lib = self.lib
        cap = circle_lane_capacity(lib.world, lib.precision)  # OBSTACLE_LANE_CAPACITY
        fields = [("params", lib.Params)] + [(f"obstacle_{k}", lib.real * cap) for k in "xyr"]
        fields += [
            (name, lib.real * n * rows)
            for name, rows, n in packed_shape_arrays(lib.world, lib.precision)
        ]
        return type("Packed", (ctypes.Structure,), {"_fields_": fields})

    @cached_property
    def _fns(self) -> tuple:
        lib, pre = self.lib, self.lib.names.prefix
        pack = getattr(lib.lib, pre + "pack")
        pack.argtypes = [ctypes.POINTER(lib.Params), ctypes.POINTER(self.Packed)]
        pack.restype = None
        ev = getattr(lib.lib, pre + "eval_packed")
        ev.argtypes = [
            ctypes.POINTER(self.Packed),
            ctypes.POINTER(lib.real),
            ctypes.POINTER(lib.EvalOut),
        ]
        ev.restype = ctypes.c_int
        return pack, ev

    def packed(self, params: ctypes.Structure | None = None) -> ctypes.Structure:
        pk = self.Packed()
        p = params if params is not None else self.lib.default_params
        self._fns[0](ctypes.byref(p), ctypes.byref(pk))
        return pk

    @cached_property
    def default_packed(self) -> ctypes.Structure:
        return self.packed()

    def evaluate(self, pose, params: ctypes.Structure | None = None) -> tuple[int, dict]:
        pk = self.default_packed if params is None else self.packed(params)
        q = (self.lib.real * 3)(*pose)
        out = self.lib.EvalOut()
        code = self._fns[1](ctypes.byref(pk), q, ctypes.byref(out))
        return code, {
            "V": float(out.V),
            "grad": [float(v) for v in out.grad],
            "hess": np.array(out.hess, dtype=float).reshape(3, 3).tolist(),
            "grad_norm": float(out.grad_norm),
            "u_new": [float(v) for v in out.u_new],
            "u_ref": [float(v) for v in out.u_ref],
        }
