# SPDX-License-Identifier: Apache-2.0
"""Terrain as data (gait.terrain) against the simulator's built geometry: the heights the
gait is told are those MuJoCo's rays find on the boxes it builds, a foothold on a ramp is
the ramp's plane and one across an edge rests on the ground, and bad tables name the bad key."""

import math

import mujoco
import numpy as np
import pytest

from gait.terrain import Block, Ramp, Terrain, rough_patch, stairs
from models import get_robot_spec
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.errors import ConfigError
from wbc.sim.simulator import ContactSolver, load_mujoco_model

TABLES = {
    "stairs up": {"stairs": {"start_x_m": 0.3, "risers": 4, "riser_m": 0.15, "tread_m": 0.25}},
    "stairs down": {"stairs": {"start_x_m": 0.3, "risers": 3, "riser_m": 0.1, "tread_m": 0.3,
                               "down": True}},
    "ramps": {"ramps": [{"start_x_m": 0.5, "length_m": 1.0, "angle_deg": 12.0},
                        {"start_x_m": 1.5, "length_m": 0.8, "angle_deg": -7.0,
                         "base_m": 0.2126}]},
    "rough": {"rough": {"start_x_m": 0.4, "length_m": 1.8, "width_m": 0.9, "cell_m": 0.3,
                        "amplitude_m": 0.03, "seed": 4}},
}


def _ray_heights(terrain: Terrain, points: np.ndarray) -> np.ndarray:
    """The heights MuJoCo's rays, cast straight down, meet on the biped's model built with
    ``terrain`` (the robot's own geoms excluded: it stands far away)."""
    model = load_mujoco_model(get_robot_spec("biped130"), terrain=terrain)
    data = mujoco.MjData(model)
    data.qpos[:3] = (-15.0, 15.0, 1.0)  # out of the way of the rays
    mujoco.mj_forward(model, data)
    hit = np.zeros(1, np.int32)
    out = []
    for x, y in points:
        distance = mujoco.mj_ray(model, data, np.array([x, y, 3.0]), np.array([0.0, 0.0, -1.0]),
                                 None, 1, -1, hit)
        out.append(3.0 - distance)
    return np.array(out)


@pytest.mark.parametrize("name", sorted(TABLES))
def test_the_heights_the_gait_is_told_are_the_simulated_grounds(name):
    terrain = Terrain.from_table(TABLES[name])
    rng = np.random.default_rng(3)
    points = np.column_stack([rng.uniform(-0.5, 3.0, 400), rng.uniform(-0.4, 0.4, 400)])
    # off the boxes' edges, where a ray and the model may round to either side
    edges = [b.x_m + s * 0.5 * b.length_m for b in terrain.blocks for s in (-1, 1)]
    edges += [r.start_x_m + s * r.length_m for r in terrain.ramps for s in (0, 1)]
    points = points[np.min(np.abs(points[:, :1] - np.array(edges)[None]), axis=1) > 2e-3]
    told = np.array([terrain.height_at(x, y) for x, y in points])
    np.testing.assert_allclose(told, _ray_heights(terrain, points), atol=1e-6)
    assert terrain.height_at(0.0, 0.0) == 0.0


def test_stairs_are_risers_and_treads_with_a_landing():
    floor, blocks = stairs(0.3, 4, 0.15, 0.25, landing_m=1.0)
    terrain = Terrain(floor, tuple(blocks))
    heights = [terrain.height_at(x, 0.0) for x in (0.29, 0.31, 0.54, 0.56, 0.79, 0.81, 1.2)]
    assert heights == pytest.approx([0.0, 0.15, 0.15, 0.30, 0.30, 0.45, 0.60])
    floor, blocks = stairs(0.3, 4, 0.15, 0.25, down=True)
    terrain = Terrain(floor, tuple(blocks))
    assert floor == pytest.approx(-0.6)
    heights = [terrain.height_at(x, 0.0) for x in (0.0, 0.31, 0.56, 0.81, 1.06, 3.0)]
    assert heights == pytest.approx([0.0, -0.15, -0.30, -0.45, -0.60, -0.60])


