# SPDX-License-Identifier: Apache-2.0
"""Reduced-model gait generation and gain design (numpy and CasADi only)."""
