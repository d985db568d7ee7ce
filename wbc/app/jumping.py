# SPDX-License-Identifier: Apache-2.0
"""The ``jumping-pendulum`` scenario (paper Sec. VIII-B, Fig. 16): a reduced-model
simulation, no robot - an inverted pendulum jumping vertically with an initial error,
stabilized by the variable gains of Eq. 27 and by the fixed gains of Eq. 28
(:func:`gait.variable_gains.simulate_jumping_pendulum`)."""

from __future__ import annotations

import inspect
import json
from pathlib import Path
from typing import Any

import numpy as np

from gait.variable_gains import jumping_pendulum_summary, simulate_jumping_pendulum
from wbc.app.result import RunResult
from wbc.app.scenario import Scenario, flat_keys
from wbc.errors import ConfigError

__all__ = ["CRITERIA", "run_jumping_pendulum"]

_PARAMETERS = set(inspect.signature(simulate_jumping_pendulum).parameters) - {"n_cycles"}

CRITERIA: dict[str, tuple[str, str]] = {
    # criterion: (what it reads from the findings, how)
    "max_final_error_m": ("final |x_pend| of either method (m)", "max"),
    "max_variable_kv_flight_over_stance": ("|K_v| in flight over stance, variable gains", "max"),
    "min_fixed_moment_against_stance_in_flight_nm": (
        "largest fixed-gain M_pend in flight against its stance sign (Nm)", "min"),
    "min_kx_force_correlation": ("correlation of -K_x with g + z'', the lower of the two", "min"),
}


def _value(name: str, findings: dict[str, float]) -> float:
    if name == "max_final_error_m":
        return max(findings["final_abs_x_m_variable"], findings["final_abs_x_m_fixed"])
    if name == "max_variable_kv_flight_over_stance":
        return findings["k_v_flight_over_stance_variable"]
    if name == "min_fixed_moment_against_stance_in_flight_nm":
        return findings["m_pend_flight_against_stance_nm_fixed"]
    if name == "min_kx_force_correlation":
        return min(findings["k_x_force_corr_variable"], findings["k_x_force_corr_fixed"])
    raise ConfigError(f"unknown criterion {name!r} for the jumping pendulum; valid: "
                      f"{sorted(CRITERIA)}")


def run_jumping_pendulum(scenario: Scenario, out_dir: Path | None = None):
    """Run the scenario: ``controller_params`` are keyword arguments of
    :func:`simulate_jumping_pendulum`; ``duration_s`` sets the number of jump cycles."""
    params = dict(scenario.controller_params)
    unknown = sorted(set(params) - _PARAMETERS)
    if unknown:
        raise ConfigError(f"scenario {scenario.name!r}: unknown controller_params {unknown}; "
                          f"valid: {sorted(_PARAMETERS)}")
    period = float(params.get("stance_s", 0.4)) + float(params.get("flight_s", 0.2))
    n_cycles = max(1, round(scenario.duration_s / period))
    try:
        log = simulate_jumping_pendulum(n_cycles=n_cycles, **params)
    except ValueError as exc:
        raise ConfigError(f"scenario {scenario.name!r}: {exc}") from None
    findings = jumping_pendulum_summary(log)
    criteria = {}
    for name, limit in scenario.criteria.items():
        value = _value(name, findings)
        ok = value >= limit if name.startswith("min_") else value <= limit
        criteria[name] = {"value": value, "limit": limit, "passed": bool(ok)}
    summary: dict[str, Any] = {
        "scenario": scenario.name, "fell": False,
        "duration_s": float(log["time_s"][-1] - log["time_s"][0]),
        "jumping_pendulum": findings, "criteria": criteria,
        "passed": all(c["passed"] for c in criteria.values()),
        "params": flat_keys(scenario.tree),
    }
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        np.savez(out_dir / "log.npz", **{k: np.asarray(v) for k, v in log.items()})
        (out_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return RunResult(summary=summary, log=log, passed=summary["passed"])

