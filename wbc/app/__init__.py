# SPDX-License-Identifier: Apache-2.0
"""What a user touches: the command line, the scenario runner and its scenarios (TOML), the
run's log, summary and plots, the Meshcat viewer, the ablation and the benchmarks. It wires the
controller (:mod:`wbc.control`) to the simulator (:mod:`wbc.sim`)."""
