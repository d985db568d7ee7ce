# SPDX-License-Identifier: Apache-2.0
"""Whole-body balance control of a biped: Takenaka et al.'s integrated balance control
(IROS 2009) as a per-tick QP, with a MuJoCo harness and a command line at its edge."""

__version__ = "0.1.0"
