# SPDX-License-Identifier: Apache-2.0
"""The walking pattern generator: its motion satisfies the three-mass model's ZMP equation,
its pendulum is the exact LIPM, it lands on the cyclic gait from rest, its replans keep
every trajectory continuous, and M_virtual accelerates its pendulum (Eq. 3)."""

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest

from gait.generator import PatternParams, WalkingPatternGenerator
from gait.reduced_models import zmp_three_mass
from gait.step_plan import MoveCommand

DT = 0.001
PARAMS = PatternParams(total_mass_kg=49.9, foot_mass_kg=1.6, com_height_m=0.743)
FEET = np.array([[0.0, 0.08, 0.0], [0.0, -0.08, 0.0]])
FORWARD = MoveCommand(forward_speed_m_s=1.55 / 3.6, step_s=0.5, double_support_s=0.1)


def _generator():
    return WalkingPatternGenerator(PARAMS, DT, FEET, np.zeros(2))


def _run(gen, n_ticks, events=None):
    """References of ``n_ticks`` ticks; ``events`` maps a tick to a call on the generator."""
    refs = []
    for tick in range(n_ticks):
        if events and tick in events:
            events[tick](gen)
        refs.append(gen.reference())
        gen.step()
    return refs


def _pendulum_acc(ref):
    """The pendulum's acceleration from the model's CoM and feet accelerations."""
    m, m_f, m_p = PARAMS.total_mass_kg, PARAMS.foot_mass_kg, PARAMS.pendulum_mass_kg
    return (m * ref.com_acc_m_s2[:2] - m_f * ref.feet_acc_m_s2[:, :2].sum(axis=0)) / m_p


def test_motion_satisfies_the_three_mass_zmp_equation():
    gen = _generator()
    refs = _run(gen, 7000, {300: lambda g: g.start(FORWARD), 3200: lambda g: g.stop()})
    assert {r.phase for r in refs} >= {"stand", "double", "single", "terminal"}
    worst = 0.0
    for r in refs:
        pend_pos = np.r_[r.pendulum_m, PARAMS.pendulum_height_m]
        pend_acc = np.r_[_pendulum_acc(r), 0.0]
        feet_pos = r.feet_pos_m + np.array([0.0, 0.0, PARAMS.foot_com_height_m])
        zmp = zmp_three_mass(PARAMS.pendulum_mass_kg, pend_pos, pend_acc, PARAMS.foot_mass_kg,
                             feet_pos, r.feet_acc_m_s2)
        worst = max(worst, float(np.abs(zmp - r.zmp_m).max()))
    assert worst < 1e-6


def test_angular_momentum_rate_is_the_models_momentum_differentiated():
    """The reference's momentum rate against central differences, tick to tick, of the
    three-mass model's angular momentum about its CoM from the references' positions and
    velocities (pendulum at its constant height, feet masses at their height)."""
    gen = _generator()
    refs = _run(gen, 2600, {300: lambda g: g.start(FORWARD)})
    m = np.array([PARAMS.pendulum_mass_kg, PARAMS.foot_mass_kg, PARAMS.foot_mass_kg])

    def momentum(r):
        pos = np.vstack([np.r_[r.pendulum_m, PARAMS.pendulum_height_m],
                         r.feet_pos_m + np.array([0.0, 0.0, PARAMS.foot_com_height_m])])
        vel = np.vstack([np.r_[r.pendulum_vel_m_s, 0.0], r.feet_vel_m_s])
        com = (m[:, None] * pos).sum(axis=0) / m.sum()
        com_vel = (m[:, None] * vel).sum(axis=0) / m.sum()
        return (m[:, None] * np.cross(pos - com, vel - com_vel)).sum(axis=0)

    singles = [k for k in range(1, len(refs) - 1)
               if refs[k - 1].phase == refs[k].phase == refs[k + 1].phase == "single"]
    assert len(singles) > 1000
    worst = scale = 0.0
    for k in singles:
        numeric = (momentum(refs[k + 1]) - momentum(refs[k - 1])) / (2 * DT)
        worst = max(worst, float(np.abs(refs[k].angular_momentum_rate_nm - numeric).max()))
        scale = max(scale, float(np.abs(numeric).max()))
    assert scale > 1.0  # the swinging foot's mass makes it nonzero
    assert worst < 1e-3 * scale


