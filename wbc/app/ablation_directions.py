# SPDX-License-Identifier: Apache-2.0
"""The ablation in every direction: for each push direction and each variant of the
balance control, the largest push recovered (:func:`wbc.app.ablation.search_variant`),
beside the direction's 0-, 1- and 2-step capture bounds (:class:`wbc.app.capture.
DirectionalBound`). The (direction, variant) searches run on Dask
(:func:`wbc.app.cluster.dask_client`), each a chain of closed-loop runs.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from typing import Any

from wbc.app.ablation import VARIANTS, search_variant
from wbc.app.capture import DirectionalBound
from wbc.app.cluster import dask_client
from wbc.app.phase_bound import PhaseAwareBound, gait_phase_at
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.errors import ConfigError

__all__ = ["ablation_by_direction", "direction_table", "search_direction"]

log = logging.getLogger(__name__)


def search_direction(name: str, assignments: Sequence[str], direction_deg: float,
                     variant: str, search: dict[str, float]) -> dict[str, Any]:
    """One search (what a Dask worker executes): scenario ``name`` with ``assignments``,
    the push toward ``direction_deg``, run as ``variant``; ``search`` the keyword arguments
    of :func:`wbc.app.ablation.largest_recovered_force`."""
    logging.getLogger("wbc").setLevel(logging.ERROR)
    scenario = apply_overrides(load_scenario(name),
                               [*assignments, f"push.direction_deg={direction_deg}"])
    found = search_variant(scenario, variant, **search)
    return {"direction_deg": direction_deg, "variant": variant,
            "largest_recovered_n": found.largest_recovered_n,
            "first_failed_n": found.first_failed_n, "runs": found.runs}


def ablation_by_direction(name: str, directions_deg: Sequence[float], *,
                          assignments: Sequence[str] = (), variants: Sequence[str] | None = None,
                          step_n: float = 25.0, max_n: float = 400.0, tolerance_n: float = 5.0,
                          workers: int | None = None, scheduler: str | None = None,
                          progress: Callable[[dict[str, Any]], Any] | None = None
                          ) -> list[dict[str, Any]]:
    """Each direction's bounds and each variant's search; one dict per direction:
    ``direction_deg``, ``bound_n`` (0-, 1- and 2-step, N), ``phase_bound_n`` (the
    phase-aware 1-step bound, N, or ``None``) and ``variants`` (name ->
    ``largest_recovered_n``, ``first_failed_n``, ``runs``). ``progress`` is called with each
    search's result as it finishes."""
    variants = list(variants or VARIANTS)
    unknown = sorted(set(variants) - set(VARIANTS))
    if unknown:
        raise ConfigError(f"unknown variants {unknown}; valid: {sorted(VARIANTS)}")
    if not directions_deg:
        raise ConfigError("no directions given")
    scenario = apply_overrides(load_scenario(name), list(assignments))
    if "push" not in scenario.tree:
        raise ConfigError(f"scenario {name!r} has no push to vary")
    bound = DirectionalBound.for_scenario(scenario)
    phased = _phase_aware(scenario)
    search = {"step_n": step_n, "max_n": max_n, "tolerance_n": tolerance_n}
    with dask_client(workers, scheduler) as client:
        keys = {client.submit(search_direction, name, list(assignments), float(d), v,
                              search, pure=False): (float(d), v)
                for d in directions_deg for v in variants}
        from distributed import as_completed

        results = []
        for future in as_completed(list(keys)):
            results.append(_search_result(future, *keys[future]))
            if progress is not None:
                progress(results[-1])
    rows = []
    for d in directions_deg:
        rows.append({"direction_deg": float(d),
                     "bound_n": [bound.force_n(float(d), n) for n in (0, 1, 2)],
                     "phase_bound_n": None if phased is None else phased(float(d)),
                     "variants": {r["variant"]: {k: r[k] for k in
                                                 ("largest_recovered_n", "first_failed_n", "runs",
                                                  "error") if k in r}
                                  for r in results if r["direction_deg"] == float(d)}})
    return rows


def _search_result(future, direction_deg: float, variant: str) -> dict[str, Any]:
    """A finished search's result; a search that raised is recorded with its ``error``
    (no forces, no runs) and the other searches go on."""
    try:
        return future.result()
    except Exception as exc:  # one failed search must not lose the table's other cells
        log.warning("search toward %g deg, %s, raised: %s: %s", direction_deg, variant,
                    type(exc).__name__, exc)
        return {"direction_deg": direction_deg, "variant": variant,
                "largest_recovered_n": None, "first_failed_n": None, "runs": [],
                "error": f"{type(exc).__name__}: {exc}"}


def _phase_aware(scenario) -> Callable[[float], float] | None:
    """The phase-aware 1-step bound (N) of the scenario's push by direction (standing, or at
    the gait's phase at the push's start, from a run to it without the push); ``None`` for
    a moving gait, where it is not defined."""
    try:
        bound = PhaseAwareBound.for_scenario(scenario)
    except ConfigError:
        return None
    phase = None
    if scenario.gait_schedule is not None:
        start = float(scenario.tree["push"]["start_s"])
        quiet = apply_overrides(scenario, ["push.force_n=0", f"duration_s={start + 0.5}"])
        phase = gait_phase_at(run_scenario(quiet).log, start)
    return lambda direction_deg: bound.force_n(direction_deg, 1, phase)


def direction_table(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The rows of :func:`ablation_by_direction` as a Markdown table; each variant's share is
    of the phase-aware 1-step bound where the row has one, else of the 1-step bound."""
    variants = list(rows[0]["variants"])
    phased = rows[0].get("phase_bound_n") is not None
    of = "phase-aware 1-step" if phased else "1-step"
    head = ("| push toward (deg) | 0-step bound (N) | 1-step | 2-step | "
            + ("phase-aware 1-step | " if phased else "")
            + " | ".join(f"{v} (N, of {of})" for v in variants)
            + (" | integrated / ground reaction |" if {"integrated", "ground-reaction"}
               <= set(variants) else " |"))
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for row in rows:
        b0, b1, b2 = row["bound_n"]
        cells = [f"{row['direction_deg']:g}", f"{b0:.0f}", f"{b1:.0f}", f"{b2:.0f}"]
        reference = b1
        if phased:
            reference = row["phase_bound_n"]
            cells.append(f"{reference:.0f}")
        for v in variants:
            entry = row["variants"][v]
            largest = entry["largest_recovered_n"]
            cells.append("error" if "error" in entry
                         else f"{largest:.0f} ({100 * largest / reference:.0f} %)")
        if {"integrated", "ground-reaction"} <= set(variants):
            grf = row["variants"]["ground-reaction"]["largest_recovered_n"]
            integrated = row["variants"]["integrated"]["largest_recovered_n"]
            if grf is None or integrated is None:
                cells.append("-")
            else:
                cells.append(f"{integrated / grf:.2f}" if grf else "inf")
        lines.append("| " + " | ".join(cells) + " |")
    return lines
