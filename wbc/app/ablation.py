# SPDX-License-Identifier: Apache-2.0
"""Which part of the integrated balance control catches which push (paper Sec. VIII).

Three variants of the same controller take the same push; a push is recovered when the robot
does not fall and its upper body is back upright in time (:data:`RECOVERY_CRITERIA`):

* ``integrated``: ground reaction force control, model ZMP control (pendulum and flywheel)
  and the step position and duration search (standing: stepping out of the stand);
* ``model-zmp``: the same without step changes (the gait's ZMP alone meets the boundary;
  standing: no step);
* ``ground-reaction``: ground reaction force control only (no model ZMP, no step).

For each variant, :func:`largest_recovered_force` scans the push force upwards and then bisects
between the last force recovered and the first not. The result sits
beside the N-step capture bound of the linear inverted pendulum (:func:`capture_bound`), the
physical limit of a robot with these feet, step lengths and step times.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from gait.lipm import GRAVITY_M_S2
from wbc.app.runner import run_scenario
from wbc.app.scenario import Scenario, apply_overrides
from wbc.errors import ConfigError

__all__ = ["RECOVERY_CRITERIA", "VARIANTS", "CaptureBound", "ForceSearch", "capture_bound", "largest_recovered_force",
           "run_variant", "search_variant"]

VARIANTS: dict[str, tuple[str, ...]] = {
    "integrated": (),
    "model-zmp": ("gait.step_changes=false", "supervisors.step_out=false"),
    "ground-reaction": ("stabilizer.model_zmp=false", "gait.step_changes=false",
                        "supervisors.step_out=false"),
}


def _variant_overrides(name: str) -> tuple[str, ...]:
    try:
        return VARIANTS[name]
    except KeyError:
        raise ConfigError(f"unknown variant {name!r}; valid: {sorted(VARIANTS)}") from None


RECOVERY_CRITERIA = ("recover_within_s", "max_dcm_error_after_m")
"""The criteria that say the push was recovered (besides not falling): the upper body back
upright in time, or, walking, the divergent component back on the cyclic gait. The others
(landing accuracy, QP failures, step counts) say how well the walk went."""


def run_variant(scenario: Scenario, variant: str, force_n: float | None = None) -> dict:
    """Run ``scenario`` as ``variant`` (optionally with another push force, N); returns
    ``recovered`` (no fall, :data:`RECOVERY_CRITERIA` met), ``passed`` (every criterion met),
    ``fell`` and the summary."""
    overrides = list(_variant_overrides(variant))
    if scenario.gait_schedule is None:  # standing never changes a step: no gait keys to set
        overrides = [o for o in overrides if not o.startswith("gait.")]
    if force_n is not None:
        overrides.append(f"push.force_n={force_n}")
    result = run_scenario(apply_overrides(scenario, overrides))
    criteria = result.summary["criteria"]
    used = [name for name in RECOVERY_CRITERIA if name in criteria]
    if not used:
        raise ConfigError(f"scenario {scenario.name!r} has none of the recovery criteria "
                          f"{list(RECOVERY_CRITERIA)}")
    recovered = not result.summary["fell"] and all(criteria[name]["passed"] for name in used)
    return {"recovered": recovered, "passed": result.passed, "fell": result.summary["fell"],
            "summary": result.summary}


@dataclass
class ForceSearch:
    """What :func:`largest_recovered_force` found (forces in N)."""

    variant: str
    largest_recovered_n: float          # the last force that passed (0 if none did)
    first_failed_n: float               # the smallest force seen to fail (inf if none did)
    runs: list[tuple[float, bool]] = field(default_factory=list)  # (force, passed)


def largest_recovered_force(passes: Callable[[float], bool], *, step_n: float = 25.0,
                            max_n: float = 400.0, tolerance_n: float = 5.0,
                            known: dict[float, bool] | None = None) -> ForceSearch:
    """Scan the push force from ``step_n`` upwards in steps of ``step_n`` until ``passes``
    (a run at that force, N, recovers) is false, then bisect to
    ``tolerance_n``. The scan, not a bisection from the start, keeps the search honest where
    recovery is not monotonic in the force: it stops at the first failure. ``known``: forces
    already run (N) and whether they recovered, not run again."""
    search = ForceSearch("", 0.0, math.inf)
    known = dict(known or {})

    def run(force: float) -> bool:
        ok = known[force] if force in known else bool(passes(force))
        search.runs.append((force, ok))
        return ok

    force = step_n
    while force <= max_n + 1e-9:
        if not run(force):
            search.first_failed_n = force
            break
        search.largest_recovered_n = force
        force += step_n
    else:
        return search
    lo, hi = search.largest_recovered_n, search.first_failed_n
    while hi - lo > tolerance_n:
        mid = 0.5 * (lo + hi)
        if run(mid):
            lo = mid
        else:
            hi = mid
    search.largest_recovered_n, search.first_failed_n = lo, hi
    return search


def search_variant(scenario: Scenario, variant: str, **kwargs) -> ForceSearch:
    """:func:`largest_recovered_force` of ``scenario`` run as ``variant``."""
    _variant_overrides(variant)
    search = largest_recovered_force(lambda f: run_variant(scenario, variant, f)["recovered"],
                                     **kwargs)
    search.variant = variant
    return search


@dataclass(frozen=True)
class CaptureBound:
    """The N-step capture bound of the LIPM (Koolen et al., IJRR 2012, Eq. 26).

    ``d_m[N]`` is the largest distance (m) from the stance ankle to the capture point from
    which N steps stop the robot; ``impulse_ns[N] = m w d_N`` the impulse on a robot at rest
    that moves the capture point that far; ``force_n[N]`` that impulse spread over the push's
    duration. The last entries are N = infinity."""

    omega_rad_s: float
    d_m: tuple[float, ...]
    impulse_ns: tuple[float, ...]
    force_n: tuple[float, ...]
    steps: tuple[str, ...]


def capture_bound(mass_kg: float, com_height_m: float, r_max_m: float, l_max_m: float,
                  t_min_s: float, push_duration_s: float, n_max: int = 3,
                  gravity_m_s2: float = GRAVITY_M_S2, t_next_s: float | None = None
                  ) -> CaptureBound:
    """``d_N = r_max + l_max e^{-w t_1} sum_{i=0..N-1} e^{-i w t_2}`` and ``d_inf = r_max +
    l_max e^{-w t_1} / (1 - e^{-w t_2})``, with ``w = sqrt(g / h)``, ``t_1 = t_min_s`` the first
    step's shortest time and ``t_2`` the later steps' (the same by default: then
    ``d_N = r_max + l_max sum_{i=1..N} e^{-i w t_min}``, Koolen et al., IJRR 2012, Eq. 26).

    Args:
        mass_kg, com_height_m: the robot as a pendulum.
        r_max_m: largest CoP offset from the ankle to the sole's edge (m).
        l_max_m: largest step length (m); t_min_s: shortest time of the first step (s).
        push_duration_s: duration over which the impulse is spread to give a force (s).
        t_next_s: shortest time of each later step (s; default ``t_min_s``).
    """
    t_next_s = t_min_s if t_next_s is None else t_next_s
    if (min(mass_kg, com_height_m, t_min_s, t_next_s, push_duration_s) <= 0 or r_max_m < 0
            or l_max_m < 0):
        raise ConfigError("capture_bound needs positive mass, height, step times and push "
                          f"duration, got {mass_kg}, {com_height_m}, {t_min_s}, {t_next_s}, "
                          f"{push_duration_s}")
    omega = math.sqrt(gravity_m_s2 / com_height_m)
    first, decay = math.exp(-omega * t_min_s), math.exp(-omega * t_next_s)
    d = [r_max_m + l_max_m * first * sum(decay**i for i in range(n)) for n in range(n_max + 1)]
    d.append(r_max_m + l_max_m * first / (1.0 - decay))
    impulse = [mass_kg * omega * x for x in d]
    return CaptureBound(omega, tuple(d), tuple(impulse),
                        tuple(j / push_duration_s for j in impulse),
                        tuple(str(n) for n in range(n_max + 1)) + ("inf",))
