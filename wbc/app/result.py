# SPDX-License-Identifier: Apache-2.0
"""What a run returns: its summary, its log and whether its success criteria held."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["RunResult"]


@dataclass
class RunResult:
    """A finished run: ``summary`` (as in ``summary.json``), ``log`` (one array per logged
    quantity, a row per control tick) and ``passed`` (the scenario's success criteria)."""

    summary: dict[str, Any]
    log: dict[str, np.ndarray]
    passed: bool
