# SPDX-License-Identifier: Apache-2.0
"""Summaries computed from a run's log (never from the controller's insides), and from the
records the gait generator keeps of its own decisions (its step changes)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from gait.lipm import GRAVITY_M_S2
from gait.phases import PHASES

__all__ = ["cop_edge_fraction", "criteria_lines", "detect_steps", "gait_step_changes", "number_steps", "response_order",
           "measured_flights", "running_lines", "running_statistics", "true_runs",
           "split_statistics", "summarize", "walking_statistics"]

CONTACT_FZ_N = 20.0
"""A foot is in contact while its vertical contact force exceeds this (N)."""


def detect_steps(
    time_s: np.ndarray,
    fz_n: np.ndarray,
    sole_center_world: np.ndarray,
    contact_fz_n: float = CONTACT_FZ_N,
    min_air_s: float = 0.03,
    min_lift_m: float = 0.01,
) -> list[dict[str, float]]:
    """Steps from the contact forces: a step is a foot's lift-off followed by its touchdown
    at least ``min_air_s`` later, the sole having moved at least ``min_lift_m`` from where
    it lifted off in between (a shorter dip of the force below the threshold, as when a foot
    is unloaded before it lifts, is not a step; nor is a longer one where the foot stays: a
    foot on the lower step of a stair unloads for 60 ms as the weight goes to the upper one).

    Args:
        time_s: (T,) tick times.
        fz_n: (T, 2) vertical contact force of the left and right sole.
        sole_center_world: (T, 2, 3) sole centres.

    Returns:
        One dict per step, in touchdown order: ``start_s`` (lift-off), ``single_support_s``
        (time in the air), ``length_m`` and ``width_m`` (landing foot relative to the other
        foot at touchdown, along world x and y), ``foot`` ("left" or "right").
    """
    contact = fz_n > contact_fz_n
    steps = []
    for k, side in enumerate(("left", "right")):
        c = contact[:, k]
        lift = np.flatnonzero(c[:-1] & ~c[1:]) + 1
        land = np.flatnonzero(~c[:-1] & c[1:]) + 1
        for t_lift in lift:
            later = land[land > t_lift]
            if later.size == 0:
                break
            t_land = later[0]
            if time_s[t_land] - time_s[t_lift] < min_air_s:
                continue
            moved = sole_center_world[t_lift:t_land + 1, k] - sole_center_world[t_lift, k]
            if np.max(np.linalg.norm(moved, axis=1)) < min_lift_m:
                continue
            rel = sole_center_world[t_land, k] - sole_center_world[t_land, 1 - k]
            steps.append({
                "foot": side,
                "start_s": float(time_s[t_lift]),
                "single_support_s": float(time_s[t_land] - time_s[t_lift]),
                "length_m": float(rel[0]),
                "width_m": float(abs(rel[1])),
            })
    return sorted(steps, key=lambda s: s["start_s"] + s["single_support_s"])


def number_steps(steps: list[dict[str, Any]], log: dict[str, np.ndarray]
                 ) -> list[dict[str, Any]]:
    """Give each of ``steps`` (:func:`detect_steps`) its ``number``: the gait's step index at
    its lift-off (the log's ``gait_step``; the number the gait's step changes carry and the
    command line prints), or, where a step lifted off without one (no gait, or a stand), its
    place in touchdown order from 1. Returns ``steps``."""
    gait_step = log.get("gait_step")
    numbers = list(range(1, len(steps) + 1))
    if gait_step is not None and steps:
        lifts = np.searchsorted(log["time_s"], [s["start_s"] for s in steps])
        planned = gait_step[np.minimum(lifts, gait_step.size - 1)].astype(int)
        if np.all(planned >= 1):
            numbers = planned.tolist()
    for step, number in zip(steps, numbers):
        step["number"] = int(number)
    return steps


def timing_us(samples_s) -> dict[str, float]:
    """Median, p99 and max (us) of durations in seconds (NaN without samples)."""
    us = np.asarray(samples_s, float) * 1e6
    if us.size == 0:
        return {"median": math.nan, "p99": math.nan, "max": math.nan}
    return {"median": float(np.median(us)), "p99": float(np.percentile(us, 99)),
            "max": float(us.max())}


def summarize(log: dict[str, np.ndarray], fell: bool, params: dict[str, Any],
              step_changes: Sequence[dict[str, Any]] | None = None,
              landing_changes: Sequence[dict[str, Any]] | None = None) -> dict[str, Any]:
    """The run summary: the keys every scenario reports, then the parameters as run.

    ``step_changes``: the gait generator's record of its step changes
    (``WalkingPatternGenerator.step_changes``); without it a walking summary has no
    ``step_changes`` and its response order no step change. ``landing_changes``: the
    running generator's moved landing points (``RunningPatternGenerator.landing_changes``),
    listed in the running table."""
    time_s = log["time_s"]
    com = log["com_world"]
    incl = log["inclination_deg"]
    summary: dict[str, Any] = {
        "fell": bool(fell),
        "duration_s": float(time_s[-1] - time_s[0]) if time_s.size else 0.0,
        "max_inclination_deg": float(np.max(incl)) if incl.size else 0.0,
        "final_inclination_deg": float(incl[-1]) if incl.size else 0.0,
        "com_drift_m": float(np.linalg.norm(com[-1, :2] - com[0, :2])) if com.size else 0.0,
        "qp_failures": int(np.sum(log["qp_failed"])) if "qp_failed" in log else 0,
        "tick_us": timing_us(log["controller_s"]),
        "steps": number_steps(detect_steps(time_s, log["contact_force_world"][:, :, 2],
                                           log["sole_center_world"]), log),
        "params": params,
    }
    if "m_stab" in log:
        summary["split"] = split_statistics(log)
    if "sensor_faults" in log and time_s.size:  # non-finite readings the controller replaced
        summary["sensor_faults"] = int(np.nanmax(log["sensor_faults"]))
    if "est_q" in log and time_s.size:
        # the state estimate's base position against the truth (leg odometry drifts)
        error = np.linalg.norm(log["est_q"][:, :3] - log["q"][:, :3], axis=1)
        summary["estimate_drift_m"] = {"final": float(error[-1]), "max": float(np.max(error))}
    if "gait_phase" in log and np.any(log["gait_phase"] == FLIGHT_PHASE):
        summary["running"] = running_statistics(log, params)
        if landing_changes is not None:
            summary["running"]["landing_changes"] = [dict(c) for c in landing_changes]
    if "landing_plan" in log and np.any(log["gait_phase"] > 0):
        walking = summary["walking"] = walking_statistics(log, summary["steps"], step_changes)
        push_s = float(params.get("push.start_s", math.nan))
        if params.get("push.force_n") and math.isfinite(push_s):
            walking["response_order_s"] = response_order(log, push_s,
                                                         step_changes=walking.get("step_changes"))
    return summary


FLIGHT_PHASE = PHASES.index("flight")
"""The gait phase code of a planned flight (the log's ``gait_phase``)."""

MIN_FLIGHT_S = 0.01
"""Both soles unloaded for less than this (s) is a bounce, not a flight."""

FLIGHT_MATCH_S = 0.05
"""A measured flight belongs to a planned one it overlaps within this (s) either side."""


def true_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, end) index pairs of the runs of True in ``mask`` (end exclusive)."""
    edges = np.flatnonzero(np.diff(np.r_[0, np.asarray(mask).astype(np.int8), 0]))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist()))


def measured_flights(log: dict[str, np.ndarray]) -> tuple[list[tuple[int, int]], int]:
    """The flight each planned flight (a running step's) got: the longest stretch with both
    soles below ``CONTACT_FZ_N`` that overlaps it, extended by ``FLIGHT_MATCH_S`` either side
    (a foot that scuffs the ground mid-flight splits the stretch: the step keeps the longer
    part), stretches shorter than ``MIN_FLIGHT_S`` being bounces, not flights. Returns their
    (start, end) ticks and how many finished running steps had none."""
    time_s = log["time_s"]
    dt = float(np.median(np.diff(time_s))) if time_s.size > 1 else 0.0
    air = np.all(log["contact_force_world"][:, :, 2] < CONTACT_FZ_N, axis=1)
    min_ticks = max(round(MIN_FLIGHT_S / dt), 1) if dt > 0 else 1
    stretches = [(a, b) for a, b in true_runs(air) if b < time_s.size and b - a >= min_ticks]
    margin = round(FLIGHT_MATCH_S / dt) if dt > 0 else 0
    flights, missing = [], 0
    for a, b in true_runs(log["gait_phase"] == FLIGHT_PHASE):
        overlapping = [(c, e) for c, e in stretches if c < b + margin and e > a - margin]
        if overlapping:
            flights.append(max(overlapping, key=lambda ce: ce[1] - ce[0]))
        elif b < time_s.size:  # a running step whose flight the robot did not make
            missing += 1
    return flights, missing


def running_statistics(log: dict[str, np.ndarray], params: dict[str, Any]) -> dict[str, Any]:
    """How a run with flight phases went (paper Sec. VIII-B, Fig. 15).

    The flights are :func:`measured_flights`: ``flights`` counts the running steps with one,
    ``steps_without_flight`` those without; the supports are the stretches between two
    flights. ``inclination_error_*`` is the upper body's deviation from upright (true: the
    simulator's; ``..._estimated``: the controller's tilt) over the running ticks (from the
    first planned flight's support to the last flight's landing), and ``..._at_speed`` over
    the ticks whose one-step mean speed is within 5 % of the top speed (a run forward:
    without the launch, the speed changes and the walk-on); ``desired_error_*`` the
    controller's tilt against the desired one, the running model's flywheel (Fig. 15's
    error; the log's ``upper_body_tilt_des_rad``), and ``desired_tilt_deg_max`` how far that
    turns; the flywheel angle is the upper body's pitch. Forces in body weights;
    ``speed_kmh_max`` the largest forward speed of the true CoM averaged over one step."""
    time_s = log["time_s"]
    dt = float(np.median(np.diff(time_s))) if time_s.size > 1 else 0.0
    fz = log["contact_force_world"][:, :, 2]
    flights, missing = measured_flights(log)
    out: dict[str, Any] = {"flights": len(flights), "steps_without_flight": missing}
    if not flights:
        return out
    flight_s = np.array([(b - a) * dt for a, b in flights])
    support_s = np.array([(flights[i + 1][0] - flights[i][1]) * dt
                          for i in range(len(flights) - 1)])
    plan = true_runs(log["gait_phase"] == FLIGHT_PHASE)
    rows = slice(max(plan[0][0] - round(float(params.get("gait.step_s", 0.36)) / dt), 0),
                 flights[-1][1])
    weight = float(np.median(fz.sum(axis=1)[:round(0.3 / dt)]))  # standing still first
    incl_true = log["inclination_deg"][rows]
    out.update({
        "flight_s_min": float(flight_s.min()),
        "flight_s_mean": float(flight_s.mean()),
        "support_s_mean": float(support_s.mean()) if support_s.size else math.nan,
        "peak_vertical_force_bw": float(np.max(fz.sum(axis=1)[rows]) / weight),
        "inclination_error_deg_max": float(np.max(incl_true)),
        "inclination_error_deg_rms": float(np.sqrt(np.mean(incl_true**2))),
    })
    if "upper_body_tilt_rad" in log:
        tilt = log["upper_body_tilt_rad"][rows]
        est = np.degrees(np.linalg.norm(tilt, axis=1))
        pitch = np.degrees(tilt[:, 1])
        out.update({
            "inclination_error_deg_max_estimated": float(np.max(est)),
            "inclination_error_deg_rms_estimated": float(np.sqrt(np.mean(est**2))),
            "flywheel_angle_deg_range": [float(pitch.min()), float(pitch.max())],
        })
        if "upper_body_tilt_des_rad" in log:
            desired = log["upper_body_tilt_des_rad"][rows]
            error = np.degrees(np.linalg.norm(tilt - desired, axis=1))
            out.update({
                "desired_error_deg_max": float(np.max(error)),
                "desired_error_deg_rms": float(np.sqrt(np.mean(error**2))),
                "desired_tilt_deg_max": float(np.degrees(np.max(np.linalg.norm(desired,
                                                                               axis=1)))),
            })
    step = max(round(float(params.get("gait.step_s", 0.36)) / dt), 1)
    com_x = log["com_world"][rows, 0]
    if com_x.size > step:
        speed = np.abs(com_x[step:] - com_x[:-step]) / (step * dt) * 3.6  # one step's mean
        out["speed_kmh_max"] = float(np.max(speed))
        if out["speed_kmh_max"] > 1.0:  # running forward: the ticks at speed
            at_speed = incl_true[step // 2:step // 2 + speed.size][speed >= 0.95 * speed.max()]
            out["inclination_error_deg_max_at_speed"] = float(np.max(at_speed))
            out["inclination_error_deg_rms_at_speed"] = float(np.sqrt(np.mean(at_speed**2)))
    out["gains"] = str(params.get("stabilizer.gains", "critical"))
    return out


def walking_statistics(log: dict[str, np.ndarray], steps: list[dict[str, Any]],
                       step_changes: Sequence[dict[str, Any]] | None = None) -> dict[str, Any]:
    """How the walk followed its plan; adds ``landing_error_m`` to each step of ``steps``.

    Landing error: the sole centre (x, y, ground truth) at the detected touchdown against the
    landing point the gait generator planned for that foot just before it. CoM tracking
    error: horizontal distance of the true centre of mass from the controller's reference,
    over the ticks the gait is not standing still. ``step_changes`` (the generator's record,
    if given) becomes ``step_changes``, one entry per changed step (:func:`gait_step_changes`)."""
    time_s = log["time_s"]
    errors = []
    for step in steps:
        k = 0 if step["foot"] == "left" else 1
        touchdown = int(np.searchsorted(time_s, step["start_s"] + step["single_support_s"]))
        planned = log["landing_plan"][max(touchdown - 1, 0), k, :2]
        error = float(np.linalg.norm(log["sole_center_world"][touchdown, k, :2] - planned))
        step["landing_error_m"] = error
        errors.append(error)
    moving = log["gait_phase"] > 0
    com_err = np.linalg.norm(log["com_world"][:, :2] - log["com_ref"][:, :2], axis=1)[moving]
    out = {
        "steps_planned": int(np.max(log["gait_step"])),
        "max_landing_error_m": float(max(errors)) if errors else math.nan,
        "mean_landing_error_m": float(np.mean(errors)) if errors else math.nan,
        "com_tracking_max_m": float(np.max(com_err)) if com_err.size else math.nan,
        "com_tracking_rms_m": float(np.sqrt(np.mean(com_err**2))) if com_err.size else math.nan,
        "dcm_errors": dcm_errors_at_step_ends(log),
    }
    if step_changes is not None:
        out["step_changes"] = gait_step_changes(step_changes)
    return out


def gait_step_changes(records: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """The steps whose landing point or duration the gait generator changed while they were
    under way (Sec. VI-A/B), one entry per step, from the generator's own record
    (``WalkingPatternGenerator.step_changes``, one entry per change): ``step_index``,
    ``foot`` (the one that swings), ``time_s`` (the first change), ``landing_change_m`` (world
    x and y, m: all of the step's changes together), ``single_support_s`` (the step's
    single support after its last change, s) and ``double_support_cut`` (a change made its
    double support end at once)."""
    out: dict[int, dict[str, Any]] = {}
    for change in records:
        index = int(change["step_index"])
        dx, dy = (float(v) for v in change["landing_change_m"])
        entry = out.get(index)
        if entry is None:
            out[index] = {"step_index": index, "foot": change["foot"],
                          "time_s": float(change["time_s"]), "landing_change_m": [dx, dy],
                          "single_support_s": float(change["single_support_s"]),
                          "double_support_cut": bool(change["double_support_cut"])}
        else:
            entry["double_support_cut"] |= bool(change["double_support_cut"])
            entry["landing_change_m"] = [entry["landing_change_m"][0] + dx,
                                         entry["landing_change_m"][1] + dy]
            entry["single_support_s"] = float(change["single_support_s"])
    return sorted(out.values(), key=lambda e: e["time_s"])


def response_order(log: dict[str, np.ndarray], after_s: float, moment_nm: float = 5.0,
                   step_changes: Sequence[dict[str, Any]] | None = None
                   ) -> list[tuple[str, float]]:
    """When each part of the integrated control first responded to the push that starts at
    ``after_s`` (s): the flywheel and the pendulum, when their moment along the push's
    horizontal direction has grown by more than ``moment_nm`` from its value at the push's
    start (a walking gait's own flywheel moment, often above the threshold in another
    direction, is no response), and the first of ``step_changes`` (entries with ``time_s``),
    in order of time. Without a logged push force, the moment's norm above ``moment_nm``."""
    time_s = log["time_s"]
    late = time_s >= after_s
    if not np.any(late):
        return []
    start = int(np.flatnonzero(late)[0])
    push = log.get("push_force_world")
    direction = None
    if push is not None:
        pushed = np.flatnonzero(late & (np.linalg.norm(push[:, :2], axis=1) > 0))
        if pushed.size:
            f = push[pushed[0], :2]
            direction = f / np.linalg.norm(f)
    out = []
    for name, key in (("flywheel", "m_wheel"), ("pendulum", "m_pend")):
        moment = np.nan_to_num(log[key])
        if direction is None:
            response = np.abs(moment).max(axis=1)
        else:
            along = moment @ direction
            response = along - along[start]
        hits = np.flatnonzero(late & (response > moment_nm))
        if hits.size:
            out.append((name, float(time_s[hits[0]] - after_s)))
    changes = [c for c in step_changes or () if c["time_s"] >= after_s]
    if changes:
        out.append(("step change", changes[0]["time_s"] - after_s))
    return sorted(out, key=lambda item: item[1])


def dcm_errors_at_step_ends(log: dict[str, np.ndarray], gravity_m_s2: float = GRAVITY_M_S2
                            ) -> list[dict[str, Any]]:
    """How far the robot is from the cyclic gait at the end of each step (m).

    At each step's end the reference meets the boundary condition, so its divergent component
    is the cyclic gait's there; the error is the distance of the robot's divergent component
    ``c + c'/w`` (true centre of mass, ``w = sqrt(g / c_z)`` at the start) from the
    reference's (``com_ref`` and its finite-difference velocity), horizontal. The reference
    lives in the controller's world, which its leg odometry lets drift from the true one; it is
    moved by the estimator's base position error (``q - est_q``) before the comparison."""
    time_s, index = log["time_s"], log["gait_step"]
    if time_s.size < 3:
        return []
    omega = math.sqrt(gravity_m_s2 / float(log["com_world"][0, 2]))
    dt = float(time_s[1] - time_s[0])
    ref = log["com_ref"][:, :2]
    # the offset is added, not differentiated: the base estimate jumps at touchdowns
    q_ref = ref + np.gradient(ref, dt, axis=0) / omega + (log["q"][:, :2] - log["est_q"][:, :2])
    q_robot = log["com_world"][:, :2] + log["com_vel_world"][:, :2] / omega
    ends = np.flatnonzero(np.diff(index) != 0) + 1  # first row of the next step
    return [{"step_index": int(index[e - 1]), "time_s": float(time_s[e]),
             "dcm_error_m": float(np.linalg.norm(q_robot[e] - q_ref[e]))} for e in ends]


MIN_EDGE_DISTANCE_M = 0.002
"""Where the desired ZMP is closer than this to the support box's edge (m), a fraction of
the way there says nothing (:func:`cop_edge_fraction`)."""


def cop_edge_fraction(log: dict[str, np.ndarray]) -> float:
    """The largest fraction of the way from the desired ZMP to the support box's edge that the
    QP's centre of pressure reached, per axis (1: at the edge; it cannot be beyond, the corner
    forces being unilateral); NaN if never measurable (ticks in flight, or with the desired ZMP
    within :data:`MIN_EDGE_DISTANCE_M` of the edge, do not count)."""
    offset = log["cop_cmd"] - log["zmp_des"][:, :2]
    lower, upper = log["support_box"][:, 0], log["support_box"][:, 1]
    edge = np.where(offset >= 0, upper, lower) - log["zmp_des"][:, :2]
    with np.errstate(invalid="ignore", divide="ignore"):
        usable = (np.abs(edge) >= MIN_EDGE_DISTANCE_M) & (np.sign(edge) == np.sign(offset))
        fraction = np.where(usable, offset / edge, np.nan)
    return float(np.nanmax(fraction)) if np.any(np.isfinite(fraction)) else math.nan


def split_statistics(log: dict[str, np.ndarray]) -> dict[str, Any]:
    """Peaks of the moment split (Nm, per axis x/y), how many ticks each limit was active,
    ``peak_cmpl_saturation`` (the largest ``m_cmpl`` over the split's planned bound,
    ``cmpl_lower/upper``: above 1 where the vertical force exceeds the weight or the
    Sec. V correction adds to the corner forces' moment) and ``peak_cop_edge_fraction``
    (:func:`cop_edge_fraction`: where the ground reaction's centre of pressure went within the
    support polygon)."""
    def peak(key: str) -> list[float]:
        return [float(v) for v in np.nanmax(np.abs(log[key]), axis=0)]

    stats: dict[str, Any] = {f"peak_{k}_nm": peak(k) for k in
                             ("m_stab", "m_cmpl", "m_pend", "m_wheel", "m_model_zmp")}
    upper, lower = log["cmpl_upper"], log["cmpl_lower"]
    bound = np.where(log["m_cmpl"] >= 0, upper, lower)
    with np.errstate(divide="ignore", invalid="ignore"):
        # where the desired ZMP sits on the polygon's edge the bound is ~0 and the ratio
        # says nothing: only bounds of at least 1 Nm count
        ratio = np.where(np.abs(bound) >= 1.0, log["m_cmpl"] / bound, np.nan)
    stats["peak_cmpl_saturation"] = float(np.nanmax(ratio))
    if "cop_cmd" in log and "support_box" in log:
        stats["peak_cop_edge_fraction"] = cop_edge_fraction(log)
    stats["active_ticks"] = {k[len("active_"):]: int(np.sum(log[k])) for k in log
                             if k.startswith("active_")}
    if "m_act" in log:
        err = log["m_act"] - log["m_cmpl"]
        stats["cmpl_tracking_rms_nm"] = [float(v) for v in np.sqrt(np.nanmean(err**2, axis=0))]
    return stats


def walking_lines(summary: dict) -> list[str]:
    """How the walk followed its plan (:func:`walking_statistics`) as text: none without
    a walk."""
    w = summary.get("walking")
    if not w:
        return []
    parts = [f"{w['steps_planned']} planned steps"]
    if math.isfinite(w["max_landing_error_m"]):  # not before the first landing
        parts.append(f"landing error max {w['max_landing_error_m'] * 1000:.1f} mm, mean "
                     f"{w['mean_landing_error_m'] * 1000:.1f} mm")
    else:
        parts.append("no landing yet")
    if math.isfinite(w["com_tracking_max_m"]):
        parts.append(f"CoM tracking error max {w['com_tracking_max_m'] * 1000:.1f} mm, rms "
                     f"{w['com_tracking_rms_m'] * 1000:.1f} mm")
    return ["; ".join(parts)]


def running_lines(summary: dict) -> list[str]:
    """The running table of a run's summary (:func:`running_statistics`) as text: none
    without a flight."""
    r = summary.get("running", {})
    if not r.get("flights"):
        return []
    line = (f"{r['flights']} flights ({r['steps_without_flight']} steps without): "
            f"{r['flight_s_min'] * 1e3:.0f} ms shortest, {r['flight_s_mean'] * 1e3:.0f} ms mean; "
            f"top speed {r.get('speed_kmh_max', math.nan):.2f} km/h; peak vertical force "
            f"{r['peak_vertical_force_bw']:.2f} x weight")
    at_speed = (f" (at speed {r['inclination_error_deg_max_at_speed']:.1f} max, "
                f"{r['inclination_error_deg_rms_at_speed']:.1f} rms)"
                if "inclination_error_deg_max_at_speed" in r else "")
    incline = (f"inclination {r['inclination_error_deg_max']:.1f} deg max, "
               f"{r['inclination_error_deg_rms']:.1f} deg rms{at_speed}; gains {r['gains']}; "
               f"{len(r.get('landing_changes', []))} landing changes")
    lines = [line, incline]
    if "desired_error_deg_max" in r:
        lines.append(f"against the desired tilt (the model's flywheel, up to "
                     f"{r['desired_tilt_deg_max']:.1f} deg): {r['desired_error_deg_max']:.1f} "
                     f"deg max, {r['desired_error_deg_rms']:.1f} deg rms")
    return lines


def criteria_lines(summary: dict) -> list[str]:
    """One line per success criterion of a run's summary: ``ok``/``FAIL``, value and limit."""
    return [f"{'ok  ' if c['passed'] else 'FAIL'} {name}: {c['value']:.4g} (limit {c['limit']})"
            for name, c in summary["criteria"].items()]
