"""Models of Pepper's sensors, computed from geometry and physics.

These turn what is really there into what Pepper's hardware would report:
image angles of faces and bodies (camera frustum plus an occlusion ray), the
front sonar's range (a fan of rays over its cone), and held, noisy sound
bearings. The 6-D state is then built from the reports by
:mod:`pepper_mj.observation`, exactly as on the robot. MuJoCo is imported only
inside the functions that need it, so the panorama can use the sonar model alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pepper_mj import settings, spec
from pepper_mj.observation import SoundHold


def sonar_reading_m(true_range_m: float | None) -> float | None:
    """Front-sonar report for the nearest surface in its cone.

    Beyond the 2.5 m operational range (or nothing in the cone) there is no
    reading; surfaces closer than about 0.3 m read 0.3 m.
    """
    if true_range_m is None or true_range_m > spec.SONAR_MAX_RANGE_M:
        return None
    return max(true_range_m, spec.SONAR_TOO_CLOSE_READING_M)


# -- camera: pinhole projection, frustum, occlusion ----------------------------------------
def camera_angles(point: np.ndarray, cam_pos: np.ndarray, cam_mat: np.ndarray) -> tuple[float, float] | None:
    """Image angles (alpha left+, beta down+, degrees) of a world point, as NAOqi reports them.

    MuJoCo cameras look along their -z axis with +x right and +y up; a point
    behind the camera gives None. The angles are the pinhole's: tan(alpha) =
    left offset / depth, so the frustum is |alpha| <= hfov/2, |beta| <= vfov/2.
    """
    local = cam_mat.reshape(3, 3).T @ (np.asarray(point) - cam_pos)
    depth = -local[2]
    if depth <= 1e-6:
        return None
    return math.degrees(math.atan2(-local[0], depth)), math.degrees(math.atan2(-local[1], depth))


def horizontal_fov_deg(vfov_deg: float, aspect: float) -> float:
    """Horizontal field of view of a pinhole camera from its vertical one and width/height."""
    return 2.0 * math.degrees(math.atan(math.tan(math.radians(vfov_deg) / 2.0) * aspect))


def in_frustum(angles: tuple[float, float] | None, hfov_deg: float, vfov_deg: float) -> bool:
    return angles is not None and abs(angles[0]) <= hfov_deg / 2 and abs(angles[1]) <= vfov_deg / 2


def line_of_sight(model, data, origin: np.ndarray, point: np.ndarray, target_body: int, groups: np.ndarray) -> bool:
    """True when the first geom a ray from ``origin`` to ``point`` meets belongs to ``target_body``
    (or nothing lies in between)."""
    import mujoco

    vec = np.asarray(point, dtype=float) - origin
    length = float(np.linalg.norm(vec))
    geom = np.array([-1], dtype=np.int32)
    dist = mujoco.mj_ray(model, data, origin, vec / length, groups, 1, -1, geom)
    if dist < 0 or dist >= length - 1e-3:
        return True
    return int(model.geom_bodyid[geom[0]]) == target_body


# -- sonar: a fan of rays over the cone --------------------------------------------------------
def cone_directions(half_angle_deg: float, rings: int = 5, per_ring: int = 16) -> np.ndarray:
    """Unit vectors (site frame, axis +x) covering a cone: the axis plus rings out to its edge."""
    directions = [np.array([1.0, 0.0, 0.0])]
    for k in range(1, rings + 1):
        polar = math.radians(half_angle_deg) * k / rings
        for j in range(per_ring):
            phi = 2 * math.pi * j / per_ring
            ring = (math.cos(polar), math.sin(polar) * math.cos(phi), math.sin(polar) * math.sin(phi))
            directions.append(np.array(ring))
    return np.array(directions)


def sonar_range_m(model, data, site: int, directions: np.ndarray, groups: np.ndarray) -> float | None:
    """Distance to the nearest surface inside the sonar's cone (None if nothing is hit)."""
    import mujoco

    world = (data.site_xmat[site].reshape(3, 3) @ directions.T).T
    n = len(world)
    geom = np.full(n, -1, dtype=np.int32)
    dist = np.full(n, -1.0)
    mujoco.mj_multiRay(model, data, data.site_xpos[site], world.ravel(), groups, 1, -1, geom, dist, None, n,
                       SONAR_CUTOFF_M)
    hits = dist[dist >= 0]
    return float(hits.min()) if hits.size else None


SONAR_CUTOFF_M = 10.0


# -- sound localisation ------------------------------------------------------------------------
@dataclass(frozen=True)
class SoundModel:
    """How Pepper's sound localisation errs (ALSoundLocalization, about 10-20 deg on NAO)."""

    noise_deg: float = settings.knob(10.0, low=0.0)
    """Standard deviation of the Gaussian azimuth error."""
    front_back_confusion: float = settings.knob(0.0, low=0.0, high=1.0)
    """Probability that a reading is mirrored front to back (interaural-time ambiguity)."""
    dropout: float = settings.knob(0.0, low=0.0, high=1.0)
    """Probability that a buffer yields no reading."""
    period_s: float = settings.knob(spec.SOUND_PERIOD_S, above=0.0)
    """One reading per audio buffer."""
    speech_s: float = settings.knob(1.0, low=0.0)
    """How long a source sounds from the start of the episode; the last reading is then held."""

    def __post_init__(self) -> None:
        settings.check(self)


class SoundLocalizer:
    """Readings of the active source at the localiser's cadence, held between readings.

    A reading is the source's azimuth in the head frame at capture time plus
    noise; it goes into a :class:`SoundHold` as a world bearing (the head pose
    at capture added), as the robot bridge does with NAOqi's readings.
    """

    def __init__(self, model: SoundModel, rng: np.random.Generator) -> None:
        self.model = model
        self.rng = rng
        self.hold = SoundHold()
        self.capture: tuple[float, float, float] | None = None
        """The held reading as the robot reports it: (capture time s, azimuth in the head frame deg,
        head world yaw at capture deg)."""
        self.readings = 0
        self._next_capture_s = 0.0

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.hold.clear()
        self.capture = None
        self.readings = 0
        self._next_capture_s = 0.0

    def update(self, time_s: float, source_bearing_deg: float | None, head_world_yaw_deg: float,
               voice: bool = False) -> None:
        """Take every reading due by ``time_s`` (``source_bearing_deg`` is the source's true world bearing;
        ``voice``: the source is someone speaking)."""
        m = self.model
        while self._next_capture_s <= time_s:
            capture = self._next_capture_s
            self._next_capture_s += m.period_s
            if source_bearing_deg is None or capture > m.speech_s:
                continue
            if m.dropout and self.rng.random() < m.dropout:
                continue
            in_head = spec.wrap_deg(source_bearing_deg - head_world_yaw_deg) + self.rng.normal(0.0, m.noise_deg)
            if m.front_back_confusion and self.rng.random() < m.front_back_confusion:
                in_head = 180.0 - in_head
            self.hold.add(capture, spec.wrap_deg(in_head + head_world_yaw_deg), voice)
            self.capture = (capture, spec.wrap_deg(in_head), head_world_yaw_deg)
            self.readings += 1

    def theta_bearing_deg(self, body_yaw_deg: float) -> float | None:
        """The held reading relative to the body now (None before any reading)."""
        return self.hold.body_bearing_deg(body_yaw_deg)
