# SPDX-License-Identifier: Apache-2.0
"""Errors a user can cause name the bad value."""

import dataclasses
import json
from pathlib import Path

import pytest

from models import ModelFileNotFoundError, UnknownRobotError, get_robot_spec
from wbc.app.cli import main
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.control.robot_model import RobotModel
from wbc.errors import ConfigError, UnknownScenarioError
from wbc.sim import load_mujoco_model
from wbc.sim.push import Push


def test_missing_model_file(spec):
    bad = dataclasses.replace(spec, mjcf_path=Path("/nonexistent/robot.xml"))
    with pytest.raises(ModelFileNotFoundError, match="/nonexistent/robot.xml"):
        RobotModel(bad)
    with pytest.raises(ModelFileNotFoundError, match="/nonexistent/robot.xml"):
        load_mujoco_model(bad)


def test_unknown_robot():
    with pytest.raises(UnknownRobotError, match="'asimo'.*biped130"):
        get_robot_spec("asimo")


def test_unknown_scenario():
    with pytest.raises(UnknownScenarioError, match="'no-such'.*pd-stand"):
        load_scenario("no-such")


def test_push_with_negative_duration():
    with pytest.raises(ConfigError, match=r"push.duration_s.*-0.1"):
        Push(force_n=10.0, duration_s=-0.1)
    with pytest.raises(ConfigError, match=r"push.duration_s"):
        apply_overrides(load_scenario("pd-stand"), ["push.duration_s=-0.1"])


def test_unknown_key_lists_valid_keys():
    with pytest.raises(ConfigError, match=r"'push.forse_n'.*push.force_n"):
        apply_overrides(load_scenario("pd-stand"), ["push.forse_n=1"])


def test_malformed_value():
    with pytest.raises(ConfigError, match=r"'abc'.*push.force_n"):
        apply_overrides(load_scenario("pd-stand"), ["push.force_n=abc"])
    with pytest.raises(ConfigError, match=r"key=value"):
        apply_overrides(load_scenario("pd-stand"), ["push.force_n"])


def test_cli_exits_nonzero_naming_the_key(capsys):
    assert main(["run", "pd-stand", "--set", "push.forse_n=1"]) == 2
    err = capsys.readouterr().err
    assert "push.forse_n" in err and "push.force_n" in err


def test_cli_unknown_scenario(capsys):
    assert main(["run", "no-such-scenario"]) == 2
    assert "no-such-scenario" in capsys.readouterr().err


def test_cli_unknown_robot(capsys):
    assert main(["check-model", "--robot", "asimo"]) == 2
    assert "asimo" in capsys.readouterr().err


def test_check_model_json(capsys):
    assert main(["check-model", "--json"]) == 0
    facts = json.loads(capsys.readouterr().out)
    assert set(facts) == {"robot", "model_file", "mass_kg", "height_m", "com_height_m",
                          "sole_size_m", "dof", "actuated_joints", "torque_limits_nm"}
    # what the text output lists: every actuated joint's torque limit
    assert list(facts["torque_limits_nm"]) == facts["actuated_joints"]
    assert all(tau > 0 for tau in facts["torque_limits_nm"].values())
    assert 48.0 <= facts["mass_kg"] <= 54.0
    assert facts["height_m"] == pytest.approx(1.30, abs=0.02)
    assert facts["dof"] == 25


def test_bad_controller_parameters_are_named():
    from wbc.control.controller import BalanceParams

    def make(table, values):
        return BalanceParams.from_tables({table: values})

    with pytest.raises(ConfigError, match=r"stabilizer.split_lowpass_s must be > 0"):
        make("stabilizer", {"split_lowpass_s": 0.0})
    with pytest.raises(ConfigError, match="stabilizer.model_zmp must be true or false"):
        make("stabilizer", {"model_zmp": "false"})
    with pytest.raises(ConfigError, match="supervisors.fallback_hold_ticks must be an integer"):
        make("supervisors", {"fallback_hold_ticks": 2.5})
    with pytest.raises(ConfigError, match="unknown stabilizer settings.*nope"):
        make("stabilizer", {"nope": 1.0})
    with pytest.raises(ConfigError, match="stabilizer.gains .*'adaptive'"):
        make("stabilizer", {"gains": "adaptive"})
    with pytest.raises(ConfigError, match="planner.mode .*'thread'"):
        make("planner", {"mode": "thread"})
    with pytest.raises(ConfigError, match="unknown balance-controller tables.*'stabiliser'"):
        BalanceParams.from_tables({"stabiliser": {}})
    # a scenario's bad value is refused when it is loaded, naming the file
    with pytest.raises(ConfigError, match=r"scenario 'stand'.*contact.mu must be > 0"):
        apply_overrides(load_scenario("stand"), ["contact.mu=0"])


