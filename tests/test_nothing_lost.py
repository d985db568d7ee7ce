# SPDX-License-Identifier: Apache-2.0
"""Nothing lost: Ctrl-C keeps the run so far, bad output paths and durations are refused
before anything runs, malformed scenario files are named with their line, and a long run's
log streams to disk with its memory bounded."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from wbc.app.log import TickLog, load_log
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.errors import ConfigError

WBC = [sys.executable, "-m", "wbc.app.cli"]


def _wbc(*args, timeout=300):
    return subprocess.run([*WBC, *args], capture_output=True, text=True, timeout=timeout)


def test_ctrl_c_writes_the_run_so_far_and_exits_130_without_a_traceback(tmp_path):
    out = tmp_path / "run"
    # SIGINT at its default in the child even where this test runs with it ignored (a shell
    # starts background jobs so, and Python then installs no KeyboardInterrupt handler)
    proc = subprocess.Popen([*WBC, "run", "walk-in-place", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    stream = out / f".log-stream-{proc.pid}"
    deadline = time.monotonic() + 240
    # wait until the closed loop runs (its log streams to disk), then interrupt it
    while not (stream.is_dir() and any(stream.iterdir())) and time.monotonic() < deadline:
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr and "interrupted" in stderr
    # the printed summary says what ran, not a verdict on what did not, and no "nan"
    assert "result          interrupted (not judged)" in stdout
    assert "FAILED" not in stdout and "nan" not in stdout and "FAIL " not in stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["passed"] is False
    log, _ = load_log(out / "log.npz")
    assert log["time_s"].size >= 2000  # the streamed blocks and the last partial one
    assert summary["duration_s"] == pytest.approx(log["time_s"][-1] - log["time_s"][0])
    assert not stream.exists()


@pytest.mark.parametrize("out", ["/proc/no-such-dir", "FILE/sub"])
def test_an_unwritable_out_is_refused_before_the_simulation_starts(tmp_path, out):
    (tmp_path / "FILE").write_text("")
    out = out.replace("FILE", str(tmp_path / "FILE"))
    done = _wbc("run", "stand", "--out", out)
    assert done.returncode == 2
    assert out in done.stderr and "Traceback" not in done.stderr
    assert "wrote" not in done.stdout and "real time" not in done.stdout


@pytest.mark.parametrize("value", ["0", "-1", "nan"])
def test_a_duration_that_is_not_positive_is_refused(value):
    done = _wbc("run", "stand-push", "--set", f"duration_s={value}")
    assert done.returncode == 2 and "duration_s" in done.stderr
    assert "Traceback" not in done.stderr


def test_a_malformed_scenario_file_is_named_with_its_line(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text('name = "mine"\ncontroller = "balance"\nduration_s = = 2\n')
    done = _wbc("run", str(path))
    assert done.returncode == 2
    assert str(path) in done.stderr and "line 3" in done.stderr
    with pytest.raises(ConfigError, match="no scenario file"):
        load_scenario(str(tmp_path / "missing.toml"))


def test_a_scenario_file_of_ones_own_runs(tmp_path):
    text = load_scenario("stand").tree
    path = tmp_path / "short-stand.toml"
    path.write_text(f'name = "short-stand"\ncontroller = "{text["controller"]}"\n'
                    'duration_s = 0.3\n')
    result = run_scenario(load_scenario(str(path)))
    assert result.summary["duration_s"] == pytest.approx(0.299, abs=2e-3)


def test_the_log_streams_in_bounded_blocks(tmp_path):
    rows = 3 * TickLog.SPILL_BLOCK_ROWS + 17
    log = TickLog(spill_dir=tmp_path / "s")
    held = set()
    for k in range(rows):
        log.append({"t": k * 1e-3, "x": np.array([k, -k, 2.0 * k])})
        held.add(sum(b.nbytes for b in log._block.values()))
    assert held == {TickLog.SPILL_BLOCK_ROWS * 4 * 8}  # one block, all along
    spilled = tmp_path / "s" / "x.f64"
    assert spilled.stat().st_size == 3 * TickLog.SPILL_BLOCK_ROWS * 24
    arrays = log.arrays()
    assert arrays["t"].shape == (rows,) and arrays["x"].shape == (rows, 3)
    np.testing.assert_array_equal(arrays["x"][:, 1], -np.arange(rows))
    assert spilled.stat().st_size == rows * 24
    log.save(tmp_path / "log.npz")
    saved, _ = load_log(tmp_path / "log.npz")
    np.testing.assert_array_equal(saved["x"], arrays["x"])


def test_a_closed_loop_run_streams_its_log_and_its_memory_stays_one_block(tmp_path,
                                                                          monkeypatch):
    """A shortened soak: 3 s of walking in place, the log streamed in 500-row blocks. The
    bytes the log holds in memory stay one block; the bytes on disk grow with the run."""
    monkeypatch.setattr(TickLog, "SPILL_BLOCK_ROWS", 500)
    seen = []
    original = TickLog.append

    def watch(self, row):
        original(self, row)
        if self.spill_dir is not None:
            files = list(self.spill_dir.glob("*.f64"))
            seen.append((sum(b.nbytes for b in self._block.values()),
                         sum(f.stat().st_size for f in files)))

    monkeypatch.setattr(TickLog, "append", watch)
    scenario = apply_overrides(load_scenario("walk-in-place"), ["duration_s=3.0"])
    result = run_scenario(scenario, out_dir=tmp_path / "soak")
    in_memory = {m for m, _ in seen}
    assert len(in_memory) == 1  # flat
    on_disk = [d for _, d in seen]
    assert on_disk[-1] >= 5 * next(iter(in_memory)) and on_disk == sorted(on_disk)
    log, _ = load_log(tmp_path / "soak" / "log.npz")
    assert log["time_s"].size == 3000 == result.log["time_s"].size
    np.testing.assert_array_equal(log["com_world"], result.log["com_world"])
    assert "estimate_drift_m" in result.summary


def test_lateral_walking_speed_is_a_setting_of_the_walking_scenarios():
    scenario = apply_overrides(load_scenario("walk-forward"), ["gait.lateral_kmh=0.5"])
    assert scenario.gait_schedule.command.lateral_speed_m_s == pytest.approx(0.5 / 3.6)


def test_two_runs_into_one_directory_at_once_both_finish(tmp_path):
    """Each run streams its log to a directory of its own process (``.log-stream-PID``) and
    writes its files whole (to a file of its own, then renamed): two at once into the same
    ``--out`` do not append to, or delete, each other's stream, nor write into one file."""
    out = tmp_path / "run"
    args = [*WBC, "run", "stand", "--set", "duration_s=2.5", "--out", str(out)]
    procs = [subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    results = [p.communicate(timeout=300) for p in procs]
    for proc, (_, stderr) in zip(procs, results):
        assert proc.returncode == 0, stderr
    log, _ = load_log(out / "log.npz")
    assert log["time_s"].size == 2500  # one run's rows, not both interleaved
    assert json.loads((out / "summary.json").read_text())["passed"] is True
    assert not list(out.glob(".log-stream*")) and not list(out.glob(".*.partial"))
