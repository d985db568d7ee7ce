# SPDX-License-Identifier: Apache-2.0
"""The ``jumping-pendulum`` scenario (Fig. 16) through the runner and the command line."""

import pytest

from wbc.app.cli import main
from wbc.app.runner import run_scenario
from wbc.app.scenario import load_scenario
from wbc.errors import ConfigError


def test_the_scenario_reproduces_the_papers_findings(tmp_path):
    result = run_scenario(load_scenario("jumping-pendulum"), out_dir=tmp_path)
    assert result.passed, result.summary["criteria"]
    assert (tmp_path / "log.npz").stat().st_size > 0
    assert set(result.summary["criteria"]) == {
        "max_final_error_m", "max_variable_kv_flight_over_stance",
        "min_fixed_moment_against_stance_in_flight_nm", "min_kx_force_correlation"}


def test_cli_prints_both_methods(capsys, tmp_path):
    assert main(["run", "jumping-pendulum", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "variable (Eq. 27)" in out and "fixed (Eq. 28)" in out


def test_an_unknown_parameter_is_named():
    scenario = load_scenario("jumping-pendulum")
    scenario.tree["controller_params"]["stance_ms"] = 400
    with pytest.raises(ConfigError, match="stance_ms"):
        run_scenario(scenario)
