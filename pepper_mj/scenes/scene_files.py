"""Scene files: TOML descriptions of scenes and scene families (docs/scene-files.md).

Each ``[[scene]]`` table is a family: its people, sounds and obstacles, the
sensor model and the outcome expected. Any number may be given as
``[low, high]``: it is drawn uniformly for every episode, so one table
describes a family of scenes. ``scenario = k`` draws from the paper's
scenario k instead. A malformed file is refused as a whole, with its line and
key named, before anything runs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from pepper_mj.checks import SettingError, check_magnitudes, in_file, join, read_toml
from pepper_mj.files import bundled_files, named_file
from pepper_mj.hearing.room import Room
from pepper_mj.scenes.dicts import scene_from_dict
from pepper_mj.scenes.paper import DEFAULT_SAMPLER, sample_scene
from pepper_mj.scenes.scene import Scene, check_scenario
from pepper_mj.sensors import SoundModel
from pepper_mj.settings import refusal

SCENE_KEYS = {"name", "expected", "target", "keep_waiting", "scenario", "sensors", "room", "people", "sounds",
              "obstacles"}
SENSOR_KEYS = {"sound_noise_deg": "noise_deg", "front_back_confusion": "front_back_confusion",
               "sound_dropout": "dropout", "speech_s": "speech_s"}
ROOM_KEYS = ("size_m", "rt60_s", "noise_db", "robot_m")
VECTOR_KEYS = {"center", "size", "size_m", "robot_m"}
OUTCOMES = ("interacted", "watching", "returned", "idle")


class SceneFileError(ValueError):
    """A scene file that cannot be used; the message names the file, line and key."""


@dataclass(frozen=True)
class SceneFamily:
    """One ``[[scene]]`` table: how to draw an episode's scene, with its sensors and task options."""

    name: str
    index: int = 0
    spec: dict[str, Any] = field(default_factory=dict)
    scenario: int | None = None
    expected: str | None = None
    keep_waiting: bool = False
    sensors: dict[str, Any] = field(default_factory=dict)
    """The family's sensors table (numbers or [low, high] ranges; empty: the world's own)."""
    target: int | bool | None = None
    where: str = ""
    room_table: dict[str, Any] = field(default_factory=dict)
    """The family's room table (numbers, vectors or [low, high] ranges; empty: the world's own room)."""

    def sample(self, rng: np.random.Generator) -> Scene:
        """Draw one episode's scene (ranges resolved with ``rng``), with the family's sensors and
        waiting rule."""
        if self.scenario is not None:
            scene = sample_scene(self.scenario, rng, DEFAULT_SAMPLER)
        else:
            spec = _resolve(self.spec, _uniform(rng))
            if self.expected is not None:
                spec["expected"] = self.expected
            if self.target is not None:
                spec["target"] = self.target
            scene = scene_from_dict(spec, self.where or f"scene[{self.index}]")
        return replace(scene, sound=self.sound(rng), room=self.room(rng), keep_waiting=self.keep_waiting)

    def sound(self, rng: np.random.Generator | None = None) -> SoundModel | None:
        """The sound model of one episode (ranges drawn with ``rng``; None: no sensors table)."""
        if not self.sensors:
            return None
        values = _resolve(self.sensors, _uniform(rng)) if rng is not None else self.sensors
        return SoundModel(**{SENSOR_KEYS[k]: float(v) for k, v in values.items()})


    def room(self, rng: np.random.Generator | None = None) -> Room | None:
        """The room of one episode (ranges drawn with ``rng``; None: no room table)."""
        if not self.room_table:
            return None
        values = _resolve(self.room_table, _uniform(rng)) if rng is not None else self.room_table
        return _room(values)


def _room(values: dict[str, Any]) -> Room:
    return Room(**{k: tuple(float(c) for c in v) if isinstance(v, list) else float(v) for k, v in values.items()})


def _check_room(table: Any, spec: dict[str, Any], where: str) -> dict[str, Any]:
    """A ``[scene.room]`` table: known keys, numbers or ranges, a valid room at every end of its ranges,
    and the scene's people, sounds and waypoints inside it, clear of its walls, however it is drawn."""
    where = f"{where}.room"
    if not isinstance(table, dict):
        raise SettingError(where, f"must be a table of keys, got {table!r}")
    for key, value in table.items():
        if key not in ROOM_KEYS:
            raise SettingError(join(where, key), f"unknown key (known: {', '.join(ROOM_KEYS)})")
        parts = value if key in VECTOR_KEYS and isinstance(value, list) else [value]
        if key in VECTOR_KEYS and (not isinstance(value, list) or len(value) != (3 if key == "size_m" else 2)):
            raise SettingError(join(where, key), f"must be a list of {3 if key == 'size_m' else 2} numbers or "
                               f"[low, high] ranges, got {value!r}")
        for part in parts:
            if not (_is_range(part) or _is_number(part)):
                raise SettingError(join(where, key), f"must be a number or [low, high], got {value!r}")
    _check_ranges(table, where)
    for end in (0, 1):
        values = _resolve(table, lambda bounds, end=end: float(bounds[end]))
        try:
            room = _room(values)
        except ValueError as exc:
            raise refusal(exc, Room, where) from None
        stray = _stray(spec, room)
        if stray:
            raise SettingError(f"{where}.size_m", f"the {_size(room)} m room does not hold {stray}")
    return dict(table)


