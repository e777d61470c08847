"""A hall's traffic measured as the field measures recorded pedestrians: how fast people walk, who stands,
how many come, and how much of them the robot's station sees, recorded and simulated people apart.

The crowd walks the hall with the robot standing still at its station, looking ahead (nobody is
greeted: the traffic as the hall brings it), each hour an independent shard seeded as
``pepper-mj hall`` seeds it, so the simulated people are those a hall run meets. Everyone's position
is sampled every :data:`FRAME_S` into PedPy's ``TrajectoryData``, one per source, and PedPy gives each
person's speed over :data:`SPEED_WINDOW_S`. The sources: ``recorded`` (a recording's people), ``simulated``
(JuPedSim's, every kind) and ``passers_by`` (JuPedSim's passers-by alone: like everyone recorded, they
did not come for a robot, so these two are what to compare when calibrating a hall's walkers). The
figures per source:

- ``speed_mps``: p10, p50 and p90 over people of each person's walking speed (the median of their
  speed while they move, at or above :data:`~pepper_mj.hall.recordings.STANDING_MPS`);
- ``stood_share``: the share of people who stood (below that speed) for :data:`STOOD_S` or more at once;
- ``arrivals_per_hour``: people who came in, an hour;
- ``near_s_per_hour``: person-seconds an hour within 1.5 m and within 3.5 m of the station (the
  interaction range and the reach of Pepper's people perception);
- ``closest_m``: p10, p50 and p90 over people of their closest approach to the station.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from pepper_mj.hall.crowd import Crowd
from pepper_mj.hall.hall_files import Hall
from pepper_mj.hall.recordings import STANDING_MPS
from pepper_mj.hall.visitors import Kind

FRAME_S = 0.1
"""How often everyone's position is sampled (PedPy's frames)."""
SPEED_WINDOW_S = 1.0
"""PedPy's speed at a frame: the distance walked over this long around it."""
STOOD_S = 2.0
"""Standing this long at once is standing (the shared recordings' README counts the same)."""
NEAR_M = (1.5, 3.5)
"""The station's two ranges: interaction, and where Pepper's people perception reaches."""
SOURCES = ("recorded", "simulated", "passers_by")


def walk_hour(hall: Hall, seed: int, hour: int, seconds: float = 3600.0) -> dict[str, np.ndarray]:
    """One hour's people, sampled every :data:`FRAME_S`: per source, rows of (person, frame, x, y) in the
    robot's start frame (the station at the origin)."""
    arrivals, behaviour = (np.random.default_rng(s) for s in np.random.SeedSequence((seed, hour)).spawn(4)[:2])
    crowd = Crowd(hall, arrivals, behaviour, start_s=hour * 3600.0)
    rows: dict[str, list[tuple[int, int, float, float]]] = {source: [] for source in SOURCES}
    for frame in range(round(seconds / FRAME_S)):
        crowd.tick(FRAME_S, 0.0)
        for visitor in crowd.visitors.values():
            row = (visitor.id, frame, *hall.to_robot(visitor.position))
            rows["recorded" if visitor.kind == Kind.RECORDED else "simulated"].append(row)
            if visitor.kind == Kind.PASSER_BY:
                rows["passers_by"].append(row)
    return {source: np.array(r, dtype=float).reshape(-1, 4) for source, r in rows.items()}


def traffic(hall: Hall, hours: float, seed: int, progress: Callable[[float], None] = lambda _: None
            ) -> dict[str, Any]:
    """The hall's traffic over ``hours`` (whole hours and a last part), each source's figures."""
    shards = [min(1.0, hours - h) * 3600.0 for h in range(int(np.ceil(hours - 1e-9)))]
    figures: dict[str, list[dict[str, Any]]] = {source: [] for source in SOURCES}
    for hour, seconds in enumerate(shards):
        for source, rows in walk_hour(hall, seed, hour, seconds).items():
            figures[source].append(_people(rows))
        progress(seconds / 3600.0)
    return {"sources": {source: _summary(per_hour, hours) for source, per_hour in figures.items()}}


def _people(rows: np.ndarray) -> dict[str, np.ndarray]:
    """Each person's walking speed, whether they stood, their closest approach and their time near."""
    import pandas as pd
    import pedpy

    if not len(rows):
        return {k: np.empty(0) for k in ("speed", "stood", "closest", "near_1", "near_2")}

    data = pd.DataFrame({"id": rows[:, 0].astype(int), "frame": rows[:, 1].astype(int), "x": rows[:, 2],
                         "y": rows[:, 3]})
    trajectories = pedpy.TrajectoryData(data=data, frame_rate=1.0 / FRAME_S)
    speeds = pedpy.compute_individual_speed(traj_data=trajectories, frame_step=round(SPEED_WINDOW_S / FRAME_S / 2),
                                            speed_calculation=pedpy.SpeedCalculation.BORDER_SINGLE_SIDED)
    speeds = speeds.sort_values(["id", "frame"])
    distance = np.hypot(data["x"], data["y"])
    near = data.assign(distance=distance).groupby("id")["distance"]
    walking, stood = [], []
    for _, person in speeds.groupby("id"):
        speed = person["speed"].to_numpy()
        moving = speed[speed >= STANDING_MPS]
        walking.append(float(np.median(moving)) if len(moving) else np.nan)
        stood.append(_longest_run(speed < STANDING_MPS) * FRAME_S >= STOOD_S)
    return {"speed": np.array(walking), "stood": np.array(stood), "closest": near.min().to_numpy(),
            "near_1": near.apply(lambda d: (d <= NEAR_M[0]).sum() * FRAME_S).to_numpy(),
            "near_2": near.apply(lambda d: (d <= NEAR_M[1]).sum() * FRAME_S).to_numpy()}


def _longest_run(flags: np.ndarray) -> int:
    """The most consecutive True values."""
    edges = np.diff(np.r_[0, flags.astype(np.int8), 0])
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return int((ends - starts).max()) if len(starts) else 0


def _summary(per_hour: list[dict[str, np.ndarray]], hours: float) -> dict[str, Any]:
    """A source's figures over all its hours (a person is of the hour they were in)."""
    people = {k: np.concatenate([h[k] for h in per_hour]) for k in per_hour[0]}
    count = len(people["closest"])
    if not count:
        return {"people": 0}

    def spread(values: np.ndarray) -> dict[str, float] | None:
        values = values[np.isfinite(values)]
        if not len(values):
            return None
        return {f"p{q}": round(float(np.percentile(values, q)), 3) for q in (10, 50, 90)}

    return {"people": count, "arrivals_per_hour": round(count / hours, 1), "speed_mps": spread(people["speed"]),
            "stood_share": round(float(people["stood"].mean()), 4),
            "near_s_per_hour": {f"{NEAR_M[0]:g}m": round(float(people["near_1"].sum()) / hours, 1),
                                f"{NEAR_M[1]:g}m": round(float(people["near_2"].sum()) / hours, 1)},
            "closest_m": spread(people["closest"])}
