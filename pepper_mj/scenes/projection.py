"""Where a person appears on the paper's 360 x 135 panorama (x = bearing, y = elevation + 65)."""

from __future__ import annotations

import math

from pepper_mj import pepper
from pepper_mj.scenes.people import Person


def elevation_deg(target_height_m: float, distance_m: float, eye_height_m: float = pepper.CAMERA_HEIGHT_M) -> float:
    """Elevation of a point seen from the camera at the robot's axis (positive up)."""
    return math.degrees(math.atan2(target_height_m - eye_height_m, distance_m))


def panorama_face(person: Person) -> tuple[float, float]:
    """(F_x, F_y): the face on the paper's 360 x 135 panorama, x = bearing."""
    return person.azimuth_deg, pepper.VIEW_REFERENCE_Y_DEG + elevation_deg(person.face_height_m, person.distance_m)


def panorama_body(person: Person) -> tuple[float, float]:
    """(B_x, B_y): the body centre on the panorama."""
    return person.azimuth_deg, pepper.VIEW_REFERENCE_Y_DEG + elevation_deg(person.body_height_m, person.distance_m)


def camera_distance_m(point_height_m: float, distance_m: float) -> float:
    """How far a point of a person (at ``point_height_m``, ``distance_m`` from the robot's axis) is
    from the head camera looking at them, which sits ``pepper.CAMERA_OFFSET_IN_HEAD_M`` forward."""
    return math.hypot(distance_m - pepper.CAMERA_OFFSET_IN_HEAD_M[0], point_height_m - pepper.CAMERA_HEIGHT_M)
