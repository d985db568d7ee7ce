# SPDX-License-Identifier: Apache-2.0
"""The divergent component of the linear inverted pendulum in discrete time (paper Eq. 6).

With a ZMP held constant over each step of length ``dt``, ``x'' = w0^2 (x - p)`` has the
divergent component ``q = x + x' / w0`` obeying ``q' = w0 (q - p)``, so that exactly

    q(k+1) = e^{w0 dt} q(k) + (1 - e^{w0 dt}) p(k),

which unrolls into Eq. 6.

These are the paper's reference forms of the divergent-component equations, written out as
printed (one tick, or one axis over many ticks); nothing outside the tests calls them. The
tests check them against an independent integration of the pendulum and use them as the
independent check of the vectorized (x, y) forms the generator runs instead:
:func:`gait.cyclic.dcm_end_of_samples` and :func:`gait.cyclic.cyclic_dcm` (the boundary
condition and the cyclic gait; the generator also writes Eq. 6's ZMP sensitivity inline) and
the closed forms of :mod:`gait.step_search`. The generator's tick-by-tick pendulum step
(cosh/sinh on the state) is the same dynamics, tested on its own against RK4.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["dcm_after_steps", "dcm_step"]


def dcm_step(q: float | np.ndarray, zmp: float | np.ndarray, omega0: float, dt_s: float):
    """One step of the exact discrete DCM dynamics under a constant ZMP (Eq. 6 for k = 1).

    Reference form of Eq. 6, one tick (used by the tests as an independent, tick-by-tick check
    of :func:`gait.cyclic.cyclic_dcm`, the boundary condition and Eq. 34 of the step search).
    """
    a = math.exp(omega0 * dt_s)
    return a * np.asarray(q) + (1.0 - a) * np.asarray(zmp)


def dcm_after_steps(q0: float, zmp: np.ndarray, omega0: float, dt_s: float) -> float:
    """Eq. 6: the divergent component after ``k = len(zmp)`` steps from ``q0``,

    ``q(k) = e^{w0 k dT} q(0) + e^{w0 k dT} (e^{-w0 dT} - 1) sum_{i<k} e^{-w0 i dT} x_zmp(i)``.

    Reference form of Eq. 6, one axis (used by the tests as an independent check of
    :func:`gait.cyclic.dcm_end_of_samples`, the generator's (x, y) form of it).
    """
    zmp = np.asarray(zmp, dtype=float)
    k = zmp.size
    growth = math.exp(omega0 * k * dt_s)
    weights = np.exp(-omega0 * dt_s * np.arange(k))
    return float(growth * q0 + growth * (math.exp(-omega0 * dt_s) - 1.0) * weights @ zmp)
