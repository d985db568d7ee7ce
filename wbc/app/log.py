# SPDX-License-Identifier: Apache-2.0
"""One log row per control tick, saved as ``.npz`` (arrays with names, units alongside)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

__all__ = ["TickLog", "load_log"]


class TickLog:
    """Collects rows of named scalars and arrays; every row must have the same keys.

    ``units`` maps a key to its unit string; it is saved with the arrays under ``__units__``.
    """

    def __init__(self) -> None:
        self._columns: dict[str, list] = {}
        self.units: dict[str, str] = {}
        self.n_rows = 0

    def append(self, row: dict[str, float | np.ndarray]) -> None:
        if self.n_rows and row.keys() != self._columns.keys():
            extra = sorted(set(row) ^ set(self._columns))
            raise KeyError(f"log row keys differ from the first row's: {extra}")
        for key, value in row.items():
            self._columns.setdefault(key, []).append(np.array(value, dtype=float, copy=True))
        self.n_rows += 1

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.stack(v) for k, v in self._columns.items()}

    def save(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(path, __units__=np.array(json.dumps(self.units)), **self.arrays())


def load_log(path: Path) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Arrays and units of a saved log."""
    with np.load(path) as f:
        units = json.loads(str(f["__units__"])) if "__units__" in f else {}
        return {k: f[k] for k in f.files if k != "__units__"}, units
