"""Whether people can walk a hall as JuPedSim will see it, checked before any work.

The crowd (:mod:`pepper_mj.hall.crowd`) walks everyone through the floor with
the furniture and Pepper's base cut out; a hall whose floor crosses itself,
whose furniture cuts it in two, whose doors Pepper or a counter blocks, or
whose station faces a wall with no room to stand in front of it would crash
JuPedSim, or run with figures that mean nothing (nobody could reach the
robot, or leave). Each such hall is refused with the key at fault.
"""

from __future__ import annotations

import math

import jupedsim as jps
import shapely
import shapely.validation

from pepper_mj.checks import SettingError
from pepper_mj.hall.hall_files import PEPPER_CLEARANCE_M, Door, Hall
from pepper_mj.hall.visitors import BODY_RADIUS_M

CLEAR_M = BODY_RADIUS_M + 0.05
"""How far from walls and furniture a walker's centre keeps."""
DOOR_DEPTH_M = 0.4
"""How deep a door's area reaches into the hall (where an exit takes people)."""
STANDING = (0.6, 1.2, 25.0)
"""Where a visitor stands to be greeted: this near and far in front of Pepper, within this bearing."""
LEAST_STANDING_M2 = 0.05
"""The least floor in front of Pepper a visitor's centre must be able to reach."""


def walkable_area(hall: Hall) -> shapely.Polygon:
    """The floor less the furniture and Pepper's base, and less every gap narrower than a walker: one
    piece people can walk all of. JuPedSim routes through any gap its geometry holds, however narrow,
    and a walker sent into one stands there; closed, it routes them round."""
    floor = shapely.Polygon(hall.floor)
    if not floor.is_valid:
        raise SettingError("floor", f"the floor's outline crosses or touches itself "
                           f"({shapely.validation.explain_validity(floor)})")
    blocked = [shapely.box(*f.low, *f.high) for f in hall.furniture]
    blocked.append(shapely.Point(hall.pepper).buffer(PEPPER_CLEARANCE_M))
    area = floor.difference(shapely.union_all(blocked))
    if area.geom_type != "Polygon":
        parts = len(getattr(area, "geoms", ()))
        raise SettingError("furniture", f"the furniture (and Pepper) cut the floor into {parts} parts: nobody can "
                           "walk from one to another")
    clear = clear_area(area)
    if clear.geom_type != "Polygon" or clear.is_empty:
        raise SettingError("floor", f"a walker ({2 * BODY_RADIUS_M:g} m across) cannot pass everywhere on this floor: "
                           "a part of it is too narrow between walls, furniture and Pepper")
    return clear.buffer(CLEAR_M)  # the opening: what a walker's body sweeps, no gap narrower than its width


def clear_area(walkable: shapely.Polygon) -> shapely.Geometry:
    """Where a walker's centre may be: the walkable area less its radius and a margin."""
    return walkable.buffer(-CLEAR_M)


def door_area(door: Door, walkable: shapely.Polygon) -> shapely.Geometry:
    return shapely.LineString([door.start, door.end]).buffer(DOOR_DEPTH_M).intersection(walkable)


def check_walkable(hall: Hall) -> None:
    """Refuse a hall people cannot walk as the crowd will walk it."""
    walkable = walkable_area(hall)
    clear = clear_area(walkable)
    simulation = jps.Simulation(model=jps.CollisionFreeSpeedModel(), geometry=walkable)
    for kind, doors in (("entrance", hall.entrances), ("exit", hall.exits)):
        for i, door in enumerate(doors):
            _check_door(hall, door, f"{kind}[{i}]", walkable, clear, simulation)
    _check_front(hall, clear)


def _check_door(hall: Hall, door: Door, at: str, walkable: shapely.Polygon, clear: shapely.Geometry,
                simulation: jps.Simulation) -> None:
    line = shapely.LineString([door.start, door.end])
    gap = line.distance(shapely.Point(hall.pepper)) - PEPPER_CLEARANCE_M
    if gap < DOOR_DEPTH_M + 2 * BODY_RADIUS_M:
        raise SettingError(f"{at}.from", f"Pepper stands in the doorway of {door.name!r} ({max(gap, 0):.2f} m from "
                           f"it): people need {DOOR_DEPTH_M + 2 * BODY_RADIUS_M:g} m to pass")
    blocked = shapely.union_all([shapely.box(*f.low, *f.high) for f in hall.furniture])
    free = line.difference(blocked)
    widest = max((part.length for part in getattr(free, "geoms", [free])), default=0.0)
    area = door_area(door, walkable)
    if widest < 2 * CLEAR_M or area.geom_type != "Polygon" or area.intersection(clear).is_empty:
        raise SettingError(f"{at}.from", f"nobody can pass through {door.name!r}: furniture stands in it (the "
                           f"widest way through is {widest:.2f} m, a walker needs {2 * CLEAR_M:g} m)")
    try:
        simulation.add_exit_stage(area)
    except RuntimeError as err:
        raise SettingError(f"{at}.from", f"JuPedSim cannot take {door.name!r} as a door ({err})") from None


def _check_front(hall: Hall, clear: shapely.Geometry) -> None:
    """A visitor can stand in front of Pepper, where it greets people."""
    near, far, half_deg = STANDING
    points = []
    for step in range(9):
        a = math.radians(hall.facing_deg - half_deg + step * half_deg / 4)
        points.append((hall.pepper[0] + far * math.cos(a), hall.pepper[1] + far * math.sin(a)))
    for step in range(9):
        a = math.radians(hall.facing_deg + half_deg - step * half_deg / 4)
        points.append((hall.pepper[0] + near * math.cos(a), hall.pepper[1] + near * math.sin(a)))
    sector = shapely.Polygon(points)
    if sector.intersection(clear).area < LEAST_STANDING_M2:
        raise SettingError("pepper.at", f"nobody can stand in front of Pepper ({near:g}-{far:g} m ahead, within "
                           f"{half_deg:g} deg of its heading): it faces a wall or furniture too closely")
