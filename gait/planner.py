# SPDX-License-Identifier: Apache-2.0
"""The gait's expensive solves beside the control loop: a planner takes a job (the step
position and duration search, a running cycle) and hands its answer back a fixed number of
ticks later.

A generator submits a job at tick ``k`` and takes the answer at tick ``k + latency_ticks``:
the searches cost 0.3-1.7 ms and a new running cycle up to 4 ms, several control periods,
while a tick of the loop must stay well inside one. With :class:`ProcessPlanner` the job runs
in a process of its own meanwhile (the two machines' cores work at once: a thread would not,
as Pinocchio and ProxSuite hold Python's lock); with :class:`InlinePlanner` it runs at
submission, in the caller's process. Either way the answer is a pure function of the job, and
it is taken at the same tick: a run gives the same log with both, and on any host. Only a
planner asked not to wait (``wait=False``, a loop paced by the wall clock) may find an answer
not there yet at its tick; it then counts a late plan and the generator asks again on the
next tick.
"""

from __future__ import annotations

import atexit
import itertools
import socket
import subprocess
import sys
import threading
from multiprocessing.connection import Connection
from dataclasses import dataclass, field
from typing import Any

__all__ = ["InlinePlanner", "Job", "PlannerError", "ProcessPlanner", "shared_process_planner",
           "solve_job"]


class PlannerError(RuntimeError):
    """The planner's process is gone or a job failed in it."""


@dataclass(frozen=True)
class Job:
    """A solve: ``kind`` (``"step_search"``, ``"two_step_search"``, ``"running_cycle"``), the
    solver's construction arguments ``setup`` (its cache key) and the solve's ``arguments``."""

    kind: str
    setup: tuple
    arguments: dict = field(default_factory=dict)


def solve_job(job: Job, solvers: dict) -> Any:
    """The answer of ``job``, with the solvers built so far in ``solvers`` (reused)."""
    if job.kind == "prepare":  # build a solver now, not on the tick that needs it
        kind, setup = job.setup
        solve_job(Job(kind, setup, None), solvers)
        return None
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
            raise PlannerError(f"unknown planner job {job.kind!r}; known: "
                               f"{sorted(kinds) + ['running_cycle']}")
        solver = solvers[key] = kinds[job.kind](*job.setup)
    return None if job.arguments is None else solver.solve(**job.arguments)


class InlinePlanner:
    """Solves each job when it is submitted, in this process; the answer is taken
    ``latency_ticks`` later all the same (0: at once, the generator's synchronous form)."""

    def __init__(self, latency_ticks: int = 0):
        self.latency_ticks = int(latency_ticks)
        self.late_plans = 0
        self._solvers: dict = {}
        self._answers: dict[int, Any] = {}
        self._tickets = itertools.count()

    def submit(self, job: Job) -> int:
        ticket = next(self._tickets)
        self._answers[ticket] = solve_job(job, self._solvers)
        return ticket

    def take(self, ticket: int, wait: bool = True) -> Any:
        return self._answers.pop(ticket)

    def discard(self, ticket: int) -> None:
        """Forget a job whose answer is no longer wanted."""
        self._answers.pop(ticket, None)

    def prepare(self, kind: str, setup: tuple) -> None:
        """Build the solver of jobs ``(kind, setup)`` now (its first job then costs no more
        than the others)."""
        solve_job(Job("prepare", (kind, setup)), self._solvers)


_NOT_YET = object()


class ProcessPlanner:
    """Solves jobs in a process of its own (spawned once, shared by the generators that use
    it); ``take`` waits for an answer, unless told not to.

    Args:
        latency_ticks: the ticks between a job's submission and the taking of its answer.
    """

    def __init__(self, latency_ticks: int = 2):
        self.latency_ticks = int(latency_ticks)
        self.late_plans = 0
        self._worker = _shared_worker()

    def submit(self, job: Job) -> int:
        return self._worker.submit(job)

    def take(self, ticket: int, wait: bool = True) -> Any:
        answer = self._worker.take(ticket, wait)
        if answer is _NOT_YET:
            self.late_plans += 1
            return None
        return answer

    def discard(self, ticket: int) -> None:
        self._worker.discard(ticket)

    def prepare(self, kind: str, setup: tuple) -> None:
        """Have the planner's process build the solver of jobs ``(kind, setup)`` now."""
        self._worker.discard(self._worker.submit(Job("prepare", (kind, setup))))

    def with_latency(self, latency_ticks: int) -> ProcessPlanner:
        """A planner on the same process with another latency."""
        return ProcessPlanner(latency_ticks)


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

    def __init__(self):
        ours, theirs = socket.socketpair()
        self._process = subprocess.Popen(
            [sys.executable, "-m", "gait.planner", str(theirs.fileno())],
            pass_fds=(theirs.fileno(),), stdin=subprocess.DEVNULL)
        theirs.close()
        self._connection = Connection(ours.detach())
        self._tickets = itertools.count()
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


def _shared_worker() -> _Worker:
    global _WORKER
    if _WORKER is None or not _WORKER.alive:
        _WORKER = _Worker()
        atexit.register(_WORKER.close)
    return _WORKER


def shared_process_planner(latency_ticks: int) -> ProcessPlanner:
    """A :class:`ProcessPlanner` on this process's one planner process (started on first
    use)."""
    return ProcessPlanner(latency_ticks)


if __name__ == "__main__":
    _main()
