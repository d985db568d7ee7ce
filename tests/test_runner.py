# SPDX-License-Identifier: Apache-2.0
"""The scenario runner writes the log and summary and reports what happened."""

import json

import numpy as np
import pytest

from wbc.app.cli import main
from wbc.app.log import load_log
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.app.summary import detect_steps


def test_pd_stand_run_writes_log_and_summary(tmp_path, capsys):
    rc = main(["run", "pd-stand", "--set", "duration_s=0.5", "--out", str(tmp_path), "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert rc == 0
    for key in ("fell", "duration_s", "max_inclination_deg", "qp_failures", "tick_us", "steps",
                "params"):
        assert key in summary
    assert summary["params"]["duration_s"] == 0.5
    assert not summary["fell"]
    log, units = load_log(tmp_path / "log.npz")
    assert log["time_s"].shape == (500,)
    assert units["com_world"] == "m"
    assert json.loads((tmp_path / "summary.json").read_text())["scenario"] == "pd-stand"


def test_failing_criterion_exits_nonzero(tmp_path):
    rc = main(["run", "pd-stand", "--set", "duration_s=0.3", "--set",
               "criteria.max_inclination_deg=0.0", "--out", str(tmp_path)])
    assert rc == 1


def test_strong_push_knocks_the_pd_robot_over():
    """Without balance control a hard push must topple the robot, and the run says so."""
    scenario = apply_overrides(load_scenario("pd-stand"), [
        "duration_s=3.0", "push.force_n=400", "push.start_s=0.2", "push.duration_s=0.2"])
    result = run_scenario(scenario)
    assert result.summary["fell"]
    assert not result.passed


def test_detect_steps_from_contact_forces():
    t = np.arange(0, 2.0, 0.01)
    fz = np.full((t.size, 2), 250.0)
    fz[(t >= 0.5) & (t < 0.9), 0] = 0.0  # left foot in the air 0.4 s
    soles = np.zeros((t.size, 2, 3))
    soles[:, 0, 1], soles[:, 1, 1] = 0.08, -0.08
    soles[t >= 0.9, 0, 0] = 0.2  # lands 0.2 m ahead
    steps = detect_steps(t, fz, soles)
    assert len(steps) == 1
    assert steps[0]["foot"] == "left"
    assert steps[0]["start_s"] == pytest.approx(0.5)
    assert steps[0]["single_support_s"] == pytest.approx(0.4)
    assert steps[0]["length_m"] == pytest.approx(0.2)
    assert steps[0]["width_m"] == pytest.approx(0.16)


def test_dcm_errors_at_step_ends_ignore_the_odometry_drift():
    """A robot exactly on its reference, with the controller's world drifting from the true
    one, is 0 from the cyclic gait at every step end; a true 5 mm offset shows as 5 mm."""
    import numpy as np

    from wbc.app.summary import dcm_errors_at_step_ends

    t = np.arange(0.0, 2.0, 0.001)
    com = np.c_[0.2 * t, 0.01 * np.sin(3 * t), np.full_like(t, 0.74)]
    vel = np.c_[np.full_like(t, 0.2), 0.03 * np.cos(3 * t), np.zeros_like(t)]
    drift = np.c_[0.0005 * t, -0.0002 * t]  # the estimate's base error
    q = np.zeros((t.size, 7))
    est_q = q.copy()
    est_q[:, :2] = -drift
    log = {"time_s": t, "gait_step": np.floor(t / 0.5), "com_world": com, "com_vel_world": vel,
           "com_ref": com - np.c_[drift, np.zeros_like(t)], "q": q, "est_q": est_q}
    assert max(e["dcm_error_m"] for e in dcm_errors_at_step_ends(log)) < 2e-4
    log["com_world"] = com + np.array([0.005, 0.0, 0.0])
    errors = [e["dcm_error_m"] for e in dcm_errors_at_step_ends(log)]
    assert len(errors) == 3 and all(abs(e - 0.005) < 2e-4 for e in errors)


def test_a_walking_run_ending_before_the_first_landing_fails_its_walking_criteria():
    result = run_scenario(apply_overrides(load_scenario("walk-in-place"), ["duration_s=0.3"]))
    criteria = result.summary["criteria"]
    assert criteria["max_landing_error_m"]["value"] == float("inf")
    assert not criteria["max_landing_error_m"]["passed"]
    assert not result.passed


def test_criteria_lines_say_which_criterion_failed_with_value_and_limit():
    from wbc.app.summary import criteria_lines

    summary = {"criteria": {"max_steps": {"value": 3, "limit": 0, "passed": False},
                            "max_qp_failures": {"value": 0, "limit": 0, "passed": True}}}
    assert criteria_lines(summary) == ["FAIL max_steps: 3 (limit 0)",
                                       "ok   max_qp_failures: 0 (limit 0)"]
