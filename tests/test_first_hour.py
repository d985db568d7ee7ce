# SPDX-License-Identifier: Apache-2.0
"""What a new user types in the first hour: bad paths and names exit 2 with one clear line
before anything is simulated and leave nothing behind; the solver is named as the README
names it and always reported; an interrupted run says so."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import wbc.app.runner as runner
from wbc.app.cli import main
from wbc.app.criteria import CRITERIA
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.control.qp.solvers import check_solver_name
from wbc.errors import ConfigError
from wbc.sim.video import VideoError


@pytest.fixture
def no_simulation(monkeypatch):
    """Fail the test if a run starts."""
    def refuse(*args, **kwargs):
        raise AssertionError("a run was started")
    monkeypatch.setattr(runner, "run_scenario", refuse)


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("wbc: error: ")
    return err[0]


@pytest.mark.parametrize("option, path", [("--record", "/proc/x.html"),
                                          ("--video", "/proc/x.mp4"),
                                          ("--record", "/etc/hostname/x.html")])
def test_an_output_file_that_cannot_be_written_is_refused_before_the_run(
        option, path, tmp_path, capsys, no_simulation):
    out = tmp_path / "runs" / "g"
    assert main(["run", "stand-push", option, path, "--out", str(out)]) == 2
    line = _one_error_line(capsys)
    assert option in line and path in line
    assert not (tmp_path / "runs").exists()  # nothing left behind


def test_a_record_file_in_folders_not_made_yet_is_accepted_and_the_check_makes_none(
        tmp_path, monkeypatch):
    from wbc.app.paths import check_writable_file

    target = tmp_path / "a" / "b" / "run.html"
    assert check_writable_file(target, "--record") == target
    assert not (tmp_path / "a").exists()
    with pytest.raises(ConfigError, match="is a directory"):
        check_writable_file(tmp_path, "--record")


def test_an_output_directory_that_cannot_be_written_is_refused(capsys, no_simulation):
    assert main(["run", "stand", "--out", "/proc/wbc-run"]) == 2
    assert "/proc/wbc-run" in _one_error_line(capsys)


def test_a_video_that_fails_to_start_leaves_no_folder_and_no_log_stream(
        tmp_path, capsys, monkeypatch):
    import wbc.app.runner as runner_module

    def no_renderer(*args, **kwargs):
        raise VideoError("offscreen rendering is unavailable (test)")
    monkeypatch.setattr(runner_module, "VideoRecorder", no_renderer)
    out = tmp_path / "runs" / "v"
    assert main(["run", "stand", "--video", str(tmp_path / "v.mp4"), "--out", str(out)]) == 2
    assert "offscreen rendering" in _one_error_line(capsys)
    assert not out.exists() and not (tmp_path / "runs").exists()

    out.mkdir(parents=True)  # a folder that was there stays, without a stream in it
    assert main(["run", "stand", "--video", str(tmp_path / "v.mp4"), "--out", str(out)]) == 2
    assert out.is_dir() and list(out.iterdir()) == []


def test_a_misspelt_criterion_in_a_scenario_file_is_named_with_the_valid_ones(
        tmp_path, capsys, no_simulation):
    text = load_scenario("stand").tree
    path = tmp_path / "mine.toml"
    path.write_text(f'name = "mine"\ncontroller = "balance"\nduration_s = 1.0\n'
                    f'description = "{text["description"]}"\n'
                    "[criteria]\nmax_inclinaton_deg = 5.0\n")
    out = tmp_path / "runs" / "mine"
    assert main(["run", str(path), "--out", str(out)]) == 2
    line = _one_error_line(capsys)
    assert "'max_inclinaton_deg'" in line and "did you mean 'max_inclination_deg'" in line
    assert all(name in line for name in CRITERIA)
    assert not out.exists()


def test_a_criterion_limit_that_is_not_a_number_is_named(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text('name = "mine"\ncontroller = "balance"\nduration_s = 1.0\n'
                    '[criteria]\nmax_inclination_deg = "small"\n')
    with pytest.raises(ConfigError, match=r"criteria.max_inclination_deg='small'"):
        load_scenario(str(path))


def test_every_criterion_is_listed_by_wbc_criteria(capsys):
    assert main(["criteria"]) == 0
    out = capsys.readouterr().out
    assert all(name in out for name in CRITERIA)


def test_a_misspelt_key_gets_the_closest_one_and_where_the_keys_are_listed(capsys):
    assert main(["run", "push-in-place", "--set", "push.forse_n=100"]) == 2
    line = _one_error_line(capsys)
    assert "did you mean 'push.force_n'" in line
    assert "wbc scenarios push-in-place" in line
    assert len(line) < 250  # one line a terminal shows, not the 126 keys
    assert main(["scenarios", "push-in-place"]) == 0
    listing = capsys.readouterr().out
    assert "push.force_n" in listing and "stabilizer.stab_omega_rad_s" in listing


def test_a_criterion_the_scenario_leaves_out_can_be_set():
    scenario = apply_overrides(load_scenario("stand"), ["criteria.max_steps=0"])
    assert scenario.criteria["max_steps"] == 0.0


@pytest.mark.parametrize("given", ["proxsuite", "ProxSuite", "proxqp", "PROXQP"])
def test_the_default_solver_is_known_by_its_package_name_too(given):
    assert check_solver_name(given) == "proxqp"


def test_the_solver_is_recorded_and_printed_also_when_it_is_the_default(tmp_path, capsys):
    assert main(["run", "stand", "--set", "duration_s=0.2", "--out", str(tmp_path)]) == 0
    assert "QP solver       proxqp" in capsys.readouterr().out
    assert json.loads((tmp_path / "summary.json").read_text())["solver"] == "proxqp"
    assert main(["run", "stand", "--set", "duration_s=0.2", "--solver", "ProxSuite",
                 "--json", "--out", str(tmp_path)]) == 0
    assert json.loads(capsys.readouterr().out)["solver"] == "proxqp"


def test_an_unknown_solver_lists_the_package_names_too(capsys):
    assert main(["run", "stand", "--solver", "proxsuit"]) == 2
    line = _one_error_line(capsys)
    assert "'proxsuit'" in line and "proxsuite for proxqp" in line


def test_a_walk_without_a_landing_yet_prints_no_nan():
    from wbc.app.summary import walking_lines

    nan = float("nan")
    summary = {"walking": {"steps_planned": 1, "max_landing_error_m": nan,
                           "mean_landing_error_m": nan, "com_tracking_max_m": 0.0004,
                           "com_tracking_rms_m": 0.0002}}
    line, = walking_lines(summary)
    assert "no landing yet" in line and "nan" not in line and "0.4 mm" in line


def test_the_cop_edge_fraction_is_the_way_from_the_desired_zmp_to_the_edge():
    """Against the fractions worked out by hand on a 0.2 x 0.1 m box."""
    import numpy as np

    from wbc.app.summary import cop_edge_fraction

    box = np.array([[[-0.1, -0.05], [0.1, 0.05]]] * 4)
    zmp = np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.0, 0.0, 0.0], [0.099, 0.0, 0.0]])
    cop = np.array([[0.05, -0.01],    # x: 0.05 of 0.1 ahead; y: 0.01 of 0.05 to the right
                    [0.08, 0.045],    # x: 0.03 of 0.05 ahead; y: 0.045 of 0.05: 0.9
                    [np.nan, np.nan],  # in flight: nothing
                    [0.0995, 0.0]])   # x within 1 mm of the edge: does not count
    log = {"cop_cmd": cop, "zmp_des": zmp, "support_box": box}
    assert cop_edge_fraction(log) == pytest.approx(0.9)
    assert np.isnan(cop_edge_fraction({k: v[2:3] for k, v in log.items()}))


def test_json_output_is_json_alone_when_a_solver_prints_from_c():
    """OSQP's polishing notes are printed by its compiled code on the process's stdout, one
    per solve; with ``--json`` they go to stderr and stdout parses (a subprocess: the file
    descriptors themselves are what is checked)."""
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "wbc.app.cli", "bench-qp", "--scenario",
                           "stand-push", "--ticks", "30", "--solvers", "osqp", "--json"],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "Polishing" in done.stderr  # the notes were printed, and not where the JSON is
    assert [s["solver"] for s in json.loads(done.stdout)["solvers"]] == ["osqp"]


def test_a_recovery_the_run_ended_before_is_not_judged_a_recovery():
    """A run shortened to end before its push ends has shown no recovery: infinite, so the
    criterion fails, where it used to read 0 s and pass. Against a hand-made inclination:
    above 0.2 deg up to 1.5 s, below after it."""
    from wbc.app.criteria import recovery_time_s

    t = np.arange(0.0, 3.0, 0.001)
    log = {"time_s": t, "inclination_deg": np.where(t < 1.5, 1.0, 0.1)}
    assert recovery_time_s(log, 0.2, after_s=1.1) == pytest.approx(0.4, abs=1e-9)
    assert recovery_time_s(log, 0.2, after_s=2.0) == 0.0  # already below when the push ends
    assert recovery_time_s(log, 0.2, after_s=3.2) == math.inf  # the run ended before
    still_up = {"time_s": t, "inclination_deg": np.ones_like(t)}
    assert recovery_time_s(still_up, 0.2, after_s=1.1) == math.inf
