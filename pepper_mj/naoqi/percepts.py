"""NAOqi's memory values turned into the 6-D state, with the functions every world uses.

Inputs are the raw values of ``ALMemory.getData`` (documented formats in
../shared/reference, NAOqi 2.5/2.9):

* ``ALSoundLocalization/SoundLocated``: ``[[sec, usec], [azimuth, elevation,
  confidence, energy], head Position6D in FRAME_TORSO, head Position6D in
  FRAME_ROBOT]`` — the azimuth is in the head frame at capture time; adding the
  head's yaw in the robot frame (the last Position6D's wz) gives the bearing
  from the body, theta's definition.
* ``FaceDetected``: ``[TimeStamp, [FaceInfo..., RecoInfo], CameraPose_InTorso,
  CameraPose_InRobot, Camera_Id]`` with ``FaceInfo = [[0, alpha, beta, sizeX,
  sizeY], ExtraInfo]``; camera angles in radians, alpha positive left, beta
  positive down; ``[]`` when no face.
* ``PeoplePerception/PeopleDetected``: ``[[sec, usec], [[Id, Distance,
  PitchAngleInImage, YawAngleInImage]...], ...]``; per person
  ``PeoplePerception/Person/<Id>/PositionInWorldFrame``: ``[x, y, z]`` in metres in
  FRAME_WORLD (the motion cue's input: the robot's own turns do not move it).
* the front sonar value in metres.

Anything malformed, non-finite or out of range counts as absent: the state
is always finite and inside the observation space.

The encoders at the end write the same formats: the virtual robot fills its
ALMemory with them, so each format is written down once, decoder beside
encoder (``tests/test_naoqi_percepts.py`` round-trips them).
"""

from __future__ import annotations

import math
from typing import Any

from pepper_mj import pepper
from pepper_mj.naoqi import keys
from pepper_mj.observation import Observation, from_own_body, sensed_state
from pepper_mj.sensors import MODEL_CONFIDENCE, MODEL_ENERGY

MAX_CAMERA_ANGLE_RAD = math.radians(90.0)


def _number(value: Any) -> float | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    number = float(value)
    return number if math.isfinite(number) else None


def _angles(alpha: Any, beta: Any) -> tuple[float, float] | None:
    a, b = _number(alpha), _number(beta)
    if a is None or b is None or abs(a) > MAX_CAMERA_ANGLE_RAD or abs(b) > MAX_CAMERA_ANGLE_RAD:
        return None
    return pepper.deg(a), pepper.deg(b)


def _nearest(candidates: list[tuple[tuple[float, float] | None, float]], far_first: bool) -> int | None:
    """The index of the nearest candidate with angles: candidates are (angles, key), the key a distance
    (``far_first``: smallest wins) or an apparent size (largest wins); ties go to the centre."""
    seen = [(i, angles, key) for i, (angles, key) in enumerate(candidates) if angles is not None]
    if not seen:
        return None
    return min(seen, key=lambda c: (c[2] if far_first else -c[2], abs(c[1][0])))[0]


def face_angles(face_detected: Any) -> tuple[float, float] | None:
    """(alpha, beta) in degrees of the nearest face (the largest in the image; of equal ones the
    nearest the centre), or None: the who-to-greet rule attends the nearest person in view."""
    try:
        faces = face_detected[1][:-1]  # the last entry is Time_Filtered_Reco_Info
        candidates = [(_angles(f[0][1], f[0][2]), _number(f[0][3]) or 0.0) for f in faces
                      if isinstance(f, (list, tuple))]
    except (TypeError, IndexError, KeyError):
        return None
    nearest = _nearest(candidates, far_first=False)
    return None if nearest is None else candidates[nearest][0]


def body_angles(people_detected: Any) -> tuple[float, float] | None:
    """(yaw, pitch) image angles in degrees of the nearest person (PeopleDetected's distance; of
    equal ones the nearest the centre), or None."""
    nearest = nearest_body(people_detected)
    return None if nearest is None else nearest[0]


