# SPDX-License-Identifier: Apache-2.0
"""Scenarios are data: a TOML file per scenario under ``wbc/app/scenarios/``.

A scenario names the robot, the controller and its settings, the simulation settings, the push
and the success criteria. The command line, the examples, the tests and the benchmarks all load
scenarios through :func:`load_scenario` and override values with dotted keys
(``push.force_n=40``) through :func:`apply_overrides`.

The balance controller's settings are one table per concern (``[estimator]``, ``[contact]``,
``[stabilizer]``, ``[qp]``, ``[supervisors]``, ``[planner]``:
:mod:`wbc.control.balance_params`); a scenario gives only what it changes. A setting comes,
last one winning, from its default, the robot's tuning (:attr:`models.RobotSpec.tuning`), the
scenario's tables, its ``[on_robot.NAME]`` table for the robot it runs on, and ``--set``.
"""

from __future__ import annotations

import copy
import math
import tomllib
import warnings
from dataclasses import MISSING, dataclass, fields
from importlib import resources
from pathlib import Path
from typing import Any

from gait.cadence import stance_knee_for_step, step_duration_for_speed
from gait.generator import PatternParams
from gait.params import ROBOT_FACTS
from gait.running_generator import RunCommand, RunningParams
from gait.step_plan import MoveCommand, StepLimits
from gait.terrain import Terrain
from models import RobotSpec, get_robot_spec
from wbc.app.criteria import criteria_for, did_you_mean
from wbc.app.criteria import check_names as check_criteria_names
from wbc.control.balance_params import CONCERNS, BalanceParams, legacy_key
from wbc.control.robot_model import RobotModel
from wbc.errors import ConfigError, UnknownScenarioError
from wbc.sim.faults import Fault
from wbc.sim.model_errors import SIM_KEYS, ModelErrors
from wbc.sim.simulator import ContactSolver, ImuNoise
from wbc.sim.push import Push

__all__ = ["SCHEDULE_KEYS", "GaitSchedule", "Scenario", "apply_overrides", "available_scenarios",
           "flat_keys", "load_scenario", "settable_keys"]

_TOP_KEYS = {"name", "description", "robot", "controller", "duration_s"}
_TABLES = {"sim", "push", "criteria", "controller_params", "gait", "fault", "tasks",
           "terrain", *CONCERNS}
LEGACY_TABLE = "controller_params"
"""The one table the balance controller's settings used to share; its keys are still taken,
each moved to its concern's table with a warning (:func:`wbc.control.balance_params.
legacy_key`). The joint PD and the jumping pendulum keep their settings there."""
ON_ROBOT = "on_robot"
"""A scenario's table of per-robot settings: ``[on_robot.g1]`` holds dotted keys (``"push.
force_n" = 27.0``) applied when the scenario runs on that robot, before any ``--set``: how the
scenario's pushes and criteria scale to a robot other than the one it was written for."""


_RUN_SETTINGS = set(RunningParams.__dataclass_fields__) - ROBOT_FACTS
_PATTERN_KEYS = (set(PatternParams.__dataclass_fields__) - ROBOT_FACTS - {"limits"}) | set(
    StepLimits.__dataclass_fields__) | (set(RunningParams.__dataclass_fields__) - ROBOT_FACTS
                                        - {"max_length_m"})

SCHEDULE_KEYS = ("speed_kmh", "lateral_kmh", "turn_deg_s", "step_s", "double_support_s",
                 "start_s", "stop_s", "first_swing", "min_knee_deg", "mode", "flight_s",
                 "walk_run_kmh")
"""Keys of a scenario's ``gait`` table that say when and how to walk; the table's other keys
are settings of the pattern generator (:class:`gait.generator.PatternParams`, and
:class:`gait.running_generator.RunningParams` when running). ``mode`` is ``"walk"`` (the
default) or ``"run"``: running, ``step_s`` is one support plus one flight of ``flight_s``,
straight ahead at ``speed_kmh``; with ``walk_run_kmh`` it walks (at ``step_s`` steps with
``double_support_s``) up to that speed from standing and back down to a stand, and runs
above it. ``step_s = 0``
schedules the step duration by speed (:func:`gait.cadence.step_duration_for_speed`), and the
stance is lowered for long steps to keep the knees bent by ``min_knee_deg``
(:func:`gait.cadence.stance_knee_for_step`)."""

