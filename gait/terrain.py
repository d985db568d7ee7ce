# SPDX-License-Identifier: Apache-2.0
"""The ground off the flat floor: blocks (stairs, platforms, rough patches) and ramps.

A :class:`Terrain` is data, world frame, metres: the floor plane's height, blocks standing on
it (flat tops) and ramps (inclined planes rising along +x). The robot starts at the origin on
ground of height 0. The simulator builds it into its model (:mod:`wbc.sim.terrain`); when it
is ``known`` the gait takes its footholds' heights and slopes from it
(:class:`gait.ground.GroundOverlay`), otherwise only the simulator has it.

:meth:`Terrain.from_table` reads a scenario's ``[terrain]`` table, where ``stairs`` and
``rough`` are shorthands that expand into blocks.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

__all__ = ["RAMP_THICKNESS_M", "Block", "Ramp", "Terrain", "rough_patch", "stairs"]


def _number(owner: str, name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{owner}.{name}={value!r}: expected a finite number")
    return float(value)


def _positive(owner: str, obj, names: tuple[str, ...]) -> None:
    for name in names:
        if getattr(obj, name) <= 0.0:
            raise ValueError(f"{owner}.{name}={getattr(obj, name)!r}: expected > 0")


@dataclass(frozen=True)
class Block:
    """A box standing on the floor, axis-aligned, its top flat at ``top_m``: centre
    (``x_m``, ``y_m``), extent ``length_m`` along x and ``width_m`` along y (m)."""

    x_m: float
    y_m: float
    length_m: float
    width_m: float
    top_m: float

    def __post_init__(self):
        for f in fields(self):
            object.__setattr__(self, f.name, _number("block", f.name, getattr(self, f.name)))
        _positive("block", self, ("length_m", "width_m"))

    def covers(self, x: float, y: float) -> bool:
        return (abs(x - self.x_m) <= 0.5 * self.length_m
                and abs(y - self.y_m) <= 0.5 * self.width_m)


@dataclass(frozen=True)
class Ramp:
    """An inclined plane from ``start_x_m`` (at height ``base_m``) over ``length_m`` along x,
    rising at ``angle_deg`` (negative: falling), ``width_m`` wide about ``y_m``."""

    start_x_m: float
    length_m: float
    angle_deg: float
    base_m: float = 0.0
    y_m: float = 0.0
    width_m: float = 2.0

    def __post_init__(self):
        for f in fields(self):
            object.__setattr__(self, f.name, _number("ramp", f.name, getattr(self, f.name)))
        _positive("ramp", self, ("length_m", "width_m"))
        if not abs(self.angle_deg) < 45.0:
            raise ValueError(f"ramp.angle_deg={self.angle_deg!r}: expected within (-45, 45)")

    @property
    def end_m(self) -> float:
        """The height at its far end (m)."""
        return self.base_m + self.length_m * math.tan(math.radians(self.angle_deg))

    def covers(self, x: float, y: float) -> bool:
        return (self.start_x_m <= x <= self.start_x_m + self.length_m
                and abs(y - self.y_m) <= 0.5 * self.width_m)

    def height_at(self, x: float) -> float:
        return self.base_m + (x - self.start_x_m) * math.tan(math.radians(self.angle_deg))


def stairs(start_x_m: float, risers: int, riser_m: float, tread_m: float, *,
           down: bool = False, width_m: float = 1.2, y_m: float = 0.0,
           landing_m: float = 1.0) -> tuple[float, list[Block]]:
    """A flight of ``risers`` steps from ``start_x_m`` (the first riser's face), each
    ``riser_m`` high and ``tread_m`` deep, and a landing ``landing_m`` long at the top (up)
    or bottom (down); returns the floor's height and the blocks. Down, the robot starts on a
    platform of height 0 that ends at ``start_x_m`` and the floor lies ``risers * riser_m``
    below."""
    if not (isinstance(risers, int) and not isinstance(risers, bool) and risers >= 1):
        raise ValueError(f"stairs.risers={risers!r}: expected an integer >= 1")
    for name, value in (("riser_m", riser_m), ("tread_m", tread_m), ("width_m", width_m),
                        ("landing_m", landing_m)):
        if _number("stairs", name, value) <= 0.0:
            raise ValueError(f"stairs.{name}={value!r}: expected > 0")
    start = _number("stairs", "start_x_m", start_x_m)
    blocks = []
    if not down:
        for k in range(risers):
            depth = tread_m if k < risers - 1 else landing_m
            x0 = start + k * tread_m
            blocks.append(Block(x0 + 0.5 * depth, y_m, depth, width_m, (k + 1) * riser_m))
        return 0.0, blocks
    floor = -risers * riser_m
    back = 3.0  # the platform the robot starts on reaches this far behind the origin
    blocks.append(Block(0.5 * (start - back), y_m, start + back, width_m, 0.0))
    for k in range(1, risers):
        blocks.append(Block(start + (k - 0.5) * tread_m, y_m, tread_m, width_m, -k * riser_m))
    return floor, blocks


def rough_patch(start_x_m: float, length_m: float, *, width_m: float = 1.2, y_m: float = 0.0,
                cell_m: float = 0.3, amplitude_m: float = 0.02, seed: int = 0) -> list[Block]:
    """Square cells of ``cell_m`` over ``length_m`` x ``width_m`` from ``start_x_m``, each
    at a height drawn uniformly within +-``amplitude_m`` (seeded)."""
    for name, value in (("length_m", length_m), ("width_m", width_m), ("cell_m", cell_m)):
        if _number("rough", name, value) <= 0.0:
            raise ValueError(f"rough.{name}={value!r}: expected > 0")
    if _number("rough", "amplitude_m", amplitude_m) < 0.0:
        raise ValueError(f"rough.amplitude_m={amplitude_m!r}: expected >= 0")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"rough.seed={seed!r}: expected an integer >= 0")
    nx, ny = max(1, round(length_m / cell_m)), max(1, round(width_m / cell_m))
    heights = np.random.default_rng(seed).uniform(-amplitude_m, amplitude_m, (nx, ny))
    y0 = y_m - 0.5 * ny * cell_m
    return [Block(start_x_m + (i + 0.5) * cell_m, y0 + (j + 0.5) * cell_m, cell_m, cell_m,
                  float(heights[i, j])) for i in range(nx) for j in range(ny)]


RAMP_THICKNESS_M = 0.05
"""How thick a ramp's plate is (m), as built (:meth:`Terrain.boxes`)."""

_APRON_M = 10.0
"""How far the ground keeps its height before and after a rough patch that lowered the floor."""

_TABLE_KEYS = {"known", "floor_m", "blocks", "ramps", "stairs", "rough"}


@dataclass(frozen=True)
class Terrain:
    """The ground: a floor plane at ``floor_m``, blocks and ramps on it; ``known``: the
    controller is given it (else only the simulator has it). Heights are the highest surface
    over a point, the floor where nothing stands."""

    floor_m: float = 0.0
    blocks: tuple[Block, ...] = ()
    ramps: tuple[Ramp, ...] = ()
    known: bool = True

    def __post_init__(self):
        object.__setattr__(self, "floor_m", _number("terrain", "floor_m", self.floor_m))
        object.__setattr__(self, "blocks", tuple(self.blocks))
        object.__setattr__(self, "ramps", tuple(self.ramps))
        low = [b for b in self.blocks if b.top_m < self.floor_m]
        if low:
            raise ValueError(f"terrain: a block's top {low[0].top_m} m is below the floor "
                             f"(floor_m={self.floor_m}): lower the floor")
        start = self.height_at(0.0, 0.0)
        if abs(start) > 1e-9:
            raise ValueError(f"terrain: the robot starts at the origin on ground of height 0; "
                             f"the ground there is {start:+.3f} m")

    @property
    def flat(self) -> bool:
        """Nothing but a floor at height 0."""
        return not self.blocks and not self.ramps and self.floor_m == 0.0

    def height_at(self, x: float, y: float) -> float:
        """The ground's height (m) under (x, y) (m)."""
        z = self.floor_m
        for block in self.blocks:
            if block.covers(x, y):
                z = max(z, block.top_m)
        for ramp in self.ramps:
            if ramp.covers(x, y):
                z = max(z, ramp.height_at(x))
        return z

    def foothold(self, x: float, y: float, yaw: float, heel_m: float, toe_m: float,
                 samples: int = 12) -> tuple[float, float]:
        """Where a sole centred at (x, y) (m), heading ``yaw`` (rad), reaching ``heel_m``
        behind and ``toe_m`` ahead of its centre (m), comes to rest: its centre's height (m)
        and its pitch (rad, toe up). The sole lies on the chord from its heel's ground to
        its toe's, raised until no ground under it is above it (a sole across a ramp's
        foot rests on the floor and the ramp; on a plain ramp, its plane)."""
        c, s = math.cos(yaw), math.sin(yaw)
        along = np.linspace(-heel_m, toe_m, samples)
        ground = np.array([self.height_at(x + d * c, y + d * s) for d in along])
        slope = (ground[-1] - ground[0]) / (heel_m + toe_m)
        chord = ground[0] + slope * (along + heel_m)
        lift = float(np.max(ground - chord))
        return float(ground[0] + slope * heel_m + lift), math.atan(slope)

    def supported_run(self, x: float, y: float, yaw: float, heel_m: float, toe_m: float,
                      half_width_m: float, max_m: float = 0.3, step_m: float = 0.005,
                      gap_m: float = 0.005) -> tuple[float, float]:
        """How far (m) a sole centred at (x, y), heading ``yaw``, may move back and forward
        along its heading and still rest on the ground under all of it (no point of its
        foothold more than ``gap_m`` above the ground there, across its ``half_width_m``):
        on a tread, to the tread's edges; on a ramp, along it. (0, 0) if it does not rest
        on the ground where it is."""
        c, s = math.cos(yaw), math.sin(yaw)
        along = np.linspace(-heel_m, toe_m, 12)

        def supported(shift: float) -> bool:
            px, py = x + shift * c, y + shift * s
            z, pitch = self.foothold(px, py, yaw, heel_m, toe_m)
            for w in (-half_width_m, 0.0, half_width_m):
                for d in along:
                    ground = self.height_at(px + d * c - w * s, py + d * s + w * c)
                    if z + d * math.tan(pitch) - ground > gap_m:
                        return False
            return True

        if not supported(0.0):
            return 0.0, 0.0
        reach = []
        for sign in (-1.0, 1.0):
            shift = 0.0
            while shift + step_m <= max_m + 1e-12 and supported(sign * (shift + step_m)):
                shift += step_m
            reach.append(shift)
        return reach[0], reach[1]

    def boxes(self) -> list[tuple[str, tuple, tuple, float]]:
        """The terrain as boxes, for a simulator or a viewer to build: (name, centre (m),
        half sizes (m), pitch about y (rad)) each. A block stands on the floor up to its
        top; a ramp is a plate :data:`RAMP_THICKNESS_M` thick whose top face is its surface."""
        boxes = []
        for i, b in enumerate(self.blocks):
            height = b.top_m - self.floor_m
            if height <= 0.0:
                continue  # level with the floor: nothing to build
            boxes.append((f"terrain_block_{i}", (b.x_m, b.y_m, self.floor_m + 0.5 * height),
                          (0.5 * b.length_m, 0.5 * b.width_m, 0.5 * height), 0.0))
        for i, r in enumerate(self.ramps):
            angle = math.radians(r.angle_deg)
            half_run = 0.5 * r.length_m / math.cos(angle)  # along the incline
            mid_x, mid_z = r.start_x_m + 0.5 * r.length_m, 0.5 * (r.base_m + r.end_m)
            # the plate's centre half a thickness below the surface, along its normal
            nx, nz = -math.sin(angle), math.cos(angle)
            t = 0.5 * RAMP_THICKNESS_M
            boxes.append((f"terrain_ramp_{i}", (mid_x - t * nx, r.y_m, mid_z - t * nz),
                          (half_run, 0.5 * r.width_m, t), -angle))
        return boxes

    @classmethod
    def from_table(cls, table: dict[str, Any]) -> Terrain:
        """A scenario's ``[terrain]`` table: ``known`` (default true), ``floor_m``,
        ``blocks`` and ``ramps`` (lists of tables with :class:`Block`'s and :class:`Ramp`'s
        fields), ``stairs`` (a table of :func:`stairs`' arguments) and ``rough`` (of
        :func:`rough_patch`'s; it lowers the floor to the patch's lowest cell and keeps the
        ground before and after the patch at the floor's height before it).

        Raises:
            ValueError: naming the unknown key or the bad value.
        """
        unknown = sorted(set(table) - _TABLE_KEYS)
        if unknown:
            raise ValueError(f"unknown terrain keys {unknown}; valid: {sorted(_TABLE_KEYS)}")
        known = table.get("known", True)
        if not isinstance(known, bool):
            raise ValueError(f"terrain.known={known!r}: expected true or false")
        floor = _number("terrain", "floor_m", table.get("floor_m", 0.0))
        blocks = [_call(Block, "block", b) for b in _tables(table, "blocks")]
        ramps = [_call(Ramp, "ramp", r) for r in _tables(table, "ramps")]
        if "stairs" in table:
            floor_s, flight = _call(stairs, "stairs", table["stairs"])
            floor, blocks = min(floor, floor_s), blocks + flight
        if "rough" in table:
            cells = _call(rough_patch, "rough", table["rough"])
            low = min([floor] + [c.top_m for c in cells])
            if low < floor:  # the floor lowered under the patch's lowest cell: level ground
                start = min(c.x_m - 0.5 * c.length_m for c in cells)  # before and after it
                end = max(c.x_m + 0.5 * c.length_m for c in cells)
                blocks += [Block(start - 0.5 * _APRON_M, 0.0, _APRON_M, _APRON_M, floor),
                           Block(end + 0.5 * _APRON_M, 0.0, _APRON_M, _APRON_M, floor)]
            floor, blocks = low, blocks + cells
        return cls(floor, tuple(blocks), tuple(ramps), known)


def _tables(table: dict, key: str) -> list[dict]:
    items = table.get(key, [])
    if not isinstance(items, list) or not all(isinstance(i, dict) for i in items):
        raise ValueError(f"terrain.{key}: expected a list of tables, got {items!r}")
    return items


def _call(function, label: str, args: Any):
    """``function(**args)`` (a builder, or a dataclass), its unknown and mistyped arguments
    raised as a ValueError naming them."""
    if not isinstance(args, dict):
        raise ValueError(f"terrain.{label}: expected a table, got {args!r}")
    valid = set(inspect.signature(function).parameters)
    unknown = sorted(set(args) - valid)
    if unknown:
        raise ValueError(f"unknown {label} keys {unknown}; valid: {sorted(valid)}")
    try:
        return function(**args)
    except TypeError as exc:
        raise ValueError(f"terrain.{label} {args!r}: {exc}") from None
