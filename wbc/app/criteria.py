# SPDX-License-Identifier: Apache-2.0
"""A scenario's success criteria: each has a name, what it measures and a limit.

A scenario's ``[criteria]`` table maps names of :data:`CRITERIA` to limits: a ``min_`` name
passes when the measured value is at least its limit, every other one when it is at most its
limit. :data:`CRITERION_SETTINGS` are not criteria but settings of one (the threshold of
``recover_within_s``). Names are checked when the scenario is loaded (:func:`check_names`),
so a misspelt one is refused before anything is simulated; ``wbc criteria`` lists them.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from wbc.errors import ConfigError

__all__ = ["CRITERIA", "CRITERION_SETTINGS", "JUMPING_PENDULUM_CRITERIA", "Criterion",
           "check_criteria", "check_names", "criteria_for", "did_you_mean", "recovery_time_s"]

Measure = Callable[[dict[str, Any], dict[str, np.ndarray], dict[str, Any]], float]


@dataclass(frozen=True)
class Criterion:
    """What a criterion measures (its unit in :attr:`description`) and how, from the run's
    summary, its log and the scenario's whole criteria table."""

    description: str
    measure: Measure


def recovery_time_s(log: dict[str, np.ndarray], threshold_deg: float, after_s: float) -> float:
    """Time after ``after_s`` from which the inclination stays below ``threshold_deg``
    (s; infinite if it is above at the end, or if the run ended before ``after_s``: a
    recovery not seen is not judged a recovery)."""
    t, incl = log["time_s"], log["inclination_deg"]
    if t.size == 0 or t[-1] < after_s:
        return math.inf
    above = np.flatnonzero((incl >= threshold_deg) & (t >= after_s))
    if above.size == 0:
        return 0.0
    if above[-1] == t.size - 1:
        return math.inf
    return float(t[above[-1] + 1] - after_s)


def _push_end_s(summary: dict[str, Any]) -> float:
    params = summary["params"]
    return float(params.get("push.start_s", 0.0)) + float(params.get("push.duration_s", 0.0))


def _recovery(summary, log, criteria) -> float:
    return recovery_time_s(log, float(criteria.get("recover_below_deg", 0.2)),
                           _push_end_s(summary))


def _dcm_error_after_push(summary, log, criteria) -> float:
    """Largest distance from the cyclic gait at the step ends from ``dcm_settle_steps``
    steps after the one the push began in (m); infinite if the run ended before."""
    settle_steps = int(criteria.get("dcm_settle_steps", 2))
    push_s = float(summary["params"].get("push.start_s", 0.0))
    pushed = int(log["gait_step"][min(np.searchsorted(log["time_s"], push_s),
                                      log["time_s"].size - 1)])
    errors = [e["dcm_error_m"] for e in summary.get("walking", {}).get("dcm_errors", [])
              if e["step_index"] >= pushed + settle_steps]
    return max(errors) if errors else math.inf


def _height_estimate_error(summary, log, criteria) -> float:
    if "est_q" not in log or not log["time_s"].size:
        return math.inf
    return float(np.max(np.abs(log["est_q"][:, 2] - log["q"][:, 2])))


def _min_flight(summary, log, criteria) -> float:
    running = summary.get("running", {})
    return (running.get("flight_s_min", 0.0)
            if running.get("flights") and not running.get("steps_without_flight") else 0.0)


def _speed_ratio(summary, log, criteria) -> float:
    command = float(summary["params"].get("gait.speed_kmh", 0.0))
    reached = summary.get("running", {}).get("speed_kmh_max", 0.0)
    return reached / command if command > 0 else math.inf


