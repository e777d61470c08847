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
from typing import NamedTuple

import numpy as np

from pepper_mj import pepper, settings
from pepper_mj.observation import SoundHold


def sonar_reading_m(true_range_m: float | None) -> float | None:
    """Front-sonar report for the nearest surface in its cone.

    Beyond the 2.5 m operational range (or nothing in the cone) there is no
    reading; surfaces closer than about 0.3 m read 0.3 m.
    """
    if true_range_m is None or true_range_m > pepper.SONAR_MAX_RANGE_M:
        return None
    return max(true_range_m, pepper.SONAR_TOO_CLOSE_READING_M)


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


def face_width_px(depth_m: float, face_width_m: float = pepper.FACE_WIDTH_M,
                  image_width_px: int = pepper.FACE_DETECTION_IMAGE_WIDTH_PX,
                  hfov_deg: float = pepper.CAMERA_HFOV_DEG) -> float:
    """How many pixels wide a face ``depth_m`` in front of the camera is (pinhole: focal length in
    pixels times width over depth)."""
    focal_px = image_width_px / 2.0 / math.tan(math.radians(hfov_deg) / 2.0)
    return focal_px * face_width_m / depth_m if depth_m > 0 else math.inf


def face_resolved(depth_m: float, hfov_deg: float = pepper.CAMERA_HFOV_DEG,
                  min_px: float = pepper.FACE_DETECTION_MIN_PX) -> bool:
    """A face ``depth_m`` in front of the camera is at least ``min_px`` wide in ALFaceDetection's image."""
    return face_width_px(depth_m, hfov_deg=hfov_deg) >= min_px


def body_in_range(distance_m: float) -> bool:
    """A body ``distance_m`` from the camera is within ALPeoplePerception's detection range."""
    return distance_m <= pepper.PEOPLE_PERCEPTION_MAX_RANGE_M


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
    period_s: float = settings.knob(pepper.SOUND_PERIOD_S, above=0.0)
    """One reading per audio buffer."""
    speech_s: float = settings.knob(1.0, low=0.0)
    """How long a source sounds from the start of the episode; the last reading is then held."""

    def __post_init__(self) -> None:
        settings.check(self)


class Ears(NamedTuple):
    """What a sound localiser hears from at one control tick: the geometry of the microphones, the
    active source and the robot's own noise makers (world frame), and whether the robot moves."""

    source: np.ndarray | None
    """Where the active source is (a speaking person's mouth, or a sound); None: silence."""
    voice: bool
    """The source is someone speaking (a voice), not a noise."""
    head: np.ndarray
    """The head's yaw axis (where the model's bearings are taken from)."""
    mics: np.ndarray
    """The four head microphones, one per row."""
    head_world_yaw_deg: float
    """Base yaw plus HeadYaw: what turns a head-frame azimuth into a world bearing."""
    fan: np.ndarray | None = None
    neck_motors: np.ndarray | None = None
    wheel_motors: np.ndarray | None = None
    head_moving: bool = False
    base_moving: bool = False


class Capture(NamedTuple):
    """A reading as ALSoundLocalization/SoundLocated reports it, with the head's world yaw when it was
    taken (angles in degrees, in the head frame at capture time)."""

    time_s: float
    azimuth_deg: float
    elevation_deg: float
    confidence: float
    energy: float
    head_world_yaw_deg: float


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
        self.capture: Capture | None = None
        """The newest reading as the robot reports it."""
        self.readings = 0
        self._next_capture_s = 0.0

    def reset(self, rng: np.random.Generator, model: SoundModel | None = None, room: object = None) -> None:
        """A new scene: a fresh hold, ``rng`` for the errors, the scene's sound model (``room`` is
        acoustic hearing's; the model has none)."""
        self.rng = rng
        self.model = model or self.model
        self.hold.clear()
        self.capture = None
        self.readings = 0
        self._next_capture_s = 0.0

    def due(self, time_s: float, head_moving: bool = False, base_moving: bool = False) -> bool:
        """Whether a reading is due by ``time_s``."""
        return self._next_capture_s <= time_s

    def update(self, time_s: float, ears: Ears) -> None:
        """Take every reading due by ``time_s``: the source's true bearing from the head plus the
        model's errors."""
        m = self.model
        source_bearing_deg = None
        if ears.source is not None:
            head = ears.head
            source_bearing_deg = math.degrees(math.atan2(ears.source[1] - head[1], ears.source[0] - head[0]))
        head_world_yaw_deg = ears.head_world_yaw_deg
        while self._next_capture_s <= time_s:
            capture = self._next_capture_s
            self._next_capture_s += m.period_s
            if source_bearing_deg is None or capture > m.speech_s:
                continue
            if m.dropout and self.rng.random() < m.dropout:
                continue
            in_head = pepper.wrap_deg(source_bearing_deg - head_world_yaw_deg) + self.rng.normal(0.0, m.noise_deg)
            if m.front_back_confusion and self.rng.random() < m.front_back_confusion:
                in_head = 180.0 - in_head
            self.hold.add(capture, pepper.wrap_deg(in_head + head_world_yaw_deg), ears.voice)
            self.capture = Capture(capture, pepper.wrap_deg(in_head), 0.0, MODEL_CONFIDENCE, MODEL_ENERGY,
                                   head_world_yaw_deg)
            self.readings += 1

    def theta_bearing_deg(self, body_yaw_deg: float) -> float | None:
        """The held reading relative to the body now (None before any reading)."""
        return self.hold.body_bearing_deg(body_yaw_deg)


MODEL_CONFIDENCE = 0.7
MODEL_ENERGY = 0.5
"""What the model's readings report as confidence and energy (it has no signal to measure them on)."""