def test_settings_of_the_one_table_they_used_to_share_move_to_their_concerns(tmp_path):
    """``controller_params.X`` (before the settings had a table per concern) still works,
    with a warning that names the new key, in a ``--set`` and in a scenario file."""
    old_file = tmp_path / "old.toml"
    old_file.write_text('name = "old"\ncontroller = "balance"\nduration_s = 1.0\n'
                        '[controller_params]\nmu = 0.9\nstep_out = false\n')
    with pytest.warns(FutureWarning, match="controller_params.mu -> contact.mu, "
                                           "controller_params.step_out -> supervisors.step_out"):
        params = load_scenario(str(old_file)).balance_params()
    assert params.contact.mu == 0.9 and params.supervisors.step_out is False
    old_file.write_text(old_file.read_text() + "stab_omga = 6.0\n")
    with pytest.raises(ConfigError, match="old.toml: unknown balance-controller setting "
                                          "controller_params.stab_omga"):
        load_scenario(str(old_file))
    with pytest.warns(FutureWarning, match="controller_params.cmpl_limit_m is "
                                           "stabilizer.cmpl_limit_m now"):
        old = apply_overrides(load_scenario("stand"), ["controller_params.cmpl_limit_m=0.02"])
    assert old.balance_params().stabilizer.cmpl_limit_m == 0.02
    with pytest.warns(FutureWarning, match="planner.mode"):
        old = apply_overrides(load_scenario("stand"), ["controller_params.planner=inline"])
    assert old.balance_params().planner.mode == "inline"


def test_bad_running_settings_are_named():
    from wbc.app.scenario import apply_overrides, load_scenario

    with pytest.raises(ConfigError, match="gait.mode .*'hop'"):
        apply_overrides(load_scenario("run-in-place"), ["gait.mode=hop"])
    with pytest.raises(ConfigError,
                       match="gait \\(running\\): flywheel must be one of .*'sometimes'"):
        apply_overrides(load_scenario("run-in-place"), ["gait.flywheel=sometimes"])
    with pytest.raises(ConfigError, match="flight_s=0.5"):
        apply_overrides(load_scenario("run-in-place"), ["gait.flight_s=0.5"])
    with pytest.raises(ConfigError, match="step-length limit"):
        apply_overrides(load_scenario("run-in-place"), ["gait.speed_kmh=6"])


def test_a_scenario_without_a_push_takes_the_push_keys():
    """Running scenarios have no push table; ``--set push.*`` gives them one, the keys left
    out at :class:`Push`'s defaults, and a bad value is named."""
    from wbc.app.scenario import apply_overrides, load_scenario
    from wbc.sim.push import Push

    assert load_scenario("run-forward").pushes() == ()
    scenario = apply_overrides(load_scenario("run-forward"),
                               ["push.force_n=40", "push.start_s=8", "push.direction_deg=90"])
    assert scenario.pushes() == (Push(force_n=40.0, direction_deg=90.0, start_s=8.0),)
    with pytest.raises(ConfigError, match="push.force_n"):
        apply_overrides(load_scenario("run-in-place"), ["push.force_n=strong"])


def test_cli_bad_control_rate_exits_2(capsys):
    assert main(["run", "pd-stand", "--set", "sim.control_rate_hz=300"]) == 2
    assert "control_rate_hz=300" in capsys.readouterr().err


def test_cli_unknown_solver_lists_the_available_ones(capsys):
    assert main(["run", "stand", "--solver", "nosuch"]) == 2
    err = capsys.readouterr().err
    assert "'nosuch'" in err and "proxqp" in err


def test_list_values_parse_and_a_wrong_length_names_the_key():
    scenario = apply_overrides(load_scenario("push-walking"), ["gait.zmp_shift_max_m=[0.03,0.02]"])
    assert scenario.tree["gait"]["zmp_shift_max_m"] == [0.03, 0.02]
    with pytest.raises(ConfigError, match=r"'\[0.03\]'.*gait.zmp_shift_max_m"):
        apply_overrides(load_scenario("push-walking"), ["gait.zmp_shift_max_m=[0.03]"])


def test_settings_a_scenario_leaves_out_can_be_set_with_their_types():
    scenario = apply_overrides(load_scenario("push-in-place"), [
        "stabilizer.stab_omega_rad_s=6", "stabilizer.model_zmp=off",
        "gait.min_single_support_s=0.3", "gait.zmp_shift_max_m=[0.05,0.03]"])
    assert scenario.balance_params().stabilizer.stab_omega_rad_s == 6.0
    assert scenario.balance_params().stabilizer.model_zmp is False
    assert scenario.gait["min_single_support_s"] == 0.3
    assert scenario.gait["zmp_shift_max_m"] == [0.05, 0.03]
    with pytest.raises(ConfigError, match="stab_omga.*stabilizer.stab_omega_rad_s"):
        apply_overrides(load_scenario("push-in-place"), ["stabilizer.stab_omga=6"])
    with pytest.raises(ConfigError, match="malformed value 'fast'"):
        apply_overrides(load_scenario("push-in-place"), ["stabilizer.stab_omega_rad_s=fast"])
    # a scenario that does not walk has no pattern-generator settings
    with pytest.raises(ConfigError, match="'gait.min_single_support_s' for scenario 'stand'"):
        apply_overrides(load_scenario("stand"), ["gait.min_single_support_s=0.3"])


