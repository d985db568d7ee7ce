# SPDX-License-Identifier: Apache-2.0
"""The contact wrench cone of a sole against independent computations: a linear program over
the corner forces (a wrench passes the rows iff corner forces in their friction pyramids
realize it), Caron, Pham and Nakamura's closed form on a centred rectangle, and the least
corner forces of a wrench by a pseudo-inverse."""

import numpy as np
import pytest
from conftest import corner_wrench_map, friction_pyramid_rows
from scipy.optimize import linprog

from wbc.control.qp.contact import (
    cone_generators,
    contact_wrench_cone,
    rectangle_cwc,
    sole_contact_rows,
)
from wbc.control.qp.formulation import corner_regularization

BIPED130_SOLE = np.array([[0.13, 0.06, 0], [0.13, -0.06, 0], [-0.09, 0.06, 0], [-0.09, -0.06, 0]])
G1_SOLE = np.array([[0.12, 0.03, 0], [0.12, -0.03, 0], [-0.05, 0.025, 0], [-0.05, -0.025, 0]])


def _realizable(corners, mu, wrench, f_min_total=0.0, gamma=None) -> bool:
    """Whether corner forces within ``|f_x|, |f_y| <= mu f_z`` sum to ``wrench`` (at the
    origin), with their normal forces summing to at least ``f_min_total`` and, with
    ``gamma``, ``|tau_z| <= gamma f_z`` (a linear program over the 3k corner forces)."""
    k = len(corners)
    A = corner_wrench_map(corners)
    rows = friction_pyramid_rows(k, mu)
    res = linprog(np.zeros(3 * k), A_ub=rows, b_ub=np.zeros(len(rows)), A_eq=A,
                  b_eq=wrench, bounds=[(None, None)] * (3 * k), method="highs")
    if res.status != 0:
        return False
    return wrench[2] >= f_min_total - 1e-9 and (gamma is None
                                                 or abs(wrench[5]) <= gamma * wrench[2] + 1e-9)


def _random_wrenches(rng, n, corners, mu, fz=100.0):
    """Wrenches of the sole's scale, about as many inside the cone as outside: tangential
    forces up to its friction, centres of pressure over its extent, yaw moments of its size."""
    half = np.abs(corners[:, :2]).max(axis=0)
    normal = fz * rng.uniform(0.2, 1.5, (n, 1))
    return np.c_[rng.normal(0, 0.6 * mu, (n, 2)) * normal, normal,
                 rng.normal(0, 0.6, (n, 1)) * half[1] * normal,
                 rng.normal(0, 0.6, (n, 1)) * half[0] * normal,
                 rng.normal(0, 0.04, (n, 1)) * normal]


@pytest.mark.parametrize("corners", [BIPED130_SOLE, G1_SOLE], ids=["biped130", "g1"])
@pytest.mark.parametrize("mu", [0.3, 0.7])
def test_the_cone_holds_exactly_what_corner_forces_realize(corners, mu):
    rng = np.random.default_rng(1)
    rows = contact_wrench_cone(corners, mu)
    assert np.all(rows @ cone_generators(corners, mu).T <= 1e-12)
    inside = 0
    for w in _random_wrenches(rng, 400, corners, mu):
        member = _realizable(corners, mu, w)
        assert bool(np.all(rows @ w <= 1e-9 * np.abs(w).max())) == member, w
        inside += member
    assert 40 < inside < 360  # both sides of the boundary were tried


def test_on_a_centred_rectangle_the_cone_is_carons_closed_form():
    corners = np.array([[0.1, 0.05, 0], [0.1, -0.05, 0], [-0.1, 0.05, 0], [-0.1, -0.05, 0]])
    ours = contact_wrench_cone(corners, 0.7)
    theirs = rectangle_cwc(0.1, 0.05, 0.7)
    theirs /= np.linalg.norm(theirs, axis=1, keepdims=True)
    assert len(ours) == len(theirs) == 16
    for row in theirs:
        assert np.min(np.linalg.norm(ours - row, axis=1)) < 1e-9


@pytest.mark.parametrize("corners", [BIPED130_SOLE, G1_SOLE], ids=["biped130", "g1"])
def test_the_sole_rows_add_the_floor_and_the_yaw_bound(corners):
    rng = np.random.default_rng(2)
    rows, upper = sole_contact_rows(corners, 0.7, 12.0, 0.02)
    inside = 0
    for w in _random_wrenches(rng, 300, corners, 0.7, fz=20.0):
        member = _realizable(corners, 0.7, w, f_min_total=12.0, gamma=0.02)
        assert bool(np.all(rows @ w <= upper + 1e-9 * np.abs(w).max())) == member, w
        inside += member
    assert 20 < inside < 280


def test_a_wrenchs_regularization_is_that_of_its_least_corner_forces():
    rng = np.random.default_rng(3)
    wn, wt = 1e-3, 1e-2
    B = corner_regularization(BIPED130_SOLE, wn, wt)
    k = len(BIPED130_SOLE)
    A = corner_wrench_map(BIPED130_SOLE)
    root = np.tile([np.sqrt(wt), np.sqrt(wt), np.sqrt(wn)], k)
    for w in _random_wrenches(rng, 20, BIPED130_SOLE, 0.7):
        f = np.linalg.pinv(A / root) @ w / root  # min |W^1/2 f| with A f = w
        np.testing.assert_allclose(A @ f, w, atol=1e-9)
        assert w @ B @ w == pytest.approx(float(np.sum(root**2 * f**2)), rel=1e-9)


def test_the_centre_of_pressure_is_where_the_wrenches_horizontal_moment_vanishes():
    """About the returned ground point the feet's wrenches have no horizontal moment (the
    moments computed with numpy's cross product, independently of the formula)."""
    from wbc.control.qp.contact import centre_of_pressure

    rng = np.random.default_rng(3)
    for _ in range(50):
        soles = rng.normal(size=(2, 3)) * [0.2, 0.2, 0.02]
        wrench = rng.normal(size=(2, 6)) * [20, 20, 1, 5, 5, 1]
        wrench[:, 2] = rng.uniform(10, 400, 2)
        c = np.r_[centre_of_pressure(soles, wrench), 0.0]
        moment = sum(w[3:] + np.cross(p - c, w[:3]) for p, w in zip(soles, wrench))
        np.testing.assert_allclose(moment[:2], 0.0, atol=1e-9)
    assert np.isnan(centre_of_pressure(soles, np.zeros((2, 6)))).all()  # no load: no point
