# SPDX-License-Identifier: Apache-2.0
"""Faults injected mid-walk in closed loop on the MuJoCo robot: each is survived (no fall,
the walk goes on) and counted where the controller can tell, never an exception."""

from __future__ import annotations

import numpy as np
import pytest

from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.control.balance_params import EstimatorParams
from wbc.errors import ConfigError
from wbc.sim import Fault

FAULT_AT_S = 3.05  # the double support of the fourth step


def _walk_with(*fault: str):
    scenario = apply_overrides(load_scenario("walk-in-place"),
                               ["duration_s=5.0", f"fault.start_s={FAULT_AT_S}", *fault])
    return run_scenario(scenario)


def _after(log, t_s):
    return log["time_s"] >= t_s


@pytest.mark.parametrize(("foot", "duration_s"), [("left", 0.05), ("both", 0.05),
                                                  ("left", 0.2)])
def test_a_six_axis_sensor_reading_zero_under_a_foot_in_support_is_flagged(foot, duration_s):
    # the left foot supports from the double support at the fault through the single
    # support after it: 200 ms of it under the left foot alone
    result = _walk_with("fault.kind=ft_zero", f"fault.foot={foot}",
                        f"fault.duration_s={duration_s}")
    s, log = result.summary, result.log
    assert not s["fell"] and s["qp_failures"] == 0
    assert s["sensor_faults"] == round(duration_s * 1000)  # every tick of it flagged
    assert s["max_inclination_deg"] < 6.0
    assert s["walking"]["max_landing_error_m"] < 0.02
    assert len(s["steps"]) >= 7  # it walked on


@pytest.mark.parametrize("duration_s", [0.01, 0.05, 0.2])
def test_an_imu_spike_is_rejected_for_as_long_as_it_lasts_and_counted(duration_s):
    result = _walk_with("fault.kind=imu_spike", f"fault.duration_s={duration_s}")
    s, log = result.summary, result.log
    # every tick of it, and the legs' rate kept while the reading agrees with them again
    agree = EstimatorParams().gyro_kinematics_agree_ticks
    assert not s["fell"] and s["sensor_faults"] == round(duration_s * 1000) + agree - 1
    assert s["max_inclination_deg"] < 4.0
    assert s["walking"]["max_landing_error_m"] < 0.02


def test_an_imu_spike_unchecked_tilts_the_robot():
    # without either test the 10 ms spike tilted the robot past 20 deg
    unguarded = _walk_with("fault.kind=imu_spike", "fault.duration_s=0.01",
                           "estimator.gyro_jump_max_rad_s=100.0",
                           "estimator.gyro_kinematics_onset_rad_s=100.0")
    assert unguarded.summary["sensor_faults"] == 0
    assert unguarded.summary["max_inclination_deg"] > 10.0


def test_nan_encoders_for_10_ticks_are_replaced_and_counted():
    result = _walk_with("fault.kind=encoder_nan", "fault.duration_s=0.01")
    s, log = result.summary, result.log
    assert not s["fell"] and s["sensor_faults"] == 10 and s["qp_failures"] == 0
    assert np.isfinite(log["torque_nm"]).all()
    assert s["walking"]["max_landing_error_m"] < 0.02


def test_a_solver_failing_for_10_ticks_then_working_again():
    result = _walk_with("fault.kind=qp_fail", "fault.duration_s=0.01")
    s, log = result.summary, result.log
    assert not s["fell"] and s["qp_failures"] == 10
    assert s["sensor_faults"] == 0  # the sensors' checks take nothing of a sound walk for a fault
    failed = log["qp_failed"].astype(bool)
    window = (log["time_s"] >= FAULT_AT_S - 1e-9) & (log["time_s"] < FAULT_AT_S + 0.01 - 1e-9)
    np.testing.assert_array_equal(failed, window)  # exactly the injected ticks, then solved
    assert np.isfinite(log["torque_nm"]).all()
    assert s["walking"]["max_landing_error_m"] < 0.02
    assert log["inclination_deg"][_after(log, FAULT_AT_S + 0.5)].max() < 3.0


def test_a_bad_fault_is_refused_naming_it():
    with pytest.raises(ConfigError, match="sensor_melt"):
        apply_overrides(load_scenario("walk-in-place"), ["fault.kind=sensor_melt"])
    with pytest.raises(ConfigError, match="foot"):
        Fault(kind="ft_zero", foot="middle")
