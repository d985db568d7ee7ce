# SPDX-License-Identifier: Apache-2.0
"""The tick's compiled kernels (numba, ``cache=True``), loaded before the first tick.

numba compiles a kernel on its first call, or loads it from its cache on disk: 5-10 ms a
kernel when cached, seconds when not (the first run after an install or a change of the
code). :func:`load_kernels` does that for every kernel the tick calls, with the argument
types it calls them with, so the controller pays it at construction and its first tick is as
fast as the others. A kernel called with other types still works (numba compiles that
version then); a test runs the tick on both robots and checks that it never has to.

The argument types are written in a short code: ``f``, ``i``, ``b`` a float64, int64 or
boolean scalar; ``f1C`` a C-contiguous float64 vector, ``f2C`` / ``f3C`` a C-order matrix or
3-array, ``f2F`` a Fortran-order matrix (Pinocchio's), ``b1C`` / ``i1C`` a boolean or int64
vector; ``x*n`` the same type n times.
"""

from __future__ import annotations

import importlib
import time

from numba.core import types

__all__ = ["KERNELS", "kernel_signature", "load_kernels"]

KERNELS: tuple[tuple[str, str, str], ...] = (  # (module, kernel, argument types)
    ("wbc.control.estimator_kernels", "all_finite", "f1C*8"),
    ("wbc.control.estimator_kernels", "tilt_filter_step", "f1C*4 f2C f1C*2 f f1C f*6 b"),
    ("wbc.control.estimator_kernels", "leg_odometry",
     "f2C f1C f2F f1C f2C*2 f1C b1C*2 f2C f f2C f1C*2"),
    ("wbc.control.estimator_kernels", "finish_estimate", "f2C f1C*4 f2F f*2 f1C*6"),
    ("wbc.control.dynamics", "_corner_points_into", "f2C f3C f2C i1C f2C"),
    ("wbc.control.split", "plan_split", "f1C*7 f2C b1C f1C*9"),
    ("wbc.control.qp.blocks", "acceleration_bounds_into", "f1C*5 f*2 f1C*2"),
    ("wbc.control.qp.reduced", "reduced_size", "i b1C"),
    ("wbc.control.qp.reduced", "reduce_qp",
     "f2C f1C f2C b1C f3C f2C f3C f2C f3C f1C f2C f1C*2 f2C f1C f2C f1C*6 f2C f1C f2C f1C*4 "
     "f2C f1C"),
    ("wbc.control.qp.reduced", "expand_solution",
     "f1C f2C f1C f2C b1C f2C f1C f2C f1C f2C f1C f2C f1C*4 i f f1C f2C f1C*3"),
)

_SCALARS = {"f": types.float64, "i": types.int64, "b": types.boolean}


def _type(code: str):
    if code in _SCALARS:
        return _SCALARS[code]
    dtype, ndim, layout = _SCALARS[code[0]], int(code[1]), code[2]
    return types.Array(dtype, ndim, layout)


def kernel_signature(codes: str) -> tuple:
    """The numba argument types of a code string such as ``"f1C*3 f2F b"``."""
    out = []
    for item in codes.split():
        code, _, count = item.partition("*")
        out += [_type(code)] * int(count or 1)
    return tuple(out)


def kernel(module: str, name: str):
    """The numba dispatcher ``module.name``."""
    return getattr(importlib.import_module(module), name)


_LOADED: float | None = None  # the seconds the first load took, once done


def load_kernels() -> float:
    """Compile or load from the cache every kernel of :data:`KERNELS` (once per process);
    the seconds it took (0 after the first call)."""
    global _LOADED
    if _LOADED is not None:
        return 0.0
    start = time.perf_counter()
    for module, name, codes in KERNELS:
        kernel(module, name).compile(kernel_signature(codes))
    _LOADED = time.perf_counter() - start
    return _LOADED