def nearest_body(people_detected: Any) -> tuple[tuple[float, float], int | None] | None:
    """The nearest person's (yaw, pitch) image angles (as :func:`body_angles`) and PeopleDetected's Id
    of them (None when it is no whole number), or None when nobody is detected."""
    try:
        people = [p for p in people_detected[1] if isinstance(p, (list, tuple))]
        candidates = [(_angles(p[3], p[2]), _number(p[1]) or math.inf) for p in people]
    except (TypeError, IndexError, KeyError):
        return None
    nearest = _nearest(candidates, far_first=True)
    if nearest is None:
        return None
    who = _number(people[nearest][0])
    return candidates[nearest][0], int(who) if who is not None and who == int(who) else None  # type: ignore[return-value]


def person_position_key(person_id: int) -> str:
    """The memory key of a tracked person's position in FRAME_WORLD."""
    return f"PeoplePerception/Person/{person_id}/PositionInWorldFrame"


def floor_position(position_in_world: Any) -> tuple[float, float] | None:
    """(x, y) in metres of a ``PositionInWorldFrame`` value, or None when it is not three finite numbers."""
    try:
        xyz = [_number(v) for v in position_in_world]
    except TypeError:
        return None
    if len(xyz) != 3 or any(v is None or abs(v) > 1e4 for v in xyz):
        return None
    return xyz[0], xyz[1]  # type: ignore[return-value]


def sound_bearing_deg(sound_located: Any) -> float | None:
    """Bearing of the located sound from the body (degrees, left +), or None."""
    try:
        azimuth = _number(sound_located[1][0])
        head_yaw = _number(sound_located[3][5])
    except (TypeError, IndexError, KeyError):
        return None
    if azimuth is None or head_yaw is None:
        return None
    return pepper.wrap_deg(pepper.deg(azimuth + head_yaw))


def own_body_sound(sound_located: Any) -> bool:
    """Whether a reading comes from below the head, where the robot's own motors are
    (``observation.from_own_body``): a valid reading the state does not hold. No elevation (or
    one that is no number) counts as level."""
    try:
        elevation = _number(sound_located[1][1])
    except (TypeError, IndexError, KeyError):
        return False
    return elevation is not None and from_own_body(pepper.deg(elevation))


def sonar_m(value: Any) -> float | None:
    """The front sonar's reading in metres, or None when absent or implausible."""
    number = _number(value)
    return number if number is not None and 0.0 <= number <= 10.0 else None


def speech_detected(value: Any) -> bool | None:
    """ALSpeechRecognition's SpeechDetected: True while it hears a voice, False after, None when absent
    or malformed."""
    number = _number(value)
    return None if number not in (0.0, 1.0) else number == 1.0


def timestamp_s(value: Any) -> float | None:
    """The ``[sec, usec]`` timestamp a FaceDetected, PeopleDetected or SoundLocated value starts with."""
    try:
        sec, usec = _number(value[0][0]), _number(value[0][1])
    except (TypeError, IndexError, KeyError):
        return None
    if sec is None or usec is None or sec < 0 or not 0 <= usec < 1e6:
        return None
    return sec + usec * 1e-6


def _empty_detection(value: Any) -> bool:
    """A valid "nothing seen": FaceDetected ``[]``, or a timestamped value with an empty list."""
    if isinstance(value, (list, tuple)) and len(value) == 0:
        return True
    try:
        return timestamp_s(value) is not None and isinstance(value[1], (list, tuple)) and len(value[1]) == 0
    except (TypeError, IndexError, KeyError):
        return False


