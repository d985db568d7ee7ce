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


def test_response_order_counts_a_moment_along_the_push_not_a_gaits_own_swing():
    """A flywheel moment of 8 Nm sideways throughout (a walking gait's own) is no response to
    a push from behind; its growth along the push is, and so is the pendulum's."""
    from wbc.app.summary import response_order

    t = np.arange(0.0, 1.0, 0.001)
    push = np.zeros((t.size, 3))
    push[(t >= 0.2) & (t < 0.3), 0] = 100.0
    wheel = np.zeros((t.size, 2))
    wheel[:, 1] = 8.0
    pend = np.zeros((t.size, 2))
    pend[t >= 0.25, 0] = 6.0
    log = {"time_s": t, "push_force_world": push, "m_wheel": wheel, "m_pend": pend}
    assert response_order(log, 0.2, step_changes=[{"time_s": 0.4}]) == [
        ("pendulum", pytest.approx(0.05)), ("step change", pytest.approx(0.2))]
    wheel[t >= 0.21, 0] = 6.0
    assert [name for name, _ in response_order(log, 0.2)] == ["flywheel", "pendulum"]
    backwards = dict(log, m_wheel=-wheel)  # a moment against the push is no response either
    assert [name for name, _ in response_order(backwards, 0.2)] == ["pendulum"]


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


def test_the_summary_has_the_real_time_factor_of_the_closed_loop(tmp_path):
    """Simulated seconds per wall-clock second of the ticks (its value depends on the
    machine: only its presence and sanity are checked)."""
    import math

    result = run_scenario(apply_overrides(load_scenario("pd-stand"), ["duration_s=0.3"]),
                          out_dir=tmp_path)
    factor = result.summary["real_time_factor"]
    assert isinstance(factor, float) and factor > 0 and math.isfinite(factor)
    assert json.loads((tmp_path / "summary.json").read_text())["real_time_factor"] == factor


PUSH_S = 2.2  # the start of a double support, as in push-in-place (3.2 s), a step earlier


@pytest.fixture(scope="module")
def pushed_walk():
    """A 200 N push while walking in place (push-in-place's step change, 3 s), with the
    controller the runner built and the gait generator's count of periodic replans (those
    M_virtual asks for) when the push begins."""
    from wbc.app import runner

    built = []

    def make_controller(*args, **kwargs):
        built.append(make(*args, **kwargs))
        return built[-1]

    class BeforePush:
        virtual_replans = None

        def on_tick(self, row):
            if self.virtual_replans is None and row["time_s"] >= PUSH_S - 1e-9:
                self.virtual_replans = sum(r == "virtual" for r, _ in built[0].gait.replan_log)

    make, before = runner._make_controller, BeforePush()
    scenario = apply_overrides(load_scenario("push-in-place"), [
        "duration_s=3.0", "push.force_n=200", f"push.start_s={PUSH_S}"])
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(runner, "_make_controller", make_controller)
        result = run_scenario(scenario, observers=[before])
    return result, built[0], before.virtual_replans


def test_the_walking_summary_takes_its_step_changes_from_the_gait_generator(pushed_walk):
    from wbc.app.summary import gait_step_changes

    result, controller, _ = pushed_walk
    record = controller.gait.step_changes
    changes = result.summary["walking"]["step_changes"]
    assert record and changes == gait_step_changes(record)
    # the 200 N push changes one step, in several replans; the next step's search may move
    # its landing by millimetres (a residual just above the 5 mm threshold)
    change = changes[0]
    assert all(np.abs(later["landing_change_m"]).max() < 0.01 for later in changes[1:])
    assert set(change) == {"step_index", "foot", "time_s", "landing_change_m",
                           "single_support_s", "double_support_cut"}
    assert change["landing_change_m"][0] > 0.1
    assert change["time_s"] == record[0]["time_s"]
    # the record is what the log shows: the plan moves at that tick, by that much in all
    log = result.log
    rows = np.flatnonzero(log["gait_step"] == change["step_index"])
    k = ("left", "right").index(change["foot"])
    plan = log["landing_plan"][rows, k, :2]
    moved = np.flatnonzero(np.linalg.norm(plan - plan[0], axis=1) > 1e-6)
    assert log["time_s"][rows[moved[0]]] == pytest.approx(change["time_s"], abs=1e-6)
    np.testing.assert_allclose(plan[-1] - plan[0], change["landing_change_m"], atol=1e-9)
    single = np.sum(log["gait_phase"][rows] == 2.0) * 0.001  # gait.phases: 2 = single support
    assert single == pytest.approx(change["single_support_s"], abs=1e-6)
    # handed to the gait at once, the push cut the step's double support (0.1 s planned)
    double = np.sum(log["gait_phase"][rows] == 1.0) * 0.001
    assert double < 0.1
    order = [name for name, _ in result.summary["walking"]["response_order_s"]]
    assert order.index("pendulum") < order.index("step change")


def test_calm_walking_does_not_replan_for_the_tiny_virtual_moment_a_push_still_does(pushed_walk):
    """The deadband on M_virtual: 1.7 s of calm walking before the push (85 replan periods
    of 20 ms) asks for no periodic replan; the push asks for them, and changes the step."""
    result, controller, calm = pushed_walk
    gait = controller.gait
    assert calm == 0
    pushed = sum(reason == "virtual" for reason, _ in gait.replan_log)
    assert pushed >= 10  # every 20 ms while the push's moment acts
    assert gait.step_changes
    assert not result.summary["fell"]


def test_a_step_has_one_number_in_the_summary_the_step_changes_and_the_footprints(pushed_walk):
    """The changed step the command line prints as "step N (foot)" is the summary's step whose
    ``number`` is N, lifted off by that foot; the footprints plot writes every step's number."""
    from wbc.app.plots import _footholds, footprints_figure

    result, _, _ = pushed_walk
    summary, log = result.summary, result.log
    steps = summary["steps"]
    assert [s["number"] for s in steps] == list(range(1, len(steps) + 1))  # in place, no skip
    change = summary["walking"]["step_changes"][0]
    changed = next(s for s in steps if s["number"] == change["step_index"])
    assert changed["foot"] == change["foot"]
    # the changed step is the one that lifted off while the change was made
    assert changed["start_s"] <= change["time_s"] + 0.01
    assert changed["start_s"] + changed["single_support_s"] > change["time_s"]
    assert abs(changed["length_m"]) > 0.1  # it moved forward by the change
    fig = footprints_figure(log, summary)
    ax = fig.axes[0]
    labels = ", ".join(t.get_text() for t in ax.texts)
    # drawn over the landing plan's markers, which sit on the same sole centres
    numbers = [t for t in ax.texts if t.get_text()[:1].isdigit()]
    assert min(t.get_zorder() for t in numbers) > max(line.get_zorder() for line in ax.lines)
    written = {int(n) for n in labels.replace("push", "").split(",") if n.strip().isdigit()}
    assert written == {n for _, n, _ in _footholds(log)} == {0} | {s["number"] for s in steps}
