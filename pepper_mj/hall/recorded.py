"""The recorded people in a hall's crowd: they move exactly as recorded, and JuPedSim's walkers route round them.

Every tick, whoever's track spans the recording's time (:mod:`pepper_mj.hall.replay`)
is where the recording has them, facing their walking direction, in the same
MuJoCo bodies as JuPedSim's people. JuPedSim's positions cannot be set, so each
recorded person has a twin in its simulation, placed anew every tick where the
recording has them (for the tick's second step; as large as fits between
JuPedSim's walkers and the walls, none where nothing fits): JuPedSim's walkers
avoid it as they avoid each other. Only those within :data:`TWIN_RANGE_M` of a
walker need one (the others are beyond what a walker's steering looks at).

The hall's rule judges them as it judges everyone (docs/hall-files.md): one who
stops in front of Pepper's station, within its interaction range and facing it,
and stands there (below the recordings' :data:`~pepper_mj.hall.recordings.STANDING_MPS`)
for :data:`STOPPED_S` or more, wants the robot from the moment they stopped
until they move on; everyone else recorded is a passer-by. The recording is
known, so each stop is judged whole, before the robot meets anyone. One greeted
while wanting it leaves the recording: a JuPedSim walker takes their place, who
stands and talks, then walks to the nearest exit. One greeted while not wanting
it was bothered, and walks on as recorded.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import jupedsim as jps
import numpy as np
import shapely

from pepper_mj import pepper
from pepper_mj.hall.hall_files import Hall
from pepper_mj.hall.recordings import STANDING_MPS
from pepper_mj.hall.replay import Replay
from pepper_mj.hall.visitors import BODY_RADIUS_M, Kind, Point, State, Visitor
from pepper_mj.hall.walkable import STANDING
from pepper_mj.scenes.people import axis_distance_m

STOPPED_S = 2.0
"""Standing still this long is stopping (a step's pause is not; the recordings' standing share counts
the same 2 s)."""
FACING_DEG = 30.0
"""Facing the robot: their facing this close to the direction to it."""
INTERACTION_M = pepper.INTERACTION_DISTANCE * pepper.SONAR_NORMALISER_M
"""The interaction range as the front sonar reads it (d <= 0.5)."""
FRONT_DEG = STANDING[2]
"""In front of the station: within this bearing of its heading, where visitors stand to be greeted."""
LEAST_TWIN_M = 0.05
"""A twin smaller than this is not placed (someone recorded who overlaps a walker or a wall)."""
STEP_SLACK_M = 0.02
"""Room a twin leaves beyond the bodies round it: JuPedSim checks a new agent against where its
neighbours were when its last step began, and a 10 ms step moves a walker up to 1.4 cm."""
TWIN_RANGE_M = 4.0
"""A recorded person this near one of JuPedSim's walkers gets a twin (its model steers round
neighbours within a couple of metres; a tick moves them centimetres)."""
TALK_SPEED_MPS = 1.2
"""How fast one who answered walks off, as JuPedSim's walker."""


