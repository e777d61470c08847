"""Random crowds: lobby-like scenes for training a policy that greets the right person.

Domain randomisation, not a list of scenes: 0-4 people anywhere around the
robot (adults, seated adults, children; any build; some turned away), at most
one of them calling, or a noise with nobody at it, each drawn afresh. The
who-to-greet rule (:func:`pepper_mj.scenes.scene.who_to_greet`) names the target
and the outcome. Walkers (:func:`sample_walker`) are the moving part: someone
who comes up to the robot from anywhere, and passers-by (:func:`sample_passer`)
who walk by close without stopping; :func:`sample_at_the_tablet` puts someone
close in front, where the view may hold none of them. The
families of ``scenarios/lobby.toml`` are not drawn here: they stay a test the
training never saw.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from pepper_mj import pepper
from pepper_mj.scenes.paper import DEFAULT_SAMPLER, SamplerConfig, sample_person
from pepper_mj.scenes.people import Person, Sound, axis_distance_m
from pepper_mj.scenes.scene import Scene, expected_outcome, in_view_at_start, who_to_greet
from pepper_mj.scenes.walking import bearing_point, point_bearing
from pepper_mj.task import Outcome

CROWD_SIZES = (0.1, 0.3, 0.3, 0.2, 0.1)
"""Probabilities of 0, 1, 2, 3 and 4 people."""
STATURES = {(1.5, 1.95): 0.7, (1.15, 1.3): 0.1, (1.0, 1.25): 0.2}
"""Height ranges (m) of adults, seated adults and children, and how often each is drawn."""
BUILD = (0.8, 1.6)
TURNED_AWAY = 0.15
"""The share of people outside the start view who show the robot their back (150-210 deg). In the
start view everyone faces the robot: a body seen there is a face to look up for (Eq. 5), never a
back to turn away from, which a memoryless policy could not tell from a walker seen side-on."""
CALLER = 0.5
"""The chance that one of the people calls for the robot."""
NOISE = 0.4
"""The chance of a noise with nobody at it when nobody calls."""
APART_DEG, APART_M = 12.0, 0.8
"""Two people are at least this far apart in bearing or in distance (one would hide the other)."""
EDGE_BAND_DEG = (22.0, 34.0)
"""Nobody stands this close to the edge of the start view (27.85 deg): whether they are in view
from where the robot stands would turn on a degree."""
TARGET_CLEAR_DEG = 30.0
"""Nobody nearer than the target stands within this bearing of them: the state holds the nearest
person in view, so the target's face would never be seen."""


WALKER_STATURES = {(1.5, 1.95): 0.75, (1.0, 1.25): 0.25}
"""Adults and children walk (seated adults do not)."""
WALK_SPEED_MPS = (0.4, 1.0)
WALK_START_M = (2.2, 4.2)
"""Where someone coming up starts: any bearing, this far from the robot."""
STOP_BEARING_DEG = 15.0
"""They stop within this bearing of the robot's front, in or beyond interaction range."""


def sample_walker(rng: np.random.Generator, cfg: SamplerConfig = DEFAULT_SAMPLER) -> Scene:
    """One person walking up to the robot, alone: from any bearing (in view or not, from beyond
    the sonar's range) to stop in front, within interaction range (greet) or beyond it (watch).
    The robot must keep waiting for them (``keep_waiting``); the scene names them as its target.
    (Someone who walks away is left out: whether greeting them before they turn was right is a
    matter of timing, not of whom.)"""
    height = float(rng.uniform(*_stature(rng, WALKER_STATURES)))
    build = float(rng.uniform(*BUILD))
    near = rng.random() < cfg.near_probability
    stop_range = float(rng.uniform(*(cfg.near_range_m if near else cfg.far_range_m)))
    stop = (float(rng.uniform(-STOP_BEARING_DEG, STOP_BEARING_DEG)), axis_distance_m(stop_range, height, build))
    walker = Person(azimuth_deg=float(rng.uniform(-180.0, 180.0)), distance_m=float(rng.uniform(*WALK_START_M)),
                    height_m=height, build=build, waypoints=(stop,), speed_mps=float(rng.uniform(*WALK_SPEED_MPS)))
    expected = expected_outcome(replace(walker, azimuth_deg=stop[0], distance_m=stop[1]))
    return Scene(people=(walker,), expected=expected, target=0, keep_waiting=True)