MIN_KNEE_DEG = 21.5
"""Default straightest knee (deg) of the stance's reach bound: the bound's value for the
30 deg stance of biped130 at the 0.215 m steps of ``walk-forward`` (1.55 km/h), so that the
scenarios up to that step length keep their stance."""


@dataclass(frozen=True)
class GaitSchedule:
    """When the robot walks or runs in a scenario: start at ``start_s`` with ``command``
    (``run_command`` when running), stop at ``stop_s`` (never if 0)."""

    command: MoveCommand
    start_s: float
    stop_s: float
    first_swing: str
    min_knee_rad: float
    run_command: RunCommand | None = None

    @classmethod
    def from_table(cls, table: dict[str, Any], source: str) -> GaitSchedule:
        get = lambda key, default: float(table.get(key, default))
        limits = _step_limits(table)
        speed = get("speed_kmh", 0.0) / 3.6
        scheduled = get("step_s", 0.5) == 0.0
        step_s = (step_duration_for_speed(speed, limits.max_length_m) if scheduled
                  else get("step_s", 0.5))
        command = MoveCommand(forward_speed_m_s=speed,
                              lateral_speed_m_s=get("lateral_kmh", 0.0) / 3.6,
                              turn_rate_rad_s=math.radians(get("turn_deg_s", 0.0)),
                              step_s=step_s,
                              double_support_s=get("double_support_s", 0.1))
        min_knee_deg = get("min_knee_deg", MIN_KNEE_DEG)
        if not 0.0 <= min_knee_deg < 90.0:
            raise ConfigError(f"{source}: gait.min_knee_deg={min_knee_deg} must be in [0, 90)")
        running = str(table.get("mode", "walk")) == "run"
        try:
            if not running:  # a running command is checked below
                command.validate(limits)
        except ValueError as exc:
            given = ", ".join(f"{k}={table[k]}" for k in SCHEDULE_KEYS[:5] if k in table)
            if scheduled:
                given += f" (step_s scheduled by speed: {step_s:.3f} s)"
            raise ConfigError(f"{source}: gait ({given}): {exc}") from None
        first_swing = str(table.get("first_swing", "right"))
        if first_swing not in ("left", "right"):
            raise ConfigError(f"{source}: gait.first_swing must be 'left' or 'right', "
                              f"got {first_swing!r}")
        start_s, stop_s = get("start_s", 0.5), get("stop_s", 0.0)
        if start_s < 0 or stop_s < 0 or (stop_s and stop_s <= start_s):
            raise ConfigError(f"{source}: gait.stop_s={stop_s} must be 0 (never) or after "
                              f"gait.start_s={start_s} >= 0")
        mode = str(table.get("mode", "walk"))
        if mode not in ("walk", "run"):
            raise ConfigError(f"{source}: gait.mode must be 'walk' or 'run', got {mode!r}")
        run_command = None
        if mode == "run":
            run_command = RunCommand(speed_m_s=speed, step_s=get("step_s", 0.36),
                                     flight_s=get("flight_s", 0.06),
                                     walk_run_speed_m_s=get("walk_run_kmh", 0.0) / 3.6,
                                     walk_double_support_s=get("double_support_s", 0.1))
            settings = {k: v for k, v in table.items() if k in _RUN_SETTINGS}
            try:
                run_command.validate(limits.max_length_m)
                RunningParams(total_mass_kg=1.0, com_height_m=1.0, **settings)
            except ValueError as exc:
                raise ConfigError(f"{source}: gait (running): {exc}") from None
        else:
            for key in ("flight_s", "walk_run_kmh"):
                if key in table:
                    raise ConfigError(f"{source}: gait.{key} is a running setting: set "
                                      "gait.mode = 'run' or leave it out")
            _check_pattern_settings(table, source)
        return cls(command, start_s, stop_s, first_swing, math.radians(min_knee_deg),
                   run_command)

    @property
    def step_length_m(self) -> float:
        """The longest forward step of the command (m): the length the stance's reach bound
        (:func:`gait.cadence.stance_knee_for_step`) takes. Running, no two feet are down at
        once: a leg reaches half of what the body travels over one support forward and back,
        so the bound takes ``speed * support_s``, not the stride."""
        run = self.run_command
        if run is not None:  # and its walking steps, if any
            return max(abs(run.speed_m_s) * run.support_s,
                       min(run.speed_m_s, run.walk_run_speed_m_s) * run.step_s)
        return abs(self.command.forward_speed_m_s) * self.command.step_s


