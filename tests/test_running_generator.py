# SPDX-License-Identifier: Apache-2.0
"""The running pattern generator (gait.running_generator): ballistic flights, the vertical
impulse, the cyclic gait it settles on, its return after a push, the swing feet's landings,
and the way back to standing, each against a computation of its own."""

import numpy as np
import pytest

from gait.lipm import GRAVITY_M_S2
from gait.running_generator import RunCommand, RunningParams, RunningPatternGenerator

MASS, HEIGHT, DT = 50.0, 0.62, 0.001
FEET = np.array([[0.0, 0.08, 0.0], [0.0, -0.08, 0.0]])


def _generator(**params):
    return RunningPatternGenerator(RunningParams(total_mass_kg=MASS, com_height_m=HEIGHT,
                                                 **params), DT, FEET, np.zeros(2))


def _record(gen, ticks, stop_at=None, push=None):
    """Every tick's reference (and the generator's segment kind) over ``ticks`` ticks; a
    ``push`` (first tick, last tick, moment) acts as ``M_virtual``."""
    out = []
    for k in range(ticks):
        if k == stop_at:
            gen.stop()
        ref = gen.reference()
        out.append((ref, gen._seg.kind, gen.x.copy(), gen.xdot.copy()))
        moment = push[2] if push is not None and push[0] <= k < push[1] else None
        gen.step(moment)
    return out


def _touchdowns(rows, foot):
    """Indices where ``foot`` comes into contact."""
    return [k for k in range(1, len(rows))
            if rows[k][0].contact[foot] and not rows[k - 1][0].contact[foot]]


@pytest.fixture(scope="module")
def in_place():
    gen = _generator()
    gen.start(RunCommand(0.0, 0.36, 0.06))
    return gen, _record(gen, 9000, stop_at=6000)


def test_flight_is_ballistic(in_place):
    """Every planned flight tick has the CoM's vertical acceleration at exactly -g, no foot in
    contact, and heights whose second difference is -g dT^2."""
    _, rows = in_place
    flight = [k for k, r in enumerate(rows) if r[0].phase == "flight"]
    assert len(flight) > 15 * 60
    for k in flight:
        assert rows[k][0].com_acc_m_s2[2] == -GRAVITY_M_S2
        assert not rows[k][0].contact.any()
    inner = [k for k in flight if k - 1 in flight and k + 1 in flight]
    z = np.array([r[0].com_m[2] for r in rows])
    second = z[np.array(inner) + 1] - 2 * z[inner] + z[np.array(inner) - 1]
    np.testing.assert_allclose(second, -GRAVITY_M_S2 * DT**2, atol=1e-12)


def test_vertical_impulse_of_a_running_step_is_its_weight_times_its_period(in_place):
    """Over one running step (support and flight) the planned vertical ground reaction's
    impulse sum m (g + z'') dT equals m g T, and the force is never negative."""
    _, rows = in_place
    run = [k for k, r in enumerate(rows) if r[1] == "run"]
    starts = [k for k in run if rows[k - 1][0].step_index != rows[k][0].step_index]
    a, b = starts[3], starts[4]
    force = np.array([MASS * (GRAVITY_M_S2 + rows[k][0].com_acc_m_s2[2]) for k in range(a, b)])
    assert force.sum() * DT == pytest.approx(MASS * GRAVITY_M_S2 * (b - a) * DT, rel=1e-3)
    every = np.array([GRAVITY_M_S2 + r[0].com_acc_m_s2[2] for r in rows])
    assert every.min() >= -1e-9


def test_the_gait_settles_on_its_cycle(in_place):
    """Running in place, the pendulum's state relative to the support foot at each touchdown
    of the left foot repeats itself: the boundary condition has put it on the periodic orbit
    (its convergent part decays by about 0.25 per step)."""
    _, rows = in_place
    states = []
    for k in _touchdowns(rows, 0)[4:9]:
        ref, _, x, xdot = rows[k]
        states.append(np.r_[x - ref.feet_pos_m[0, :2], xdot])
    np.testing.assert_allclose(np.diff(states, axis=0), 0.0, atol=1e-6)
    # and it sways toward the support foot and back, within the feet
    y = np.array([r[2][1] for r in rows])
    assert 0.01 < y.max() < 0.08 and -0.08 < y.min() < -0.01


