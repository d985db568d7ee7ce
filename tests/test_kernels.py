"""The tick's compiled kernels are loaded at the controller's construction
(wbc.control.kernels): the first tick compiles nothing."""

import subprocess
import sys

from numba.core import types

from wbc.control.kernels import KERNELS, kernel_signature

PROBE = """
import importlib, json
from numba.core.registry import CPUDispatcher
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.control.kernels import KERNELS, kernel, kernel_signature
modules = sorted({m for m, _, _ in KERNELS})
def signatures():
    return {f"{m}:{n}": [str(s) for s in v.signatures] for m in modules
            for n, v in vars(importlib.import_module(m)).items() if isinstance(v, CPUDispatcher)}
loaded = {}
runs = (("stand-push", ["push.force_n=280", "duration_s=1.6"]),
        ("walk-in-place", ["duration_s=1.2"]), ("run-in-place", ["duration_s=1.5"]),
        ("stand-push", ["robot=g1", "duration_s=1.0"]), ("walk-in-place", ["robot=g1", "duration_s=1.0"]))
for name, extra in runs:
    import wbc.app.runner as runner
    make = runner._make_controller
    def made(*a, **k):
        controller = make(*a, **k)
        loaded.setdefault("after_construction", signatures())
        return controller
    runner._make_controller = made
    run_scenario(apply_overrides(load_scenario(name), extra))
    runner._make_controller = make
print(json.dumps({"after_construction": loaded["after_construction"], "after_runs": signatures()}))
"""


def test_the_signature_code_reads_as_documented():
    assert kernel_signature("f1C*2 f2F b i1C f") == (
        types.float64[::1], types.float64[::1], types.Array(types.float64, 2, "F"),
        types.boolean, types.int64[::1], types.float64)


def test_the_first_tick_compiles_nothing_on_either_robot():
    """Five runs (standing, stepping out, walking, running; both robots): every kernel the
    ticks call was compiled for the types they call it with when the first controller was
    made, and no kernel got a second version."""
    import json

    done = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                          timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    seen = json.loads(done.stdout.splitlines()[-1])
    listed = {f"{m}:{n}": [str(kernel_signature(c))] for m, n, c in KERNELS}
    for name, signatures in listed.items():
        assert seen["after_construction"][name] == signatures, name
    for name, signatures in seen["after_runs"].items():  # helpers compiled with the kernels
        assert signatures == seen["after_construction"][name], f"{name} compiled at a tick"
