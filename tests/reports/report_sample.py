"""A realistic assessment dict (the shape of docs/decisions/reports.md): a 20-second retraction
session on the liver with three trainees, their forces sampled at 100 Hz from smooth pulls, the
metrics computed from those samples so that the figures agree with the plots."""

from __future__ import annotations

import math

SAMPLE_HZ = 100.0
DURATION_S = 20.0
WARNING_N, DAMAGE_N = 2.0, 5.0

#: Per trainee: (user, name, person, pulls as (start_s, end_s, peak_n, node)).
TRAINEES = (
    (2, "Ana Ruiz", "inv_a1", ((1.0, 6.0, 1.6, 311), (9.0, 15.5, 2.6, 311))),
    (3, "Bo Chen", "inv_b2", ((2.0, 12.0, 5.8, 97),)),
    (4, "Chidi Okafor", "inv_c3", ()),
)


def _force(t: float, pulls) -> float:
    for start, end, peak, _ in pulls:
        if start <= t < end:
            return round(peak * math.sin(math.pi * (t - start) / (end - start)) ** 2, 4)
    return 0.0


def _pairs(forces: list[float]):
    """Each sample with the one before it (0 N before the first)."""
    return zip([0.0, *forces[:-1]], forces, strict=True)


def _rises(forces: list[float], limit: float) -> int:
    return sum(1 for before, now in _pairs(forces) if before <= limit < now)


def _metrics(times: list[float], forces: list[float], dt: float) -> dict:
    held = [f for f in forces if f > 0]
    return {
        "peak_force_n": max(forces, default=0.0),
        "mean_force_n": sum(held) / len(held) if held else 0.0,
        "impulse_n_s": sum(forces) * dt,
        "time_over_warning_s": sum(dt for f in forces if f > WARNING_N),
        "time_over_damage_s": sum(dt for f in forces if f > DAMAGE_N),
        "breaches": _rises(forces, WARNING_N) + _rises(forces, DAMAGE_N),
        "grasp_time_s": len(held) * dt,
    }


def _breaches(user: int, times, forces) -> list[dict]:
    out = []
    for i, (before, now) in enumerate(_pairs(forces)):
        for level, limit in (("warning", WARNING_N), ("damage", DAMAGE_N)):
            if before <= limit < now:
                out.append({"user": user, "tick": round(times[i] * 1000), "time_s": times[i],
                            "level": level, "force_n": now})  # fmt: skip
    return out


def trainee(user: int, name: str, person: str, pulls) -> tuple[dict, list[dict]]:
    dt = 1.0 / SAMPLE_HZ
    times = [round(i * dt, 2) for i in range(int(DURATION_S * SAMPLE_HZ))]
    forces = [_force(t, pulls) for t in times]
    grasps = []
    for number, (start, end, _, node) in enumerate(pulls, 1):
        inside = [(t, f) for t, f in zip(times, forces, strict=True) if start <= t < end]
        metrics = _metrics([t for t, _ in inside], [f for _, f in inside], dt)
        metrics["path_length_m"] = 0.012 * number + 0.004 * (end - start)
        metrics["max_displacement_m"] = 0.0021 * (end - start)
        metrics["peak_strain"] = 0.03 * number
        grasps.append({"number": number, "start_s": start, "end_s": end, "node": node, **metrics})
    totals = _metrics(times, forces, dt)
    totals.update(
        grasps=len(grasps),
        path_length_m=sum(g["path_length_m"] for g in grasps),
        max_displacement_m=max((g["max_displacement_m"] for g in grasps), default=0.0),
        peak_strain=max((g["peak_strain"] for g in grasps), default=None),
    )
    record = {"user": user, "name": name, "role": "trainee", "person": person, "metrics": totals,
              "grasps": grasps, "attempts": [],
              "force_series": {"t_s": times, "force_n": forces}}  # fmt: skip
    return record, _breaches(user, times, forces)


def _attempt(number: int, start: float, end: float, shown: float, held: float,
             still_open: bool = False) -> dict:  # fmt: skip
    """An attempt as rooms.assessment gives it: one still going when the session ended is
    evaluated as if it ended then, and marked open."""
    criteria = [
        {"name": "displacement_mm", "value": shown, "limit": 8.0, "passed": shown >= 8.0},
        {"name": "time_s", "value": end - start, "limit": 10.0, "passed": end - start <= 10.0},
        {"name": "peak_force_n", "value": held, "limit": DAMAGE_N, "passed": held <= DAMAGE_N},
    ]
    return {"number": number, "task": "retraction", "start_s": start, "end_s": end,
            "passed": all(c["passed"] for c in criteria), "open": still_open,
            "criteria": criteria}  # fmt: skip


def assessment() -> dict:
    """The fixture assessment with what the web layer adds (session, room, organ, times)."""
    trainees, breaches = [], []
    for user, name, person, pulls in TRAINEES:
        record, crossed = trainee(user, name, person, pulls)
        trainees.append(record)
        breaches.extend(crossed)
    trainees[0]["attempts"] = [_attempt(1, 1.0, 6.0, 5.2, 1.6), _attempt(2, 9.0, 15.5, 9.1, 2.6)]
    trainees[1]["attempts"] = [_attempt(1, 2.0, 12.0, 12.5, 5.8)]
    trainees[2]["attempts"] = [_attempt(1, 14.0, DURATION_S, 0.0, 0.0, still_open=True)]
    breaches.sort(key=lambda b: (b["tick"], b["user"]))
    return {
        "physics_hz": 1000.0, "sample_hz": SAMPLE_HZ, "start_tick": 0, "end_tick": 20000,
        "duration_s": DURATION_S,
        "limits": {"warning_n": WARNING_N, "damage_n": DAMAGE_N,
                   "source": "liver: blunt rupture about 34 N; warning and damage well below "
                             "(docs/decisions/assessment.md)"},
        "limit_changes": [{"time_s": 0.0, "warning_n": WARNING_N, "damage_n": DAMAGE_N}],
        "task": {"name": "retraction", "title": "Retract the liver lobe",
                 "description": "Retract the lobe until the target marker is exposed (displaced "
                                "by at least 8 mm) within 10 s without exceeding the limit.",
                 "criteria": {"displacement_mm": 8.0, "time_s": 10.0, "peak_force_n": DAMAGE_N}},
        "trainees": trainees,
        "breaches": breaches,
        "session": "s-Abc123_def-45", "room": "ward-3", "organ": "liver",
        "started_at": "2026-12-17T14:00:00Z", "ended_at": "2026-12-17T14:00:20Z",
    }  # fmt: skip
