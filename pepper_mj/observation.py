"""The 6-D state s = (fx, fy, bx, by, theta, d) of the paper (Section III.B.2).

Every world builds its state through the functions here, so a policy sees the
same numbers in the panorama, in MuJoCo and on a real Pepper:

* ``image_offsets`` turns a target's camera angles into the paper's Eq. 1-2
  offsets. Camera angles follow NAOqi: ``alpha`` positive to the left, ``beta``
  positive downwards. Eq. 1 is ``fx = (mu_x - F_x) / 56`` with panorama x
  growing to the left, so a face left of the image centre gives fx < 0, and
  ``fy = (mu_y - F_y) / 44`` with y growing upwards, so a face above the centre
  gives fy < 0. Unseen targets read (-1, -1).
* ``sound_state`` turns a body-relative sound bearing into theta = bearing/180
  in [-1, 1); no sound reads -2.
* ``sonar_state`` turns a sonar range in metres into d = r / 3 m in [0, 1];
  nothing in range reads 1.

Beyond the paper, a world may add a seventh value, the voice cue ``v``: 1 when
the held sound is a voice (someone calling), 0 for a noise or no sound. The 6-D
state cannot tell a caller from a door bang (docs/paper-interpretation.md, row
39); a policy that reads 7 values asks its world for the cue
(``TaskConfig.voice_cue``), and the paper-faithful ones never see it.

An eighth value, the motion cue ``m``, says whether the person the state holds
is walking: their ground speed over the last half second over 1.5 m/s, clipped to
[0, 1] (:class:`BodyMotion`). The 7-D state cannot tell someone passing close in
front from someone who stopped there; Pepper's people perception reports each
person's position in the world several times a second, so the robot computes
the cue as the worlds do (``TaskConfig.motion_cue``, which needs the voice cue:
the states nest, 6, 7, 8).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
from gymnasium import spaces

from pepper_mj import pepper

NOT_SEEN = -1.0
NO_SOUND = -2.0
OFFSET_LIMIT = 0.5

LOW = np.array([NOT_SEEN, NOT_SEEN, NOT_SEEN, NOT_SEEN, NO_SOUND, 0.0, 0.0, 0.0], dtype=np.float32)
HIGH = np.array([OFFSET_LIMIT, OFFSET_LIMIT, OFFSET_LIMIT, OFFSET_LIMIT, 1.0, 1.0, 1.0, 1.0], dtype=np.float32)
FIELDS = ("fx", "fy", "bx", "by", "theta", "d")
"""The paper's state."""
VOICE_FIELDS = (*FIELDS, "v")
"""The paper's state and the voice cue."""
MOTION_FIELDS = (*VOICE_FIELDS, "m")
"""The paper's state, the voice cue and the motion cue."""
STATES = (FIELDS, VOICE_FIELDS, MOTION_FIELDS)
"""Every state a policy may read, each the one before with one cue more."""
CUE_OPTIONS = {"v": "voice_cue", "m": "motion_cue"}
"""The world option (``WorldOptions``, ``TaskConfig``) that gives each cue."""


def state_fields(voice_cue: bool = False, motion_cue: bool = False) -> tuple[str, ...]:
    """The state a task with these cues gives (the motion cue comes only with the voice cue)."""
    return MOTION_FIELDS if motion_cue else VOICE_FIELDS if voice_cue else FIELDS


def state_of_size(n: int) -> tuple[str, ...]:
    """The state of ``n`` values (6, 7 or 8)."""
    for fields in STATES:
        if len(fields) == n:
            return fields
    raise ValueError(f"a state has 6 values {FIELDS}, 7 with the voice cue or 8 with the motion cue, not {n!r}")


def cue_options(fields: tuple[str, ...]) -> dict[str, bool]:
    """The world options that give a policy reading ``fields`` its state."""
    return {CUE_OPTIONS[f]: True for f in fields if f in CUE_OPTIONS}