def test_pendulum_is_integrated_exactly_tick_to_tick():
    """Each tick against a brute-force RK4 of x'' = w^2 (x - p) with the tick's ZMP."""
    gen = _generator()
    refs = _run(gen, 2000, {100: lambda g: g.start(FORWARD)})
    w2 = 9.81 / PARAMS.pendulum_height_m
    worst = 0.0
    for a, b in itertools.pairwise(refs):
        p = a.pendulum_m - _pendulum_acc(a) / w2  # the pendulum's ZMP held over the tick
        x, v = a.pendulum_m.copy(), a.pendulum_vel_m_s.copy()
        h = DT / 50
        for _ in range(50):
            k1v, k1x = w2 * (x - p), v
            k2v, k2x = w2 * (x + 0.5 * h * k1x - p), v + 0.5 * h * k1v
            k3v, k3x = w2 * (x + 0.5 * h * k2x - p), v + 0.5 * h * k2v
            k4v, k4x = w2 * (x + h * k3x - p), v + h * k3v
            x = x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
            v = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        worst = max(worst, float(np.abs(x - b.pendulum_m).max()),
                    float(np.abs(v - b.pendulum_vel_m_s).max()) * DT)
    assert worst < 1e-10


@pytest.mark.parametrize("command", [
    MoveCommand(step_s=0.5, double_support_s=0.1),
    FORWARD,
    MoveCommand(forward_speed_m_s=0.2, turn_rate_rad_s=math.radians(15), step_s=0.5,
                double_support_s=0.1),
    MoveCommand(forward_speed_m_s=-0.3, step_s=0.5, double_support_s=0.1),
], ids=["in-place", "forward", "turn", "backward"])
def test_from_rest_the_gait_lands_on_the_cyclic_gait(command):
    """No disturbance: every step ends with the divergent component its replan aimed for,
    the cyclic gait's (Eq. 6); and in place the motion repeats every two steps."""
    gen = _generator()
    gen.start(command)
    errors, starts = [], []
    for _ in range(14):
        target, index = gen.dcm_target.copy(), gen.phase.index
        while gen.phase.index == index:
            gen.step()
        ref = gen.reference()
        errors.append(float(np.linalg.norm(ref.dcm_m - target)))
        starts.append((ref.pendulum_m.copy(), ref.pendulum_vel_m_s.copy()))
    assert max(errors) < 1e-4, errors
    assert gen.boundary_failures == 0
    if command.forward_speed_m_s == 0:
        (x4, v4), (x6, v6) = starts[-4], starts[-2]
        np.testing.assert_allclose(x6, x4, atol=1e-5)
        np.testing.assert_allclose(v6, v4, atol=1e-5)


def test_the_zmp_stays_on_the_support_and_the_walk_ends_standing():
    gen = _generator()
    refs = _run(gen, 9000, {200: lambda g: g.start(FORWARD), 3000: lambda g: g.stop()})
    for r in refs:
        if r.phase == "single":
            support = int(np.flatnonzero(r.contact)[0])
            offset = r.zmp_m - r.feet_pos_m[support, :2]
            assert abs(offset[0]) < 0.11 and abs(offset[1]) < 0.06  # within the sole
    last = refs[-1]
    assert last.phase == "stand" and last.contact.all()
    assert np.linalg.norm(last.feet_pos_m[0, :2] - last.feet_pos_m[1, :2]) == pytest.approx(0.16)
    np.testing.assert_allclose(last.com_vel_m_s, 0.0, atol=1e-3)
    np.testing.assert_allclose(last.com_m[:2], last.feet_pos_m[:, :2].mean(axis=0), atol=2e-3)