CRITERIA: dict[str, Criterion] = {
    "max_inclination_deg": Criterion(
        "largest upper-body inclination from upright over the run (deg)",
        lambda s, log, c: s["max_inclination_deg"]),
    "max_com_drift_m": Criterion(
        "horizontal distance of the CoM at the end from where it started (m)",
        lambda s, log, c: s["com_drift_m"]),
    "max_qp_failures": Criterion(
        "control ticks whose QP found no solution (fallback torques sent)",
        lambda s, log, c: s["qp_failures"]),
    "recover_within_s": Criterion(
        "time after the push ends until the inclination stays below recover_below_deg "
        "(default 0.2 deg) (s)", _recovery),
    "max_dcm_error_after_m": Criterion(
        "largest distance of the divergent component from the cyclic gait's at the step ends "
        "from dcm_settle_steps (default 2) steps after the pushed one (m)", _dcm_error_after_push),
    "min_steps": Criterion("steps taken (touchdowns after a lift-off)",
                           lambda s, log, c: len(s["steps"])),
    "max_steps": Criterion("steps taken (touchdowns after a lift-off)",
                           lambda s, log, c: len(s["steps"])),
    "min_cmpl_saturation": Criterion(
        "largest M_cmpl over the split's planned bound (weight x distance of the desired ZMP to "
        "the support polygon's edge less the margin; a fraction)",
        lambda s, log, c: s["split"]["peak_cmpl_saturation"]),
    "min_model_zmp_peak_nm": Criterion(
        "largest |M_pend + M_wheel|: what the model ZMP took (Nm)",
        lambda s, log, c: float(np.nanmax(np.linalg.norm(log["m_pend"] + log["m_wheel"],
                                                          axis=1)))),
    "min_step_changes": Criterion(
        "steps whose landing or duration the gait generator changed while under way",
        lambda s, log, c: len(s.get("walking", {}).get("step_changes", []))),
    "max_landing_error_m": Criterion(
        "largest distance of a landing from its plan (m; infinite before the first landing)",
        lambda s, log, c: s.get("walking", {}).get("max_landing_error_m", math.inf)),
    "min_distance_m": Criterion(
        "horizontal distance of the CoM at the end from where it started (m): walked at least",
        lambda s, log, c: s["com_drift_m"]),
    "max_height_estimate_error_m": Criterion(
        "largest error of the estimated base height against the truth (m): the leg odometry "
        "over ground off the flat floor", _height_estimate_error),
    "max_com_tracking_error_m": Criterion(
        "largest horizontal distance of the CoM from its reference while walking (m)",
        lambda s, log, c: s.get("walking", {}).get("com_tracking_max_m", math.inf)),
    "max_cmpl_tracking_rms_nm": Criterion(
        "rms of the measured ground moment against M_cmpl, the larger axis (Nm)",
        lambda s, log, c: max(s["split"]["cmpl_tracking_rms_nm"])),
    "min_flight_s": Criterion(
        "shortest flight of a running step (s; 0 if a running step had none)", _min_flight),
    "min_speed_ratio": Criterion(
        "fastest step's CoM speed over the commanded gait.speed_kmh", _speed_ratio),
}
"""Every criterion a scenario's ``[criteria]`` table may name, by name."""

def _jumping(key: str, pick=max) -> Measure:
    """A jumping-pendulum finding (``key`` of both gain designs, ``pick`` of the two, or
    ``key`` itself)."""
    def measure(summary, log, criteria) -> float:
        f = summary["jumping_pendulum"]
        if key in f:
            return f[key]
        return pick(f[f"{key}_variable"], f[f"{key}_fixed"])
    return measure


JUMPING_PENDULUM_CRITERIA: dict[str, Criterion] = {
    "max_final_error_m": Criterion("final |x_pend| of either gain design (m)",
                                   _jumping("final_abs_x_m")),
    "max_variable_kv_flight_over_stance": Criterion(
        "|K_v| in flight over stance, variable gains", _jumping("k_v_flight_over_stance_variable")),
    "min_fixed_moment_against_stance_in_flight_nm": Criterion(
        "largest fixed-gain M_pend in flight against its stance sign (Nm)",
        _jumping("m_pend_flight_against_stance_nm_fixed")),
    "min_kx_force_correlation": Criterion(
        "correlation of -K_x with g + z'', the lower of the two gain designs",
        _jumping("k_x_force_corr", min)),
}
"""The criteria of the ``jumping-pendulum`` scenario (a reduced model, its own findings)."""


def criteria_for(controller: str) -> dict[str, Criterion]:
    """The criteria a scenario of ``controller`` may name."""
    return JUMPING_PENDULUM_CRITERIA if controller == "jumping-pendulum" else CRITERIA


CRITERION_SETTINGS = {
    "recover_below_deg": "the inclination recover_within_s waits for (deg, default 0.2)",
    "dcm_settle_steps": "steps after the pushed one max_dcm_error_after_m starts at (default 2)",
}
"""Keys of a ``[criteria]`` table that set a criterion up instead of being one."""


def did_you_mean(name: str, valid) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``valid``, or ``""``."""
    close = difflib.get_close_matches(name, list(valid), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def check_names(criteria: dict[str, Any], source: str, controller: str = "balance") -> None:
    """Raise a :class:`ConfigError` naming the first unknown key of a ``[criteria]`` table
    (for a scenario of ``controller``), the closest valid name and all of them; a limit that
    is not a number too."""
    valid = {**criteria_for(controller), **CRITERION_SETTINGS}
    for name, limit in criteria.items():
        if name not in valid:
            raise ConfigError(f"{source}: unknown criterion {name!r}{did_you_mean(name, valid)};"
                              f" valid: {', '.join(sorted(valid))} (wbc criteria explains each)")
        if isinstance(limit, bool) or not isinstance(limit, (int, float)):
            raise ConfigError(f"{source}: criteria.{name}={limit!r}: expected a number")


def check_criteria(criteria: dict[str, Any], summary: dict[str, Any],
                   log: dict[str, np.ndarray], controller: str = "balance"
                   ) -> dict[str, dict[str, Any]]:
    """Evaluate a scenario's criteria; each entry has value, limit and passed."""
    check_names(criteria, "criteria", controller)
    registry = criteria_for(controller)
    out: dict[str, dict[str, Any]] = {}
    for name, limit in criteria.items():
        if name in CRITERION_SETTINGS:
            continue
        value = registry[name].measure(summary, log, criteria)
        ok = value >= limit if name.startswith("min_") else value <= limit
        out[name] = {"value": value, "limit": limit, "passed": bool(ok)}
    return out
