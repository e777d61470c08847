"""Hall files: a hall's floor, doors, furniture, Pepper's station, its traffic and its acoustics.

A hall file (docs/hall-files.md) is TOML in the hall's own metres (x, y on the
floor). Its content is read and checked as a whole here, with the grammar of
every file a user writes (:mod:`pepper_mj.checks`): a floor polygon that is
not closed, a door off the floor's edge or across it, Pepper inside a wall or
a piece of furniture, a negative rate, seated visitors without a bench; a
mistake is one line naming the file, the line and the key.
:func:`pepper_mj.hall.halls.load_hall` also checks that people can walk it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from pepper_mj.checks import SettingError, in_file, number, read_toml, shown
from pepper_mj.files import bundled_files
from pepper_mj.hall.polygons import edge_distance, inside, inside_all
from pepper_mj.hall.recordings import FIXED_FRAME_RATE, FORMATS, RecordingError, read_recording
from pepper_mj.hall.replay import Replay
from pepper_mj.hall.visitors import BODY_RADIUS_M, KINDS, Point
from pepper_mj.hearing.room import Room
from pepper_mj.settings import refusal

PAUSE_CLEAR_M = 2.5
"""A passer-by pauses at least this far from Pepper's station: beyond where its rule would make them a
visitor (1.5 m of sonar range, within 25° of its front, is at most 1.8 m from its axis)."""
PEPPER_CLEARANCE_M = 0.35
"""Pepper's base radius: the station must have this much floor around it."""
DOOR_TOLERANCE_M = 0.05
MAX_RATE_PER_HOUR = 3600.0
MIN_FURNITURE_M = 0.05
"""The least width and depth of a piece of furniture (a thinner one is a mistake, not a wall)."""
MAX_NAME_CHARS = 200
ROOM_KEYS = {"size_m": "floor", "robot_m": "pepper.at"}
"""Where a hall file gives what its acoustic room is made of (the others have the room's own names)."""


class HallFileError(ValueError):
    """A hall file that cannot be used; the message names the file, line and key."""


@dataclass(frozen=True)
class Door:
    """An opening in the floor's edge, from ``start`` to ``end``; people arrive through an entrance
    at ``rate_per_hour`` (a Poisson stream) and leave through an exit."""

    name: str
    start: Point
    end: Point
    rate_per_hour: float = 0.0

    @property
    def middle(self) -> Point:
        return (0.5 * (self.start[0] + self.end[0]), 0.5 * (self.start[1] + self.end[1]))


@dataclass(frozen=True)
class Furniture:
    """A box on the floor (a counter, a bench): corners ``low`` and ``high``, ``height_m`` tall."""

    name: str
    low: Point
    high: Point
    height_m: float
    seats: bool = False
    """Seated visitors sit at it (a bench)."""


@dataclass(frozen=True)
class Traffic:
    """Who arrives (shares of each kind, summing to 1) and how long they give the robot."""

    shares: dict[str, float]
    patience_s: tuple[float, float] = (20.0, 60.0)
    """How long a visitor or caller waits for a greeting, drawn per person."""
    conversation_s: tuple[float, float] = (15.0, 40.0)
    """How long a conversation after a greeting holds the robot."""
    seated_s: tuple[float, float] = (120.0, 600.0)
    """How long a seated visitor stays."""
    walking_mps: tuple[float, float] = (0.9, 1.4)
    """How fast people mean to walk (JuPedSim's desired speed), drawn per person."""
    pause_share: float = 0.0
    """The share of passers-by who stand a while on their way (never where the robot would take them
    for a visitor: at least :data:`PAUSE_CLEAR_M` from its station)."""
    pause_s: tuple[float, float] = (3.0, 10.0)
    """How long a passer-by who pauses stands."""