@pytest.mark.parametrize("speed_m_s", [0.3, -0.3], ids=["forward", "backward"])
def test_the_single_support_zmp_runs_the_way_the_robot_walks(speed_m_s):
    """Heel to toe walking forward, toe to heel walking backward: the ZMP of each single
    support ends on the side of the sole the body moves to, and each double support starts
    where the single support before it ended."""
    gen = _generator()
    gen.start(MoveCommand(forward_speed_m_s=speed_m_s, step_s=0.5, double_support_s=0.1))
    refs = _run(gen, 4000)
    travel = []
    for before, ref, after in zip(refs, refs[1:], refs[2:]):
        if ref.phase == "single" and after.phase != "single":  # the last tick of a support
            support = int(np.flatnonzero(ref.contact)[0])
            travel.append(float(ref.zmp_m[0] - ref.feet_pos_m[support, 0]))
        if ref.phase == "double" and before.phase == "single":
            assert np.linalg.norm(ref.zmp_m - before.zmp_m) < 2e-3
    steady = travel[2:]
    assert len(steady) >= 4
    assert all(math.copysign(1.0, x) == math.copysign(1.0, speed_m_s) for x in steady), travel
    assert min(abs(x) for x in steady) > 0.02, travel


def _largest_jumps(refs, key_pos, key_vel, key_acc):
    """Largest tick-to-tick change of a position and of its velocity, and the bounds the
    velocity and acceleration put on them over one tick."""
    pos = np.array([getattr(r, key_pos) for r in refs])
    vel = np.array([getattr(r, key_vel) for r in refs])
    acc = np.array([getattr(r, key_acc) for r in refs])
    dpos = np.abs(np.diff(pos, axis=0)).max()
    dvel = np.abs(np.diff(vel, axis=0)).max()
    return dpos, dvel, np.abs(vel).max() * DT, np.abs(acc).max() * DT


@pytest.mark.parametrize("change_at_s", [0.75, 1.35], ids=["double-support", "mid-swing"])
def test_trajectories_stay_continuous_through_a_command_change(change_at_s):
    """Walking forward, then a new command (faster, turning) in mid-step: positions move by
    no more than their velocity allows in a tick, velocities by no more than their
    acceleration allows, for the CoM and both feet, and the landing point does change."""
    gen = _generator()
    turn = MoveCommand(forward_speed_m_s=0.3, turn_rate_rad_s=math.radians(20), step_s=0.5,
                       double_support_s=0.1)
    change_tick = int(change_at_s / DT)
    landing = {}

    def change(g):
        landing["before"] = g.phase.landing.copy()
        g.set_command(turn)
        landing["after"] = g.phase.landing.copy()

    refs = _run(gen, 3000, {10: lambda g: g.start(FORWARD), change_tick: change})
    assert np.abs(landing["after"] - landing["before"]).max() > 0.01
    for keys in (("com_m", "com_vel_m_s", "com_acc_m_s2"),
                 ("feet_pos_m", "feet_vel_m_s", "feet_acc_m_s2"),
                 ("feet_yaw_rad", "feet_yaw_rate_rad_s", "feet_yaw_acc_rad_s2")):
        dpos, dvel, pos_bound, vel_bound = _largest_jumps(refs, *keys)
        assert dpos <= 1.05 * pos_bound + 1e-9, keys
        assert dvel <= 1.05 * vel_bound + 1e-9, keys


def test_virtual_moment_accelerates_the_pendulum_and_flows_into_the_plan():
    """Eq. 3: M_virtual adds M / (m h) to the pendulum's acceleration; the replans that
    follow start from the pendulum so moved and still end the step on the cyclic gait."""
    a, b = _generator(), _generator()
    for g in (a, b):
        g.start(FORWARD)
        for _ in range(700):
            g.step()
    moment = np.array([20.0, -10.0])
    a.step()
    b.step(moment)
    m_p, h_p = PARAMS.pendulum_mass_kg, PARAMS.pendulum_height_m
    expected_dv = moment / (m_p * h_p) * DT  # to first order in the tick
    np.testing.assert_allclose(b.xdot - a.xdot, expected_dv, rtol=1e-2)
    replans = b.replans
    for _ in range(100):  # a push-like virtual moment over 0.1 s
        b.step(moment)
    assert b.replans > replans + 3  # replanned while it acted
    target, index = b.dcm_target.copy(), b.phase.index
    while b.phase.index == index:
        b.step()
    assert np.linalg.norm(b.reference().dcm_m - target) < 1e-3


