# SPDX-License-Identifier: Apache-2.0
"""The README's extend section, run: a task added in one file and one line (the example
``examples/extend/hand_position.py``) takes effect, and a scenario's table turns it on."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.control.robot_model import RobotModel
from wbc.control.terms import TERM_KINDS
from wbc.errors import ConfigError

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "extend" / "hand_position.py"


@pytest.fixture(scope="module")
def hand_task():
    spec = importlib.util.spec_from_file_location("hand_position", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert TERM_KINDS["hand_position"] is module.HandPositionTask  # the file's one line
    return module


def _stand(*overrides):
    scenario = load_scenario("stand")
    tree = {**scenario.tree, "tasks": {"left_hand": {
        "kind": "hand_position", "side": "left", "target_offset_m": [0.10, 0.0, 0.10],
        "weight": 1000.0}}}
    return run_scenario(apply_overrides(type(scenario)(tree), ["duration_s=1.5", *overrides]))


def _hand_in_pelvis(robot: RobotModel, q: np.ndarray, module) -> np.ndarray:
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    frame = data.oMf[robot.frame_id(module.FOREARM["left"])]
    hand = frame.translation + frame.rotation @ np.array(module.HAND_IN_FOREARM_M)
    return data.oMi[1].actInv(hand)


def test_the_hand_task_moves_the_hand_where_it_is_asked_and_the_robot_stands(hand_task):
    """10 cm forward and 10 cm up from where the hand hangs, in the pelvis's axes: there
    within 1 cm after 1.5 s, the stand's criteria held (upper body within 1 deg)."""
    with_task = _stand()
    without = run_scenario(apply_overrides(load_scenario("stand"), ["duration_s=1.5"]))
    assert with_task.passed and without.passed, with_task.summary["criteria"]
    robot = RobotModel(load_scenario("stand").robot_spec())
    start = _hand_in_pelvis(robot, without.log["q"][-1], hand_task)  # where it stays untasked
    end = _hand_in_pelvis(robot, with_task.log["q"][-1], hand_task)
    np.testing.assert_allclose(end - start, [0.10, 0.0, 0.10], atol=0.01)


def test_a_task_of_an_unknown_kind_is_refused_with_the_known_ones(hand_task):
    scenario = load_scenario("stand")
    tree = {**scenario.tree, "tasks": {"grip": {"kind": "hand_postion"}}}
    with pytest.raises(ConfigError, match="hand_postion.*hand_position"):
        run_scenario(apply_overrides(type(scenario)(tree), ["duration_s=0.1"]))


def test_wbc_run_takes_the_task_from_its_file_and_the_scenarios_table(hand_task, tmp_path,
                                                                      capsys):
    from wbc.app.cli import main

    scenario = EXAMPLE.with_name("stand-hand.toml")
    assert main(["run", str(scenario), "--task-module", str(EXAMPLE), "--out",
                 str(tmp_path / "run")]) == 0
    assert "PASSED" in capsys.readouterr().out
    assert main(["run", str(scenario), "--task-module", str(tmp_path / "none.py"),
                 "--out", str(tmp_path / "x")]) == 2
    assert "none.py" in capsys.readouterr().err


def test_wbc_check_terms_passes_the_example_and_fails_a_wrong_jacobian(hand_task, tmp_path,
                                                                       capsys):
    from wbc.app.cli import main

    scenario = EXAMPLE.with_name("stand-hand.toml")
    assert main(["check-terms", str(scenario), "--task-module", str(EXAMPLE)]) == 0
    assert "left_hand        ok" in capsys.readouterr().out
    wrong = tmp_path / "wrong_task.py"
    wrong.write_text(
        "from wbc.control.terms import FramePositionTask, register_term\n"
        "class Doubled(FramePositionTask):\n"
        "    def rows(self, state):\n"
        "        J, drift, acc = super().rows(state)\n"
        "        return 2.0 * J, drift, acc\n"
        "register_term('doubled_frame', Doubled)\n")
    table = tmp_path / "wrong.toml"
    table.write_text(scenario.read_text().split("[tasks.")[0]
                     + '[tasks.doubled]\nkind = "doubled_frame"\nframe = "l_forearm"\n')
    try:
        assert main(["check-terms", str(table), "--task-module", str(wrong)]) == 1
    finally:  # the kind stays registered in this process: the other tests know only theirs
        TERM_KINDS.pop("doubled_frame", None)
    assert "doubled          FAILS" in capsys.readouterr().out