def test_a_scenarios_settings_for_another_robot_apply_before_the_users():
    """``[on_robot.g1]`` of a scenario applies when it runs on the G1 (the mass-scaled push),
    a ``--set`` of the same key wins over it, a second round of overrides does not apply it
    again, and on its own robot the scenario runs as written."""
    from wbc.app.scenario import apply_overrides, load_scenario

    g1 = apply_overrides(load_scenario("stand-push"), ["robot=g1"])
    assert g1.pushes()[0].force_n == 26.7 and g1.pushes()[0].height_m == 1.18
    mine = apply_overrides(load_scenario("stand-push"), ["robot=g1", "push.force_n=30"])
    assert mine.pushes()[0].force_n == 30.0
    again = apply_overrides(apply_overrides(load_scenario("stand-push"),
                                            ["robot=g1", "push.height_m=1.0"]), ["duration_s=3"])
    assert again.pushes()[0].height_m == 1.0
    own = apply_overrides(load_scenario("stand-push"), [])
    assert own.pushes()[0].force_n == 40.0 and own.pushes()[0].height_m == 1.14


def test_every_robots_tuning_names_keys_that_exist():
    """A misspelt key in a robot's tuning would be passed over by every scenario: each key
    is one a walking balance scenario takes."""
    from models import available_robots
    from wbc.app.scenario import settable_keys

    valid = settable_keys(load_scenario("walk-in-place"))
    for name in available_robots():
        unknown = sorted(set(get_robot_spec(name).tuning) - set(valid))
        assert not unknown, (name, unknown)


def test_the_command_line_says_a_moved_setting_in_one_line(capsys, tmp_path):
    assert main(["run", "stand", "--set", "controller_params.mu=0.8", "--set",
                 "duration_s=0.01", "--out", str(tmp_path / "run")]) == 0
    err = capsys.readouterr().err
    assert "wbc: warning: controller_params.mu is contact.mu now" in err
    assert "FutureWarning" not in err and "apply_overrides(" not in err


def test_a_robots_tuning_applies_under_the_scenarios_own_settings():
    """The G1's tuning (``models.RobotSpec.tuning``) reaches every scenario run on it, under
    what the scenario sets (its tables, then its ``[on_robot.g1]`` table, then ``--set``); a
    stand gets no walking settings from it, and biped130 runs each scenario as written."""
    tuning = get_robot_spec("g1").tuning
    assert tuning["stabilizer.wheel_kp"] == 400.0 and tuning["gait.start_double_support_s"] == 0.6
    walk = apply_overrides(load_scenario("walk-in-place"), ["robot=g1"])
    assert walk.balance_params().stabilizer.wheel_kp == 400.0
    assert walk.gait["start_double_support_s"] == 0.6
    push = apply_overrides(load_scenario("push-in-place"), ["robot=g1"])
    assert push.balance_params().qp.foot_kp == 900.0  # the scenario's own
    assert push.balance_params().stabilizer.wheel_pitch_kp == 400.0
    assert push.balance_params().stabilizer.wheel_kd == 40.0  # the robot's
    stand = apply_overrides(load_scenario("stand"), ["robot=g1"])
    assert "gait" not in stand.tree and stand.balance_params().stabilizer.wheel_kp == 400.0
    mine = apply_overrides(load_scenario("walk-in-place"), ["robot=g1", "stabilizer.wheel_kp=50"])
    assert mine.balance_params().stabilizer.wheel_kp == 50.0
    own = apply_overrides(load_scenario("walk-in-place"), [])
    assert own.balance_params().stabilizer.wheel_kp == 25.0
    assert "start_double_support_s" not in own.gait


def test_cli_ablation_directions_are_named_when_bad(capsys):
    assert main(["ablation", "stand-push", "--directions", "0,north"]) == 2
    assert "--directions '0,north'" in capsys.readouterr().err
    assert main(["ablation", "stand-push", "--directions", "0", "--variants", "wheel"]) == 2
    assert "unknown variants ['wheel']" in capsys.readouterr().err


@pytest.mark.parametrize("assignment, words", [
    ("gait.heel_toe_m=-1", "heel_toe_m must be >= 0, got -1.0"),
    ("gait.swing_horizontal_window=0.6,0.7", "swing_horizontal_window must be (start, end)"),
    ("gait.step_rise_share=0", "step_rise_share must be within (0, 1], got 0.0"),
    ("gait.unknown_ground_lift_m=0.03", "swing_horizontal_window's end within (0.3, 1)"),
])
def test_bad_walking_generator_settings_are_named_when_the_scenario_loads(assignment, words):
    """Before the run starts, as the running ones are (a traceback from the generator's
    construction, before)."""
    with pytest.raises(ConfigError) as info:
        apply_overrides(load_scenario("walk-in-place"), [assignment])
    assert words in str(info.value) and "walk-in-place" in str(info.value)