AT_THE_TABLET_M = (0.45, 0.8)
"""How far from the robot's axis someone using the tablet stands (the sonar reads 0.2-0.55 m)."""
AT_THE_TABLET_DEG = 12.0
TABLET_STATURES = {(1.5, 1.95): 0.5, (1.15, 1.3): 0.2, (1.0, 1.25): 0.3}
"""Children use the tablet more than they stand in a crowd: the view may hold none of a child
this close, and only the sonar says someone is there."""


def sample_at_the_tablet(rng: np.random.Generator, cfg: SamplerConfig = DEFAULT_SAMPLER) -> Scene:
    """One silent person close in front, as at the tablet: an adult whose face is far above the
    view, a seated adult, or a child whose face may be below it; to be greeted."""
    height = float(rng.uniform(*_stature(rng, TABLET_STATURES)))
    person = Person(azimuth_deg=float(rng.uniform(-AT_THE_TABLET_DEG, AT_THE_TABLET_DEG)),
                    distance_m=float(rng.uniform(*AT_THE_TABLET_M)), height_m=height,
                    build=float(rng.uniform(*BUILD)))
    return Scene(people=(person,), expected=expected_outcome(person), target=0)


@dataclass(frozen=True)
class CrowdFamily:
    """Random scenes of one kind (``KINDS``: crowds, walkers, people at the tablet) as a scene
    family of an evaluation (``name``, ``sample``)."""

    sampler: SamplerConfig = DEFAULT_SAMPLER
    name: str = "crowd"

    def sample(self, rng: np.random.Generator) -> Scene:
        return KINDS[self.name](rng, self.sampler)


def sample_crowd(rng: np.random.Generator, cfg: SamplerConfig = DEFAULT_SAMPLER) -> Scene:
    """One crowd whose target the who-to-greet rule names without ambiguity (see :func:`clear`);
    ``cfg`` gives the distances within and beyond interaction range."""
    for _ in range(1000):
        scene = _draw(rng, cfg)
        if clear(scene):
            target, expected = who_to_greet(scene)
            return replace(scene, target=target, expected=expected)
    raise RuntimeError("no unambiguous crowd in 1000 draws")


def _draw(rng: np.random.Generator, cfg: SamplerConfig) -> Scene:
    people: list[Person] = []
    size = int(rng.choice(len(CROWD_SIZES), p=CROWD_SIZES))
    for _ in range(100 * (size + 1)):
        if len(people) == size:
            break
        height = _stature(rng, STATURES)
        person = sample_person(rng, float(rng.uniform(-180.0, 180.0)), replace(cfg, height_m=height), speaking=False)
        aside = abs(pepper.wrap_deg(person.azimuth_deg)) > EDGE_BAND_DEG[1]
        facing = float(rng.uniform(150.0, 210.0)) if aside and rng.random() < TURNED_AWAY else 0.0
        person = replace(person, build=float(rng.uniform(*BUILD)), facing_deg=facing)
        if all(_apart(person, other) for other in people):
            people.append(person)
    sounds: tuple[Sound, ...] = ()
    facing_robot = [i for i, p in enumerate(people) if p.facing_deg == 0.0]
    if facing_robot and rng.random() < CALLER:  # someone who calls for the robot looks at it
        caller = facing_robot[int(rng.integers(len(facing_robot)))]
        people[caller] = replace(people[caller], speaking=True)
    elif rng.random() < NOISE:
        sounds = (Sound(float(rng.uniform(-180.0, 180.0))),)
    return Scene(people=tuple(people), sounds=sounds)


