"""Explicit scenes from plain data (``reset(options={"scene": {...}})`` and scene files), validated.

Errors name the key at fault. Who is to be greeted comes from the
who-to-greet rule unless the data names a ``target`` or an ``expected`` outcome.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from pepper_mj import pepper
from pepper_mj.scenes.people import Obstacle, Person, Sound
from pepper_mj.scenes.scene import Scene, expected_outcome, who_to_greet
from pepper_mj.task import Outcome

_PERSON_FIELDS = {
    "azimuth_deg": (None, -1e9, 1e9),
    "distance_m": (None, 0.3, 20.0),
    "height_m": (1.70, 0.5, 2.5),
    "build": (1.0, 0.5, 2.0),
    "facing_deg": (0.0, -1e9, 1e9),
    "speed_mps": (0.0, 0.0, 3.0),
}
_SOUND_FIELDS = {"azimuth_deg": (None, -1e9, 1e9), "distance_m": (2.0, 0.3, 20.0), "height_m": (1.0, 0.0, 3.0)}
SCENE_DATA_KEYS = ("people", "sounds", "obstacles", "expected", "target")


def _number(value: object, where: str, low: float, high: float) -> float:
    """A finite number (numpy's scalars too) within [low, high]."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise ValueError(f"{where} must be a finite number, got {value!r}")
    if not low <= value <= high:
        raise ValueError(f"{where} must be within [{low:g}, {high:g}], got {value!r}")
    return float(value)  # type: ignore[arg-type]


def _fields(entry: object, where: str, fields: dict, extra: tuple[str, ...] = ()) -> dict:
    if not isinstance(entry, dict):
        raise ValueError(f"{where} must be a table of keys, got {entry!r}")
    unknown = set(entry) - set(fields) - set(extra)
    if unknown:
        raise ValueError(f"{where}: unknown key {sorted(unknown)[0]!r} (known: {', '.join([*fields, *extra])})")
    values = {}
    for key, (default, low, high) in fields.items():
        if key not in entry:
            if default is None:
                raise ValueError(f"{where}.{key} is required")
            values[key] = default
        else:
            values[key] = _number(entry[key], f"{where}.{key}", low, high)
    return values


def _vector(value: object, where: str, positive: bool) -> tuple[float, float, float]:
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise ValueError(f"{where} must be three numbers, got {value!r}")
    low = 1e-3 if positive else -1e3
    return tuple(_number(v, f"{where}[{i}]", low, 1e3) for i, v in enumerate(value))  # type: ignore[return-value]


def _person(entry: object, where: str) -> Person:
    values = _fields(entry, where, _PERSON_FIELDS, ("speaking", "waypoints"))
    speaking = entry.get("speaking", False)  # type: ignore[union-attr]
    if not isinstance(speaking, bool):
        raise ValueError(f"{where}.speaking must be true or false, got {speaking!r}")
    waypoints = entry.get("waypoints", [])  # type: ignore[union-attr]
    if not isinstance(waypoints, (list, tuple)):
        raise ValueError(f"{where}.waypoints must be a list of [azimuth_deg, distance_m]")
    points = []
    for j, point in enumerate(waypoints):
        at = f"{where}.waypoints[{j}]"
        if not isinstance(point, (list, tuple)) or len(point) != 2:
            raise ValueError(f"{at} must be [azimuth_deg, distance_m], got {point!r}")
        points.append((_number(point[0], at + "[0]", -1e9, 1e9), _number(point[1], at + "[1]", 0.3, 20.0)))
    if points and values["speed_mps"] <= 0:
        raise ValueError(f"{where}.speed_mps must be positive for a person with waypoints")
    return Person(speaking=speaking, waypoints=tuple(points), **values)


def scene_from_dict(spec_: dict, where: str = "scene") -> Scene:
    """Validate and build a :class:`Scene`; errors name the key at fault.

    ``{"people": [{"azimuth_deg", "distance_m", "height_m"?, "speaking"?, "build"?, "facing_deg"?}],
    "sounds": [{"azimuth_deg", "distance_m"?, "height_m"?}], "obstacles": [{"center": [x, y, z],
    "size": [hx, hy, hz]}], "expected"?: outcome}`` with azimuths relative to the robot's start
    heading (positive left) and obstacles in its start frame (x forward, y left, z up).
    """
    if not isinstance(spec_, dict):
        raise ValueError(f"{where} must be a table, got {type(spec_).__name__}")
    unknown = set(spec_) - set(SCENE_DATA_KEYS)
    if unknown:
        raise ValueError(f"{where}: unknown key {sorted(unknown)[0]!r} (known: {', '.join(SCENE_DATA_KEYS)})")
    lists = {}
    limits = {"people": pepper.MAX_PEOPLE, "sounds": pepper.MAX_SOUNDS, "obstacles": pepper.MAX_OBSTACLES}
    for key, most in limits.items():
        value = spec_.get(key, [])
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"{where}.{key} must be a list, got {value!r}")
        if len(value) > most:
            raise ValueError(f"{where}.{key}: a scene holds at most {most} {key} (the MuJoCo scene's slots), "
                             f"got {len(value)}")
        lists[key] = value
    people = [_person(entry, f"{where}.people[{i}]") for i, entry in enumerate(lists["people"])]
    sounds = [Sound(**_fields(e, f"{where}.sounds[{i}]", _SOUND_FIELDS)) for i, e in enumerate(lists["sounds"])]
    obstacles = []
    for i, entry in enumerate(lists["obstacles"]):
        if not isinstance(entry, dict) or set(entry) != {"center", "size"}:
            raise ValueError(f"{where}.obstacles[{i}] needs exactly the keys 'center' and 'size', got {entry!r}")
        obstacles.append(Obstacle(_vector(entry["center"], f"{where}.obstacles[{i}].center", False),
                                  _vector(entry["size"], f"{where}.obstacles[{i}].size", True)))
    scene = Scene(people=tuple(people), sounds=tuple(sounds), obstacles=tuple(obstacles))
    target, expected = who_to_greet(scene)
    if "target" in spec_:
        target = _target(spec_["target"], len(people), where)
        if "expected" not in spec_:
            expected = expected_outcome(people[target]) if target is not None else expected
    if "expected" in spec_:
        names = {o.value: o for o in (Outcome.INTERACTED, Outcome.WATCHING, Outcome.RETURNED, Outcome.IDLE)}
        if not isinstance(spec_["expected"], str) or spec_["expected"] not in names:
            raise ValueError(f"{where}.expected must be one of {', '.join(names)}, got {spec_['expected']!r}")
        expected = names[spec_["expected"]]
        if expected in (Outcome.RETURNED, Outcome.IDLE) and "target" not in spec_:
            target = None  # a return or a wait concerns nobody
        if expected in (Outcome.INTERACTED, Outcome.WATCHING) and target is None:
            raise ValueError(f"{where}.expected = {expected.value!r} concerns a person, but the who-to-greet rule "
                             "finds nobody to attend from where the robot starts (no caller, nobody in view): name "
                             "them with target (someone who walks in is judged where they stop)")
    return Scene(scene.people, scene.sounds, scene.obstacles, expected=expected, scenario=0, target=target)


def _target(value: object, people: int, where: str) -> int | None:
    """A scene's ``target``: the index of one of its people (or ``false`` for nobody)."""
    if value is False:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{where}.target must be a person index (0 for the first), got {value!r}")
    if people == 0:
        raise ValueError(f"{where}.target names person {value}, but the scene has no people")
    if not 0 <= int(value) < people:
        raise ValueError(f"{where}.target must be a person index 0..{people - 1}, got {value!r}")
    return int(value)
