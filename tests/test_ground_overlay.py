# SPDX-License-Identifier: Apache-2.0
"""The gait put on the ground (gait.ground.GroundOverlay): the heights, rates and
accelerations it adds agree with finite differences over a walk, the swing foot meets each
foothold's height at touchdown and clears a riser's edge, the CoM follows the support foot
without a jump between steps, and over unknown ground the plan goes on from where the feet
touched down."""

import copy
import math

import numpy as np
import pytest

from gait.generator import PatternParams
from gait.ground import UNKNOWN_LIFT_RISE, GroundOverlay, blend
from gait.reference import GaitReference
from gait.terrain import Terrain, stairs

DT = 0.001
DS, SS = 0.2, 0.8  # a step's double and single support (s)


def _reference(t_s: float, landings: list[np.ndarray]) -> GaitReference:
    """A flat-floor walking reference at time ``t_s``: steps of DS + SS, the left foot
    swinging first, each foot's landing from ``landings`` in turn (x, y, yaw); heights 0."""
    step = int(t_s // (DS + SS))
    tau = t_s - step * (DS + SS)
    support = 1 if step % 2 == 0 else 0  # the left foot swings in step 0
    swing = 1 - support
    progress, rate = np.full(2, np.nan), np.zeros(2)
    contact = np.ones(2, bool)
    if tau >= DS:
        progress[swing], rate[swing], contact[swing] = (tau - DS) / SS, 1.0 / SS, False
    landing = np.array([landings[min(step + (k != swing), len(landings) - 1)] if k == swing
                        else landings[max(step - 1, 0)] for k in range(2)], float)
    z3 = np.zeros(3)
    return GaitReference(
        time_s=t_s, phase="single" if tau >= DS else "double", step_index=step,
        com_m=np.array([0.0, 0.0, 0.7]), com_vel_m_s=z3.copy(), com_acc_m_s2=z3.copy(),
        pendulum_m=np.zeros(2), pendulum_vel_m_s=np.zeros(2), dcm_m=np.zeros(2),
        zmp_m=np.zeros(2), feet_pos_m=np.zeros((2, 3)), feet_vel_m_s=np.zeros((2, 3)),
        feet_acc_m_s2=np.zeros((2, 3)), feet_yaw_rad=np.zeros(2),
        feet_yaw_rate_rad_s=np.zeros(2), feet_yaw_acc_rad_s2=np.zeros(2), contact=contact,
        landing_m=landing, body_yaw_rad=0.0, body_yaw_rate_rad_s=0.0, swing_progress=progress,
        swing_rate_per_s=rate, support_foot=support, phase_time_s=tau, double_support_s=DS,
        single_support_s=SS)


def _walk(overlay: GroundOverlay, landings, duration_s: float, ground=None):
    """The overlay's output over a walk, each foot reported landed (at ``ground``'s height
    under its landing, else the planned one) when the plan puts it down."""
    rows = []
    was_down = np.ones(2, bool)
    for i in range(round(duration_s / DT)):
        ref = overlay.apply(_reference(i * DT, landings))
        for k in range(2):
            if ref.contact[k] and not was_down[k]:
                x, y = ref.landing_m[k, :2]
                z = ground(x, y) if ground is not None else ref.landing_z_m[k]
                overlay.foot_landed(k, np.array([x, y, z]))
        was_down = ref.contact.copy()
        rows.append((ref.feet_pos_m[:, 2].copy(), ref.feet_vel_m_s[:, 2].copy(),
                     ref.feet_acc_m_s2[:, 2].copy(), ref.com_m[2], ref.com_vel_m_s[2],
                     ref.com_acc_m_s2[2], ref.contact.copy()))
    return rows


STAIRS = Terrain(*stairs(0.35, 4, 0.15, 0.25))
LANDINGS = [np.array([0.25 * (k + 1) + 0.2, 0.08 if k % 2 == 0 else -0.08, 0.0])
            for k in range(7)]  # on the treads' middles, from the first on


def test_the_blend_derivatives_are_its_finite_differences():
    s = np.linspace(-0.1, 1.1, 2401)
    values = np.array([blend(v, 0.2, 0.7) for v in s])
    h = s[1] - s[0]
    np.testing.assert_allclose(np.gradient(values[:, 0], h), values[:, 1], atol=2e-2)
    np.testing.assert_allclose(np.gradient(values[:, 1], h), values[:, 2], atol=0.5)
    assert values[0, 0] == 0.0 and values[-1, 0] == 1.0


@pytest.mark.parametrize("terrain", [STAIRS, Terrain(*stairs(0.35, 4, 0.15, 0.25, down=True))],
                         ids=["up", "down"])
def test_the_heights_and_rates_added_over_a_walk_are_continuous_and_consistent(terrain):
    overlay = GroundOverlay(terrain, clearance_m=0.03, descent_start=0.85)
    rows = _walk(overlay, LANDINGS, 6.0)
    z, v = (np.array([r[i] for r in rows]) for i in range(2))
    com_z, com_v = (np.array([r[i] for r in rows]) for i in range(3, 5))
    for pos, vel in ((z, v), (com_z, com_v)):
        np.testing.assert_allclose(np.gradient(pos, DT, axis=0)[1:-1], vel[1:-1], atol=2e-3)
    assert np.max(np.abs(np.diff(com_z))) < 1e-3  # no jump from one step to the next
    assert np.max(np.abs(np.diff(z, axis=0))) < 3e-3


@pytest.mark.parametrize("terrain, lift_m", [
    (STAIRS, 0.0), (Terrain(*stairs(0.35, 4, 0.15, 0.25, down=True)), 0.0), (None, 0.03)],
    ids=["up", "down", "unknown"])
def test_the_accelerations_added_are_the_rates_derivatives(terrain, lift_m):
    """At every progress of a swing (and of the step, for the CoM), the overlay's added
    acceleration against a central difference of its added rate over +-1 us."""
    overlay = GroundOverlay(terrain, unknown_lift_m=lift_m, descent_start=0.85)
    for i in range(round((DS + SS + DS) / DT)):  # into the second step's swing start
        ref = overlay.apply(_reference(i * DT, LANDINGS))
        for k in np.flatnonzero(ref.contact):
            overlay.foot_landed(k, np.r_[ref.landing_m[k, :2], ref.landing_z_m[k]])
    start = DS + SS + DS
    h = 1e-6
    for t in start + np.linspace(0.003, SS - 0.003, 150):
        out = [copy.deepcopy(overlay).apply(_reference(t + d, LANDINGS)) for d in (-h, 0.0, h)]
        foot = (np.array([o.feet_vel_m_s[:, 2] for o in out]),
                np.array([o.com_vel_m_s[2] for o in out]))
        acc = (out[1].feet_acc_m_s2[:, 2], out[1].com_acc_m_s2[2])
        for vel, a in zip(foot, acc):
            np.testing.assert_allclose((vel[2] - vel[0]) / (2 * h), a, atol=2e-3, rtol=1e-4)


def test_the_swing_foot_lands_on_each_tread_and_clears_the_riser_before_it():
    overlay = GroundOverlay(STAIRS, clearance_m=0.03, descent_start=0.85)
    for i in range(round(6.0 / DT)):
        t = i * DT
        ref = overlay.apply(_reference(t, LANDINGS))
        for k in np.flatnonzero(~ref.contact):
            s = ref.swing_progress[k]
            # the foothold it lands on, and near touchdown the foot is there
            target = STAIRS.height_at(*ref.landing_m[k, :2])
            assert ref.landing_z_m[k] == pytest.approx(target)
            if s > 0.999:
                assert ref.feet_pos_m[k, 2] == pytest.approx(target, abs=1e-4)
            if s >= overlay.rise_share:  # up early: above the landing tread by mid-swing
                assert ref.feet_pos_m[k, 2] >= target - 1e-9
        for k in np.flatnonzero(ref.contact):
            if ref.swing_progress[k] != ref.swing_progress[k]:  # standing on a foothold
                overlay.foot_landed(k, np.r_[ref.landing_m[k, :2], ref.landing_z_m[k]])


def test_the_com_follows_the_support_foot_and_is_lowered_ahead_of_a_step_down():
    up = GroundOverlay(STAIRS)
    rows = _walk(up, LANDINGS, 6.0)
    com_z = np.array([r[3] for r in rows]) - 0.7  # the flat gait's CoM height
    # at the end of each single support the CoM stands on the support foot's tread
    for step in range(1, 5):
        t = step * (DS + SS) + DS + SS - DT
        support = 1 if step % 2 == 0 else 0
        tread = STAIRS.height_at(*LANDINGS[step - 1][:2])
        assert com_z[round(t / DT)] == pytest.approx(tread, abs=1e-6), (step, support)
    down_terrain = Terrain(*stairs(0.35, 4, 0.15, 0.25, down=True))
    rows = _walk(GroundOverlay(down_terrain), LANDINGS, 6.0)
    com_z = np.array([r[3] for r in rows]) - 0.7
    t = 1 * (DS + SS) + DS + SS - DT  # the end of the step onto the second tread (-0.30)
    support_tread = down_terrain.height_at(*LANDINGS[0][:2])
    landing_tread = down_terrain.height_at(*LANDINGS[1][:2])
    lowered = com_z[round(t / DT)] - support_tread
    assert lowered == pytest.approx(0.8 * (landing_tread - support_tread), rel=1e-3)


def test_over_unknown_ground_the_plan_goes_on_from_where_the_feet_landed():
    rough = Terrain.from_table({"rough": {"start_x_m": 0.3, "length_m": 3.0, "seed": 7,
                                          "amplitude_m": 0.02}})
    overlay = GroundOverlay(None, unknown_lift_m=0.03, descent_start=0.85)
    for i in range(round(5.0 / DT)):
        ref = overlay.apply(_reference(i * DT, LANDINGS))
        for k in range(2):
            if not ref.contact[k]:  # each landing planned at the support foot's height
                assert ref.landing_z_m[k] == pytest.approx(overlay.stand_z[1 - k])
                s = ref.swing_progress[k]
                if UNKNOWN_LIFT_RISE <= s <= 0.85 - 0.2:  # carried up by the uncertainty
                    assert ref.feet_pos_m[k, 2] >= max(overlay.stand_z) + 0.03 - 1e-9
        for k in range(2):
            if ref.contact[k] and i % 50 == 0:
                x, y = ref.landing_m[k, :2]
                overlay.foot_landed(k, np.array([x, y, rough.height_at(x, y)]))
                assert overlay.stand_z[k] == rough.height_at(x, y)


def test_a_foot_the_plan_puts_down_before_it_is_felt_stays_on_its_planned_foothold():
    overlay = GroundOverlay(STAIRS)
    t = DS + 0.5 * SS  # mid-swing of the first step (the left foot up to the first tread)
    for i in range(round(t / DT)):
        overlay.apply(_reference(i * DT, LANDINGS))
    planned = STAIRS.height_at(*LANDINGS[0][:2])
    late = _reference(DS + SS + 0.01, LANDINGS)  # the plan's touchdown came, no foot_landed
    ref = overlay.apply(late)
    assert ref.contact[0] and ref.feet_pos_m[0, 2] == pytest.approx(planned)


def test_the_overlays_settings_come_from_the_gaits_and_are_checked():
    overlay = GroundOverlay.from_options(None, {"unknown_ground_lift_m": 0.02,
                                                "swing_horizontal_window": (0.0, 0.8)})
    assert overlay.unknown_lift_m == 0.02 and overlay.descent_start == 0.8
    defaults = PatternParams.__dataclass_fields__
    clearance = defaults["step_clearance_m"].default
    assert GroundOverlay.from_options(STAIRS, {}).clearance_m == clearance
    with pytest.raises(ValueError, match="descent_start"):
        GroundOverlay(None, unknown_lift_m=0.03, descent_start=1.0)
    assert math.isclose(GroundOverlay(STAIRS, unknown_lift_m=0.05).unknown_lift_m, 0.0)
