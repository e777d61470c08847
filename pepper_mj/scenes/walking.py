"""People walking their waypoints: the one walk every world moves people with."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from pepper_mj import pepper
from pepper_mj.scenes.people import Person


def bearing_point(azimuth_deg: float, distance_m: float) -> np.ndarray:
    """A floor point in the robot's start frame from a bearing (left +) and a distance."""
    az = pepper.rad(azimuth_deg)
    return np.array([distance_m * math.cos(az), distance_m * math.sin(az)])


def point_bearing(point: np.ndarray) -> tuple[float, float]:
    """The inverse of :func:`bearing_point`: a floor point's bearing (deg, left +) and distance."""
    return pepper.deg(math.atan2(point[1], point[0])), float(np.hypot(point[0], point[1]))


def walk(person: Person, position: np.ndarray, progress: int, dt: float) -> tuple[np.ndarray, int, float | None]:
    """``dt`` seconds of ``person`` walking their waypoints from ``position`` (a floor point of the
    start frame), ``progress`` being the next waypoint's index. Returns the new position, progress
    and heading (radians; None while there is nothing to turn to): the way they go, and past the
    last waypoint towards the robot's start position, turned by ``facing_deg``. Every world that
    moves people (MuJoCo's mocap bodies, the panorama's dots) walks them with this."""
    position = np.array(position, dtype=float)
    budget, heading = person.speed_mps * dt, None
    while budget > 1e-9 and progress < len(person.waypoints):
        gap = bearing_point(*person.waypoints[progress]) - position
        length = float(np.hypot(*gap))
        step = min(budget, length)
        if length > 1e-9:
            position += gap / length * step
            heading = math.atan2(gap[1], gap[0])
        budget -= step
        if step >= length:
            progress += 1
    if person.waypoints and progress >= len(person.waypoints):
        heading = math.atan2(-position[1], -position[0]) + pepper.rad(person.facing_deg)
    return position, progress, heading


def standing_at(person: Person, position: np.ndarray, heading: float | None) -> Person:
    """``person`` as they stand at ``position`` with yaw ``heading`` (None: as they face now)."""
    azimuth, distance = point_bearing(position)
    facing = person.facing_deg if heading is None else pepper.wrap_deg(pepper.deg(heading) - azimuth - 180.0)
    return replace(person, azimuth_deg=azimuth, distance_m=distance, facing_deg=facing)
