"""The gait planner (gait.planner): an answer is the job's whoever solves it, and a planner
process that is late, dies or fails a job costs the loop time, not the answer nor the run."""

import time

import numpy as np
import pytest

import gait.planner as planner_module
from gait.planner import LATE, InlinePlanner, Job, PlannerError, ProcessPlanner

SETUP = (3.5, 0.1, 0.001)  # omega (1/s), double support (s), tick (s)


def _search(shift_x_m: float) -> Job:
    return Job("step_search", SETUP, dict(
        q0=np.array([0.05 + shift_x_m, 0.02]), p_ss=np.zeros(2), a=np.array([0.1, 0.0]),
        l_nom=np.array([0.2, -0.18]), b_offset=np.array([0.05, 0.03]),
        q_offset=np.array([0.01, 0.0]), t_nom=0.3, t_min=0.2, t_max=0.5,
        dl_min=np.array([-0.2, -0.1]), dl_max=np.array([0.2, 0.1])))


def _same(a, b) -> None:
    assert a.solved and b.solved
    np.testing.assert_array_equal(a.dL, b.dL)
    assert (a.t_ss, a.residual_m) == (b.t_ss, b.residual_m)


def _answered(planner: ProcessPlanner, job: Job):
    ticket = planner.submit(job)
    time.sleep(1.0)  # well past the solve (about a millisecond once built)
    return planner.take(ticket, job)


@pytest.fixture
def inline():
    return InlinePlanner()


def _inline_answer(inline: InlinePlanner, job: Job):
    return inline.take(inline.submit(job))


def test_the_process_answers_as_the_loops_own_process_does(inline):
    planner = ProcessPlanner(2)
    planner.prepare("step_search", SETUP)
    for shift in (0.0, 0.03, -0.04):
        job = _search(shift)
        _same(_answered(planner, job), _inline_answer(inline, job))
    assert (planner.late_plans, planner.process_failures) == (0, 0)
    assert _inline_answer(inline, _search(0.03)).dL[0] != _inline_answer(inline, _search(0.0)).dL[0]


class _NeverAnswers:
    generation = 0

    def submit(self, job):
        return 7

    def take(self, ticket, wait):
        return planner_module._NOT_YET

    def discard(self, ticket):
        self.discarded = ticket


def test_an_answer_not_there_yet_is_solved_in_the_loop_and_counted_late(monkeypatch, inline):
    worker = _NeverAnswers()
    monkeypatch.setattr(planner_module, "_shared_worker", lambda start=True: worker)
    planner = ProcessPlanner(2)
    job = _search(0.02)
    ticket = planner.submit(job)
    _same(planner.take(ticket, job), _inline_answer(inline, job))
    assert planner.late_plans == 1 and worker.discarded == ticket  # its late answer dropped


def test_a_planner_process_that_dies_costs_no_answer_and_is_replaced(inline, caplog):
    planner = ProcessPlanner(2)
    job = _search(-0.02)
    _answered(planner, job)  # the process is up and has built the search
    dead = planner_module._shared_worker()
    ticket = planner.submit(job)
    dead._process.kill()
    dead._process.wait()
    _same(planner.take(ticket, job), _inline_answer(inline, job))
    assert planner.process_failures == 1
    assert "solved in the control loop" in caplog.text
    _same(_answered(planner, job), _inline_answer(inline, job))  # a new process answers
    assert planner_module._shared_worker().generation == dead.generation + 1
    assert planner.process_failures == 1


def test_a_job_that_fails_fails_as_it_would_in_the_loop():
    planner = ProcessPlanner(2)
    job = Job("no_such_search", SETUP, {})
    ticket = planner.submit(job)
    time.sleep(0.5)
    with pytest.raises(PlannerError, match="unknown planner job 'no_such_search'"):
        planner.take(ticket, job)


class _AnswersOnThirdTake(_NeverAnswers):
    def __init__(self, answer):
        self.answer, self.takes = answer, 0

    def take(self, ticket, wait):
        self.takes += 1
        return self.answer if self.takes == 3 else planner_module._NOT_YET


def test_a_paced_loop_takes_a_late_answer_when_it_comes(monkeypatch, inline):
    """``solve_late=False`` (a loop held to the wall clock): LATE until the process answers,
    the plan counted late once, and nothing solved in the loop meanwhile."""
    job = _search(0.01)
    worker = _AnswersOnThirdTake(_inline_answer(inline, job))
    monkeypatch.setattr(planner_module, "_shared_worker", lambda start=True: worker)
    monkeypatch.setattr(planner_module, "solve_job", None)  # would fail if called
    planner = ProcessPlanner(2)
    ticket = planner.submit(job)
    assert planner.take(ticket, job, solve_late=False) is LATE
    assert planner.take(ticket, job, solve_late=False) is LATE
    _same(planner.take(ticket, job, solve_late=False), worker.answer)
    assert planner.late_plans == 1
