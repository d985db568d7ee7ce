# SPDX-License-Identifier: Apache-2.0
"""Every scenario has an example script under ``examples/``, and every script runs: shortened,
as a user would start it, the robot does not fall, the script writes its summary, and it
exits as ``wbc run`` does: 0 when the criteria held, 1 when one failed or the robot fell;
and every criterion the shortened run could judge held (a step count or a speed reached
counts up over the whole run; a landing error before the first landing is not judged)."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from wbc.app.scenario import available_scenarios

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

# Simulated seconds per example, chosen so that all of them together take well under a minute
# on two cores: the standing pushes (at 1.0-1.1 s) and push-in-place's (at 3.2-3.3 s) are in
# the run; push-walking's (4.2 s) and push-slow-steps' (3.94 s) would cost too much, those
# two only walk a step. Scenarios not listed run for 1 s.
DURATIONS_S = {
    "stand-push": 1.3, "stand-push-saturate": 1.3, "stand-push-bush": 1.3, "stand-step-out": 1.3,
    "walk-in-place": 1.3, "walk-forward": 1.3, "walk-turn": 1.3,
    "push-in-place": 3.5, "push-walking": 1.3, "push-slow-steps": 1.3,
    "run-in-place": 1.3, "run-forward": 1.3, "push-running": 1.3,
    "jumping-pendulum": 3.0,  # the full run: a reduced model, well under a second
    # the first step onto the terrain: up the first riser, down the first, onto the ramp,
    # over the first patches, off the drop
    "stairs-up": 2.8, "stairs-down": 2.8, "slope": 2.6, "rough-ground": 2.4, "step-down": 5.0,
}
WITH_PLOTS = {"pd-stand", "jumping-pendulum"}
# criteria whose value grows over a run: a shortened run may fall short of them
GROW_WITH_THE_RUN = {"min_steps", "min_speed_ratio", "min_flight_s", "min_model_zmp_peak_nm",
                     "min_distance_m"}  # the others skip the PNGs (about 1 s each)


def script_for(scenario: str) -> Path:
    return EXAMPLES / f"{scenario.replace('-', '_')}.py"


@pytest.mark.parametrize("scenario", sorted(available_scenarios()))
def test_example_runs_and_writes_its_summary(scenario, tmp_path):
    script = script_for(scenario)
    assert script.is_file(), f"scenario {scenario!r} has no example: add {script.name} to examples/"
    out = tmp_path / "run"
    args = [sys.executable, str(script), "--duration", str(DURATIONS_S.get(scenario, 1.0)),
            "--out", str(out)] + ([] if scenario in WITH_PLOTS else ["--no-plots"])
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.run(args, cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=120, check=False)
    assert proc.returncode in (0, 1), f"{script.name} exited {proc.returncode}:\n{proc.stderr}"
    summary = json.loads((out / "summary.json").read_text())
    assert proc.returncode == (0 if summary["passed"] else 1), summary["criteria"]
    # what the shortened run could judge held: a criterion may fail only if it counts up
    # over the whole run or has nothing to judge yet (no landing, no recovery: not finite)
    misjudged = {name: c for name, c in summary["criteria"].items()
                 if not c["passed"] and name not in GROW_WITH_THE_RUN
                 and math.isfinite(c["value"])}
    assert not misjudged, misjudged
    assert not summary["fell"], f"{script.name}: the robot fell"
    assert summary["scenario"] == scenario
    assert (out / "log.npz").is_file()
    assert "criteria" in proc.stdout and str(out) in proc.stdout


def test_every_example_belongs_to_a_scenario():
    scripts = {p.stem for p in EXAMPLES.glob("*.py")}
    assert scripts == {script_for(s).stem for s in available_scenarios()}


def test_an_example_whose_robot_falls_exits_1(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, str(script_for("push-in-place")), "--force", "450",
                           "--duration", "5.0", "--out", str(out), "--no-plots"],
                          cwd=tmp_path, env={**os.environ, "MPLBACKEND": "Agg"},
                          capture_output=True, text=True, timeout=300, check=False)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["fell"]
    assert proc.returncode == 1, proc.stderr
