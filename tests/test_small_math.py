# SPDX-License-Identifier: Apache-2.0
"""The small vector helpers equal numpy's and Pinocchio's general functions."""

import numpy as np
import pinocchio as pin
from hypothesis import given, settings
from hypothesis import strategies as st

from wbc.control.small_math import (
    clamp,
    cross3,
    quat_wxyz_to_matrix,
    yaw_of,
    yaw_rotation,
)

floats = st.floats(-10.0, 10.0, allow_nan=False)


@settings(max_examples=50, deadline=None)
@given(st.lists(floats, min_size=6, max_size=6))
def test_cross3_is_numpys_cross(values):
    a, b = np.array(values[:3]), np.array(values[3:])
    np.testing.assert_allclose(cross3(a, b), np.cross(a, b), rtol=0, atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(st.lists(floats, min_size=6, max_size=6))
def test_clamp_is_numpys_clip(values):
    x, a, b = np.array(values[:2]), np.array(values[2:4]), np.array(values[4:])
    lower, upper = np.minimum(a, b), np.maximum(a, b)
    np.testing.assert_array_equal(clamp(x, lower, upper), np.clip(x, lower, upper))


def test_yaw_helpers_invert_each_other_and_match_pinocchio():
    rng = np.random.default_rng(0)
    for yaw in rng.uniform(-np.pi, np.pi, 50):
        rotation = yaw_rotation(yaw)
        np.testing.assert_allclose(rotation, pin.exp3(np.array([0.0, 0.0, yaw])), atol=1e-14)
        assert abs(yaw_of(rotation) - yaw) < 1e-12
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    w, x, y, z = quat
    np.testing.assert_allclose(quat_wxyz_to_matrix(quat),
                               pin.Quaternion(w, x, y, z).toRotationMatrix(), atol=1e-12)