def observation_space(fields: tuple[str, ...] = FIELDS) -> spaces.Box:
    """The Box every world declares as its observation space (6, 7 or 8 values)."""
    n = len(fields)
    return spaces.Box(LOW[:n], HIGH[:n], dtype=np.float32)


class Observation(NamedTuple):
    """One state with names; ``to_array(fields)`` gives the policy's input (6, 7 or 8 values)."""

    fx: float = NOT_SEEN
    fy: float = NOT_SEEN
    bx: float = NOT_SEEN
    by: float = NOT_SEEN
    theta: float = NO_SOUND
    d: float = 1.0
    v: float = 0.0
    """1 when the held sound is a voice; a 6-D state reads as 0."""
    m: float = 0.0
    """The held person's ground speed over the last half second / 1.5 m/s (:class:`BodyMotion`): 0 standing
    (or nobody held), 1 walking briskly or just come into view."""

    @property
    def face_seen(self) -> bool:
        return self.fx != NOT_SEEN or self.fy != NOT_SEEN

    @property
    def body_seen(self) -> bool:
        return self.bx != NOT_SEEN or self.by != NOT_SEEN

    @property
    def sound_heard(self) -> bool:
        return self.theta != NO_SOUND

    @property
    def voice_heard(self) -> bool:
        return self.sound_heard and self.v >= 0.5

    def to_array(self, fields: tuple[str, ...] = FIELDS) -> np.ndarray:
        """The values a policy reading ``fields`` (one of ``STATES``) takes, in order."""
        return np.array(self[: len(fields)], dtype=np.float32)

    @classmethod
    def from_array(cls, array: np.ndarray) -> Observation:
        values = np.asarray(array, dtype=np.float64).reshape(-1)
        if values.ndim != 1 or len(values) not in {len(f) for f in STATES}:
            raise ValueError(f"a state has 6 values {FIELDS}, 7 with the voice cue or 8 with the motion cue, got "
                             f"shape {np.shape(array)}")
        if not np.all(np.isfinite(values)):
            raise ValueError(f"a state must be finite, got {values.tolist()}")
        return cls(*(float(v) for v in values))


def image_offsets(alpha_deg: float | None, beta_deg: float | None) -> tuple[float, float]:
    """Eq. 1-2 offsets of a target seen at camera angles (alpha left+, beta down+).

    ``None`` (not seen) or a non-finite angle gives (-1, -1). Offsets are
    clipped to +-0.5: the camera's 56.3 deg width slightly exceeds the paper's
    56 deg normaliser.
    """
    if alpha_deg is None or beta_deg is None or not (math.isfinite(alpha_deg) and math.isfinite(beta_deg)):
        return NOT_SEEN, NOT_SEEN
    x = -alpha_deg / pepper.OFFSET_NORMALISER_X_DEG
    y = beta_deg / pepper.OFFSET_NORMALISER_Y_DEG
    return min(max(x, -OFFSET_LIMIT), OFFSET_LIMIT), min(max(y, -OFFSET_LIMIT), OFFSET_LIMIT)


def offset_angles(x: float, y: float) -> tuple[float, float]:
    """The inverse of Eq. 1-2 (before clipping): camera angles (alpha left+, beta down+, deg) of the
    normalised offsets (x, y)."""
    return -x * pepper.OFFSET_NORMALISER_X_DEG, y * pepper.OFFSET_NORMALISER_Y_DEG


def sound_state(bearing_deg: float | None) -> float:
    """theta = body-relative sound bearing / 180 (positive = left); None gives -2."""
    if bearing_deg is None or not math.isfinite(bearing_deg):
        return NO_SOUND
    return pepper.wrap_deg(bearing_deg) / 180.0


def theta_bearing_deg(theta: float) -> float:
    """The inverse of ``sound_state``: the body-relative sound bearing (deg, left +) theta stands for."""
    return theta * 180.0