def test_bad_commands_raise_errors_naming_the_value():
    gen = _generator()
    with pytest.raises(ValueError, match="double_support_s=0.5"):
        gen.start(MoveCommand(step_s=0.5, double_support_s=0.5))
    with pytest.raises(ValueError, match="forward_speed_m_s=1.2"):
        gen.start(MoveCommand(forward_speed_m_s=1.2, step_s=0.5))
    with pytest.raises(ValueError, match="'middle'"):
        gen.start(FORWARD, first_swing="middle")
    with pytest.raises(ValueError, match="foot_mass_kg=30"):
        WalkingPatternGenerator(PatternParams(total_mass_kg=49.9, foot_mass_kg=30,
                                              com_height_m=0.74), DT, FEET, np.zeros(2))


def _virtual_push(step_changes, force_n=100.0):
    """Walking in place; a virtual push (the moment of a force at the pendulum) for 0.1 s at
    the start of a double support."""
    params = PatternParams(total_mass_kg=49.9, foot_mass_kg=1.6, com_height_m=0.743,
                           step_changes=step_changes)
    gen = WalkingPatternGenerator(params, DT, FEET, np.zeros(2))
    gen.start(MoveCommand(step_s=0.5, double_support_s=0.1))
    moment = np.array([force_n * params.pendulum_height_m, 0.0])
    ends, target = [], gen.dcm_target.copy()  # the target of the step under way
    for _ in range(7000):
        gen.step(moment if 3.2 <= gen.time_s < 3.3 else None)
        if gen.tick == gen.phase.start_tick and gen.time_s > 3.3:
            ends.append(float(np.linalg.norm(gen.reference().dcm_m - target)))
        target = gen.dcm_target.copy()
    return gen, ends


def test_a_virtual_push_changes_the_step_and_the_gait_returns_to_the_cyclic_one():
    gen, ends = _virtual_push(step_changes=True, force_n=200.0)
    assert gen.step_changes, "the ZMP alone cannot absorb this push"
    change = gen.step_changes[0]
    assert change["landing_change_m"][0] > 0.05  # a step forward, with the push
    assert PARAMS.min_single_support_s <= change["single_support_s"] < 0.4  # shortened
    assert gen.boundary_failures == 0 and gen.phase.kind == "walk"
    assert max(ends[2:]) < 0.01  # from two steps on, every step ends on its cyclic target


def test_without_step_changes_the_same_virtual_push_leaves_the_pendulum_off_its_gait():
    _, with_steps = _virtual_push(step_changes=True, force_n=200.0)
    gen, without = _virtual_push(step_changes=False, force_n=200.0)
    assert not gen.step_changes
    # the ZMP stays in the sole: every later step ends further from the cyclic gait
    assert without[-1] > without[2] > 0.05
    assert without[-1] > 100 * max(with_steps[-1], 1e-4)


def test_a_step_changed_in_double_support_keeps_the_shortest_single_support():
    """The search's time runs to the touchdown, so in double support its lower bound holds the
    rest of the double support too: a push that wants the quickest step gets no single support
    shorter than ``min_single_support_s``."""
    gen, _ = _virtual_push(step_changes=True, force_n=400.0)
    changes = [c for c in gen.step_changes if c["step_index"] == gen.step_changes[0]["step_index"]]
    assert changes, "a 400 N virtual push must change the step"
    assert min(c["single_support_s"] for c in changes) >= PARAMS.min_single_support_s - DT / 2


