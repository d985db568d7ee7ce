# SPDX-License-Identifier: Apache-2.0
"""What a run returns: its summary, its log and whether its success criteria held."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["RunInterrupted", "RunResult"]


@dataclass
class RunResult:
    """A finished run: ``summary`` (as in ``summary.json``), ``log`` (one array per logged
    quantity, a row per control tick) and ``passed`` (the scenario's success criteria)."""

    summary: dict[str, Any]
    log: dict[str, np.ndarray]
    passed: bool


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C during a run, raised once the run so far has been summarized (its summary says
    ``"interrupted": true``) and, with an output directory, written; ``result`` holds it."""

    def __init__(self, result: RunResult):
        super().__init__("run interrupted")
        self.result = result