def test_with_the_feet_masses_a_run_settles_on_its_cycle_about_their_pivot():
    """Running at 2 m/s with the feet's masses in the model (Eq. 11's M_feet): the CoM's
    state at each left touchdown, relative to the foot, repeats (to 1e-5) without a landing
    change (the cyclic target and the segments agree about the pivot); the reference
    hands the controller the feet's angular momentum rate in support, none in flight, and a
    CoM acceleration about the pivot, a (x - (p + d)), not the ZMP."""
    gen = _generator(foot_mass_kg=2.6, foot_com_height_m=0.0, max_length_m=1.0)
    gen.start(RunCommand(2.0, 0.36, 0.08))
    rows = _record(gen, 12000)
    states = []
    for k in _touchdowns(rows, 0)[-4:]:
        ref, _, x, xdot = rows[k]
        states.append(np.r_[x - ref.feet_pos_m[0, :2], xdot])
    np.testing.assert_allclose(np.diff(states, axis=0), 0.0, atol=1e-5)
    assert gen.landing_changes == []
    rates = np.array([r[0].angular_momentum_rate_nm for r in rows[3000:]])
    flight = np.array([r[0].phase == "flight" for r in rows[3000:]])
    np.testing.assert_array_equal(rates[flight], 0.0)
    assert np.abs(rates[~flight, 1]).max() > 20.0  # the swing leg's, about y
    ref = next(r[0] for r in rows[5000:] if r[0].phase == "single"
               and r[0].com_acc_m_s2[2] > 0.0 and abs(r[0].angular_momentum_rate_nm[1]) > 5.0)
    a = (GRAVITY_M_S2 + ref.com_acc_m_s2[2]) / ref.com_m[2]
    pivot = ref.zmp_m + ref.angular_momentum_rate_nm[[1, 0]] * (1.0, -1.0) / (
        MASS * (GRAVITY_M_S2 + ref.com_acc_m_s2[2]))
    np.testing.assert_allclose(ref.com_acc_m_s2[:2], a * (ref.com_m[:2] - pivot), atol=1e-9)


def test_a_perturbed_run_returns_to_its_cycle():
    """A virtual moment for 100 ms (a push of the model, Sec. VI-B) displaces the pendulum;
    the replans hold its divergent component on the cycle, so at each touchdown after it the
    deviation from the unperturbed run shrinks by the cycle's convergent eigenvalue (about
    0.25), and three steps on it is below 0.5 mm."""
    calm, pushed = _generator(), _generator()
    calm.start(RunCommand(0.0, 0.36, 0.06))
    pushed.start(RunCommand(0.0, 0.36, 0.06))
    push = (2450, 2550, np.array([40.0, 20.0]))
    rows_calm = _record(calm, 5000)
    rows_pushed = _record(pushed, 5000, push=push)
    assert any(reason == "virtual" for reason, _ in pushed.replan_log)
    td = sorted(k for k in _touchdowns(rows_pushed, 0) + _touchdowns(rows_pushed, 1)
                if k > push[1])
    deviation = [np.linalg.norm(rows_pushed[k][2] - rows_calm[k][2]) for k in td[:6]]
    assert max(deviation) > 0.004  # the push did move it
    eigenvalue = pushed._cycle(0.0).convergence_per_step
    for before, after in zip(deviation[1:], deviation[2:]):
        assert after < 1.05 * eigenvalue * before
    assert deviation[3] < 5e-4