@dataclass(frozen=True)
class Hall:
    name: str
    floor: tuple[Point, ...]
    """The floor polygon, its first corner repeated at the end."""
    pepper: Point
    facing_deg: float
    """Pepper's heading on the floor (0 = +x, 90 = +y)."""
    entrances: tuple[Door, ...]
    exits: tuple[Door, ...]
    furniture: tuple[Furniture, ...]
    traffic: Traffic
    height_m: float = 3.0
    rt60_s: float = 0.0
    noise_db: float = 40.0
    source: str = ""
    recording: Replay | None = None
    """Recorded people who walk the floor as they were recorded (a ``[recording]`` table)."""

    def to_robot(self, point: Point) -> Point:
        """A floor point in the robot's start frame (x ahead of Pepper's station, y to its left)."""
        a = math.radians(self.facing_deg)
        dx, dy = point[0] - self.pepper[0], point[1] - self.pepper[1]
        return (dx * math.cos(a) + dy * math.sin(a), -dx * math.sin(a) + dy * math.cos(a))

    def to_floor(self, point: Point) -> Point:
        """A point of the robot's start frame on the hall's floor."""
        a = math.radians(self.facing_deg)
        return (self.pepper[0] + point[0] * math.cos(a) - point[1] * math.sin(a),
                self.pepper[1] + point[0] * math.sin(a) + point[1] * math.cos(a))

    @property
    def room(self) -> Room:
        """The hall as acoustic hearing's room: the shoebox of the floor's extent in the robot's frame
        (the floor itself when Pepper faces along a wall of a rectangular hall), or the free field
        without a reverberation time."""
        if not self.rt60_s:
            return Room(noise_db=self.noise_db)
        corners = [self.to_robot(p) for p in self.floor]
        xs, ys = [p[0] for p in corners], [p[1] for p in corners]
        return Room((max(xs) - min(xs), max(ys) - min(ys), self.height_m), rt60_s=self.rt60_s,
                    noise_db=self.noise_db, robot_m=(-min(xs), -min(ys)))

    @property
    def arrivals_per_hour(self) -> float:
        return sum(door.rate_per_hour for door in self.entrances)


# -- geometry ---------------------------------------------------------------------------------
def box_distance(item: Furniture, point: Point) -> float:
    """How far ``point`` is outside a piece of furniture (0 inside it)."""
    dx = max(item.low[0] - point[0], 0.0, point[0] - item.high[0])
    dy = max(item.low[1] - point[1], 0.0, point[1] - item.high[1])
    return math.hypot(dx, dy)


# -- reading ----------------------------------------------------------------------------------
def bundled_halls() -> dict[str, Path]:
    """The hall files that come with pepper_mj, by name (``halls/*.toml`` of a checkout, or their
    copy inside an installed wheel)."""
    here = Path(__file__).resolve().parent
    return bundled_files(here / "bundled", here.parent.parent / "halls")


def read_hall(file: Path) -> Hall:
    """The hall a file describes, its own content checked (:func:`pepper_mj.hall.halls.load_hall` checks
    its walkability too)."""
    text, data = read_toml(file, HallFileError)
    try:
        return _Reader(file).hall(data)
    except SettingError as exc:
        raise in_file(exc, [(file, text)], HallFileError) from None


