# SPDX-License-Identifier: Apache-2.0
"""Small vector and rotation helpers the controller calls every tick. At the size of a 2- or
3-vector numpy's general functions (``np.cross``, ``np.clip``) and Pinocchio's or scipy's
conversions cost more than the arithmetic: these do the same for less."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["clamp", "cross3", "pitch_rotation", "quat_wxyz_of_matrix", "quat_wxyz_to_matrix",
           "yaw_of", "yaw_rotation"]


def clamp(x, lower, upper):
    """``np.clip(x, lower, upper)`` for ``lower <= upper``, at a third of its cost on small
    arrays."""
    return np.minimum(np.maximum(x, lower), upper)


def quat_wxyz_to_matrix(quat_wxyz) -> np.ndarray:
    """Rotation matrix (3x3, body to world) of a quaternion in (w, x, y, z) order (an array
    or a tuple of floats; normalized here)."""
    w, x, y, z = np.asarray(quat_wxyz, dtype=float).tolist()
    n = 1.0 / math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w * n, x * n, y * n, z * n
    return np.array((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                     2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                     2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y))
                    ).reshape(3, 3)


def quat_wxyz_of_matrix(rotation: np.ndarray) -> tuple:
    """Unit quaternion (w, x, y, z) of a rotation matrix, in plain floats (Shepperd's
    method: the largest of w, x, y, z is found first, for accuracy)."""
    (a, b, c), (d, e, f), (g, h, i) = rotation.tolist()
    trace = a + e + i
    if trace > 0.0:
        s = 0.5 / math.sqrt(trace + 1.0)
        quat = (0.25 / s, (h - f) * s, (c - g) * s, (d - b) * s)
    elif a > e and a > i:
        s = 2.0 * math.sqrt(1.0 + a - e - i)
        quat = ((h - f) / s, 0.25 * s, (b + d) / s, (c + g) / s)
    elif e > i:
        s = 2.0 * math.sqrt(1.0 + e - a - i)
        quat = ((c - g) / s, (b + d) / s, 0.25 * s, (f + h) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + i - a - e)
        quat = ((d - b) / s, (c + g) / s, (f + h) / s, 0.25 * s)
    n = math.sqrt(sum(c * c for c in quat))
    return tuple(c / n for c in quat)


def yaw_of(rotation: np.ndarray) -> float:
    """Heading (rad) of a rotation matrix: the angle of its x axis in the ground plane."""
    return math.atan2(rotation[1, 0], rotation[0, 0])


def yaw_rotation(yaw_rad: float) -> np.ndarray:
    """The rotation (3x3) by ``yaw_rad`` about the world's z axis."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def pitch_rotation(pitch_rad: float) -> np.ndarray:
    """The rotation (3x3) that turns a sole's toe up by ``pitch_rad`` (a rotation by
    ``-pitch_rad`` about its y axis: its x axis goes to (cos, 0, sin))."""
    c, s = math.cos(pitch_rad), math.sin(pitch_rad)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """3-D cross product ``a x b`` (``np.cross`` costs about 10x more on single vectors;
    indexing numpy arrays element by element, 3x more)."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0))
