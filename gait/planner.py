# SPDX-License-Identifier: Apache-2.0
"""The gait's expensive solves beside the control loop: a planner takes a job (the step
position and duration search, a running cycle, a cyclic gait) and hands its answer back some
ticks later.

A generator submits a job at tick ``k`` and takes the answer at tick ``k + latency_ticks``
(or when it needs it, for a job asked ahead): the searches cost 0.3-1.7 ms and a new running
cycle up to 4 ms, several control periods, while a tick of the loop must stay well inside one.
:class:`ProcessPlanner` solves in a process of its own meanwhile (the machine's cores work at
once: a thread would not, as Pinocchio and ProxSuite hold Python's lock); an answer that is
not there when it is taken (the process still starting, or behind) is solved in the caller's
process then, and counted as late. :class:`InlinePlanner` solves every job in the caller's
process. The answer is a pure function of the job, taken at the same tick whoever solved it:
a run gives the same log with either planner, and on any host; only how long a tick takes
differs.
"""

from __future__ import annotations

import atexit
import itertools
import logging
import socket
import subprocess
import sys
import threading
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from typing import Any

import numpy as np

_log = logging.getLogger(__name__)

__all__ = ["LATE", "InlinePlanner", "Job", "PlannerError", "ProcessPlanner", "solve_job"]


class PlannerError(RuntimeError):
    """The planner's process is gone or a job failed in it."""


@dataclass(frozen=True)
class Job:
    """A solve: ``kind`` (``"step_search"``, ``"two_step_search"``, ``"running_cycle"``,
    ``"cyclic_target"``, ``"sample_phase"``), the solver's construction arguments ``setup`` (its cache key) and
    the solve's ``arguments``."""

    kind: str
    setup: tuple
    arguments: dict = field(default_factory=dict)


def solve_job(job: Job, solvers: dict) -> Any:
    """The answer of ``job``, with the solvers built so far in ``solvers`` (reused)."""
    if job.kind == "prepare":  # build a solver now, not on the tick that needs it
        kind, setup = job.setup
        solve_job(Job(kind, setup, None), solvers)
        return None
    if job.kind == "sample_phase":  # a walking step's samples, built ahead
        from gait.phases import sample_phase

        a = job.arguments
        return sample_phase(a["phase"], np.arange(a["n"]) * a["dt"], a["model"])
    if job.kind == "cyclic_target":  # a walking generator's, built once per setting
        params, dt_s = job.setup
        key = ("cyclic_target", job.setup)  # frozen settings: hashable
        generator = solvers.get(key)
        if generator is None:
            from gait.generator import WalkingPatternGenerator

            generator = solvers[key] = WalkingPatternGenerator(
                params, dt_s, np.array([[0.0, 0.1, 0.0], [0.0, -0.1, 0.0]]), np.zeros(2))
        a = job.arguments
        return (None if a is None
                else generator._cyclic_target_local(a["feet"], a["landed"], a["command"]))
    key = (job.kind, job.setup)
    if job.kind == "running_cycle":
        from gait.running_cycle import RunningCycle

        cycle = RunningCycle(**dict(job.setup))
        for name in ("stiffness", "transitions", "basis", "vertical", "cyclic_start"):
            getattr(cycle, name)  # its cached parts, computed here rather than in the tick
        return cycle
    solver = solvers.get(key)
    if solver is None:
        from gait.step_search import StepSearch, TwoStepSearch

        kinds = {"step_search": StepSearch, "two_step_search": TwoStepSearch}
        if job.kind not in kinds:
            known = sorted([*kinds, "running_cycle", "cyclic_target", "sample_phase", "prepare"])
            raise PlannerError(f"unknown planner job {job.kind!r}; known: {known}")
        solver = solvers[key] = kinds[job.kind](*job.setup)
    return None if job.arguments is None else solver.solve(**job.arguments)


class InlinePlanner:
    """Solves each job when it is submitted, in this process; the answer is taken
    ``latency_ticks`` later all the same (0: at once, the generator's synchronous form)."""

    kind = "inline"

    def __init__(self, latency_ticks: int = 0):
        self.latency_ticks = int(latency_ticks)
        self.late_plans = 0
        self.process_failures = 0
        self._solvers: dict = {}
        self._answers: dict[int, Any] = {}
        self._tickets = itertools.count()

    def submit(self, job: Job) -> int:
        ticket = next(self._tickets)
        self._answers[ticket] = solve_job(job, self._solvers)
        return ticket

    paced = False  # its answers are always there

    def take(self, ticket: int, job: Job | None = None, solve_late: bool = True) -> Any:
        """The answer of the job of ``ticket``."""
        return self._answers.pop(ticket)

    def discard(self, ticket: int) -> None:
        """Forget a job whose answer is no longer wanted."""
        self._answers.pop(ticket, None)

    def prepare(self, kind: str, setup: tuple) -> None:
        """Build the solver of jobs ``(kind, setup)`` now (its first job then costs no more
        than the others)."""
        solve_job(Job("prepare", (kind, setup)), self._solvers)


_NOT_YET = object()
LATE = object()  # ProcessPlanner.take's answer to a job it was told not to solve when late
_LOCAL = -1  # the ticket of a job the planner's process could not take
_GENERATION_SHIFT = 40  # a ticket's bits above this are its process's generation


