# SPDX-License-Identifier: Apache-2.0
"""The per-tick whole-body QP: constraint and cost blocks, assembly and solvers."""
