# SPDX-License-Identifier: Apache-2.0
"""Output paths checked before anything is simulated: a run that cannot write its results is
refused at once (a :class:`ConfigError` naming the path), and a refusal leaves nothing behind."""

from __future__ import annotations

import contextlib
import os
import shutil
from collections.abc import Iterator
from pathlib import Path

from wbc.errors import ConfigError

__all__ = ["RUN_OUTPUTS", "check_out_dir", "check_writable_file", "removed_if_unused"]

RUN_OUTPUTS = ("log.npz", "summary.json")
"""What a run writes into its output directory."""


def _probe(folder: Path) -> None:
    """Create and remove a file in ``folder`` (an ``OSError`` if that fails)."""
    probe = folder / f".write-test-{os.getpid()}"
    probe.write_text("")
    probe.unlink()


def check_out_dir(out_dir: Path) -> Path:
    """``out_dir``, created and checked writable, or a :class:`ConfigError` naming it."""
    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        _probe(out_dir)
    except OSError as exc:
        raise ConfigError(f"cannot write to the output directory {str(out_dir)!r}: "
                          f"{exc.strerror or exc}") from None
    return out_dir


def check_writable_file(path: Path, option: str) -> Path:
    """``path`` if a file can be written there later, else a :class:`ConfigError` naming
    ``option`` and the path. The folders it would need are created for the probe and
    removed again: the check leaves nothing behind."""
    path = Path(path)
    if path.is_dir():
        raise ConfigError(f"{option} {str(path)!r} is a directory: name a file")
    missing = []
    folder = path.parent
    while not folder.exists():
        missing.append(folder)
        folder = folder.parent
    try:
        if not folder.is_dir():
            raise NotADirectoryError(0, f"{str(folder)!r} is not a directory")
        for created in reversed(missing):
            created.mkdir()
        _probe(path.parent)
    except OSError as exc:
        raise ConfigError(f"{option} {str(path)!r} cannot be written: "
                          f"{exc.strerror or exc}") from None
    finally:
        for created in missing:  # innermost first
            with contextlib.suppress(OSError):
                created.rmdir()
    return path


@contextlib.contextmanager
def removed_if_unused(out_dir: Path) -> Iterator[Path]:
    """Create ``out_dir`` (:func:`check_out_dir`) for a run; if the run raises before it wrote
    any of :data:`RUN_OUTPUTS` and the folder did not exist before, remove it again (and the
    parents created for it, if they are empty)."""
    out_dir = Path(out_dir)
    created = [folder for folder in (out_dir, *out_dir.parents) if not folder.exists()]
    check_out_dir(out_dir)
    try:
        yield out_dir
    except BaseException:
        if created and not any((out_dir / name).exists() for name in RUN_OUTPUTS):
            shutil.rmtree(out_dir, ignore_errors=True)  # a server log, a video's start
            for folder in created[1:]:  # the parents it needed, if nothing else went there
                with contextlib.suppress(OSError):
                    folder.rmdir()
        raise
