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
from wbc.app.criteria import check_criteria
from wbc.app.result import RunResult
from wbc.app.scenario import Scenario, flat_keys
from wbc.errors import ConfigError

__all__ = ["run_jumping_pendulum"]

_PARAMETERS = set(inspect.signature(simulate_jumping_pendulum).parameters) - {"n_cycles"}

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
    summary: dict[str, Any] = {
        "scenario": scenario.name, "fell": False,
        "duration_s": float(log["time_s"][-1] - log["time_s"][0]),
        "jumping_pendulum": findings, "params": flat_keys(scenario.tree),
    }
    criteria = check_criteria(scenario.criteria, summary, log, controller=scenario.controller)
    summary["criteria"] = criteria
    summary["passed"] = all(c["passed"] for c in criteria.values())
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        np.savez(out_dir / "log.npz", **{k: np.asarray(v) for k, v in log.items()})
        (out_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return RunResult(summary=summary, log=log, passed=summary["passed"])