def sonar_state(range_m: float | None) -> float:
    """d = r / 3 m clipped to [0, 1]; None (nothing in range) gives 1."""
    if range_m is None or not math.isfinite(range_m):
        return 1.0
    return min(max(range_m / pepper.SONAR_NORMALISER_M, 0.0), 1.0)


OWN_BODY_ELEVATION_DEG = -70.0
"""Sound from further below the head than this comes from the robot itself: its neck and wheel motors
sit 75-90 deg below its microphones, while a person's mouth, or a sound even on the floor half a metre
away, is less than 67 deg below them (and a small array's elevation errs by up to 20 deg in a
corridor's reflections, docs/hearing.md)."""


def from_own_body(elevation_deg: float) -> bool:
    """Whether a sound reading (its elevation in the head frame) is the robot's own noise, which the
    state never holds."""
    return elevation_deg < OWN_BODY_ELEVATION_DEG


SOUND_HOLD_S = 15.0
"""How long a held sound lasts after its last reading (the robot bridge's and a hall's)."""


class SoundHold:
    """The sound bearing the state holds: the readings of one sound, fused, until a new sound comes.

    Readings are bearings in a frame fixed to the world (the odometry frame),
    so turning the body afterwards changes theta as it should. Readings closer
    than ``gap_s`` to the previous one belong to the same sound and are
    averaged on the circle (NAOqi reports one reading per 170 ms buffer, each
    with its own error, about 10-20 deg); a reading after a longer silence
    starts a new sound. Beyond the paper, which holds the last reading: with
    10 deg of noise per reading, averaging the five or six readings of a one-
    second call narrows the error to about 4 deg.
    """

    def __init__(self, gap_s: float = 0.6) -> None:
        self.gap_s = gap_s
        self.clear()

    def clear(self) -> None:
        self._sum = np.zeros(2)
        self._last_s: float | None = None
        self.voice = False
        """Whether the held sound is a voice (a reading of it was heard as speech)."""

    def add(self, time_s: float, world_bearing_deg: float, voice: bool = False) -> None:
        if self._last_s is None or time_s - self._last_s > self.gap_s:
            self._sum = np.zeros(2)
            self.voice = False
        angle = pepper.rad(world_bearing_deg)
        self._sum += (math.cos(angle), math.sin(angle))
        self._last_s = time_s
        self.voice = self.voice or voice

    @property
    def last_s(self) -> float | None:
        return self._last_s

    def expire(self, now_s: float, after_s: float = SOUND_HOLD_S) -> None:
        """Drop the held sound once ``after_s`` have passed since its last reading (a call long over
        is no reason to turn)."""
        if self._last_s is not None and now_s - self._last_s > after_s:
            self.clear()

    def world_bearing_deg(self) -> float | None:
        if self._last_s is None or not np.any(self._sum):
            return None
        return pepper.deg(math.atan2(self._sum[1], self._sum[0]))

    def body_bearing_deg(self, body_yaw_deg: float) -> float | None:
        """The held sound relative to the body now (None when nothing is held)."""
        world = self.world_bearing_deg()
        return None if world is None else pepper.wrap_deg(world - body_yaw_deg)


Angles = tuple[float, float]


def sensed_state(
    face: Angles | None, body: Angles | None, sound_bearing_deg: float | None, sonar_m: float | None,
    voice: bool = False, motion: float = 0.0,
) -> Observation:
    """The state from what the sensors report: face and body camera angles (deg, NAOqi signs),
    the body-relative sound bearing (deg), the sonar range (m), whether the sound is a voice and the
    held person's motion cue (:class:`BodyMotion`); None for anything absent. The MuJoCo world and the
    robot bridge both build their state here."""
    fx, fy = image_offsets(*face) if face is not None else (NOT_SEEN, NOT_SEEN)
    bx, by = image_offsets(*body) if body is not None else (NOT_SEEN, NOT_SEEN)
    theta = sound_state(sound_bearing_deg)
    held = face is not None or body is not None
    return Observation(fx, fy, bx, by, theta, sonar_state(sonar_m), float(voice and theta != NO_SOUND),
                       motion if held else 0.0)


