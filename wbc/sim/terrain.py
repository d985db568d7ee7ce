# SPDX-License-Identifier: Apache-2.0
"""A :class:`gait.terrain.Terrain` built into a robot's MuJoCo model: the floor plane moved
to the terrain's floor height, a static box per block and per ramp
(:meth:`~gait.terrain.Terrain.boxes`), each touching what the floor touches (its collision
bits and friction copied from the model's ``floor`` geom)."""

from __future__ import annotations

import math

import mujoco

from gait.terrain import Terrain
from models import ModelError

__all__ = ["FLOOR_GEOM", "TERRAIN_RGBA", "add_terrain"]

FLOOR_GEOM = "floor"
"""The name of the floor plane in every robot's model file."""

TERRAIN_RGBA = (0.55, 0.52, 0.47, 1.0)


def add_terrain(mj_spec: mujoco.MjSpec, terrain: Terrain) -> None:
    """Build ``terrain`` into ``mj_spec`` (before it is compiled).

    Raises:
        ModelError: the model has no ``floor`` geom to take the contact settings from.
    """
    floor = next((g for g in mj_spec.worldbody.geoms if g.name == FLOOR_GEOM), None)
    if floor is None:
        raise ModelError(f"the model has no geom named {FLOOR_GEOM!r} to build terrain on")
    floor.pos = [floor.pos[0], floor.pos[1], terrain.floor_m]
    for name, centre, half, pitch in terrain.boxes():
        geom = mj_spec.worldbody.add_geom(
            name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=list(half), pos=list(centre),
            quat=[math.cos(0.5 * pitch), 0.0, math.sin(0.5 * pitch), 0.0],
            rgba=list(TERRAIN_RGBA))
        geom.contype, geom.conaffinity = floor.contype, floor.conaffinity
        geom.condim, geom.friction = floor.condim, list(floor.friction)