def clear(scene: Scene) -> bool:
    """The rule's target is the one a robot with this state can attend:

    - nobody stands at the edge of the start view (``EDGE_BAND_DEG``);
    - nobody nearer than the target stands within ``TARGET_CLEAR_DEG`` of them;
    - a noise with nobody in the start view has nobody on the robot's way to it (within the view's
      half-width of the arc from the start heading to the noise), or the turn would find them.
    """
    half_view = pepper.VIEW_WIDTH_DEG / 2
    if any(EDGE_BAND_DEG[0] <= abs(pepper.wrap_deg(p.azimuth_deg)) <= EDGE_BAND_DEG[1] for p in scene.people):
        return False
    target, _ = who_to_greet(scene)
    if target is not None:
        aim = scene.people[target]
        for other in scene.people:
            near = abs(pepper.wrap_deg(other.azimuth_deg - aim.azimuth_deg)) < TARGET_CLEAR_DEG
            if other is not aim and near and other.distance_m <= aim.distance_m:
                return False
    callers = [p for p in scene.people if p.speaking]
    if scene.sounds and not callers and not any(in_view_at_start(p) for p in scene.people):
        noise = pepper.wrap_deg(scene.sounds[0].azimuth_deg)
        for p in scene.people:
            bearing = pepper.wrap_deg(p.azimuth_deg)
            on_the_way = bearing * noise > 0 and abs(bearing) <= abs(noise) + half_view
            if on_the_way or abs(pepper.wrap_deg(bearing - noise)) <= half_view:
                return False
    return True


def _stature(rng: np.random.Generator, table: dict[tuple[float, float], float]) -> tuple[float, float]:
    """One of ``table``'s height ranges, drawn by its weights."""
    ranges, weights = list(table), np.array(list(table.values()))
    return ranges[int(rng.choice(len(ranges), p=weights / weights.sum()))]


def _apart(a: Person, b: Person) -> bool:
    bearing = abs(pepper.wrap_deg(a.azimuth_deg - b.azimuth_deg))
    return bearing >= APART_DEG or abs(a.distance_m - b.distance_m) >= APART_M


PASSER_CLOSEST_M = (0.6, 2.0)
"""How close a passer-by's line passes the robot's axis (a narrow passage's 0.6 m to a hall's 2 m)."""
PASSER_FRONT = 0.7
PASSER_FRONT_DEG = 50.0
"""Most pass in front (their closest point within this bearing), where the robot looks; the rest anywhere."""
PASSER_FROM_M, PASSER_TO_M = 3.0, 4.0
"""They come from at least 3 m away and walk on to at least 4 m, out of people perception's 3.5 m."""
VISITOR_WITH_PASSER = 0.4
"""The chance that someone also stands in front, silent and facing the robot: the one to greet."""


def sample_passer(rng: np.random.Generator, cfg: SamplerConfig = DEFAULT_SAMPLER) -> Scene:
    """Someone walking past close by on a straight line, without stopping (at ``cfg.passer_speed_mps``),
    and sometimes a visitor standing in front. The passer-by is no one to greet: the robot waits while
    they pass (``keep_waiting``), and greets the visitor if there is one, else nobody (IDLE)."""
    closest = float(rng.uniform(*PASSER_CLOSEST_M))
    spread = PASSER_FRONT_DEG if rng.random() < PASSER_FRONT else 180.0
    at = bearing_point(float(rng.uniform(-spread, spread)), closest)
    way = np.array([-at[1], at[0]]) / closest * float(rng.choice((-1.0, 1.0)))
    start = at - way * (math.sqrt(max(PASSER_FROM_M**2 - closest**2, 0.0)) + float(rng.uniform(0.0, 0.5)))
    end = at + way * (math.sqrt(PASSER_TO_M**2 - closest**2) + float(rng.uniform(0.0, 0.5)))
    height = float(rng.uniform(*_stature(rng, WALKER_STATURES)))
    azimuth, distance = point_bearing(start)
    passer = Person(azimuth_deg=azimuth, distance_m=distance, height_m=height,
                    build=float(rng.uniform(*BUILD)), facing_deg=180.0,  # at the end they walk on, back turned
                    waypoints=(point_bearing(end),),
                    speed_mps=float(rng.uniform(*cfg.passer_speed_mps)))
    if rng.random() < VISITOR_WITH_PASSER:
        visitor = sample_person(rng, float(rng.uniform(-STOP_BEARING_DEG, STOP_BEARING_DEG)),
                                replace(cfg, near_probability=1.0), speaking=False)
        visitor = replace(visitor, build=float(rng.uniform(*BUILD)))
        return Scene(people=(passer, visitor), expected=expected_outcome(visitor), target=1, keep_waiting=True)
    return Scene(people=(passer,), expected=Outcome.IDLE, target=None, keep_waiting=True)


KINDS = {"crowd": sample_crowd, "walker": sample_walker, "close": sample_at_the_tablet, "passer": sample_passer}
"""The random scene generators, by the name of their evaluation row."""