def malformed_keys(values: dict[str, Any]) -> list[str]:
    """Keys whose value is present but unusable (wrong shape, non-finite, out of range): a fault,
    unlike a key that is merely absent (None) or a valid "nothing seen"."""
    parsers = {
        keys.SOUND_LOCATED: lambda v: sound_bearing_deg(v) is not None and timestamp_s(v) is not None,
        keys.FACE_DETECTED: lambda v: _empty_detection(v)
        or (face_angles(v) is not None and timestamp_s(v) is not None),
        keys.PEOPLE_DETECTED: lambda v: _empty_detection(v)
        or (body_angles(v) is not None and timestamp_s(v) is not None),
        keys.SONAR_FRONT: lambda v: sonar_m(v) is not None,
        keys.SPEECH_DETECTED: lambda v: speech_detected(v) is not None,
    }
    return [key for key, ok in parsers.items() if values.get(key) is not None and not ok(values[key])]


def state_from_memory(sound_located: Any, face_detected: Any, people_detected: Any, sonar: Any,
                      speech: Any = None) -> Observation:
    """The state from the memory values (each may be missing or malformed): a located sound heard
    while SpeechDetected is 1 is a voice."""
    sound = None if own_body_sound(sound_located) else sound_bearing_deg(sound_located)
    return sensed_state(
        face_angles(face_detected), body_angles(people_detected), sound, sonar_m(sonar), bool(speech_detected(speech)),
    )


# -- encoders: what the extractors write (the virtual robot's side) ------------------------------
Stamp = list[int]
Pose6D = list[float]
FACE_SIZE_RAD = 0.12  # ShapeInfo sizeX, sizeY of a face about 1.5 m away
PERSON_DISTANCE_M = 1.5  # PeopleDetected's distance field (unused by the bridge)


def stamp_value(seconds: float) -> Stamp:
    """NAOqi's ``[sec, usec]`` timestamp."""
    return [int(seconds), int((seconds - int(seconds)) * 1e6)]


def face_detected_value(stamp: Stamp, face_deg: tuple[float, float] | None, camera: Pose6D) -> list:
    """FaceDetected for one face at camera angles (alpha, beta) in degrees, or ``[]`` for none."""
    if face_deg is None:
        return []
    shape = [0, pepper.rad(face_deg[0]), pepper.rad(face_deg[1]), FACE_SIZE_RAD, FACE_SIZE_RAD]
    faces = [[shape, [0, [], [], [], []]], [4, []]]  # one FaceInfo, then Time_Filtered_Reco_Info
    return [stamp, faces, camera, camera, 0]


def people_detected_value(stamp: Stamp, body_deg: tuple[float, float] | None, camera: Pose6D,
                          person_id: int = 1) -> list:
    """PeoplePerception/PeopleDetected for one person (``person_id``) at image angles (yaw, pitch) in degrees."""
    people = [] if body_deg is None else [[person_id, PERSON_DISTANCE_M, pepper.rad(body_deg[1]),
                                           pepper.rad(body_deg[0])]]
    return [stamp, people, camera, camera, 0]


def person_position_value(xyz: Any) -> list[float]:
    """A person's ``PositionInWorldFrame``: [x, y, z] in metres."""
    return [float(v) for v in xyz]


def sound_located_value(stamp: Stamp, azimuth_deg: float, head: Pose6D, elevation_deg: float = 0.0,
                        confidence: float = MODEL_CONFIDENCE, energy: float = MODEL_ENERGY) -> list:
    """ALSoundLocalization/SoundLocated: a source at ``azimuth_deg`` (and ``elevation_deg``) in the
    head frame, heard with the head at ``head`` (Position6D in the torso and the robot frame alike:
    no torso motion)."""
    return [stamp, [pepper.rad(azimuth_deg), pepper.rad(elevation_deg), confidence, energy], head, head]


def speech_detected_value(voice: bool) -> int:
    """ALSpeechRecognition's SpeechDetected key for a reading of a voice (1) or of a noise (0)."""
    return int(voice)


def sonar_value(range_m: float | None) -> float:
    """The front sonar key: metres to two decimals, or what it holds when nothing is in range."""
    return pepper.SONAR_NOTHING_READING_M if range_m is None else round(range_m, 2)
