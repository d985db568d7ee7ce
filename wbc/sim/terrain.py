# SPDX-License-Identifier: Apache-2.0
"""A :class:`gait.terrain.Terrain` built into a robot's MuJoCo model: the floor plane moved
to the terrain's floor height, a static box per block and per ramp, each touching what the
floor touches (its collision bits and friction copied from the model's ``floor`` geom)."""

from __future__ import annotations

import math

import mujoco

from gait.terrain import Terrain
from models import ModelError

__all__ = ["FLOOR_GEOM", "RAMP_THICKNESS_M", "add_terrain", "terrain_boxes"]

FLOOR_GEOM = "floor"
"""The name of the floor plane in every robot's model file."""

RAMP_THICKNESS_M = 0.05
"""How thick a ramp's plate is (m): its top face is the ramp's surface."""

TERRAIN_RGBA = (0.55, 0.52, 0.47, 1.0)


def terrain_boxes(terrain: Terrain) -> list[tuple[str, tuple, tuple, float]]:
    """The terrain's boxes: (name, centre (m), half sizes (m), pitch about y (rad)) each.
    A block stands on the floor up to its top; a ramp is a plate whose top face is its
    surface."""
    boxes = []
    for i, b in enumerate(terrain.blocks):
        height = b.top_m - terrain.floor_m
        if height <= 0.0:
            continue  # level with the floor: nothing to build
        boxes.append((f"terrain_block_{i}", (b.x_m, b.y_m, terrain.floor_m + 0.5 * height),
                      (0.5 * b.length_m, 0.5 * b.width_m, 0.5 * height), 0.0))
    for i, r in enumerate(terrain.ramps):
        angle = math.radians(r.angle_deg)
        half_run = 0.5 * r.length_m / math.cos(angle)  # along the incline
        mid_x, mid_z = r.start_x_m + 0.5 * r.length_m, 0.5 * (r.base_m + r.end_m)
        # the plate's centre half a thickness below the surface, along the surface's normal
        nx, nz = -math.sin(angle), math.cos(angle)
        t = 0.5 * RAMP_THICKNESS_M
        boxes.append((f"terrain_ramp_{i}", (mid_x - t * nx, r.y_m, mid_z - t * nz),
                      (half_run, 0.5 * r.width_m, t), -angle))
    return boxes


def add_terrain(mj_spec: mujoco.MjSpec, terrain: Terrain) -> None:
    """Build ``terrain`` into ``mj_spec`` (before it is compiled).

    Raises:
        ModelError: the model has no ``floor`` geom to take the contact settings from.
    """
    floor = next((g for g in mj_spec.worldbody.geoms if g.name == FLOOR_GEOM), None)
    if floor is None:
        raise ModelError(f"the model has no geom named {FLOOR_GEOM!r} to build terrain on")
    floor.pos = [floor.pos[0], floor.pos[1], terrain.floor_m]
    for name, centre, half, pitch in terrain_boxes(terrain):
        geom = mj_spec.worldbody.add_geom(
            name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=list(half), pos=list(centre),
            quat=[math.cos(0.5 * pitch), 0.0, math.sin(0.5 * pitch), 0.0],
            rgba=list(TERRAIN_RGBA))
        geom.contype, geom.conaffinity = floor.contype, floor.conaffinity
        geom.condim, geom.friction = floor.condim, list(floor.friction)
