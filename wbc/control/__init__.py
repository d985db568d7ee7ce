# SPDX-License-Identifier: Apache-2.0
"""The controller core: it takes a :class:`~wbc.control.measurement.Measurement` (joint
encoders, IMU, six-axis force sensors, time) and returns a
:class:`~wbc.control.measurement.Command` (joint torques). Estimator, stabilizer, parameters,
the robot's Pinocchio model and the whole-body QP (:mod:`wbc.control.qp`). It imports neither
MuJoCo nor Meshcat, nor :mod:`wbc.sim` or :mod:`wbc.app` (a test says so), so the same
controller could run on a real robot."""

from wbc.control.qp.proxsuite_build import prefer_portable_build

prefer_portable_build()  # before anything imports ProxSuite: reproducible solves