def _check_pattern_settings(table: dict[str, Any], source: str) -> None:
    """The walking generator's settings in a ``gait`` table, checked as the generator will
    (a :class:`ConfigError` naming the bad one; robot facts stand in for the robot's)."""
    keys = set(PatternParams.__dataclass_fields__) - ROBOT_FACTS - {"limits"}
    settings = {k: tuple(float(x) for x in v) if isinstance(v, (list, tuple)) else v
                for k, v in table.items() if k in keys}
    try:
        PatternParams(total_mass_kg=50.0, foot_mass_kg=1.0, com_height_m=0.7,
                      **settings).validate()
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{source}: {exc}") from None


_LEG_SEGMENTS_M: dict[tuple, tuple[float, float]] = {}


def _leg_segments_m(spec: RobotSpec) -> tuple[float, float]:
    """The robot's (thigh, shank) lengths, read from its model once per process."""
    key = (spec.mjcf_path, spec.feet[0].pitch_joints)
    if key not in _LEG_SEGMENTS_M:
        _LEG_SEGMENTS_M[key] = RobotModel(spec).leg_segments_m()
    return _LEG_SEGMENTS_M[key]


def _step_limits(table: dict[str, Any]) -> StepLimits:
    keys = set(StepLimits.__dataclass_fields__)
    return StepLimits(**{k: float(v) for k, v in table.items() if k in keys})


@dataclass
class Scenario:
    """A scenario as run: its raw tree (for the summary) and typed accessors."""

    tree: dict[str, Any]

    @property
    def name(self) -> str:
        return self.tree["name"]

    @property
    def description(self) -> str:
        return self.tree.get("description", "")

    @property
    def robot(self) -> str:
        return self.tree.get("robot", "biped130")

    @property
    def controller(self) -> str:
        return self.tree["controller"]

    @property
    def duration_s(self) -> float:
        return float(self.tree["duration_s"])

    @property
    def sim(self) -> dict[str, Any]:
        return self.tree.get("sim", {})

    @property
    def controller_params(self) -> dict[str, Any]:
        """The settings of a joint-PD or jumping-pendulum scenario's controller."""
        return self.tree.get(LEGACY_TABLE, {})

    def balance_params(self) -> BalanceParams:
        """The balance controller's settings: the scenario's concern tables over the defaults;
        ``contact.bush`` (the controller assumes sole bushes) follows ``sim.bush`` unless the
        scenario sets it."""
        tables = {name: dict(self.tree.get(name, {})) for name in CONCERNS}
        tables["contact"].setdefault("bush", bool(self.sim.get("bush", False)))
        terrain = self.terrain()
        tables["contact"].setdefault("flat_floor", terrain is None or terrain.flat)
        try:
            return BalanceParams.from_tables(tables)
        except ConfigError as exc:
            raise ConfigError(f"scenario {self.name!r}: {exc}") from None

    @property
    def tasks(self) -> dict[str, dict[str, Any]]:
        """The scenario's own QP tasks, ``[tasks.NAME]`` tables (:mod:`wbc.control.terms`)."""
        return self.tree.get("tasks", {})

    @property
    def gait(self) -> dict[str, Any]:
        """The ``gait`` table: when and how to walk, and pattern-generator settings."""
        return self.tree.get("gait", {})

    @property
    def gait_schedule(self) -> GaitSchedule | None:
        """When and how the robot walks, or ``None`` if the scenario has no gait."""
        return GaitSchedule.from_table(self.gait, f"scenario {self.name!r}") if self.gait else None

    def robot_spec(self) -> RobotSpec:
        """The spec of the scenario's robot, its stance lowered if the gait's steps need it
        (:func:`gait.cadence.stance_knee_for_step`); both the simulator and the controller
        start from this stance."""
        spec = get_robot_spec(self.robot)
        schedule = self.gait_schedule
        if schedule is None or schedule.step_length_m == 0.0:
            return spec
        thigh, shank = _leg_segments_m(spec)
        try:
            knee = stance_knee_for_step(schedule.step_length_m, thigh, shank,
                                        schedule.min_knee_rad, spec.nominal_knee_rad)
        except ValueError as exc:
            raise ConfigError(f"scenario {self.name!r}: {exc}") from None
        return spec if knee == spec.nominal_knee_rad else spec.with_knee_bend(knee)

    @property
    def criteria(self) -> dict[str, Any]:
        return self.tree.get("criteria", {})

    def pushes(self) -> tuple[Push, ...]:
        table = self.tree.get("push")
        if not table or float(table.get("force_n", 0.0)) == 0.0:
            return ()
        return (_push_from_table(table, self.name),)

    def terrain(self) -> Terrain | None:
        """The ``[terrain]`` table's ground (:class:`gait.terrain.Terrain`), or ``None``
        without one (the flat floor)."""
        table = self.tree.get("terrain")
        return None if table is None else terrain_from_table(table, self.name)

    def fault(self) -> Fault | None:
        """The ``[fault]`` table's fault, or ``None`` without one (or with an empty kind)."""
        table = self.tree.get("fault")
        if not table or not table.get("kind"):
            return None
        return fault_from_table(table, self.name)