def test_swing_feet_land_on_their_planned_points():
    """Running forward, at every touchdown the foot is on the point the plan gave it the tick
    before, horizontally at rest, having come down at ``touchdown_speed_m_s``; the steps grow to
    the commanded length."""
    gen = _generator()
    gen.start(RunCommand(0.5, 0.36, 0.06))
    rows = _record(gen, 6000)
    for foot in (0, 1):
        tds = _touchdowns(rows, foot)
        assert len(tds) >= 6
        for k in tds:
            ref, before = rows[k][0], rows[k - 1][0]
            np.testing.assert_allclose(ref.feet_pos_m[foot, :2], before.landing_m[foot, :2],
                                       atol=1e-9)
            assert ref.feet_pos_m[foot, 2] == pytest.approx(0.0, abs=1e-9)
            np.testing.assert_allclose(ref.feet_vel_m_s[foot, :2], 0.0, atol=1e-9)
            if before.phase == "flight":  # the tick before: coming down at the set speed
                assert before.feet_vel_m_s[foot, 2] == pytest.approx(
                    -gen.p.touchdown_speed_m_s, rel=0.02)
    left = [rows[k][0].feet_pos_m[0, 0] for k in _touchdowns(rows, 0)]
    assert np.diff(left)[-1] == pytest.approx(2 * 0.5 * 0.36, abs=1e-9)


def test_feet_trajectories_are_continuous(in_place):
    """Through every replan the feet move continuously: no jump beyond what their speed
    covers in a tick."""
    _, rows = in_place
    pos = np.array([r[0].feet_pos_m for r in rows])
    vel = np.array([r[0].feet_vel_m_s for r in rows])
    jump = np.abs(np.diff(pos, axis=0))
    assert np.all(jump <= np.abs(vel[:-1]) * DT + np.abs(vel[1:]) * DT + 1e-6)


def test_it_lands_and_stands_again_with_the_feet_side_by_side(in_place):
    gen, rows = in_place
    assert rows[-1][1] == "stand" and not gen.running
    ref = rows[-1][0]
    middle = 0.5 * (ref.feet_pos_m[0, :2] + ref.feet_pos_m[1, :2])
    np.testing.assert_allclose(gen.x, middle, atol=1e-3)
    np.testing.assert_allclose(gen.xdot, 0.0, atol=1e-3)
    assert ref.com_m[2] == pytest.approx(HEIGHT)
    np.testing.assert_allclose(ref.feet_pos_m[:, 2], 0.0)
    assert abs(ref.feet_pos_m[0, 1] - ref.feet_pos_m[1, 1]) == pytest.approx(0.16, abs=1e-9)


@pytest.mark.parametrize("command, message", [
    (RunCommand(-0.1, 0.36, 0.06), "speed_m_s"),
    (RunCommand(0.0, 0.36, 0.0), "flight_s"),
    (RunCommand(0.0, 0.36, 0.4), "flight_s"),
    (RunCommand(1.5, 0.36, 0.06), "step-length limit"),
])
def test_a_bad_command_names_the_bad_value(command, message):
    with pytest.raises(ValueError, match=message):
        _generator().start(command)


def test_a_push_beyond_the_soles_reach_changes_the_landing_point():
    """Running at 1 m/s, a virtual moment of 150 Nm (x) and 75 Nm (y) for 100 ms needs more
    than the ZMP's shift within the sole: with step changes the landing points move (Sec.
    VI-A) and 2.5 s later the pendulum is back at the commanded speed over its feet;
    without them the same push makes it diverge."""
    ends = {}
    for step_changes in (True, False):
        gen = _generator(max_length_m=1.0, step_changes=step_changes)
        gen.start(RunCommand(1.0, 0.36, 0.08))
        _record(gen, 7000, push=(4000, 4100, np.array([150.0, 75.0])))
        support = gen._seg.feet[0, gen._seg.support, 0, :2]
        ends[step_changes] = (gen.x - support, gen.xdot, len(gen.landing_changes))
    offset, velocity, changes = ends[True]
    assert changes >= 2
    assert np.all(np.abs(offset) < 0.1)
    assert velocity[0] == pytest.approx(1.0, abs=0.1) and abs(velocity[1]) < 0.2
    offset, velocity, changes = ends[False]
    assert changes == 0 and np.linalg.norm(velocity) > 10.0


