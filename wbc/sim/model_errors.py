# SPDX-License-Identifier: Apache-2.0
"""Errors between the simulated robot and the controller's model of it.

The controller keeps its nominal model; :class:`ModelErrors` changes the simulated one (body
masses and centres of mass, friction, actuator torque limits) and the path between them
(six-axis sensor bias, control latency). A Monte Carlo campaign (``wbc campaign --vary``)
draws one per run; a scenario sets them in its ``[sim]`` table (:data:`SIM_KEYS`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import mujoco
import numpy as np

from wbc.errors import ConfigError

__all__ = ["SIM_KEYS", "ModelErrors", "apply_model_errors"]


@dataclass(frozen=True)
class ModelErrors:
    """What differs in the simulated robot (all zero or one: the nominal robot).

    Attributes:
        mass_error: largest relative error of each body's mass (and rotational inertia),
            each body drawn uniformly in ``[1 - e, 1 + e]`` times its nominal (0.1: +-10 %).
        com_offset_m: largest offset of each body's centre of mass along each of its axes,
            drawn uniformly in ``[-d, d]`` (m).
        seed: the draw of the per-body errors.
        friction: sliding friction coefficient of every contact (0: the model's own).
        ft_force_bias_n, ft_torque_bias_nm: constant offsets added to both six-axis sensors'
            force (N) and torque (Nm) readings, sensor frame.
        latency_ticks: control ticks between a measurement and the torque computed from it
            reaching the motors (0: the next physics step).
        torque_limit_scale: the motors' torque limits times this (0.8: 20 % weaker than the
            controller believes).
    """

    mass_error: float = 0.0
    com_offset_m: float = 0.0
    seed: int = 0
    friction: float = 0.0
    ft_force_bias_n: tuple[float, float, float] = (0.0, 0.0, 0.0)
    ft_torque_bias_nm: tuple[float, float, float] = (0.0, 0.0, 0.0)
    latency_ticks: int = 0
    torque_limit_scale: float = 1.0

    def __post_init__(self):
        checks = {
            "mass_error": lambda x: 0.0 <= x < 1.0,
            "com_offset_m": lambda x: 0.0 <= x <= 0.2,
            "torque_limit_scale": lambda x: 0.0 < x <= 10.0,
        }
        for name, ok in checks.items():
            value = getattr(self, name)
            if not (_is_number(value) and ok(float(value))):
                raise ConfigError(f"ModelErrors.{name}={value!r} is out of range")
            object.__setattr__(self, name, float(value))
        if not (_is_number(self.friction) and self.friction >= 0.0):
            raise ConfigError(f"ModelErrors.friction={self.friction!r}: expected >= 0")
        object.__setattr__(self, "friction", float(self.friction))
        for name in ("ft_force_bias_n", "ft_torque_bias_nm"):
            value = tuple(getattr(self, name))
            if len(value) != 3 or not all(_is_number(x) for x in value):
                raise ConfigError(f"ModelErrors.{name}={value!r}: expected 3 finite numbers")
            object.__setattr__(self, name, tuple(float(x) for x in value))
        for name in ("seed", "latency_ticks"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ConfigError(f"ModelErrors.{name}={value!r}: expected an integer >= 0")

    @property
    def changes_model(self) -> bool:
        """Whether the MuJoCo model itself differs (masses, CoMs, friction, limits)."""
        return bool(self.mass_error or self.com_offset_m or self.friction
                    or self.torque_limit_scale != 1.0)


SIM_KEYS = {f"model_{f.name}" if f.name == "seed" else f.name: f.name
            for f in fields(ModelErrors)}
"""``[sim]`` table key -> :class:`ModelErrors` field (the seed is ``model_seed``)."""


def apply_model_errors(model: mujoco.MjModel, errors: ModelErrors) -> None:
    """Change ``model`` in place as ``errors`` says (masses, CoMs, friction, torque limits),
    and recompute MuJoCo's derived constants."""
    rng = np.random.default_rng(errors.seed)
    bodies = np.arange(1, model.nbody)  # not the world
    if errors.mass_error:
        scale = rng.uniform(1.0 - errors.mass_error, 1.0 + errors.mass_error, bodies.size)
        model.body_mass[bodies] *= scale
        model.body_inertia[bodies] *= scale[:, None]
    if errors.com_offset_m:
        offsets = rng.uniform(-errors.com_offset_m, errors.com_offset_m, (bodies.size, 3))
        model.body_ipos[bodies] += offsets
    if errors.friction:
        model.geom_friction[:, 0] = errors.friction
    if errors.torque_limit_scale != 1.0:
        s = errors.torque_limit_scale
        model.jnt_actfrcrange[:] *= s
        model.actuator_forcerange[:] *= s
        limited = model.actuator_ctrllimited.astype(bool)
        model.actuator_ctrlrange[limited] *= s
    data = mujoco.MjData(model)
    mujoco.mj_setConst(model, data)


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