def available_scenarios() -> dict[str, str]:
    """Scenario names and their one-line descriptions."""
    out = {}
    for entry in sorted(resources.files("wbc.app.scenarios").iterdir(), key=lambda p: p.name):
        if entry.name.endswith(".toml"):
            tree = tomllib.loads(entry.read_text())
            out[tree["name"]] = tree.get("description", "")
    return out


def load_scenario(name: str) -> Scenario:
    """The named scenario, or the scenario file ``name`` if it ends in ``.toml`` (a user's
    own, in the packaged ones' format); raises :class:`UnknownScenarioError` listing the
    valid names, and a :class:`ConfigError` naming the file and line of malformed TOML."""
    if name.endswith(".toml"):
        entry = Path(name)
        if not entry.is_file():
            raise UnknownScenarioError(f"no scenario file {name!r}")
    else:
        entry = resources.files("wbc.app.scenarios").joinpath(f"{name}.toml")
        if not entry.is_file():
            raise UnknownScenarioError(
                f"unknown scenario {name!r}; available: {', '.join(available_scenarios())}"
            )
    try:
        tree = tomllib.loads(entry.read_text())
    except tomllib.TOMLDecodeError as exc:  # its message gives the line and column
        raise ConfigError(f"{entry}: malformed TOML: {exc}") from None
    source = str(entry) if name.endswith(".toml") else entry.name
    _move_legacy_table(tree, source)
    _validate(tree, source)
    return Scenario(tree)


def _move_legacy_table(tree: dict[str, Any], source: str) -> None:
    """A balance scenario's ``[controller_params]`` keys moved to their concerns' tables."""
    if tree.get("controller") != "balance" or LEGACY_TABLE not in tree:
        return
    moved = []
    for key, value in tree.pop(LEGACY_TABLE).items():
        new = legacy_key(key)
        if new is None:
            raise ConfigError(f"{source}: unknown balance-controller setting "
                              f"{LEGACY_TABLE}.{key}")
        table, leaf = new.split(".")
        tree.setdefault(table, {})[leaf] = value
        moved.append(f"{LEGACY_TABLE}.{key} -> {new}")
    warnings.warn(f"{source}: the balance controller's settings are tables by concern now: "
                  + ", ".join(moved), FutureWarning, stacklevel=3)


def _validate(tree: dict[str, Any], source: str) -> None:
    unknown = set(tree) - _TOP_KEYS - _TABLES - {ON_ROBOT}
    if unknown:
        raise ConfigError(f"{source}: unknown keys {sorted(unknown)}")
    for key in ("name", "controller", "duration_s"):
        if key not in tree:
            raise ConfigError(f"{source}: missing key {key!r}")
    if tree["controller"] != "balance" and set(tree) & set(CONCERNS):
        raise ConfigError(f"{source}: tables {sorted(set(tree) & set(CONCERNS))} are the "
                          f"balance controller's, not {tree['controller']!r}'s")
    if tree["controller"] == "balance":
        try:
            BalanceParams.from_tables({name: tree.get(name, {}) for name in CONCERNS})
        except ConfigError as exc:
            raise ConfigError(f"{source}: {exc}") from None
    check_criteria_names(tree.get("criteria", {}), source, str(tree["controller"]))
    duration = tree["duration_s"]
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not (
            math.isfinite(duration) and duration > 0):
        raise ConfigError(f"{source}: duration_s={duration!r}: expected a number of seconds > 0")
    if "push" in tree:
        _push_from_table(tree["push"], source)
    if "fault" in tree:
        fault_from_table(tree["fault"], source)
    if "terrain" in tree:
        terrain_from_table(tree["terrain"], source)
    if "gait" in tree:
        GaitSchedule.from_table(tree["gait"], source)