def test_a_foot_that_lands_off_its_point_moves_the_plan_with_it():
    """Told that the support foot came down 15 mm behind and 5 mm outside its point (a late
    touchdown), the generator moves that support's ZMP and foot by as much and solves the
    boundary condition again at once, and the foot's next swing starts from there."""
    gen = _generator()
    gen.start(RunCommand(0.0, 0.36, 0.06))
    while gen._seg.kind != "run" or gen.tick - gen._seg.start_tick != 5:
        gen.step()
    seg, support = gen._seg, gen._seg.support
    zmp_before = seg.zmp[:seg.support_end].copy()
    planned = seg.feet[0, support, 0, :2].copy()
    offset = np.array([-0.015, 0.005 if support == 0 else -0.005])
    replans = len(gen.replan_log)
    gen.foot_landed(support, planned + offset)
    np.testing.assert_allclose(seg.zmp[:seg.support_end] - zmp_before,
                               np.tile(offset, (seg.support_end, 1)))
    np.testing.assert_allclose(gen.reference().feet_pos_m[support, :2], planned + offset)
    assert gen.replan_log[replans][0] == "landed"
    while gen._seg is seg:
        gen.step()
    # the next step's swing of that foot starts where it landed, not where it was planned
    assert gen._seg.support == 1 - support
    np.testing.assert_allclose(gen._seg.feet[0, support, 0, :2], planned + offset, atol=1e-9)


def test_a_side_push_beyond_the_width_limit_shortens_the_support():
    """Running at 1 m/s, a sideways virtual moment of 100 Nm for 100 ms asks for a landing
    point beyond the width limit (0.35 m): with step timing changes (Sec. VI-A's duration
    change, the flight inside the step) the supports are cut short, no shorter than
    ``min_support_s``, the heights stay continuous into the same ballistic flights, and the
    run comes back over its feet at its speed; without them the same push makes it diverge."""
    ends = {}
    for timing in (True, False):
        gen = _generator(max_length_m=1.0, step_timing_changes=timing)
        gen.start(RunCommand(1.0, 0.36, 0.08))
        rows = _record(gen, 8000, push=(4000, 4100, np.array([0.0, 100.0])))
        support = gen._seg.feet[0, gen._seg.support, 0, :2]
        timed = [c["support_s"] for c in gen.landing_changes if c["landing_change_m"] == [0.0, 0.0]]
        ends[timing] = (gen.x - support, gen.xdot, timed, rows)
    offset, velocity, timed, rows = ends[True]
    assert timed and min(timed) >= gen.p.min_support_s - 1e-9
    assert max(timed) < 0.28 - 1e-9  # shorter than the planned support
    assert np.all(np.abs(offset) < 0.12)
    assert velocity[0] == pytest.approx(1.0, abs=0.1) and abs(velocity[1]) < 0.25
    z = np.array([r[0].com_m[2] for r in rows])
    zd = np.array([r[0].com_vel_m_s[2] for r in rows])
    assert np.max(np.abs(np.diff(z))) < 2.0 * DT  # under 2 m/s of vertical speed
    assert np.max(np.abs(np.diff(zd))) < 60.0 * DT  # under 6 g: no jump of velocity
    for ref, *_ in rows:
        if ref.phase == "flight":
            assert ref.com_acc_m_s2[2] == pytest.approx(-GRAVITY_M_S2)
    offset, velocity, timed, _ = ends[False]
    assert not timed and np.linalg.norm(velocity) > 10.0


