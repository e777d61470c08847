"""A hall's moments as episode scenes: what a policy fine-tuned to a site trains on.

The hall's crowd (:mod:`pepper_mj.hall.crowd`, JuPedSim) runs for a while
beside a stand-in for the robot at its post, which serves whoever wants it in
turn (after a few seconds, for one of the hall's conversations), so that
people also walk off after a conversation, as in service: the stand-in is a
robot without physics (:class:`StandIn`) run by the service loop with a
scripted policy (:class:`StandInPolicy`), as any robot in service is. A moment, at an
instant when the stand-in talks to nobody, is then the people within reach of
the robot, as a :class:`~pepper_mj.scenes.scene.Scene` in its start frame: who
stands (waiting, calling, in line, seated) stands where they are, who walks walks their
next seconds as JuPedSim moved them (a waypoint a second, at their mean
speed). The target is whom the hall's rule says wants the robot
(docs/hall-files.md): a caller first, else the nearest waiting in front of it,
else the nearest who comes to stand there within the episode. With nobody
wanting it (passers-by, seated people, someone walking off after their
conversation) the robot must wait: greeting them is a wrong greeting, as in
the hall.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, replace

import numpy as np

from pepper_mj import pepper
from pepper_mj.actions import Action
from pepper_mj.hall.crowd import Crowd
from pepper_mj.hall.hall_files import Hall
from pepper_mj.hall.visitors import COMING, STANDING, Kind, State
from pepper_mj.observation import Observation
from pepper_mj.policy import Policy
from pepper_mj.scenes.people import Person
from pepper_mj.scenes.scene import Scene, first_to_greet
from pepper_mj.scenes.walking import bearing_point
from pepper_mj.service.clock import SimClock
from pepper_mj.service.loop import SIMULATED, run_loop
from pepper_mj.service.robot import Reading, SimulatedRobot
from pepper_mj.task import Outcome

HORIZON_S = 20.0
"""How far ahead a moment's walkers are followed: a training episode (100 actions of 0.2 s)."""
REACH_M = 4.0
"""Who comes this close within the horizon is in the moment (the camera sees bodies to 3.5 m)."""
FRAME_S = 0.5
"""How often the crowd's run is recorded."""
HORIZON_FRAMES = round(HORIZON_S / FRAME_S)
TICK_S = 0.1
WAYPOINT_EVERY = 2
"""A walker's waypoint every this many frames (a second)."""
BEYOND_M = 6.0
"""Someone who leaves the hall within the horizon walks on this far (out of every sensor's reach)."""
RESPONSE_S = (1.0, 6.0)
"""How long the stand-in takes to greet whoever wants it (the default's robot-free wait in a hall)."""
WANTED_SHARE = 0.5
"""The share of moments drawn with someone who wants the robot."""


@dataclass(frozen=True)
class Sighting:
    """One person at one recorded moment, in the robot's start frame."""

    person: Person
    kind: Kind
    state: State


WANTED = Observation(fx=0.0, fy=0.0, bx=0.0, by=0.0, d=0.2)
"""What the stand-in senses while someone wants it: a face centred in front."""


class StandIn(SimulatedRobot):
    """The robot's stand-in at its post, without physics: it senses whoever wants it (and nobody else) as
    a face centred in front, its INTERACT greets the first of them and talks for one of the hall's
    conversations, and each action lasts one recorded frame of the crowd (``frames`` in all)."""

    def __init__(self, hall: Hall, seed: int, frames: int) -> None:
        arrivals, behaviour, self.rng = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(3))
        self.crowd = Crowd(replace(hall, recording=None), arrivals, behaviour)  # never the recorded: they check
        self.conversation_s = hall.traffic.conversation_s
        self.clock = SimClock(lambda: self.crowd.time_s, lambda seconds: None)
        self.length = frames
        self.frames: list[dict[int, Sighting]] = []
        self.busy: list[bool] = []
        self.talking: int | None = None
        self._free_at = 0.0
        self._pass_frame()  # a frame's time passes, then the robot decides, then the frame is recorded

    def done(self) -> bool:
        return len(self.frames) >= self.length

    def _pass_frame(self) -> None:
        crowd = self.crowd
        for _ in range(round(FRAME_S / TICK_S)):
            crowd.tick(TICK_S, 0.0, busy=self.talking is not None)
        if self.talking is not None and crowd.time_s >= self._free_at:  # the conversation is over: they walk off
            crowd.release(self.talking)
            self.talking = None

    def read(self) -> Reading:
        wanted = self.talking is None and bool(self.crowd.wanting())
        return Reading(WANTED if wanted else Observation(), self.crowd.time_s)

    def execute(self, action: Action) -> None:
        crowd, now = self.crowd, self.crowd.time_s
        wanting = crowd.wanting()
        if action is Action.INTERACT and self.talking is None and wanting and crowd.greet(wanting[0].id, now):
            self.talking = wanting[0].id
            self._free_at = now + self.rng.uniform(*self.conversation_s)
        self.frames.append({v.id: Sighting(p, v.kind, v.state) for v, p in crowd.people()})
        self.busy.append(self.talking is not None)
        self._pass_frame()


class StandInPolicy(Policy):
    """The stand-in's policy: greet whoever it senses once ``RESPONSE_S`` (drawn from ``rng``, the
    stand-in's own stream) has passed on ``clock`` since it first sensed someone while free."""

    spec = "the stand-in"

    def __init__(self, rng: np.random.Generator, clock) -> None:
        self.rng, self.clock = rng, clock
        self.greet_at: float | None = None

    def reset(self, seed: int | None = None) -> None:
        self.greet_at = None

    def act(self, obs: np.ndarray) -> int:
        if not Observation.from_array(obs).face_seen:
            return int(Action.WAIT)
        now = self.clock()
        self.greet_at = self.greet_at if self.greet_at is not None else now + self.rng.uniform(*RESPONSE_S)
        return int(Action.INTERACT if now >= self.greet_at else Action.WAIT)