def terrain_from_table(table: dict[str, Any], source: str) -> Terrain:
    """The ``[terrain]`` table as a :class:`Terrain` (a :class:`ConfigError` naming
    ``source`` and the bad key or value)."""
    try:
        return Terrain.from_table(table)
    except ValueError as exc:
        raise ConfigError(f"{source}: {exc}") from None


def fault_from_table(table: dict[str, Any], source: str) -> Fault:
    """The ``[fault]`` table as a :class:`Fault` (a :class:`ConfigError` naming ``source``)."""
    valid = set(Fault.__dataclass_fields__)
    unknown = sorted(set(table) - valid)
    if unknown:
        raise ConfigError(f"{source}: unknown fault keys {unknown}; valid: {sorted(valid)}")
    try:
        return Fault(**table)
    except ConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from None


def _push_from_table(table: dict[str, Any], source: str) -> Push:
    valid = set(Push.__dataclass_fields__)
    unknown = sorted(set(table) - valid)
    if unknown:
        raise ConfigError(f"{source}: unknown push keys {unknown}; valid: {sorted(valid)}")
    return Push(**{k: float(v) for k, v in table.items()})


def flat_keys(tree: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Dotted keys of a scenario tree and their values (``{'push.force_n': 40.0, ...}``)."""
    out = {}
    for key, value in tree.items():
        if isinstance(value, dict):
            out.update(flat_keys(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def _parse_value(key: str, text: str, default: Any) -> Any:
    if default is None:  # an optional setting: a number if it reads as one
        try:
            return float(text)
        except ValueError:
            return text
    try:
        if isinstance(default, bool):
            if text.lower() in ("true", "1", "yes", "on"):
                return True
            if text.lower() in ("false", "0", "no", "off"):
                return False
            raise ValueError(text)
        if isinstance(default, int):
            return int(text)
        if isinstance(default, float):
            return float(text)
        if isinstance(default, list):
            items = text.strip("[]()").replace(",", " ").split()
            if len(items) != len(default):
                raise ValueError(text)
            return [_parse_value(key, x, d) for x, d in zip(items, default)]
        return text
    except ValueError:
        raise ConfigError(
            f"malformed value {text!r} for {key!r}: expected {type(default).__name__}"
        ) from None


def _settable_defaults(scenario: Scenario) -> dict[str, Any]:
    """Dotted keys a scenario may leave out but ``--set`` can still set, with their defaults."""
    out: dict[str, Any] = {f"criteria.{name}": None  # any scenario: its criteria
                           for name in criteria_for(scenario.controller)}
    if scenario.controller == "balance":
        for table, section in CONCERNS.items():
            for f in fields(section):
                out[f"{table}.{f.name}"] = f.default
        for f in fields(Push):  # any scenario can be pushed (force 0: no push)
            out[f"push.{f.name}"] = f.default
        for f in fields(Fault):  # and be given a fault (kind "": none)
            out[f"fault.{f.name}"] = f.default
        # and simulated with model errors and IMU errors
        defaults = {key: ModelErrors.__dataclass_fields__[name].default
                    for key, name in SIM_KEYS.items()}
        defaults.update({f"imu_{f.name}": f.default for f in fields(ImuNoise)})
        defaults.update({f.name: f.default for f in fields(ContactSolver)})
        for key, default in defaults.items():
            out[f"sim.{key}"] = list(default) if isinstance(default, tuple) else default
    if scenario.gait:
        for cls in (PatternParams, StepLimits, RunningParams):
            for f in fields(cls):
                if f.name in _PATTERN_KEYS and f.default is not MISSING:
                    default = f.default
                    out[f"gait.{f.name}"] = list(default) if isinstance(default, tuple) else default
        out["gait.min_knee_deg"] = MIN_KNEE_DEG
        out["gait.double_support_s"] = MoveCommand.double_support_s
        out["gait.lateral_kmh"] = 0.0
        out["gait.turn_deg_s"] = 0.0
        if scenario.gait.get("mode") == "run":
            out["gait.walk_run_kmh"] = RunCommand.walk_run_speed_m_s
    return out


def settable_keys(scenario: Scenario) -> dict[str, Any]:
    """The dotted keys ``--set`` takes for ``scenario`` and their values: the scenario's own
    (``name`` and ``controller`` excepted, its per-robot table too) and the settings it leaves
    at their defaults (:func:`_settable_defaults`)."""
    own = {k: v for k, v in flat_keys(scenario.tree).items()
           if k not in ("name", "controller") and not k.startswith(f"{ON_ROBOT}.")}
    defaults = _settable_defaults(scenario)
    return {**defaults, **_robot_tuning(scenario.tree, defaults), **own}


def _robot_tuning(tree: dict[str, Any], valid: dict[str, Any]) -> dict[str, Any]:
    """The tuning of the tree's robot (:attr:`models.RobotSpec.tuning`) that applies to the
    tree: its settings of tables the scenario can take (a stand takes no ``gait.*``)."""
    if tree.get("controller") != "balance":
        return {}
    tuning = get_robot_spec(tree.get("robot", "biped130")).tuning
    return {key: value for key, value in tuning.items() if key in valid}


def apply_overrides(scenario: Scenario, assignments: list[str]) -> Scenario:
    """A copy of ``scenario`` with ``key=value`` assignments applied.

    The keys that can be set are the scenario's own (``name`` and ``controller`` excepted) and,
    with their defaults, every balance-controller setting (``stabilizer.*`` and the other
    concerns' tables) and, for a walking scenario, every pattern-generator setting
    (``gait.*``) (:func:`settable_keys`); a typo is an error that names the closest valid key.
    Under the assignments come, for the robot the scenario runs on (``robot=NAME`` among the
    assignments, else its own), the scenario's ``[on_robot.NAME]`` settings
    (:data:`ON_ROBOT`), and under the scenario's own settings the robot's tuning.
    """
    tree = copy.deepcopy(scenario.tree)
    per_robot = tree.pop(ON_ROBOT, {})
    valid = settable_keys(scenario)
    robot = tree.get("robot", "biped130")
    for assignment in assignments:
        key, _, text = assignment.partition("=")
        if key.strip() == "robot":
            robot = text.strip()
    given = flat_keys(tree)
    tuning = [f"{key}={_toml_text(value)}" for key, value in
              _robot_tuning({**tree, "robot": robot}, valid).items() if key not in given]
    # applied once: the copy returned no longer holds the table it applied
    robot_settings = [f"{key}={_toml_text(value)}" for key, value in
                      per_robot.pop(robot, {}).items()] if robot in per_robot else []
    for assignment in tuning + robot_settings + list(assignments):
        key, sep, text = assignment.partition("=")
        key = _current_key(key.strip(), scenario)
        if not sep or not key:
            raise ConfigError(f"malformed assignment {assignment!r}: expected key=value")
        if key not in valid:
            raise ConfigError(
                f"unknown key {key!r} for scenario {scenario.name!r}{did_you_mean(key, valid)}; "
                f"`wbc scenarios {scenario.name}` lists the {len(valid)} keys it takes")
        value = _parse_value(key, text.strip(), valid[key])
        node = tree
        *parents, leaf = key.split(".")
        for part in parents:
            node = node.setdefault(part, {})  # a table the scenario leaves out (push)
        node[leaf] = value
    _validate(tree, f"scenario {scenario.name!r}")
    if per_robot and not robot_settings:
        tree[ON_ROBOT] = per_robot
    return Scenario(tree)


def _current_key(key: str, scenario: Scenario) -> str:
    """``key``, or the concern's key of a balance setting given as ``controller_params.X``
    (with a warning)."""
    table, _, name = key.partition(".")
    if table != LEGACY_TABLE or scenario.controller != "balance" or legacy_key(name) is None:
        return key
    new = legacy_key(name)
    warnings.warn(f"{key} is {new} now", FutureWarning, stacklevel=3)
    return new


def _toml_text(value: Any) -> str:
    """A TOML value back as the text ``--set`` parses."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "[" + ",".join(str(v) for v in value) + "]"
    return str(value)
