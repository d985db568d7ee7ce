# SPDX-License-Identifier: Apache-2.0
"""The running table of a run's summary (wbc.app.summary.running_statistics) on a log made
up to know its answers: flights, the inclination over the run and at speed."""

import numpy as np
import pytest

from wbc.app.summary import FLIGHT_PHASE, running_statistics

DT, STEP_S, FLIGHT_S = 0.001, 0.36, 0.08


def _log(duration_s=12.0):
    """Standing for 0.5 s, then running steps (support 0.28 s, flight 0.08 s: no force,
    the flight phase); the CoM speeds up from 0 to 2 m/s by 4 s and holds it; the upper
    body leans 10 deg until 3 s, 1 deg after."""
    t = np.arange(round(duration_s / DT)) * DT
    phase = np.where(t < 0.5, 0.0, 2.0)
    fz = np.full(t.size, 490.0)
    into = t - 0.5
    flight = (t >= 0.5) & (np.mod(into, STEP_S) >= STEP_S - FLIGHT_S)
    phase[flight], fz[flight] = FLIGHT_PHASE, 0.0
    speed = np.clip(t / 4.0, 0.0, 1.0) * 2.0
    com = np.zeros((t.size, 3))
    com[:, 0] = np.cumsum(speed) * DT
    forces = np.zeros((t.size, 2, 3))
    forces[:, 0, 2] = fz
    return {"time_s": t, "gait_phase": phase, "contact_force_world": forces,
            "inclination_deg": np.where(t < 3.0, 10.0, 1.0), "com_world": com}


def test_the_inclination_at_speed_leaves_the_speed_change_out():
    stats = running_statistics(_log(), {"gait.step_s": STEP_S})
    assert stats["flights"] > 25 and stats["flight_s_min"] == pytest.approx(FLIGHT_S, abs=2 * DT)
    assert stats["speed_kmh_max"] == pytest.approx(7.2, rel=1e-3)
    assert stats["inclination_error_deg_max"] == 10.0  # the whole run
    assert stats["inclination_error_deg_max_at_speed"] == 1.0  # within 5 % of 7.2 km/h
    assert stats["inclination_error_deg_rms_at_speed"] == pytest.approx(1.0)


def test_in_place_has_no_at_speed_figures():
    log = _log()
    log["com_world"][:] = 0.0
    stats = running_statistics(log, {"gait.step_s": STEP_S})
    assert "inclination_error_deg_max_at_speed" not in stats


def test_the_error_against_the_desired_tilt_is_the_flywheel_s():
    """With the desired tilt logged, the error is the controller's tilt against it: a tilt
    that follows a turning desired one has none, though it deviates from upright."""
    log = _log()
    turn = np.radians(2.0) * np.sin(2 * np.pi * log["time_s"] / STEP_S)
    log["upper_body_tilt_des_rad"] = np.c_[np.zeros(turn.size), turn]
    log["upper_body_tilt_rad"] = log["upper_body_tilt_des_rad"] + np.radians([0.0, 0.5])
    stats = running_statistics(log, {"gait.step_s": STEP_S})
    assert stats["desired_error_deg_max"] == pytest.approx(0.5, rel=1e-3)
    assert stats["desired_error_deg_rms"] == pytest.approx(0.5, rel=1e-3)
    assert stats["desired_tilt_deg_max"] == pytest.approx(2.0, rel=1e-3)
    assert stats["inclination_error_deg_max_estimated"] == pytest.approx(2.5, rel=1e-2)
