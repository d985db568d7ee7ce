# SPDX-License-Identifier: Apache-2.0
"""The dependency rules of the layout (see the README's Layout section): the controller core
imports neither the simulator nor the application, MuJoCo nor Meshcat; the gait generator is
numpy and CasADi only; only the harness imports MuJoCo and only the viewer Meshcat."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _imports(path: Path) -> set[str]:
    """Every module a file imports, at any depth of its code (lazy imports included)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


def _offending(package: str, forbidden: tuple[str, ...]) -> dict[str, list[str]]:
    found = {}
    for path in sorted((ROOT / package).rglob("*.py")):
        bad = sorted(name for name in _imports(path)
                     if any(name == f or name.startswith(f + ".") for f in forbidden))
        if bad:
            found[str(path.relative_to(ROOT))] = bad
    return found


def test_the_controller_core_imports_no_simulator_viewer_or_application():
    assert _offending("wbc/control", ("mujoco", "meshcat", "wbc.sim", "wbc.app")) == {}


def test_the_gait_generator_is_numpy_and_casadi_only():
    assert _offending("gait", ("wbc", "pinocchio", "mujoco", "meshcat", "proxsuite")) == {}
    # and as an allow-list: the standard library, numpy, CasADi and gait itself
    allowed = set(sys.stdlib_module_names) | {"__future__", "numpy", "casadi", "gait"}
    others = {str(path.relative_to(ROOT)): sorted(bad) for path in sorted((ROOT / "gait").rglob("*.py"))
              if (bad := {n for n in _imports(path) if n.split(".")[0] not in allowed})}
    assert others == {}


@pytest.mark.parametrize("library, allowed", [("mujoco", "wbc/sim"),
                                              ("meshcat", "wbc/app/viewer/")])
def test_only_one_place_imports_each_outside_library(library, allowed):
    found = _offending("wbc", (library,))
    assert {path for path in found if not path.startswith(allowed)} == set()
    assert found, f"the check found no import of {library} at all: it would pass vacuously"


def test_importing_the_controller_loads_neither_mujoco_nor_meshcat():
    code = ("import sys, wbc.control.controller, wbc.control.joint_pd; "
            "print(sorted(m for m in ('mujoco', 'meshcat', 'wbc.sim', 'wbc.app') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT).stdout
    assert out.strip() == "[]"


def test_no_import_cycle_between_the_runner_and_the_jumping_scenario():
    assert not any(name.startswith("wbc.app.runner")
                   for name in _imports(ROOT / "wbc/app/jumping.py"))


def test_no_function_of_the_controller_or_the_gait_is_longer_than_80_lines():
    root = Path(__file__).resolve().parents[1]
    long = []
    for path in sorted([*root.glob("wbc/control/**/*.py"), *root.glob("gait/**/*.py")]):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = node.end_lineno - node.lineno + 1
                if lines > 80:
                    long.append(f"{path.relative_to(root)}:{node.lineno} {node.name} ({lines})")
    assert not long, long


def test_the_controller_tells_no_gait_from_another_by_probing_it():
    """The controller and the stages it hands the gait to use it through gait.interface.Gait:
    no isinstance, getattr or hasattr in them (which gait runs is the gait manager's
    business)."""
    root = Path(__file__).resolve().parents[1] / "wbc" / "control"
    stages = [root / name for name in ("controller.py", "moment_split.py", "task_targets.py",
                                       "terms.py")] + sorted((root / "supervisors").glob("*.py"))
    probes = []
    for path in stages:
        tree = ast.parse(path.read_text())
        probes += [f"{path.name}:{node.lineno}" for node in ast.walk(tree)
                   if isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                   and node.func.id in ("isinstance", "getattr", "hasattr")]
    assert len(stages) > 6 and not probes, probes