def test_a_rough_patch_is_seeded_and_within_its_amplitude():
    a, b = rough_patch(0.5, 3.0, seed=2), rough_patch(0.5, 3.0, seed=2)
    assert a == b and a != rough_patch(0.5, 3.0, seed=3)
    tops = np.array([c.top_m for c in a])
    assert np.all(np.abs(tops) <= 0.02) and tops.std() > 0.005
    # the ground before and after a patch that lowers the floor keeps its height
    terrain = Terrain.from_table({"rough": {"start_x_m": 0.5, "length_m": 3.0, "seed": 2}})
    assert terrain.floor_m == pytest.approx(tops.min())
    assert terrain.height_at(0.0, 0.0) == 0.0 and terrain.height_at(4.0, 0.0) == 0.0


def test_a_foothold_on_a_ramp_is_its_plane_and_across_an_edge_rests_on_the_ground():
    ramp = Ramp(0.5, 1.5, 10.0)
    terrain = Terrain(ramps=(ramp,))
    z, pitch = terrain.foothold(1.0, 0.0, 0.0, 0.09, 0.13)
    assert z == pytest.approx(ramp.height_at(1.0)) and pitch == pytest.approx(math.radians(10))
    # across the ramp's foot: on the floor at the heel and the ramp at the toe
    z, pitch = terrain.foothold(0.45, 0.0, 0.0, 0.09, 0.13)
    toe = ramp.height_at(0.58)
    assert pitch == pytest.approx(math.atan(toe / 0.22))
    assert z == pytest.approx(0.09 * toe / 0.22)
    # across a riser's edge the sole lies on it, no ground above the sole anywhere under it
    steps = Terrain(blocks=(Block(1.0, 0.0, 1.0, 1.0, 0.15),))
    z, pitch = steps.foothold(0.45, 0.0, 0.0, 0.09, 0.13)
    along = np.linspace(-0.09, 0.13, 200)
    sole = z + along * math.tan(pitch)
    ground = np.array([steps.height_at(0.45 + d, 0.0) for d in along])
    assert np.all(sole >= ground - 1e-9) and np.min(sole - ground) == pytest.approx(0.0, abs=1e-3)
    # turned, it follows the ground along its own heading
    z_turned, _ = terrain.foothold(1.0, 0.0, math.pi / 2, 0.09, 0.13)
    assert z_turned == pytest.approx(ramp.height_at(1.0))


def test_a_ramps_plate_top_face_is_its_surface():
    ramp = Ramp(0.5, 1.2, 14.0, base_m=0.05, y_m=0.3, width_m=0.8)
    (name, centre, half, pitch), = Terrain(floor_m=0.0, ramps=(ramp,)).boxes()
    rotation = np.array([[math.cos(pitch), 0, math.sin(pitch)], [0, 1, 0],
                         [-math.sin(pitch), 0, math.cos(pitch)]])
    for u in (-1.0, 0.0, 1.0):  # the top face's centre line, from its low to its high end
        point = np.array(centre) + rotation @ np.array([u * half[0], 0.0, half[2]])
        assert point[2] == pytest.approx(ramp.height_at(point[0]))
    assert name == "terrain_ramp_0" and 2 * half[1] == pytest.approx(0.8)


@pytest.mark.parametrize("table, words", [
    ({"stairz": {}}, "unknown terrain keys ['stairz']"),
    ({"stairs": {"start_x_m": 0.3, "risers": 0, "riser_m": 0.1, "tread_m": 0.3}},
     "stairs.risers=0"),
    ({"stairs": {"start_x_m": 0.3, "risers": 2, "riser": 0.1, "tread_m": 0.3}},
     "unknown stairs keys ['riser']"),
    ({"blocks": [{"x_m": 0.0, "y_m": 0.0, "length_m": 1.0, "width_m": 1.0, "top_m": 0.1}]},
     "the ground there is +0.100 m"),
    ({"floor_m": 0.0, "blocks": [{"x_m": 2.0, "y_m": 0.0, "length_m": 1.0, "width_m": 1.0,
                                  "top_m": -0.1}]}, "below the floor"),
    ({"ramps": [{"start_x_m": 1.0, "length_m": 1.0, "angle_deg": 50.0}]}, "ramp.angle_deg=50.0"),
    ({"rough": {"start_x_m": 1.0, "length_m": 1.0, "seed": -1}}, "rough.seed=-1"),
    ({"known": "yes"}, "terrain.known='yes'"),
])
def test_a_bad_terrain_table_names_what_is_wrong(table, words):
    with pytest.raises(ValueError, match=None) as info:
        Terrain.from_table(table)
    assert words in str(info.value)