def _walk_with_virtual_moments(deadband_nm: float, push_force_n: float):
    """4 s of walking in place under a calm walk's virtual moment (0.3 Nm, turning with the
    step: calm walking in place on the full robot asks for up to 0.33 Nm), with a virtual push
    for 0.1 s at 3.2 s (the start of a double support). Returns the generator and its
    periodic replans before the push."""
    params = replace(PARAMS, virtual_moment_deadband_nm=deadband_nm)
    gen = WalkingPatternGenerator(params, DT, FEET, np.zeros(2))
    gen.start(MoveCommand(step_s=0.5, double_support_s=0.1))
    push = np.array([push_force_n * params.pendulum_height_m, 0.0])
    calm = None
    for _ in range(4000):
        t = gen.time_s
        if calm is None and t >= 3.2 - 1e-9:
            calm = sum(reason == "virtual" for reason, _ in gen.replan_log)
        angle = 2.0 * math.pi * t / 0.5
        gen.step(push if 3.2 - 1e-9 <= t < 3.3 - 1e-9 else 0.3 * np.array([math.cos(angle),
                                                                             math.sin(angle)]))
    return gen, calm


def test_calm_walking_replans_once_a_step_and_a_push_still_replans_and_changes_the_step():
    """The deadband on M_virtual (Sec. VI-B): a calm walk's fraction of a newton-metre starts
    no replan every 20 ms (160 periods in the 3.2 s before the push); without the deadband it
    does. A push above it still replans every 20 ms while it acts, and changes the step."""
    gen, calm = _walk_with_virtual_moments(PARAMS.virtual_moment_deadband_nm, 200.0)
    assert calm == 0
    steps = sum(reason == "step" for reason, _ in gen.replan_log)
    assert steps == 7  # one replan as each step begins
    assert sum(reason == "virtual" for reason, _ in gen.replan_log) >= 5
    assert gen.step_changes and gen.step_changes[0]["time_s"] >= 3.2
    assert gen.step_changes[0]["landing_change_m"][0] > 0.05
    _, calm_without = _walk_with_virtual_moments(0.0, 200.0)
    assert calm_without >= 150


def test_a_virtual_moment_within_the_deadband_moves_the_pendulum_without_replanning():
    """Below the deadband the moment still acts on the model (the model stays exact, as Eq. 3
    says), but starts no periodic replan; just above it, it does."""
    a, b, c = _generator(), _generator(), _generator()
    for g in (a, b, c):
        g.start(MoveCommand(step_s=0.5, double_support_s=0.1))
    small = np.array([0.6, -0.8]) * PARAMS.virtual_moment_deadband_nm  # norm: the deadband
    for _ in range(300):  # within the first step's single support: no step change yet
        a.step()
        b.step(small)
        c.step(1.01 * small)
    assert not np.array_equal(a.xdot, b.xdot)  # the small moment moved the pendulum
    assert a.replans == b.replans  # ... and started no replan
    assert c.replans > b.replans  # just above the deadband it replans every 20 ms
    nan = _generator()
    nan.start(MoveCommand(step_s=0.5, double_support_s=0.1))
    nan.step(np.array([np.nan, 0.0]))
    a2 = _generator()
    a2.start(MoveCommand(step_s=0.5, double_support_s=0.1))
    a2.step()
    assert np.array_equal(nan.x, a2.x) and np.all(np.isfinite(nan.xdot))
    with pytest.raises(ValueError, match="virtual_moment_deadband_nm"):
        replace(PARAMS, virtual_moment_deadband_nm=-1.0).validate()


def test_after_a_push_small_virtual_moments_keep_replanning_for_the_hold_time():
    """A push's recovery asks for moments below the deadband before the pendulum is back:
    for virtual_moment_hold_s after the last moment above it, they keep the periodic replans
    (as without a deadband); after that, they start none."""
    gen = _generator()
    gen.start(MoveCommand(step_s=0.5, double_support_s=0.1))
    small = np.array([0.3, 0.0])  # below the 1 Nm deadband
    gen.step(np.array([5.0, 0.0]))  # above it
    periodic = []
    for _ in range(2500):
        gen.step(small)
        periodic.append(sum(reason == "virtual" for reason, _ in gen.replan_log))
    hold_ticks = round(PARAMS.virtual_moment_hold_s / DT)
    # about one replan per period during the hold, none after it
    assert periodic[hold_ticks - 1] >= 0.8 * hold_ticks * DT / PARAMS.replan_period_s
    assert periodic[-1] == periodic[hold_ticks + 1]