def test_the_flywheel_turns_against_the_feet_and_returns():
    """The model's flywheel (the upper body's desired tilt): under a constant moment and no
    return it turns as -M t^2 / (2 I) (closed form, to the semi-implicit Euler's O(dt)); with
    the return it settles at -M / (I w^2); with no inertia it stays upright."""
    inertia, moment, t_s = (1.2, 1.5), np.array([3.0, -6.0]), 0.2
    free = _generator(flywheel_inertia_kgm2=inertia, flywheel_return_rad_s=0.0)
    for _ in range(round(t_s / DT)):
        free._turn_flywheel(moment)
    np.testing.assert_allclose(free.wheel[0], -moment / inertia * t_s**2 / 2, rtol=0.01)
    np.testing.assert_allclose(free.wheel[1], -moment / inertia * t_s, rtol=1e-9)
    held = _generator(flywheel_inertia_kgm2=inertia, flywheel_return_rad_s=20.0)
    for _ in range(2000):
        held._turn_flywheel(moment)
    np.testing.assert_allclose(held.wheel[0], -moment / inertia / 400.0, rtol=1e-6)
    none = _generator()
    none._turn_flywheel(moment)
    np.testing.assert_array_equal(none.wheel, 0.0)


@pytest.mark.parametrize("drive", ["flight", "always"])
def test_in_flight_the_flywheel_takes_the_feet_swing(drive):
    """Running at 2 m/s with the feet and the flywheel (no return): over each flight the
    model's angular momentum about its CoM, the three masses' (from the reference's CoM,
    feet and their velocities) plus the flywheel's I w, stays within 5 % of how far the
    feet's alone sweep (what is left is the flywheel's Euler step, O(dt)); in support the
    flywheel's rate holds (``flight``) or moves too (``always``: what the pivot's bound
    leaves)."""
    inertia = (1.2, 1.5)
    gen = _generator(foot_mass_kg=2.6, foot_com_height_m=0.0, max_length_m=1.0,
                     flywheel_inertia_kgm2=inertia, flywheel_return_rad_s=0.0, flywheel=drive)
    gen.start(RunCommand(2.0, 0.36, 0.08))
    rows = _record(gen, 8000)
    m_f, m_p = 2.6, MASS - 5.2

    def momenta(ref):
        com, vel = ref.com_m, ref.com_vel_m_s
        feet, feet_vel = ref.feet_pos_m, ref.feet_vel_m_s
        pend_vel = (MASS * vel - m_f * feet_vel.sum(axis=0)) / m_p
        pend = (MASS * com - m_f * feet.sum(axis=0)) / m_p
        points = m_p * np.cross(pend - com, pend_vel - vel) + sum(
            m_f * np.cross(feet[k] - com, feet_vel[k] - vel) for k in range(2))
        return points[:2], np.asarray(inertia) * ref.upper_body_tilt_rate_rad_s

    flights = [k for k in range(5000, len(rows)) if rows[k][0].phase == "flight"
               and rows[k - 1][0].phase != "flight"]
    assert len(flights) >= 5
    for start in flights[:5]:
        end = start
        while rows[end + 1][0].phase == "flight":
            end += 1
        points, wheel = map(np.array, zip(*(momenta(rows[k][0]) for k in range(start, end + 1))))
        model = np.array([rows[k][0].angular_momentum_nms[:2] for k in range(start, end + 1)])
        np.testing.assert_allclose(model, points + wheel, atol=1e-9)  # what the reference says
        sweep = np.ptp(points, axis=0).max()
        assert sweep > 0.5  # the swing moves the feet's momentum about
        assert np.abs(points + wheel - points[0] - wheel[0]).max() < 0.05 * sweep
    held = np.array([np.array_equal(a[0].upper_body_tilt_rate_rad_s,
                                    b[0].upper_body_tilt_rate_rad_s)
                     for a, b in zip(rows[5000:], rows[5001:])
                     if a[0].phase == b[0].phase == "single"])
    if drive == "flight":
        assert held.all()
    else:
        assert not held.all()


def test_a_flywheel_drive_that_is_not_one_is_named():
    with pytest.raises(ValueError, match="flywheel must be one of"):
        _generator(flywheel="sometimes")