class RecordedPeople:
    """The recording's people of one crowd: ``start_s`` is the recording's time at the crowd's time 0."""

    def __init__(self, hall: Hall, sim: jps.Simulation, walkable: shapely.Polygon, start_s: float) -> None:
        assert hall.recording is not None
        self.hall, self.replay, self.sim, self.start_s = hall, hall.recording, sim, start_s
        self.following: dict[int, Visitor] = {}
        """The recorded people in the hall who still move as recorded, by track."""
        self._answered: set[int] = set()
        """The tracks of those who answered a greeting and left the recording, while it still has them."""
        self._wanting = self._stops(hall, self.replay)
        """Which of the recording's points are in a stop that wants the robot."""
        self._walkable = walkable
        self._edges = walkable.boundary
        shapely.prepare(walkable)
        stage = sim.add_waypoint_stage(hall.to_floor((1.0, 0.0)), 0.1)
        self._stand = (sim.add_journey(jps.JourneyDescription([stage])), stage)
        """The twins' journey: they do not walk (their desired speed is 0), the recording moves them."""

    def remove_twins(self) -> None:
        """Take the twins away (JuPedSim removes them at its next step)."""
        for visitor in self.following.values():
            if visitor.agent >= 0:
                self.sim.mark_agent_for_removal(visitor.agent)
                visitor.agent = -1

    def follow(self, now: float, dt: float, busy: bool, closed: bool, new_id: Callable[[], int],
               leave: Callable[[Visitor, float], None]) -> list[Visitor]:
        """Move the recorded people to where the recording has them at the crowd's ``now`` and place their
        twins; returns who came in (``closed``: nobody new comes). ``leave`` sees off whoever's track ended."""
        time = self.replay.time_in_recording(self.start_s + now)
        passing = self.replay.at(time) if time is not None else None
        tracks = [] if passing is None else passing.track.tolist()
        present = set(tracks)
        for track in [t for t in self.following if t not in present]:
            leave(self.following.pop(track), now)
        self._answered &= present
        came = []
        if passing is not None:
            x, y = self.hall.to_robot((passing.x, passing.y))
            distance = np.hypot(x, y)
            wants = self._wanting[passing.before] & self._wanting[passing.after]
            for n, track in enumerate(tracks):
                if track in self._answered:
                    continue
                visitor = self.following.get(track)
                if visitor is None:
                    if closed:
                        continue
                    visitor = Visitor(id=new_id(), kind=Kind.RECORDED, entered_s=now,
                                      height_m=float(passing.stature_m[n]), build=1.0, patience_s=math.inf, exit=0,
                                      track=track, following=True)
                    self.following[track], visitor.set_off_s = visitor, now
                    came.append(visitor)
                visitor.position = (float(passing.x[n]), float(passing.y[n]))
                visitor.heading = float(passing.heading[n])
                visitor.closest_m = min(visitor.closest_m, float(distance[n]))
                self._judge(visitor, bool(wants[n]), dt, busy, now)
        bodies = _Bodies(self.sim)
        if bodies.count and self.following:
            near = [v for v in self.following.values() if bodies.clearance(v.position) <= TWIN_RANGE_M]
            for visitor in near:
                visitor.agent = self._twin(visitor.position, bodies)
        return came

    @staticmethod
    def _judge(visitor: Visitor, wants: bool, dt: float, busy: bool, now: float) -> None:
        """Waiting while their stop lasts (the robot's response counted while it is free), else walking."""
        if wants and visitor.state != State.WAITING:
            visitor.state = State.WAITING
            visitor.wanted_s = now if visitor.wanted_s is None else visitor.wanted_s
        elif not wants:
            visitor.state = State.WALKING
        if visitor.state == State.WAITING and not busy:
            visitor.response_s += dt

    @staticmethod
    def _stops(hall: Hall, replay: Replay) -> np.ndarray:
        """The points of each stop of :data:`STOPPED_S` or more in front of the station, within the
        interaction range (the front sonar's reading, as :class:`~pepper_mj.scenes.people.Person` gives
        it) and facing the robot."""
        x, y = hall.to_robot((replay.x, replay.y))
        bearing = np.degrees(np.arctan2(y, x))
        heading = np.degrees(np.arctan2(replay.sin, replay.cos)) - hall.facing_deg
        facing = pepper.wrap_deg(heading - bearing - 180.0)
        track = replay.track_of(np.arange(len(replay.t)))
        reach = axis_distance_m(INTERACTION_M, replay.stature_m[track])
        there = ((replay.speed < STANDING_MPS) & (np.abs(bearing) <= FRONT_DEG) & (np.hypot(x, y) <= reach)
                 & (np.abs(facing) <= FACING_DEG))
        # runs of points there, none across two tracks: each run's first and last point
        edge = np.diff(np.r_[False, there, False].astype(np.int8))
        firsts, lasts = np.flatnonzero(edge == 1), np.flatnonzero(edge == -1) - 1
        wanting = np.zeros_like(there)
        for first, last in zip(firsts, lasts, strict=True):
            for lo, hi in _by_track(replay, first, last):
                if replay.t[hi] - replay.t[lo] >= STOPPED_S:
                    wanting[lo:hi + 1] = True
        return wanting

    def _twin(self, position: Point, bodies: _Bodies) -> int:
        """A standing JuPedSim agent where a recorded person is, as large as fits there (-1: none fits)."""
        point = shapely.Point(position)
        if not self._walkable.contains(point):
            return -1
        radius = min(BODY_RADIUS_M, self._edges.distance(point), bodies.clearance(position)) - STEP_SLACK_M
        if radius < LEAST_TWIN_M:
            return -1
        bodies.add(position, radius)
        return self.sim.add_agent(jps.CollisionFreeSpeedModelAgentParameters(
            position=position, journey_id=self._stand[0], stage_id=self._stand[1], desired_speed=0.0,
            radius=radius))

    def take_over(self, visitor: Visitor, hold: Callable[[Visitor], None]) -> bool:
        """A recorded person answered a greeting: they leave the recording and stand where they are as
        JuPedSim's walker (their twin, or a new one), who will walk to the nearest exit; False when
        nobody fits where they stand (they walk on as recorded)."""
        if visitor.agent < 0:
            visitor.agent = self._twin(visitor.position, _Bodies(self.sim))
        if visitor.agent < 0:
            return False
        self.following.pop(visitor.track, None)
        self._answered.add(visitor.track)
        visitor.following = False
        exits = [math.dist(door.middle, visitor.position) for door in self.hall.exits]
        visitor.exit = int(np.argmin(exits))
        self.sim.agent(visitor.agent).model.desired_speed = TALK_SPEED_MPS
        hold(visitor)
        return True


class _Bodies:
    """JuPedSim's agents where they are now, and the twins placed since (its own neighbour search
    still has them where its last step began)."""

    def __init__(self, sim: jps.Simulation) -> None:
        agents = list(sim.agents())
        self._at = np.array([agent.position for agent in agents], dtype=float).reshape(-1, 2)
        self._radius = np.array([agent.model.radius for agent in agents], dtype=float)

    @property
    def count(self) -> int:
        return len(self._radius)

    def clearance(self, position: Point) -> float:
        """How far ``position`` is from the nearest body's edge (inf: nobody)."""
        if not self.count:
            return math.inf
        return float(np.min(np.hypot(*(self._at - position).T) - self._radius))

    def add(self, position: Point, radius: float) -> None:
        self._at = np.vstack([self._at, position])
        self._radius = np.append(self._radius, radius)


def _by_track(replay: Replay, first: int, last: int) -> list[tuple[int, int]]:
    """The points ``first`` to ``last`` split where one track ends and the next begins."""
    cuts = [b for b in replay.bounds if first < b <= last]
    starts = [first, *cuts]
    return list(zip(starts, [c - 1 for c in cuts] + [last], strict=True))