def test_a_zero_hold_still_replans_while_a_push_acts():
    """With no hold after a push, the moment above the deadband itself still starts the
    periodic replans (and nothing after it does)."""
    gen = WalkingPatternGenerator(replace(PARAMS, virtual_moment_hold_s=0.0), DT, FEET,
                                  np.zeros(2))
    gen.start(MoveCommand(step_s=0.5, double_support_s=0.1))
    for _ in range(200):
        gen.step(np.array([8.0, 0.0]))
    assert sum(reason == "virtual" for reason, _ in gen.replan_log) >= 8


@pytest.mark.parametrize("two_step", [False, True])
def test_a_step_prepared_ahead_is_the_step_its_end_would_have_made(two_step):
    """The next step built and sampled before the current one ends (``prepare_ahead``, the
    planner's job) against the same walk building it at the end: the same references bit for
    bit through a speed ramp, virtual pushes that change steps, a push and a command that
    come between a step's preparation and its end (that step is built anew) and a stop."""
    params = replace(PARAMS, two_step_search=two_step)
    moment = np.array([250.0 * params.pendulum_height_m, 0.0])
    slow = replace(FORWARD, forward_speed_m_s=0.2)

    def walk(prepare_ahead: bool):
        gen = WalkingPatternGenerator(params, DT, FEET, np.zeros(2))
        gen.prepare_ahead = prepare_ahead
        gen.start(MoveCommand(step_s=0.5, double_support_s=0.1))
        refs, late_command, late_push = [], None, None
        for tick in range(7000):
            if tick == 1500:
                gen.set_command(FORWARD)
            left = gen.phase.n_ticks - (gen.tick - gen.phase.start_tick)
            if late_command is None and tick > 4500 and left == 4:
                gen.set_command(slow)  # after the next step was prepared
                late_command = tick
            if late_push is None and tick > 2500 and left == 6:
                late_push = tick  # a push that replans the step after its next was prepared
            if tick == 5800:
                gen.stop()
            refs.append(gen.reference())
            pushed = late_push is not None and late_push <= tick < late_push + 100
            gen.step(moment if pushed or 3200 <= tick < 3300 else None)
        return gen, refs

    ahead, with_refs = walk(True)
    at_end, without_refs = walk(False)
    assert ahead.step_changes and ahead.step_changes == at_end.step_changes
    for a, b in zip(with_refs, without_refs, strict=True):
        for name in ("zmp_m", "com_m", "dcm_m", "feet_pos_m", "feet_acc_m_s2", "landing_m",
                     "contact"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    prepared = sum(reason == "ahead" for reason, _ in ahead.replan_log)
    assert at_end.steps_prepared_ahead == 0
    assert 8 < ahead.steps_prepared_ahead <= prepared - 2  # the late push's and command's


def test_preparing_a_step_ahead_does_not_delay_a_replan_due_on_the_same_tick():
    """0.51 s steps and a 3 Nm sideways virtual moment from tick 1209: a periodic replan
    falls on the tick the next step is prepared; it happens on that tick, so the walk is the
    same, bit for bit, with and without preparing ahead."""
    command = replace(FORWARD, step_s=0.51)

    def walk(prepare_ahead: bool):
        gen = WalkingPatternGenerator(PARAMS, DT, FEET, np.zeros(2))
        gen.prepare_ahead = prepare_ahead
        gen.start(command)
        refs = []
        for tick in range(3000):
            refs.append(gen.reference())
            gen.step(np.array([0.0, 3.0]) if 1209 <= tick < 1509 else None)
        return gen, refs

    ahead, with_refs = walk(True)
    _, without_refs = walk(False)
    assert ahead.steps_prepared_ahead > 0
    for a, b in zip(with_refs, without_refs, strict=True):
        np.testing.assert_array_equal(a.zmp_m, b.zmp_m)
        np.testing.assert_array_equal(a.com_m, b.com_m)