class ProcessPlanner:
    """Solves jobs in a process of its own (started once per Python process, shared by the
    generators that use it); ``take`` never waits: an answer not there yet is solved in this
    process. A planner process that dies or fails a job is not a fault of the loop: the job
    is solved here (counted in :attr:`process_failures`, logged once), and the next job
    starts a new process.

    Args:
        latency_ticks: the ticks between a job's submission and the taking of its answer.
    """

    kind = "process"

    def __init__(self, latency_ticks: int = 2):
        self.latency_ticks = int(latency_ticks)
        self.late_plans = 0  # answers solved here because the process had not answered yet
        self.process_failures = 0  # jobs solved here because the process died or failed
        self.paced = False  # True: a loop paced by the wall clock takes a late search later
        self._solvers: dict = {}  # for the answers solved here
        self._late: set[int] = set()  # tickets found late and left for a later take

    def submit(self, job: Job) -> int:
        """Hand ``job`` to the planner's process; the ticket to take its answer with (-1:
        the process could not take it, and the answer will be solved here)."""
        try:
            return _shared_worker().submit(job)
        except (PlannerError, OSError) as exc:
            self._failed(exc)
            return _LOCAL

    def take(self, ticket: int, job: Job, solve_late: bool = True) -> Any:
        """The answer of ``job`` (submitted as ``ticket``): the process's if it has come, else
        (counted once in :attr:`late_plans`) solved here now, or with ``solve_late=False``
        :data:`LATE`, and the ticket stays good for a later take. The same answer either way."""
        if ticket != _LOCAL:
            worker = _shared_worker(start=False)
            try:
                if worker is None or worker.generation != ticket >> _GENERATION_SHIFT:
                    raise PlannerError("the planner's process that took the job is gone")
                answer = worker.take(ticket, wait=False)
                if answer is not _NOT_YET:
                    self._late.discard(ticket)
                    return answer
                if ticket not in self._late:
                    self.late_plans += 1
                if not solve_late:
                    self._late.add(ticket)
                    return LATE
                self._late.discard(ticket)
                worker.discard(ticket)
            except PlannerError as exc:
                self._failed(exc)
        return solve_job(job, self._solvers)

    def discard(self, ticket: int) -> None:
        worker = _shared_worker(start=False)
        if ticket != _LOCAL and worker is not None:
            worker.discard(ticket)

    def prepare(self, kind: str, setup: tuple) -> None:
        """Build the solver of jobs ``(kind, setup)`` now, in the planner's process and here
        (for an answer solved here when the process is late)."""
        job = Job("prepare", (kind, setup))
        self.discard(self.submit(job))
        solve_job(job, self._solvers)

    def _failed(self, exc: Exception) -> None:
        if self.process_failures == 0:
            _log.warning("gait planner: %s; its jobs are solved in the control loop's "
                         "process until a new planner process answers", exc)
        self.process_failures += 1


def _serve(connection) -> None:
    """The planner's process: answers each ``(ticket, job)`` with ``(ticket, ok, answer)``."""
    solvers: dict = {}
    while True:
        try:
            message = connection.recv()
        except EOFError:
            return
        if message is None:
            return
        ticket, job = message
        try:
            connection.send((ticket, True, solve_job(job, solvers)))
        except Exception as exc:  # noqa: BLE001 - the caller decides what a failure means
            connection.send((ticket, False, f"{type(exc).__name__}: {exc}"))


def _main() -> None:
    """``python -m gait.planner FD``: serve jobs on the socket ``FD``."""
    _serve(Connection(int(sys.argv[1])))


class _Worker:
    """The planner's process, started as ``python -m gait.planner`` (not by multiprocessing's
    spawn, which runs the caller's main module again: a script without a main guard would
    start its run anew in the planner), on one end of a socket pair."""

    def __init__(self, generation: int = 0):
        self.generation = generation
        ours, theirs = socket.socketpair()
        self._process = subprocess.Popen(
            [sys.executable, "-m", "gait.planner", str(theirs.fileno())],
            pass_fds=(theirs.fileno(),), stdin=subprocess.DEVNULL)
        theirs.close()
        self._connection = Connection(ours.detach())
        self._tickets = itertools.count(generation << _GENERATION_SHIFT)
        self._answers: dict[int, tuple[bool, Any]] = {}
        self._discarded: set[int] = set()
        self._lock = threading.Lock()

    @property
    def alive(self) -> bool:
        return self._process.poll() is None

    def submit(self, job: Job) -> int:
        ticket = next(self._tickets)
        try:
            self._connection.send((ticket, job))
        except (BrokenPipeError, OSError) as exc:
            raise PlannerError(f"the planner's process is gone: {exc}") from None
        return ticket

    def _receive(self, block: bool) -> bool:
        if not block and not self._connection.poll():
            return False
        try:
            ticket, ok, answer = self._connection.recv()
        except (EOFError, OSError) as exc:
            raise PlannerError(f"the planner's process is gone: {exc}") from None
        if ticket in self._discarded:
            self._discarded.discard(ticket)
        else:
            self._answers[ticket] = (ok, answer)
        return True

    def take(self, ticket: int, wait: bool) -> Any:
        with self._lock:
            while ticket not in self._answers:
                if not self._receive(block=wait) and not wait:
                    return _NOT_YET
            ok, answer = self._answers.pop(ticket)
        if not ok:
            raise PlannerError(f"a planner job failed: {answer}")
        return answer

    def discard(self, ticket: int) -> None:
        with self._lock:
            if self._answers.pop(ticket, None) is None:
                self._discarded.add(ticket)

    def close(self) -> None:
        try:
            self._connection.send(None)
        except (BrokenPipeError, OSError):
            pass
        try:
            self._process.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            self._process.kill()


_WORKER: _Worker | None = None


def _shared_worker(start: bool = True) -> _Worker | None:
    """This process's planner process; a new one if it is gone and ``start``."""
    global _WORKER
    if _WORKER is None or not _WORKER.alive:
        if not start:
            return None
        generation = 0 if _WORKER is None else _WORKER.generation + 1
        _WORKER = _Worker(generation)
        atexit.register(_WORKER.close)
    return _WORKER


if __name__ == "__main__":
    _main()
