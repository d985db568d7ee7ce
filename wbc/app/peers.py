# SPDX-License-Identifier: Apache-2.0
"""Same-robot peer benchmark (``wbc bench-peers``): this controller's whole tick, with each
solver, against PlaCo's whole-body dynamics QP, on the same recorded states of one run.

A closed-loop run of a scenario (``stand-push`` by default) records the measurements the
controller saw and the simulator's true states. This controller replays the measurements
(:func:`wbc.app.bench.benchmark_solvers`: its whole tick, estimation to torques); PlaCo's
``DynamicsSolver`` (:mod:`wbc.app.placo_tick`, the same MJCF, two unilateral planar contacts
with friction, CoM, trunk orientation, posture, torque and velocity limits) takes each state.
PlaCo pins pin 3.8, so it runs in a virtual environment of its own, made on first use under
the model cache (one ``pip install placo``). TSID's wheel aborts with pin 4.1 (a double
free), so it is not among the peers.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from models import cache_folder
from wbc.app.bench import benchmark_solvers, record_measurements
from wbc.app.scenario import Scenario
from wbc.app.summary import timing_us

__all__ = ["PLACO_REQUIREMENT", "bench_peers", "placo_python"]

PLACO_REQUIREMENT = "placo==0.10.2"


def placo_python() -> Path:
    """The Python of PlaCo's virtual environment, made (and PlaCo installed) if missing."""
    folder = cache_folder().parent / "placo-venv"
    python = folder / "bin" / "python"
    if not python.is_file() or subprocess.run(
            [str(python), "-c", "import placo"], capture_output=True).returncode:
        print(f"making PlaCo's virtual environment in {folder} ({PLACO_REQUIREMENT})",
              file=sys.stderr)
        subprocess.run([sys.executable, "-m", "venv", "--clear", str(folder)], check=True)
        subprocess.run([str(python), "-m", "pip", "install", "-q", PLACO_REQUIREMENT],
                       check=True)
    return python


def bench_peers(scenario: Scenario, n_ticks: int, solvers=("proxqp", "daqp")) -> dict:
    """This controller's whole tick with each of ``solvers`` and PlaCo's (median, p99, max
    in us), and their ratios, measured on the same states in one run."""
    rec = record_measurements(scenario, n_ticks, states=True)
    ours = benchmark_solvers(rec, list(solvers))
    robot, spec = rec.robot, rec.robot.spec
    with tempfile.TemporaryDirectory() as tmp:
        states = Path(tmp) / "states.npz"
        np.savez(states, q=np.array([q for q, _ in rec.states]),
                 v=np.array([v for _, v in rec.states]), joints=np.array(robot.joint_names),
                 feet=np.array([f.sole_center_frame for f in spec.feet]),
                 trunk=spec.upper_body, sole=np.array(_sole_rectangle(robot)),
                 q_nominal=robot.nominal_configuration(), mu=rec.params.contact.mu)
        script = Path(__file__).with_name("placo_tick.py")
        done = subprocess.run([str(placo_python()), str(script), str(spec.mjcf_path),
                               str(states)], capture_output=True, text=True)
    if done.returncode:
        raise RuntimeError(f"PlaCo's tick failed: {done.stderr.strip()[-2000:]}")
    placo = json.loads(done.stdout.strip().splitlines()[-1])
    placo_tick = timing_us(np.array(placo["tick_us"]) * 1e-6)
    return {
        "robot": spec.name, "scenario": scenario.name, "ticks": len(rec.states),
        "ours": [{"solver": row["solver"], "whole_tick_us": row["whole_tick_us"],
                  "qp": [row["n"], row["n_eq"], row["n_in"]],
                  "ratio_median": row["whole_tick_us"]["median"] / placo_tick["median"],
                  "ratio_p99": row["whole_tick_us"]["p99"] / placo_tick["p99"]}
                 for row in ours],
        "placo": {"tick_us": placo_tick, "n_variables": placo["n_variables"],
                  "version": placo["placo"]},
    }


def _sole_rectangle(robot) -> tuple[float, float]:
    """PlaCo's planar contact is a rectangle about the contact frame: the largest one the
    sole's corners hold centred on the sole-centre frame (m)."""
    import pinocchio as pin

    q = robot.nominal_configuration()
    pin.framesForwardKinematics(robot.model, robot.data, q)
    foot = robot.feet[0]
    centre = robot.data.oMf[foot.sole_center]
    local = np.array([centre.actInv(robot.data.oMf[c]).translation for c in foot.corners])
    return (2.0 * float(min(local[:, 0].max(), -local[:, 0].min())),
            2.0 * float(min(local[:, 1].max(), -local[:, 1].min())))


def format_peers(result: dict) -> str:
    """The ticks and their ratios, as lines for the terminal."""
    placo = result["placo"]["tick_us"]
    lines = [f"robot {result['robot']}, {result['ticks']} ticks of {result['scenario']}, "
             "median / p99 (us) and the ratio to PlaCo's",
             f"PlaCo {result['placo']['version']} DynamicsSolver "
             f"({result['placo']['n_variables']} variables): {placo['median']:.0f} / "
             f"{placo['p99']:.0f}"]
    for row in result["ours"]:
        tick = row["whole_tick_us"]
        lines.append(f"this controller, {row['solver']} (QP n={row['qp'][0]}): whole tick "
                     f"{tick['median']:.0f} / {tick['p99']:.0f} ({row['ratio_median']:.2f}x "
                     f"median, {row['ratio_p99']:.2f}x p99)")
    return "\n".join(lines)