class HallMoments:
    """``seconds`` of ``hall``'s traffic beside the robot's stand-in at its post (seeded by ``seed``),
    to draw moments from."""

    def __init__(self, hall: Hall, seed: int, seconds: float = 3600.0) -> None:
        stand_in = StandIn(hall, seed, int(seconds / FRAME_S))
        run_loop(stand_in, StandInPolicy(stand_in.rng, stand_in.clock.now), SIMULATED, clock=stand_in.clock,
                 until=stand_in.done)
        self.frames, busy = stand_in.frames, stand_in.busy
        self.starts: dict[bool, list[int]] = {True: [], False: []}
        """The moments the stand-in is free and someone there comes within reach, by whether one of them
        wants the robot."""
        for i in range(len(self.frames) - HORIZON_FRAMES):
            near = [] if busy[i] else self._near(i)
            if near:
                self.starts[_wanted(self.frames[i:i + HORIZON_FRAMES], near)[0] is not None].append(i)
        if not (self.starts[True] or self.starts[False]):
            raise ValueError(f"nobody came within {REACH_M:g} m of the robot in {seconds:g} s of {hall.name}: "
                             "give it more time or more traffic")

    def _near(self, start: int) -> list[int]:
        """Who is in the hall at frame ``start`` and comes within reach in the horizon, nearest first."""
        frames = self.frames[start:start + HORIZON_FRAMES]
        closest = {vid: min(f[vid].person.distance_m for f in frames if vid in f) for vid in frames[0]}
        return sorted((vid for vid, d in closest.items() if d <= REACH_M), key=closest.__getitem__)

    def sample(self, rng: np.random.Generator) -> Scene:
        """A moment: half of them with someone who wants the robot (a hall has far more of the others),
        where the hall has both."""
        wanted = bool(rng.random() < WANTED_SHARE)
        starts = self.starts[wanted] or self.starts[not wanted]
        return self.scene_at(starts[int(rng.integers(len(starts)))])

    def scene_at(self, start: int) -> Scene:
        """The moment of frame ``start``."""
        frames = self.frames[start:start + HORIZON_FRAMES]
        near = self._near(start)
        target_id, outcome = _wanted(frames, near)
        chosen = near[: pepper.MAX_PEOPLE]
        if target_id is not None and target_id not in chosen:
            chosen = [*chosen[: pepper.MAX_PEOPLE - 1], target_id]
        people = tuple(_as_walked([f[vid] for f in frames if vid in f], len(frames)) for vid in chosen)
        target = None if target_id is None else chosen.index(target_id)
        walking = target is not None and bool(people[target].waypoints)
        return Scene(people=people, expected=outcome, target=target, keep_waiting=target is None or walking)


def _wanted(frames: list[dict[int, Sighting]], near: list[int]) -> tuple[int | None, Outcome]:
    """Whom the moment is to greet, by the one rule (:func:`~pepper_mj.scenes.scene.first_to_greet`),
    from who wants the robot at its start: a caller, else the nearest waiting, else the nearest who
    arrives to wait within the horizon (where they will stand); nobody: wait (``near`` is nearest first)."""
    now = frames[0]

    def standing(state: State) -> list[tuple[int, Person]]:
        return [(vid, now[vid].person) for vid in near if now[vid].state == state]

    def arriving() -> Iterator[tuple[int, Person]]:  # looked through only when nobody calls or waits
        for vid in near:
            if now[vid].state in (State.WALKING, State.APPROACHING) and now[vid].kind in COMING:
                arrived = next((f[vid] for f in frames if vid in f and f[vid].state == State.WAITING), None)
                if arrived is not None:
                    yield vid, arrived.person

    chosen = first_to_greet([standing(State.CALLING), standing(State.WAITING), arriving()])
    return chosen if chosen is not None else (None, Outcome.IDLE)  # type: ignore[return-value]


def _as_walked(track: list[Sighting], horizon: int) -> Person:
    """A person as they stand at the moment's start, walking where they went next."""
    first = track[0]
    if first.state in STANDING:  # they stay for the robot (or their seat) while the episode lasts
        return replace(first.person, speaking=first.state == State.CALLING)
    start = _point(first.person)
    points = [_point(s.person) for s in track[WAYPOINT_EVERY::WAYPOINT_EVERY]] + [_point(track[-1].person)]
    path = [p for p, q in zip(points, [start, *points[:-1]], strict=True) if math.dist(p, q) > 0.05]
    if not path:
        return replace(first.person, speaking=False)
    moving = sum(s.state not in STANDING for s in track) * FRAME_S
    length = sum(math.dist(p, q) for p, q in zip(path, [start, *path[:-1]], strict=True))
    speed = min(max(length / max(moving, FRAME_S), 0.3), 1.6)
    if len(track) < horizon:  # through an exit: on out of reach
        (x0, y0), (x1, y1) = ([start, *path])[-2:]
        heading = math.atan2(y1 - y0, x1 - x0)
        path.append((x1 + BEYOND_M * math.cos(heading), y1 + BEYOND_M * math.sin(heading)))
    waypoints = tuple((pepper.deg(math.atan2(y, x)), math.hypot(x, y)) for x, y in path)
    return replace(first.person, speaking=False, facing_deg=0.0, waypoints=waypoints, speed_mps=speed)


def _point(person: Person) -> tuple[float, float]:
    x, y = bearing_point(person.azimuth_deg, person.distance_m)
    return (float(x), float(y))
