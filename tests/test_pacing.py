"""``wbc run --realtime``: the loop held to the wall clock (wbc.app.pacing), on a clock the
test drives."""

import pytest

import wbc.app.pacing as pacing
from wbc.app.pacing import WallClockPacer
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario


class _Clock:
    def __init__(self):
        self.now, self.slept = 100.0, []

    def perf_counter(self):
        return self.now

    def sleep(self, seconds):
        self.slept.append(seconds)
        self.now += seconds


@pytest.fixture
def clock(monkeypatch):
    c = _Clock()
    monkeypatch.setattr(pacing.time, "perf_counter", c.perf_counter)
    monkeypatch.setattr(pacing.time, "sleep", c.sleep)
    return c


def test_each_tick_is_slept_out_to_its_slot(clock):
    pacer = WallClockPacer(0.001)
    pacer.start()
    for work_s in (0.0004, 0.0007, 0.0001):
        clock.now += work_s
        pacer.end_tick()
    assert clock.slept == pytest.approx([0.0006, 0.0003, 0.0009])
    assert clock.now == pytest.approx(100.003)  # three slots, no drift
    assert pacer.deadline_misses == 0


def test_a_late_tick_is_counted_and_the_slots_start_again_from_it(clock):
    pacer = WallClockPacer(0.001)
    pacer.start()
    clock.now += 0.0025  # a tick of 2.5 ms
    pacer.end_tick()
    clock.now += 0.0002
    pacer.end_tick()
    assert clock.slept == pytest.approx([0.0008])  # no race to catch up
    summary = pacer.summary()
    assert summary["deadline_misses"] == 1 and summary["ticks"] == 2
    assert summary["worst_overrun_ms"] == pytest.approx(1.5)


def test_a_period_must_be_positive():
    with pytest.raises(ValueError, match="period_s"):
        WallClockPacer(0.0)


def test_a_paced_run_reports_its_slots_and_its_planner(monkeypatch):
    """A short paced walk on the real clock: every tick counted (how many missed depends on
    the host, so it is only reported, and a miss comes with an overrun), the planner told to
    use late answers later; unpaced, it is not, and there is no ``realtime`` entry."""
    import wbc.app.runner as runner

    made = []
    make = runner._make_controller
    monkeypatch.setattr(runner, "_make_controller", lambda *a: made.append(make(*a)) or made[-1])
    scenario = apply_overrides(load_scenario("push-in-place"), ["duration_s=0.4"])
    summary = run_scenario(scenario, realtime=True).summary
    assert summary["realtime"]["ticks"] == 400
    assert (summary["realtime"]["deadline_misses"] > 0) == (
        summary["realtime"]["worst_overrun_ms"] > 0)
    assert summary["planner"]["kind"] == "process" and summary["planner"]["latency_ticks"] == 2
    assert made[-1].planner.paced
    unpaced = run_scenario(scenario).summary
    assert "realtime" not in unpaced and not made[-1].planner.paced