MOTION_WINDOW_S = 0.5
"""The motion cue is the held person's speed over this long: a step (about 0.5 s) is how long someone
who stopped has stood before the robot may greet them (each second of the window adds most of a second
to every wait: someone walking at 1.2 m/s reads as standing 0.8 windows after they stopped), and over
half a second a tracker's jitter of a few centimetres stays below ``STILL_MPS``."""
MOTION_FULL_MPS = 1.5
"""The speed that reads m = 1 (a brisk walk; recorded pedestrians walk 1.1-1.5 m/s)."""
MOTION_JUMP_MPS = 4.0
"""Between two reports nobody moves faster: a jump this fast is another person under the same label
(a world re-filling a person slot, a tracker swapping identities), whose motion starts afresh."""
STILL_MPS = 0.25
"""A person moving slower than this over the window stands (m <= STILL_MPS / MOTION_FULL_MPS): the
recorded halls' stop is below 0.2 m/s, and a real tracker's position jitters by a few centimetres."""
STILL_M = STILL_MPS / MOTION_FULL_MPS


class BodyMotion:
    """The motion cue m of the person the state holds, from their positions in a frame fixed to the
    world (MuJoCo's world, a hall's floor, NAOqi's FRAME_WORLD; the robot's own turns do not move it).

    ``update(time_s, who, xy)`` takes each report: ``who`` labels the person (a scene's or a hall
    slot's index, NAOqi's person ID; None when the state holds nobody) and ``xy`` their floor position.
    m is the distance from the oldest report within ``MOTION_WINDOW_S`` to the newest over the time
    between them, over ``MOTION_FULL_MPS``, clipped to [0, 1]. A person seen only once (just come into
    view, or a label that jumped) reads 1: nobody has seen them stand yet. Nobody held reads 0, and
    whom it held is kept a window long: the same label back within it is the same person, whose
    reports go on (a one-report loss at the edge of the view does not make a stander new again).
    """

    def __init__(self, window_s: float = MOTION_WINDOW_S) -> None:
        self.window_s = window_s
        self.clear()

    def clear(self) -> None:
        self._who: object = None
        self._reports: deque[tuple[float, float, float]] = deque()

    def forget(self, gone: Callable[[Any], bool]) -> None:
        """Start afresh if the label held now is ``gone`` (a slot re-filled with someone else)."""
        if self._who is not None and gone(self._who):
            self.clear()

    def update(self, time_s: float, who: object, xy: tuple[float, float] | np.ndarray | None) -> float:
        if who is None or xy is None:
            return 0.0
        x, y = float(xy[0]), float(xy[1])
        reports = self._reports
        if who != self._who or not (math.isfinite(x) and math.isfinite(y)):
            reports.clear()
        elif reports:
            t1, x1, y1 = reports[-1]
            if time_s <= t1:  # the same moment reported again (its position read later): the first stands
                return self._cue(t1)
            if time_s - t1 > self.window_s + 1e-6:  # out of sight longer than the window: anew
                reports.clear()
            elif math.hypot(x - x1, y - y1) > MOTION_JUMP_MPS * (time_s - t1):
                reports.clear()
        self._who = who
        if not (math.isfinite(x) and math.isfinite(y)):
            return 1.0
        reports.append((time_s, x, y))
        while len(reports) > 2 and reports[1][0] <= time_s - self.window_s + 1e-6:
            reports.popleft()
        return self._cue(time_s)

    def _cue(self, time_s: float) -> float:
        """m from the oldest report kept to the newest, at ``time_s``."""
        reports = self._reports
        if len(reports) < 2:
            return 1.0
        (t0, x0, y0), (_, x, y) = reports[0], reports[-1]
        return min(math.hypot(x - x0, y - y0) / (time_s - t0) / MOTION_FULL_MPS, 1.0)