def check_world_room(families: list[SceneFamily], room: Room) -> None:
    """Refuse, before any work, a world room (``--room``) that does not hold the people, sounds and
    waypoints of a family that names no room of its own."""
    for family in families:
        stray = None if family.room_table or family.scenario is not None else _stray(family.spec, room)
        if stray:
            raise SettingError("--room", f"the {_size(room)} m room does not hold family {family.name!r}'s {stray}")


def _size(room: Room) -> str:
    return " x ".join(f"{v:g}" for v in room.size_m or ())


def _stray(spec: dict[str, Any], room: Room) -> str | None:
    """The first person, sound or waypoint of a scene table that ``room`` may not hold, however its
    ranges are drawn (None: it holds them all)."""
    for name, azimuths, distance in _places(spec):
        for azimuth in azimuths:
            if not room.holds(azimuth, distance):
                return f"{name} ({distance:g} m at {azimuth:g} deg from the robot)"
    return None


def _places(spec: dict[str, Any]) -> list[tuple[str, list[float], float]]:
    """Where the people, sounds and waypoints of a scene table may stand: (name, azimuths along the
    azimuth range, the farthest distance)."""
    def arc(value: Any) -> list[float]:
        if _is_range(value):
            return list(np.linspace(value[0], value[1], max(2, int(abs(value[1] - value[0]) // 5) + 2)))
        return [float(value)] if _is_number(value) else []

    def far(value: Any) -> float:
        return float(value[1]) if _is_range(value) else float(value) if _is_number(value) else 0.0

    places = []
    for part in ("people", "sounds"):
        entries = spec.get(part, [])
        for i, entry in enumerate(entries if isinstance(entries, list) else []):
            if not isinstance(entry, dict):
                continue
            name = f"{part[:-1] if part == 'sounds' else 'person'} {i}"
            places.append((name, arc(entry.get("azimuth_deg")), far(entry.get("distance_m", 2.0))))
            for j, point in enumerate(entry.get("waypoints", []) if isinstance(entry.get("waypoints"), list) else []):
                if isinstance(point, list) and len(point) == 2:
                    places.append((f"{name}'s waypoint {j}", arc(point[0]), far(point[1])))
    return places


def _resolve(value: Any, pick: Callable[[list], float], key: str = "") -> Any:
    """Replace every ``[low, high]`` range by ``pick(range)`` (a uniform draw, or one of its ends);
    vectors (center, size) and waypoint pairs are lists whose components may each be a range."""
    if isinstance(value, dict):
        return {k: _resolve(v, pick, k) for k, v in value.items()}
    if key in VECTOR_KEYS and isinstance(value, list):
        return [pick(v) if _is_range(v) else v for v in value]
    if key == "waypoints" and isinstance(value, list):
        return [[pick(c) if _is_range(c) else c for c in pair] if isinstance(pair, list) else pair for pair in value]
    if isinstance(value, list):
        return pick(value) if _is_range(value) else [_resolve(v, pick) for v in value]
    return value


def _uniform(rng: np.random.Generator) -> Callable[[list], float]:
    return lambda bounds: float(rng.uniform(bounds[0], bounds[1]))


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _is_range(value: Any) -> bool:
    return isinstance(value, list) and len(value) == 2 and all(_is_number(v) for v in value)


def _check_ranges(value: Any, path: str, key: str = "") -> None:
    """Every range is [low, high] with finite low <= high."""
    if isinstance(value, dict):
        for k, v in value.items():
            _check_ranges(v, f"{path}.{k}", k)
        return
    if not isinstance(value, list):
        return
    if key in VECTOR_KEYS:
        components = [(f"{path}[{i}]", v) for i, v in enumerate(value)]
    elif key == "waypoints":
        components = [
            (f"{path}[{i}][{j}]", c)
            for i, pair in enumerate(value)
            if isinstance(pair, list)
            for j, c in enumerate(pair)
        ]
    elif _is_range(value):
        components = [(path, value)]
    else:
        for i, v in enumerate(value):
            _check_ranges(v, f"{path}[{i}]")
        return
    for where, component in components:
        if _is_range(component):
            low, high = component
            if not (math.isfinite(low) and math.isfinite(high) and low <= high):
                raise SettingError(where, f"must be a range [low, high] with low <= high, got {component!r}")


def bundled_scene_files() -> dict[str, Path]:
    """The scene files that come with pepper_mj, by name: the copy inside an installed wheel
    (``pepper_mj/scenes/bundled``), or ``scenarios/*.toml`` of a checkout."""
    here = Path(__file__).resolve().parent
    return bundled_files(here / "bundled", here.parent.parent / "scenarios")


def scene_file_path(value: str | Path) -> Path:
    """A scene file's path: an existing file, or the name of a bundled one (``lobby``, ``harder``)."""
    return named_file(value, bundled_scene_files(), SceneFileError, "scene file")


def load_scene_file(path: str | Path, only: list[str] | None = None) -> list[SceneFamily]:
    """Every family of a scene file (a path or a bundled name), validated as a whole (one bad key
    refuses the file); ``only`` keeps the named families, in the file's order."""
    file = scene_file_path(path)
    text, data = read_toml(file, SceneFileError)
    try:
        families = _families(data)
    except SettingError as exc:
        raise in_file(exc, [(file, text)], SceneFileError) from None
    names = {family.name for family in families}
    if only:
        unknown = [name for name in only if name not in names]
        if unknown:
            raise SceneFileError(f"{file}: unknown family {unknown[0]!r} (--family): it has {', '.join(sorted(names))}")
        families = [f for f in families if f.name in only]
    return families


def _families(data: dict[str, Any]) -> list[SceneFamily]:
    """Every family of a scene file's data, each checked at both ends of its ranges."""
    unknown = set(data) - {"scene"}
    if unknown:
        raise SettingError(sorted(unknown)[0], "unknown top-level key (use [[scene]] tables)")
    tables = data.get("scene")
    if not isinstance(tables, list) or not tables:
        raise SettingError("scene", "no [[scene]] table")
    families, names = [], set()
    for index, table in enumerate(tables):
        family = family_from_table(table, index)
        for end in (0, 1):  # every range at its low end, then at its high end: the bounds the worlds may see
            ends = replace(family, spec=_resolve(family.spec, lambda bounds, end=end: bounds[end]))
            ends.sample(np.random.default_rng(0))
        if family.name in names:
            raise SettingError(f"scene[{index}].name", f"{family.name!r} repeats")
        names.add(family.name)
        families.append(family)
    return families


def family_from_table(table: dict[str, Any], index: int, where: str | None = None, named: bool = True) -> SceneFamily:
    """One family from a ``[[scene]]`` table (or a scene dict, ``named=False``: ``name`` optional)."""
    where = where or f"scene[{index}]"
    if not isinstance(table, dict):
        raise SettingError(where, f"must be a table of keys, got {type(table).__name__}")
    check_magnitudes(table, where)
    unknown = set(table) - SCENE_KEYS
    if unknown:
        raise SettingError(join(where, sorted(unknown)[0]), f"unknown key (known: {', '.join(sorted(SCENE_KEYS))})")
    name = table.get("name", None if named else "scene")
    if not isinstance(name, str) or not name or not name.isprintable():
        raise SettingError(f"{where}.name", f"must be a non-empty string of printable characters, got {name!r}")
    expected = table.get("expected")
    if expected is not None and (not isinstance(expected, str) or expected not in OUTCOMES):
        raise SettingError(f"{where}.expected", f"must be one of {', '.join(OUTCOMES)}, got {expected!r}")
    keep_waiting = table.get("keep_waiting", False)
    if not isinstance(keep_waiting, bool):
        raise SettingError(f"{where}.keep_waiting", f"must be true or false, got {keep_waiting!r}")
    sensors = table.get("sensors", {})
    if not isinstance(sensors, dict) or set(sensors) - set(SENSOR_KEYS):
        if not isinstance(sensors, dict):
            raise SettingError(f"{where}.sensors", f"must be a table of keys, got {sensors!r}")
        bad = sorted(set(sensors) - set(SENSOR_KEYS))[0]
        raise SettingError(f"{where}.sensors.{bad}", f"unknown key (known: {', '.join(SENSOR_KEYS)})")
    for key, value in sensors.items():
        if not (_is_range(value) or _is_number(value)):
            raise SettingError(f"{where}.sensors.{key}", f"must be a number or [low, high], got {value!r}")
    _check_ranges(sensors, f"{where}.sensors")
    for end in (0, 1):  # both ends of every range make a valid sound model
        try:
            SoundModel(**{SENSOR_KEYS[k]: float(v[end] if _is_range(v) else v) for k, v in sensors.items()})
        except ValueError as exc:
            field = refusal(exc, SoundModel, "")
            key = next((k for k, f in SENSOR_KEYS.items() if f == field.path), field.path)
            raise SettingError(join(f"{where}.sensors", key), field.reason) from None
    scenario = table.get("scenario")
    spec = {k: table[k] for k in ("people", "sounds", "obstacles") if k in table}
    target = table.get("target")
    if scenario is not None:
        if spec or target is not None:
            raise SettingError(f"{where}.scenario", "draws the paper's scene; it cannot be combined with "
                               "people, sounds, obstacles or target")
        try:
            scenario = check_scenario(scenario)
        except ValueError as exc:
            raise SettingError(f"{where}.scenario", str(exc)) from None
    _check_ranges(spec, where)
    room = _check_room(table["room"], spec, where) if "room" in table else {}
    return SceneFamily(name, index, spec, scenario, expected, keep_waiting, dict(sensors), target, where, room)
