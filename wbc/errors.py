# SPDX-License-Identifier: Apache-2.0
"""Exceptions of the package: one base class, specific ones below it."""

from __future__ import annotations

from models import ModelError, ModelFileNotFoundError, UnknownRobotError

__all__ = [
    "ConfigError",
    "ModelError",
    "ModelFileNotFoundError",
    "SolverNotAvailableError",
    "UnknownRobotError",
    "UnknownScenarioError",
    "WbcError",
]


class WbcError(Exception):
    """Base class of the errors a user of ``wbc`` can cause."""


class ConfigError(WbcError, ValueError):
    """A bad scenario key or value, or an inconsistent setting; the message names it."""


class UnknownScenarioError(ConfigError):
    """A scenario name that is not registered; the message lists the valid names."""


class SolverNotAvailableError(WbcError, ValueError):
    """A QP solver name that is unknown or not installed; the message lists the available ones."""