class _Reader:
    """Checks a hall file's tables; a mistake is a :class:`~pepper_mj.checks.SettingError` at its key path."""

    TOP = {"name", "floor", "height_m", "rt60_s", "noise_db", "pepper", "entrance", "exit", "furniture", "traffic",
           "recording"}
    RECORDING = {"file", "format", "frames_per_s", "origin", "rotation_deg", "loop"}

    def __init__(self, file: Path) -> None:
        self.file = file

    def hall(self, data: dict[str, Any]) -> Hall:
        for key in data:
            if key not in self.TOP:
                raise SettingError(key, f"unknown key (use {', '.join(sorted(self.TOP))})")
        floor = self.polygon(data.get("floor"))
        pepper_table = self.table(data, "pepper")
        pepper = self.point(pepper_table.get("at"), "pepper.at")
        facing = number(pepper_table.get("facing_deg", 0.0), "pepper.facing_deg", -360.0, 360.0)
        entrances = tuple(self.door(t, i, "entrance", floor) for i, t in enumerate(self.tables(data, "entrance")))
        exits = tuple(self.door(t, i, "exit", floor) for i, t in enumerate(self.tables(data, "exit")))
        if not entrances or not exits:
            raise SettingError("exit" if entrances else "entrance", "a hall needs at least one entrance and one exit")
        furniture = tuple(self.furniture(t, i, floor) for i, t in enumerate(self.tables(data, "furniture")))
        if not inside(floor, pepper) or edge_distance(floor, pepper) < PEPPER_CLEARANCE_M:
            raise SettingError("pepper.at", f"Pepper at {list(pepper)} stands in or outside a wall (it needs "
                               f"{PEPPER_CLEARANCE_M} m of floor around it)")
        for item in furniture:
            if box_distance(item, pepper) < PEPPER_CLEARANCE_M:
                raise SettingError("pepper.at", f"Pepper at {list(pepper)} stands in the {item.name}")
        if self.shares_seated(data) and not any(item.seats for item in furniture):
            raise SettingError("traffic.seated", "seated visitors need somewhere to sit: a [[furniture]] with "
                               "seats = true")
        hall = Hall(
            name=self.name(data.get("name", self.file.stem)),
            floor=floor, pepper=pepper, facing_deg=float(facing), entrances=entrances, exits=exits,
            furniture=furniture, traffic=self.traffic(self.table(data, "traffic")),
            height_m=float(number(data.get("height_m", 3.0), "height_m", 2.0, 30.0)),
            rt60_s=float(number(data.get("rt60_s", 0.0), "rt60_s")),
            noise_db=float(number(data.get("noise_db", 40.0), "noise_db")),
            source=str(self.file),
            recording=self.recording(data["recording"], floor, pepper, furniture) if "recording" in data else None,
        )
        try:  # the acoustic room's own bounds (reverberation, background), checked where the hall names them
            _ = hall.room
        except ValueError as exc:
            refused = refusal(exc, Room, "")
            key = refused.path.split("[")[0]
            why = f"the acoustic room ({key}) {refused.reason}" if key in ROOM_KEYS else refused.reason
            raise SettingError(ROOM_KEYS.get(key, key), why) from None
        return hall

    def recording(self, table: Any, floor: tuple[Point, ...], pepper: Point, furniture: tuple[Furniture, ...]
                  ) -> Replay:
        """The recorded people, read and placed on the floor; they must walk on it, round the furniture and
        not through Pepper."""
        if not isinstance(table, dict):
            raise SettingError("recording", "must be a table")
        for key in table:
            if key not in self.RECORDING:
                raise SettingError(f"recording.{key}", f"unknown key (use {', '.join(sorted(self.RECORDING))})")
        file = Path(self.text(table.get("file"), "recording.file"))
        file = file if file.is_absolute() else self.file.parent / file
        format = table.get("format")
        if format not in FORMATS:
            raise SettingError("recording.format", f"must be one of {', '.join(FORMATS)}, got {format!r}")
        rate = table.get("frames_per_s")
        if format in FIXED_FRAME_RATE and rate is not None:
            raise SettingError("recording.frames_per_s", f"the {format} format fixes its frame rate "
                               f"({FIXED_FRAME_RATE[format]:g} frames/s): leave it out")
        if format not in FIXED_FRAME_RATE:
            rate = float(number(rate, "recording.frames_per_s", above=0.0, high=1000.0))
        loop = table.get("loop", False)
        if not isinstance(loop, bool):
            raise SettingError("recording.loop", "must be true or false")
        origin = self.point(table.get("origin", [0.0, 0.0]), "recording.origin")
        rotation = float(number(table.get("rotation_deg", 0.0), "recording.rotation_deg", -360.0, 360.0))
        if not file.is_file():
            raise SettingError("recording.file", f"no recording at {shown(file)} (docs/hall-files.md says where to "
                               "get the published ones)")
        try:
            recorded = read_recording(file, format, rate)
        except RecordingError as err:
            raise HallFileError(str(err)) from None
        replay = Replay.place(recorded, origin, rotation, loop)
        self.check_fit(replay, floor, pepper, furniture)
        return replay

    def check_fit(self, replay: Replay, floor: tuple[Point, ...], pepper: Point, furniture: tuple[Furniture, ...]
                  ) -> None:
        """Every recorded point on the floor, outside the furniture, clear of Pepper's base."""
        x, y = replay.x, replay.y
        near = PEPPER_CLEARANCE_M + BODY_RADIUS_M
        checks = [(~inside_all(floor, x, y), "is off the floor"),
                  (np.hypot(x - pepper[0], y - pepper[1]) < near,
                   f"walks through Pepper's station (within {near:g} m of it): choose a station where nobody walked")]
        checks += [((x > f.low[0]) & (x < f.high[0]) & (y > f.low[1]) & (y < f.high[1]), f"walks through the {f.name}")
                   for f in furniture]
        for out, why in checks:
            if out.any():
                i = int(np.flatnonzero(out)[0])
                track = int(replay.tracks[replay.track_of(np.array([i]))[0]])
                raise SettingError("recording", f"the recording does not fit the hall: person {track} at "
                                   f"{replay.t[i]:.1f} s, at [{x[i]:.2f}, {y[i]:.2f}] on the floor, {why} (move it "
                                   "with origin and rotation_deg, or the hall's floor)")

    # -- tables and values ----------------------------------------------------------------------
    def table(self, data: dict[str, Any], key: str) -> dict[str, Any]:
        value = data.get(key, {})
        if not isinstance(value, dict):
            raise SettingError(key, "must be a table")
        return value

    def tables(self, data: dict[str, Any], key: str) -> list[dict[str, Any]]:
        value = data.get(key, [])
        if not isinstance(value, list) or not all(isinstance(t, dict) for t in value):
            raise SettingError(key, f"must be [[{key}]] tables")
        return value

    def shares_seated(self, data: dict[str, Any]) -> bool:
        traffic = data.get("traffic", {})
        return isinstance(traffic, dict) and isinstance(traffic.get("seated"), (int, float)) and traffic["seated"] > 0

    def name(self, value: Any) -> str:
        name = self.text(value, "name")
        if len(name) > MAX_NAME_CHARS or not name.isprintable():
            raise SettingError("name", f"must be printable and at most {MAX_NAME_CHARS} characters (it heads the "
                               "report)")
        return name

    def text(self, value: Any, key: str) -> str:
        if not isinstance(value, str) or not value.strip():
            raise SettingError(key, "must be a non-empty string")
        return value

    def point(self, value: Any, key: str) -> Point:
        if not isinstance(value, list) or len(value) != 2:
            raise SettingError(key, f"must be a point [x, y] in metres, got {value!r}")
        x, y = (float(number(v, f"{key}[{i}]", -1e4, 1e4)) for i, v in enumerate(value))
        return (x, y)

    def polygon(self, value: Any) -> tuple[Point, ...]:
        if not isinstance(value, list) or len(value) < 4:
            raise SettingError("floor", "must list the floor's corners [[x, y], ...], the first repeated at the end")
        points = tuple(self.point(v, f"floor[{i}]") for i, v in enumerate(value))
        if points[0] != points[-1]:
            raise SettingError("floor", f"the polygon is not closed: it ends at {list(points[-1])}, not at its first "
                               f"corner {list(points[0])}")
        area = 0.5 * sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(points, points[1:], strict=False))
        if abs(area) < 1.0:
            raise SettingError("floor", f"the floor's area is {abs(area):.2g} m^2: at least 1 m^2")
        return points

    def door(self, table: dict[str, Any], index: int, kind: str, floor: tuple[Point, ...]) -> Door:
        at = f"{kind}[{index}]"
        allowed = {"name", "from", "to"} | ({"rate_per_hour"} if kind == "entrance" else set())
        for key in table:
            if key not in allowed:
                raise SettingError(f"{at}.{key}", f"unknown key in [[{kind}]] (use {', '.join(sorted(allowed))})")
        name = self.text(table.get("name", f"{kind} {index + 1}"), f"{at}.name")
        start = self.point(table.get("from"), f"{at}.from")
        end = self.point(table.get("to"), f"{at}.to")
        for key, point in (("from", start), ("to", end)):
            if edge_distance(floor, point) > DOOR_TOLERANCE_M:
                raise SettingError(f"{at}.{key}", f"the {kind} {name!r} at {list(point)} is not on the floor's edge "
                                   f"({edge_distance(floor, point):.2f} m away)")
        along = [(start[0] + f * (end[0] - start[0]), start[1] + f * (end[1] - start[1])) for f in (0.25, 0.5, 0.75)]
        if any(edge_distance(floor, point) > DOOR_TOLERANCE_M for point in along):
            raise SettingError(f"{at}.to", f"the {kind} {name!r} runs across the floor or round a corner, not along "
                               "one wall: a door is a straight opening in one wall")
        if math.dist(start, end) < 0.6:
            raise SettingError(f"{at}.to", f"the {kind} {name!r} is {math.dist(start, end):.2f} m wide: at least 0.6 m")
        rate = 0.0
        if kind == "entrance":
            value = table.get("rate_per_hour")
            if isinstance(value, (int, float)) and not isinstance(value, bool) and value < 0:
                raise SettingError(f"{at}.rate_per_hour", f"the rate is negative ({value!r})")
            rate = float(number(value, f"{at}.rate_per_hour", 0.0, MAX_RATE_PER_HOUR))
        return Door(name, start, end, rate)

    def furniture(self, table: dict[str, Any], index: int, floor: tuple[Point, ...]) -> Furniture:
        at, allowed = f"furniture[{index}]", {"name", "from", "to", "height_m", "seats"}
        for key in table:
            if key not in allowed:
                raise SettingError(f"{at}.{key}", f"unknown key in [[furniture]] (use {', '.join(sorted(allowed))})")
        name = self.text(table.get("name", f"furniture {index + 1}"), f"{at}.name")
        a = self.point(table.get("from"), f"{at}.from")
        b = self.point(table.get("to"), f"{at}.to")
        low, high = (min(a[0], b[0]), min(a[1], b[1])), (max(a[0], b[0]), max(a[1], b[1]))
        if min(high[0] - low[0], high[1] - low[1]) < MIN_FURNITURE_M:
            raise SettingError(f"{at}.to", f"the {name} is {high[0] - low[0]:.2f} x {high[1] - low[1]:.2f} m: at "
                               f"least {MIN_FURNITURE_M:g} m each way")
        corners = (low, high, (low[0], high[1]), (high[0], low[1]))
        if not all(inside(floor, c) or edge_distance(floor, c) <= DOOR_TOLERANCE_M for c in corners):
            raise SettingError(f"{at}.from", f"the {name} reaches outside the floor")
        height = float(number(table.get("height_m", 0.9), f"{at}.height_m", 0.1, 3.0))
        seats = table.get("seats", False)
        if not isinstance(seats, bool):
            raise SettingError(f"{at}.seats", "must be true or false")
        return Furniture(name, low, high, height, seats)

    def traffic(self, table: dict[str, Any]) -> Traffic:
        knobs = [f.name for f in fields(Traffic) if f.name != "shares"]
        allowed = set(KINDS) | set(knobs)
        for key in table:
            if key not in allowed:
                raise SettingError(f"traffic.{key}", f"unknown key (use {', '.join(sorted(allowed))})")
        shares = {k: float(number(table.get(k, 0.0), f"traffic.{k}", 0.0, 1.0)) for k in KINDS}
        total = sum(shares.values())
        if abs(total - 1.0) > 1e-6:
            raise SettingError("traffic", f"the shares of {', '.join(KINDS)} sum to {total:g}, not 1")
        shares = {k: v / total for k, v in shares.items()}  # six written decimals: exactly 1 for the draws
        given: dict[str, Any] = {}
        for key in (k for k in knobs if k in table):
            if key == "pause_share":
                given[key] = float(number(table[key], f"traffic.{key}", 0.0, 1.0))
            elif key == "walking_mps":
                given[key] = self.span(table[key], f"traffic.{key}", "m/s", 3.0)
            else:
                given[key] = self.span(table[key], f"traffic.{key}")
        return Traffic(shares, **given)

    def span(self, value: Any, key: str, unit: str = "seconds", most: float = 86400.0) -> tuple[float, float]:
        wrong = f"must be a range [low, high] of {unit}, 0 < low <= high <= {most:g}, got {value!r}"
        if not isinstance(value, list) or len(value) != 2:
            raise SettingError(key, wrong)
        low, high = (float(number(v, f"{key}[{i}]", above=0.0, high=most)) for i, v in enumerate(value))
        if not low <= high:
            raise SettingError(key, wrong)
        return (low, high)
