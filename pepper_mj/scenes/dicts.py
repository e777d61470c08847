"""Explicit scenes from plain data (``reset(options={"scene": {...}})`` and scene files), validated.

People, sounds and obstacles are read as their dataclasses' tables (the bounds beside each field,
:func:`pepper_mj.settings.from_table`); a mistake is a :class:`~pepper_mj.checks.SettingError` at its
key path. Who is to be greeted comes from the
who-to-greet rule unless the data names a ``target`` or an ``expected`` outcome.
"""

from __future__ import annotations

import numpy as np

from pepper_mj import pepper
from pepper_mj.checks import SettingError, join, number
from pepper_mj.scenes.people import Obstacle, Person, Sound
from pepper_mj.scenes.scene import Scene, expected_outcome, who_to_greet
from pepper_mj.scenes.walking import bearing_point
from pepper_mj.settings import from_table
from pepper_mj.task import Outcome

SCENE_DATA_KEYS = ("people", "sounds", "obstacles", "expected", "target")
WAYPOINT = (("azimuth_deg", -1e9, 1e9), ("distance_m", 0.3, 20.0))
"""A waypoint's two numbers, bounded as a person's own."""


def _person(entry: object, where: str) -> Person:
    """A person from plain data: the fields of :class:`Person`, each within its bounds, and its waypoints."""
    person = from_table(Person, entry, where, checked=True)
    for j, point in enumerate(person.waypoints):
        for k, ((_, low, high), value) in enumerate(zip(WAYPOINT, point, strict=True)):
            number(value, f"{where}.waypoints[{j}][{k}]", low, high)
    if person.waypoints and person.speed_mps <= 0:
        raise SettingError(join(where, "speed_mps"), "must be positive for a person with waypoints")
    return person


def scene_from_dict(spec_: dict, where: str = "scene") -> Scene:
    """Validate and build a :class:`Scene`; errors name the key at fault.

    ``{"people": [{"azimuth_deg", "distance_m", "height_m"?, "speaking"?, "build"?, "facing_deg"?}],
    "sounds": [{"azimuth_deg", "distance_m"?, "height_m"?}], "obstacles": [{"center": [x, y, z],
    "size": [hx, hy, hz]}], "expected"?: outcome}`` with azimuths relative to the robot's start
    heading (positive left) and obstacles in its start frame (x forward, y left, z up).
    """
    if not isinstance(spec_, dict):
        raise SettingError(where, f"must be a table, got {type(spec_).__name__}")
    unknown = set(spec_) - set(SCENE_DATA_KEYS)
    if unknown:
        raise SettingError(join(where, sorted(unknown)[0]), f"unknown key (known: {', '.join(SCENE_DATA_KEYS)})")
    lists = {}
    limits = {"people": pepper.MAX_PEOPLE, "sounds": pepper.MAX_SOUNDS, "obstacles": pepper.MAX_OBSTACLES}
    for key, most in limits.items():
        value = spec_.get(key, [])
        if not isinstance(value, (list, tuple)):
            raise SettingError(join(where, key), f"must be a list, got {value!r}")
        if len(value) > most:
            raise SettingError(join(where, key), f"a scene holds at most {most} {key} (the MuJoCo scene's slots), "
                               f"got {len(value)}")
        lists[key] = value
    people = [_person(entry, f"{where}.people[{i}]") for i, entry in enumerate(lists["people"])]
    sounds = [from_table(Sound, e, f"{where}.sounds[{i}]", checked=True) for i, e in enumerate(lists["sounds"])]
    obstacles = [from_table(Obstacle, e, f"{where}.obstacles[{i}]", checked=True)
                 for i, e in enumerate(lists["obstacles"])]
    _check_clear(people, obstacles, where)
    scene = Scene(people=tuple(people), sounds=tuple(sounds), obstacles=tuple(obstacles))
    target, expected = who_to_greet(scene)
    if "target" in spec_:
        target = _target(spec_["target"], len(people), where)
        if "expected" not in spec_:
            expected = expected_outcome(people[target]) if target is not None else expected
    if "expected" in spec_:
        names = {o.value: o for o in (Outcome.INTERACTED, Outcome.WATCHING, Outcome.RETURNED, Outcome.IDLE)}
        if not isinstance(spec_["expected"], str) or spec_["expected"] not in names:
            raise SettingError(join(where, "expected"), f"must be one of {', '.join(names)}, got {spec_['expected']!r}")
        expected = names[spec_["expected"]]
        if expected in (Outcome.RETURNED, Outcome.IDLE) and "target" not in spec_:
            target = None  # a return or a wait concerns nobody
        if expected in (Outcome.INTERACTED, Outcome.WATCHING) and target is None:
            raise SettingError(join(where, "expected"), f"{expected.value!r} concerns a person, but the who-to-greet "
                               "rule finds nobody to attend from where the robot starts (no caller, nobody in view): "
                               "name them with target (someone who walks in is judged where they stop)")
    return Scene(scene.people, scene.sounds, scene.obstacles, expected=expected, scenario=0, target=target)


ROBOT_HEIGHT_M = 1.2
"""Pepper's height: an obstacle whose box holds the robot's axis below it encloses the robot."""


def _check_clear(people: list[Person], obstacles: list[Obstacle], where: str) -> None:
    """No obstacle encloses the robot or a person where they start (a scene the robot wins by seeing nobody)."""
    for i, box in enumerate(obstacles):
        if _holds(box, 0.0, 0.0, ROBOT_HEIGHT_M):
            raise SettingError(f"{where}.obstacles[{i}]", "encloses the robot (a box around its axis)")
        for j, person in enumerate(people):
            x, y = bearing_point(person.azimuth_deg, person.distance_m)
            if _holds(box, float(x), float(y), person.height_m):
                raise SettingError(f"{where}.obstacles[{i}]", f"encloses person {j} where they stand")


def _holds(box: Obstacle, x: float, y: float, top_m: float) -> bool:
    """The box holds the vertical axis at (x, y) somewhere between the floor and ``top_m``."""
    (cx, cy, cz), (sx, sy, sz) = box.center, box.size
    return abs(x - cx) <= sx and abs(y - cy) <= sy and cz - sz <= top_m and cz + sz >= 0.0


def _target(value: object, people: int, where: str) -> int | None:
    """A scene's ``target``: the index of one of its people (or ``false`` for nobody)."""
    if value is False:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise SettingError(join(where, "target"), f"must be a person index (0 for the first), got {value!r}")
    if people == 0:
        raise SettingError(join(where, "target"), f"names person {value}, but the scene has no people")
    if not 0 <= int(value) < people:
        raise SettingError(join(where, "target"), f"must be a person index 0..{people - 1}, got {value!r}")
    return int(value)
