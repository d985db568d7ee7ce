# SPDX-License-Identifier: Apache-2.0
"""One log row per control tick, saved as ``.npz`` (arrays with names, units alongside)."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
from collections.abc import Iterator
from pathlib import Path

import numpy as np

__all__ = ["TickLog", "load_log", "written_whole"]


class TickLog:
    """Collects rows of named scalars and arrays; every row must have the same keys, and each
    key the same shape in every row.

    The first row fixes the keys and their shapes; each key then gets a float64 block of
    ``(rows, *shape)`` that the rows are written into in place (booleans and integers become
    floats), and a full block is followed by a new, larger one, so an append costs one array
    assignment per key and nothing is copied while the log grows.

    Args:
        expected_rows: rows to reserve at the first append (the run's tick count, if known);
            the log grows beyond it when needed.
        spill_dir: a directory to stream the log to: each key's full blocks are appended to
            a raw file there (``KEY.f64``) and the block is reused, so the log's memory stays
            at one block of :attr:`SPILL_BLOCK_ROWS` rows however long the run;
            :meth:`arrays` then returns read-only memory maps of those files.

    ``units`` maps a key to its unit string; it is saved with the arrays under ``__units__``.
    """

    MIN_BLOCK_ROWS = 1024
    SPILL_BLOCK_ROWS = 2000

    def __init__(self, expected_rows: int | None = None, spill_dir: Path | None = None) -> None:
        self.spill_dir = None if spill_dir is None else Path(spill_dir)
        if self.spill_dir is not None:
            self.spill_dir.mkdir(parents=True, exist_ok=True)
            expected_rows = self.SPILL_BLOCK_ROWS
        self.units: dict[str, str] = {}
        self.n_rows = 0
        self._expected = max(int(expected_rows), 1) if expected_rows else self.MIN_BLOCK_ROWS
        self._shapes: dict[str, tuple[int, ...]] = {}  # each key's shape, from the first row
        self._array_shapes: tuple[tuple[str, tuple[int, ...]], ...] = ()  # the non-scalar keys
        self._done: dict[str, list[np.ndarray]] = {}  # full blocks per key
        self._block: dict[str, np.ndarray] = {}  # the block being written, per key
        self._row = 0  # next row in the current block
        self._block_rows = 0

    def append(self, row: dict[str, float | np.ndarray]) -> None:
        if self._row == self._block_rows:  # the first row, or the block is full
            if not self.n_rows:
                self._learn(row)
            self._new_block()
        block, i = self._block, self._row
        if row.keys() != block.keys():
            extra = sorted(set(row) ^ set(block))
            raise KeyError(f"log row keys differ from the first row's: {extra}")
        try:
            for key, value in row.items():
                block[key][i] = value
            # an array smaller than the first row's would broadcast into the row silently
            for key, shape in self._array_shapes:
                value = row[key]  # a list or tuple has no .shape: ask numpy
                if getattr(value, "shape", None) != shape and np.shape(value) != shape:
                    raise ValueError(key)
        except (TypeError, ValueError, AttributeError):
            self._reject(row)
        self._row = i + 1
        self.n_rows += 1

    def _learn(self, row: dict[str, float | np.ndarray]) -> None:
        shapes = {key: np.shape(np.asarray(value, dtype=float)) for key, value in row.items()}
        self._shapes = shapes
        self._array_shapes = tuple((k, shape) for k, shape in shapes.items() if shape)
        self._done = {key: [] for key in row}
        self._block = dict.fromkeys(row)  # the keys, in the row's order

    def _reject(self, row: dict[str, float | np.ndarray]) -> None:
        """Raise a :class:`ValueError` naming the first value of ``row`` that does not have its
        key's shape (that of the first row's value), or cannot be a float."""
        for key, value in row.items():
            try:
                shape = np.shape(np.asarray(value, dtype=float))
            except (TypeError, ValueError):
                raise ValueError(f"log row {self.n_rows}: {key}={value!r} is not a number or "
                                 "an array of numbers") from None
            if shape != self._shapes[key]:
                raise ValueError(f"log row {self.n_rows}: {key} has shape {shape}, the first "
                                 f"row's had {self._shapes[key]}")
        raise ValueError(f"log row {self.n_rows} does not fit the log")  # not reached

    def _new_block(self) -> None:
        if self.spill_dir is not None:
            if self._block_rows:
                self._spill()
            else:
                self._block = {key: np.empty((self.SPILL_BLOCK_ROWS, *self._shapes[key]))
                               for key in self._block}
                self._block_rows = self.SPILL_BLOCK_ROWS
            self._row = 0
            return
        if self._block_rows:
            for key, block in self._block.items():
                self._done[key].append(block)
        rows = self._expected if not self.n_rows else max(self.MIN_BLOCK_ROWS, self.n_rows)
        self._block = {key: np.empty((rows, *self._shapes[key])) for key in self._block}
        self._block_rows, self._row = rows, 0

    def _spill(self) -> None:
        """Append the current block's written rows to the spill files."""
        for key, block in self._block.items():
            with (self.spill_dir / f"{key}.f64").open("ab") as f:
                block[:self._row].tofile(f)
        self._row = 0

    def arrays(self) -> dict[str, np.ndarray]:
        """The columns, ``(n_rows, *shape)`` float arrays, read-only (they share memory with
        the log, or map its spill files: copy one to change it)."""
        if not self.n_rows:
            return {}
        if self.spill_dir is not None:
            if self._row:
                self._spill()
            return {key: np.memmap(self.spill_dir / f"{key}.f64", dtype=np.float64, mode="r",
                                   shape=(self.n_rows, *shape))
                    for key, shape in self._shapes.items()}
        if self._done[next(iter(self._done))]:  # join the blocks into one, once
            n = self.n_rows
            self._block = {key: np.concatenate([*self._done[key], block[:self._row]])
                           for key, block in self._block.items()}
            self._done = {key: [] for key in self._block}
            self._block_rows = self._row = n
        out = {}
        for key, block in self._block.items():
            view = block[:self._row]
            view.flags.writeable = False
            out[key] = view
        return out

    def save(self, path: Path) -> None:
        """Write the log as a compressed ``.npz`` (numpy writes each array in buffered
        chunks: a streamed log is not read into memory whole), to a file of this process's
        first and then renamed: a reader, or another run saving to the same path, never
        sees half a file."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with written_whole(path) as partial, partial.open("wb") as f:
            np.savez_compressed(f, __units__=np.array(json.dumps(self.units)), **self.arrays())

    def discard_spill(self) -> None:
        """Remove the spill files (maps already returned by :meth:`arrays` stay valid)."""
        if self.spill_dir is not None:
            shutil.rmtree(self.spill_dir, ignore_errors=True)


@contextlib.contextmanager
def written_whole(path: Path) -> Iterator[Path]:
    """A file of this process's to write ``path``'s contents to, renamed to ``path`` when the
    block ends without an error: a reader, or another process writing the same path, never
    sees half a file."""
    path = Path(path)
    partial = path.with_name(f".{path.name}.{os.getpid()}.partial")
    try:
        yield partial
        os.replace(partial, path)
    finally:
        partial.unlink(missing_ok=True)


def load_log(path: Path) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Arrays and units of a saved log."""
    with np.load(path) as f:
        units = json.loads(str(f["__units__"])) if "__units__" in f else {}
        return {k: f[k] for k in f.files if k != "__units__"}, units