def test_a_scenarios_bad_terrain_is_a_config_error_naming_the_scenario():
    scenario = load_scenario("stairs-up")
    with pytest.raises(ConfigError, match=r"stairs-up.*stairs.riser_m=-0.1"):
        apply_overrides(scenario, ["terrain.stairs.riser_m=-0.1"])
    with pytest.raises(ConfigError, match="sim.friction_cone='round'"):
        ContactSolver(friction_cone="round")


def test_terrain_turns_the_floor_off_and_the_scenarios_tell_the_gait_only_known_terrain():
    assert load_scenario("stairs-up").balance_params().contact.flat_floor is False
    assert load_scenario("walk-forward").balance_params().contact.flat_floor is True
    assert load_scenario("stairs-up").terrain().known
    assert not load_scenario("rough-ground").terrain().known
    assert not load_scenario("step-down").terrain().known


def test_on_an_inclined_sole_the_contact_cone_is_the_soles_friction_cone():
    """The QP's contact rows, rotated into world axes for a sole pitched 10 deg up a ramp
    (:func:`wbc.control.qp.reduced._rotate_rows`), against the friction pyramid checked by
    hand in the sole's frame (mu 0.7): a force along the sole's normal is inside, one 30 deg
    off it too (tan 30 = 0.58), one 40 deg off it is not (tan 40 = 0.84); so the world's
    vertical force holds on a 10 deg slope and slips on a 40 deg one."""
    from wbc.control.qp.contact import sole_contact_rows
    from wbc.control.qp.reduced import _rotate_rows
    from wbc.control.small_math import pitch_rotation

    corners = np.array([[0.13, 0.06, 0.0], [0.13, -0.06, 0.0], [-0.09, 0.06, 0.0],
                        [-0.09, -0.06, 0.0]])
    mu = 0.7
    rows, upper = sole_contact_rows(corners, mu, 0.0, 0.0)

    def inside(force_world, pitch_deg):
        rot = pitch_rotation(math.radians(pitch_deg))
        world = np.empty_like(rows)
        _rotate_rows(rows, rot, world)
        wrench = np.r_[force_world, 0.0, 0.0, 0.0]
        return bool(np.all(world @ wrench <= upper + 1e-9))

    for pitch in (10.0, 40.0):
        rot = pitch_rotation(math.radians(pitch))
        normal = rot[:, 2]
        assert inside(500.0 * normal, pitch)
        # 30 deg off the normal toward the sole's x axis (tan 30 = 0.58 < 0.7: holds)
        tilted = 500.0 * (math.cos(math.radians(30)) * normal + math.sin(math.radians(30))
                          * rot[:, 0])
        assert inside(tilted, pitch)
        # 40 deg off it (tan 40 = 0.84 > 0.7: slips)
        slipping = 500.0 * (math.cos(math.radians(40)) * normal + math.sin(math.radians(40))
                            * rot[:, 0])
        assert not inside(slipping, pitch)
    weight = np.array([0.0, 0.0, 500.0])  # straight up from the ground, world
    assert inside(weight, 10.0) and not inside(weight, 40.0)


@pytest.mark.parametrize("x", [0.40, 0.15, 0.47])
def test_a_soles_supported_run_ends_where_the_sole_would_leave_its_ground(x):
    """Against a brute force on a 1 mm grid: every shift within the run leaves the whole sole
    on the ground (no point of it more than 5 mm above the ground), the next 5 mm step beyond
    does not, or the run is at its 0.3 m cap."""
    terrain = Terrain(*stairs(0.295, 4, 0.15, 0.25))
    heel, toe, half = 0.09, 0.13, 0.06

    def rests(shift):
        z, pitch = terrain.foothold(x + shift, 0.0, 0.0, heel, toe)
        return all(z + d * math.tan(pitch) - terrain.height_at(x + shift + d, w) <= 0.005
                   for d in np.linspace(-heel, toe, 45) for w in (-half, 0.0, half))

    back, forward = terrain.supported_run(x, 0.0, 0.0, heel, toe, half)
    if not rests(0.0):
        assert (back, forward) == (0.0, 0.0)
        return
    for shift in np.arange(-back, forward + 1e-9, 0.001):
        assert rests(shift), shift
    for run, sign in ((back, -1.0), (forward, 1.0)):
        assert run == pytest.approx(0.3) or not rests(sign * (run + 0.005))
    ramp = Terrain(ramps=(Ramp(0.5, 1.5, 10.0),))
    assert ramp.supported_run(1.2, 0.0, 0.0, heel, toe, half) == pytest.approx((0.3, 0.3))
