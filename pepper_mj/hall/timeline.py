"""A run's timeline, kept for its busiest ten minutes: who was where and what the robot did then.

Each hour's world samples who was where every ``SAMPLE_S`` and the robot's
actions; the hour keeps its busiest window (the most people-seconds within 4 m
of Pepper), and the run keeps the busiest of its hours' windows as the results
come in, so a run of a thousand hours holds one window, not a thousand hours
of samples. The report plots that window and films its busiest two minutes.
"""

from __future__ import annotations

from typing import Any

SAMPLE_S = 0.5
"""How often the timeline is sampled (the report's plot and its top-down video)."""
WINDOW_S = 600.0


def busiest_window(samples: list, window_s: float = WINDOW_S) -> tuple[float, float]:
    """The ten minutes with the most people-seconds within 4 m of Pepper."""
    if not samples:
        return 0.0, window_s
    times = [t for t, _, _ in samples]
    crowd = [sum(d < 4.0 for *_, d in people) for _, _, people in samples]
    best, best_start, j, total = -1, times[0], 0, 0
    for i, t in enumerate(times):
        total += crowd[i]
        while times[j] < t - window_s:
            total -= crowd[j]
            j += 1
        if total > best:
            best, best_start = total, max(t - window_s, times[0])
    return best_start, best_start + window_s


def busiest(samples: list, actions: list, offset_s: float = 0.0) -> dict[str, Any]:
    """The busiest window of one hour's ``samples`` and ``actions``, their clocks shifted by ``offset_s``,
    with how busy it was (``crowd``: people-samples within 4 m)."""
    start, end = busiest_window(samples)
    kept = [(t + offset_s, gaze, people) for t, gaze, people in samples if start <= t <= end]
    return {"crowd": sum(sum(d < 4.0 for *_, d in people) for _, _, people in kept),
            "samples": kept, "actions": [(t + offset_s, name) for t, name in actions if start <= t <= end]}


def busier(kept: dict[str, Any] | None, other: dict[str, Any]) -> dict[str, Any]:
    """The busier of two windows (the first of equals)."""
    return other if kept is None or other["crowd"] > kept["crowd"] else kept
