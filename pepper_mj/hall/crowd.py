"""The people of a hall, moved by JuPedSim: who arrives, where they go, how long they wait.

JuPedSim's collision-free speed model (Tordeux et al. 2016) walks everyone
through the hall's floor (furniture and Pepper's base cut out): routing,
avoidance and bunching at the robot are its. This module decides where each
person wants to go and when, by kind (docs/hall-files.md):

* a passer-by crosses from their entrance to an exit;
* a visitor (a child too, shorter) walks up to 0.6-1.2 m in front of Pepper,
  stops facing it, waits up to their patience, and leaves if not greeted
  (the time the robot spends talking to someone else does not count: people
  queue for a robot that is busy);
* a caller stops 2-4 m away (anywhere, behind the robot too), speaks towards
  it in bursts, walks up once the robot's gaze is on them, and leaves when
  their patience ends;
* while the robot talks to someone, or others already wait their turn, a
  visitor or caller who comes for it joins the line instead: they stand
  1.8-2.8 m from it, outside the conversation's space, facing it, silent; when
  the robot is free and nobody else wants it, the first in line steps up (a
  visitor walks to the front, a caller starts calling), one at a time;
* a seated visitor sits at a bench for a while, facing where they like.

A greeted visitor or caller talks until the conversation ends, then leaves.
Positions are kept on the hall's floor; :meth:`Crowd.people` gives them in the
robot's start frame, as the MuJoCo scene places people.
"""

from __future__ import annotations

import math

import jupedsim as jps
import numpy as np
import shapely
import shapely.ops

from pepper_mj import pepper
from pepper_mj.hall.hall_files import PAUSE_CLEAR_M, Door, Hall, Point
from pepper_mj.hall.recorded import RecordedPeople
from pepper_mj.hall.visitors import (
    ADULT_STATURE_M,
    BODY_RADIUS_M,
    CHILD_STATURE_M,
    COMING,
    KINDS,
    WANTING,
    Kind,
    State,
    Visitor,
)
from pepper_mj.hall.walkable import clear_area, door_area, walkable_area
from pepper_mj.scenes.people import Person

DT_S = 0.01
"""JuPedSim's step (its default); the robot's 20 ms tick is two of them."""
ARRIVED_M = 0.3
"""A person this close to where they were going has arrived there."""
FACED_DEG = 15.0
"""A caller walks up once the robot's gaze is this close to them."""
BURST_S = (1.2, (2.0, 4.0))
"""A caller's bursts: 1.2 s of speech, then a silence drawn in 2-4 s."""
GIVE_UP_LEAVING_S = 300.0
"""Someone who has made for an exit this long and not reached it (held fast in a crowd, or where JuPedSim's
walkers lock against each other) leaves by another way: nobody stays in a hall for ever."""
GIVE_UP_WALKING_S = 90.0
"""Someone who could not reach their place in this long goes away (a blocked approach)."""
LINE_M = (1.8, 2.8)
"""Where people wait their turn: beyond the 1.2 m of the conversation they would interrupt, within the
social distance at which people stand near a group they mean to join (Hall 1966: 1.2-3.6 m)."""
PAUSE_SPREAD_M = 1.0
"""How far from the straight way a passer-by pauses (a normal spread)."""
LINE_DEG = 40.0
"""How far to either side of Pepper's front the line spreads."""


class Crowd:
    """A hall's people over time, arriving by the hall's traffic from ``rng``."""

    def __init__(self, hall: Hall, arrivals: np.random.Generator, rng: np.random.Generator, start_s: float = 0.0
                 ) -> None:
        self.hall, self.rng = hall, rng
        self.arrivals = arrivals
        """Who arrives when, who they are and where they go: its own stream, so that every policy in a
        hall meets the same people (``rng`` draws what depends on the robot: bursts, walking up)."""
        self.walkable = walkable_area(hall)
        self._clear = clear_area(self.walkable)
        self.sim = jps.Simulation(model=jps.CollisionFreeSpeedModel(), geometry=self.walkable, dt=DT_S)
        self._exit_journeys = []
        for door in hall.exits:
            stage = self.sim.add_exit_stage(door_area(door, self.walkable))
            self._exit_journeys.append((self.sim.add_journey(jps.JourneyDescription([stage])), stage))
        self.visitors: dict[int, Visitor] = {}
        self.gone: list[Visitor] = []
        self.time_s = 0.0
        self._next_arrival = [self._gap(door) for door in hall.entrances]
        self.closed = False
        """No one comes in any more (the end of a shard, while those inside are served)."""
        self._ids = 0
        self.recorded = None if hall.recording is None else RecordedPeople(hall, self.sim, self.walkable, start_s)
        """The recording's people (``start_s``: the recording's time at the crowd's time 0)."""

    # -- time --------------------------------------------------------------------------------
    def tick(self, dt: float, gaze_deg: float, busy: bool = False) -> None:
        """``dt`` seconds of the hall, the robot looking along ``gaze_deg`` (its start frame); ``busy``:
        it is talking to someone."""
        self.time_s += dt
        now = self.time_s
        for i, door in enumerate(self.hall.entrances):
            while self._next_arrival[i] <= now and not self.closed:
                self._arrive(door, now)
                self._next_arrival[i] += self._gap(door)
        steps = max(1, round(dt / DT_S))
        if self.recorded is not None:  # JuPedSim's first step without the twins, which then stand in for the second
            self.recorded.remove_twins()
            self.sim.iterate(1)
            steps -= 1
            for visitor in self.recorded.follow(now, dt, busy, self.closed, self._new_id, self._leave_hall):
                self.visitors[visitor.id] = visitor
        self.sim.iterate(steps)
        present = {agent.id: agent for agent in self.sim.agents()}
        line = busy or bool(self.in_line())
        for visitor in list(self.visitors.values()):
            if visitor.following:
                continue
            agent = present.get(visitor.agent)
            if agent is None:  # through an exit
                self._leave_hall(visitor, now)
                continue
            visitor.position = (float(agent.position[0]), float(agent.position[1]))
            if visitor.state in (State.WALKING, State.QUEUEING, State.APPROACHING, State.LEAVING):
                ox, oy = agent.orientation
                if ox or oy:
                    visitor.heading = math.atan2(oy, ox)
            if visitor.state in WANTING and not busy:
                visitor.response_s += dt
                visitor.waited_s += dt * (visitor.state != State.APPROACHING)
            self._behave(visitor, now, gaze_deg, line)
        if not busy:
            self._next_in_line(now)

    def _behave(self, visitor: Visitor, now: float, gaze_deg: float, line: bool) -> None:
        state, position = visitor.state, visitor.position
        if line and state == State.WALKING and visitor.kind in (Kind.VISITOR, Kind.CHILD) and visitor.queued_s is None:
            self._walk_to(visitor, self._line_spot(), State.QUEUEING, now)
            visitor.queued_s = now
        elif state in (State.WALKING, State.QUEUEING, State.APPROACHING) and visitor.spot is not None:
            if math.dist(position, visitor.spot) < ARRIVED_M:
                self._arrived(visitor, now, line)
            elif now - visitor.set_off_s > GIVE_UP_WALKING_S:
                self._go(visitor)
        elif state == State.WAITING and visitor.waited_s > visitor.patience_s:
            self._go(visitor)
        elif state == State.CALLING:
            if visitor.waited_s > visitor.patience_s:
                visitor.speaking = False
                self._go(visitor)
                return
            if now >= visitor.next_burst_s:
                visitor.speaking = not visitor.speaking
                visitor.next_burst_s = now + (BURST_S[0] if visitor.speaking else self.rng.uniform(*BURST_S[1]))
            bearing = self.bearing_deg(position)
            if abs(pepper.wrap_deg(bearing - gaze_deg)) < FACED_DEG:
                visitor.speaking = False
                self._walk_to(visitor, self._front_spot(0.7, 1.0, bearing, self.rng), State.APPROACHING, now)
        elif state in (State.SEATED, State.PAUSED) and now >= visitor.until_s:
            self._go(visitor)
        elif state == State.LEAVING and now - visitor.set_off_s > GIVE_UP_LEAVING_S:
            self.sim.mark_agent_for_removal(visitor.agent)
            self._leave_hall(visitor, now)

    def _arrived(self, visitor: Visitor, now: float, line: bool) -> None:
        if visitor.state == State.QUEUEING:
            visitor.state = State.QUEUED
        elif visitor.kind == Kind.CALLER and visitor.state == State.WALKING and line:
            visitor.state, visitor.queued_s = State.QUEUED, now  # waits silently where they meant to call from
        elif visitor.kind == Kind.CALLER and visitor.state == State.WALKING:
            visitor.state, visitor.wanted_s, visitor.next_burst_s = State.CALLING, now, now
        elif visitor.kind == Kind.SEATED:
            visitor.state, visitor.until_s, visitor.heading = State.SEATED, now + visitor.stay_s, visitor.seat_heading
        elif visitor.kind == Kind.PASSER_BY:
            visitor.state, visitor.until_s = State.PAUSED, now + visitor.stay_s
        else:  # a visitor, a child, or a caller who walked up
            visitor.state = State.WAITING
            if visitor.wanted_s is None:
                visitor.wanted_s = now

    def in_line(self) -> list[Visitor]:
        """Those waiting their turn, first first: in the line, on their way to it, or stepping up from it."""
        return sorted((v for v in self.visitors.values() if v.queued_s is not None and v.wanted_s is None
                       and v.state in (State.QUEUEING, State.QUEUED, State.WALKING)), key=lambda v: v.queued_s)

    def _next_in_line(self, now: float) -> None:
        """The robot is free: with nobody else wanting it or stepping up, the first in line steps up."""
        line = self.in_line()
        if not line or line[0].state != State.QUEUED or self.wanting():
            return
        first = line[0]
        if first.kind == Kind.CALLER:
            first.state, first.wanted_s, first.next_burst_s = State.CALLING, now, now
        else:
            self._walk_to(first, self._standing_spot(self.rng), State.WALKING, now)

    # -- who arrives ---------------------------------------------------------------------------
    def _gap(self, door: Door) -> float:
        return math.inf if door.rate_per_hour <= 0 else self.arrivals.exponential(3600.0 / door.rate_per_hour)

    def _arrive(self, door: Door, now: float) -> None:
        start = self._inside_door(door)
        if list(self.sim.agents_in_range(start, 2 * BODY_RADIUS_M + 0.1)):
            return  # the doorway is full: this arrival does not come in
        traffic, rng = self.hall.traffic, self.arrivals
        kind = Kind(str(rng.choice(KINDS, p=[traffic.shares[k] for k in KINDS])))
        child = kind == Kind.CHILD
        away = [i for i, e in enumerate(self.hall.exits) if math.dist(e.middle, door.middle) > 1.5]
        exits = away or list(range(len(self.hall.exits)))  # a passer-by goes on, not back out
        visitor = Visitor(
            id=self._new_id(), kind=kind, entered_s=now,
            height_m=rng.uniform(*CHILD_STATURE_M) if child else rng.uniform(*ADULT_STATURE_M),
            build=rng.uniform(0.85, 1.15), patience_s=rng.uniform(*traffic.patience_s),
            exit=exits[int(rng.integers(len(exits)))])
        if kind == Kind.SEATED:
            visitor.stay_s, visitor.seat_heading = rng.uniform(*traffic.seated_s), rng.uniform(-math.pi, math.pi)
        pauses = kind == Kind.PASSER_BY and traffic.pause_share > 0 and rng.random() < traffic.pause_share
        if pauses:
            visitor.stay_s = rng.uniform(*traffic.pause_s)
        place = {Kind.VISITOR: self._standing_spot, Kind.CHILD: self._standing_spot, Kind.CALLER: self._calling_spot,
                 Kind.SEATED: self._seat}.get(kind, lambda: None)()
        if pauses:
            place = self._pause_spot(door.middle, self.hall.exits[visitor.exit].middle)
        if place is None:  # a passer-by, or nowhere to stand: on to the exit
            journey, stage = self._exit_journeys[visitor.exit]
            visitor.state, visitor.set_off_s = State.LEAVING, now
        else:
            journey, stage = self._journey_to(place)
            visitor.spot, visitor.set_off_s = place, now
        # added on its own journey at once: a doorway is an exit too, and an agent added on an exit's
        # journey there is gone before it could be sent elsewhere
        visitor.agent = self.sim.add_agent(jps.CollisionFreeSpeedModelAgentParameters(
            position=start, journey_id=journey, stage_id=stage, desired_speed=rng.uniform(*traffic.walking_mps),
            radius=BODY_RADIUS_M))
        self.visitors[visitor.id] = visitor

    def _new_id(self) -> int:
        """The next newcomer's number (everyone's, recorded or not, in order of coming in)."""
        self._ids += 1
        return self._ids - 1

    def _inside_door(self, door: Door) -> Point:
        """A place just inside the doorway, where a person clears the walls."""
        t = self.arrivals.uniform(0.2, 0.8)
        point = shapely.Point(door.start[0] + t * (door.end[0] - door.start[0]),
                              door.start[1] + t * (door.end[1] - door.start[1]))
        inner = shapely.ops.nearest_points(self._clear, point)[0]
        return (float(inner.x), float(inner.y))

    # -- places ---------------------------------------------------------------------------------
    def bearing_deg(self, floor_point: Point) -> float:
        """The bearing of a floor point from Pepper's station, in the robot's start frame."""
        x, y = self.hall.to_robot(floor_point)
        return math.degrees(math.atan2(y, x))

    def _standing_spot(self, rng: np.random.Generator | None = None) -> Point | None:
        rng = rng or self.arrivals
        return self._front_spot(0.6, 1.2, rng.uniform(-25.0, 25.0), rng)

    def _line_spot(self) -> Point | None:
        return self._somewhere(lambda: (self.rng.uniform(*LINE_M), self.rng.uniform(-LINE_DEG, LINE_DEG)))

    def _front_spot(self, near: float, far: float, bearing_deg: float, rng: np.random.Generator) -> Point | None:
        return self._somewhere(lambda: (rng.uniform(near, far), bearing_deg + rng.uniform(-5.0, 5.0)))

    def _calling_spot(self) -> Point | None:
        return self._somewhere(lambda: (self.arrivals.uniform(2.0, 4.0), self.arrivals.uniform(-180.0, 180.0)))

    def _pause_spot(self, start: Point, end: Point) -> Point | None:
        """Somewhere near the way from ``start`` to ``end``, clear of the robot's station."""
        rng = self.arrivals
        for _ in range(30):
            t = rng.uniform(0.2, 0.8)
            point = (start[0] + t * (end[0] - start[0]) + rng.normal(0.0, PAUSE_SPREAD_M),
                     start[1] + t * (end[1] - start[1]) + rng.normal(0.0, PAUSE_SPREAD_M))
            if math.dist(point, self.hall.pepper) >= PAUSE_CLEAR_M and self._clear.contains(shapely.Point(point)):
                return point
        return None

    def _seat(self) -> Point | None:
        benches = [f for f in self.hall.furniture if f.seats]
        if not benches:
            return None
        bench = benches[int(self.arrivals.integers(len(benches)))]
        ring = shapely.box(*bench.low, *bench.high).buffer(0.45).exterior
        for _ in range(20):
            point = ring.interpolate(self.arrivals.uniform(0.0, ring.length))
            if self._clear.contains(point):
                return (float(point.x), float(point.y))
        return None

    def _somewhere(self, draw) -> Point | None:
        """A floor point drawn as (distance, bearing) from Pepper, where a person fits."""
        for _ in range(30):
            distance, bearing = draw()
            a = math.radians(bearing)
            point = self.hall.to_floor((distance * math.cos(a), distance * math.sin(a)))
            if self._clear.contains(shapely.Point(point)):
                return point
        return None

    def _journey_to(self, spot: Point) -> tuple[int, int]:
        stage = self.sim.add_waypoint_stage(spot, 0.1)
        return self.sim.add_journey(jps.JourneyDescription([stage])), stage

    def _walk_to(self, visitor: Visitor, spot: Point | None, state: State, now: float) -> None:
        if spot is None:
            self._go(visitor)
            return
        self.sim.switch_agent_journey(visitor.agent, *self._journey_to(spot))
        visitor.spot, visitor.state, visitor.set_off_s = spot, state, now

    def _go(self, visitor: Visitor) -> None:
        """Off to their exit."""
        journey, stage = self._exit_journeys[visitor.exit]
        self.sim.switch_agent_journey(visitor.agent, journey, stage)
        visitor.state, visitor.spot, visitor.speaking, visitor.set_off_s = State.LEAVING, None, False, self.time_s

    def _leave_hall(self, visitor: Visitor, now: float) -> None:
        visitor.state, visitor.left_s = State.GONE, now
        self.gone.append(self.visitors.pop(visitor.id))

    # -- the robot's side -------------------------------------------------------------------------
    def greet(self, visitor_id: int, now: float) -> bool:
        """The robot greeted this person; True when they answer (a visitor or caller, who then talk)."""
        visitor = self.visitors.get(visitor_id)
        if visitor is None:
            return False
        visitor.greeted_s.append(now)
        visitor.response_s = max(visitor.response_s - (self.time_s - now), 0.0)  # not the greeting's own time
        if visitor.following:  # one who wants the robot answers and leaves the recording; anyone else was bothered
            assert self.recorded is not None
            if visitor.state != State.WAITING:
                visitor.bothered += 1
                return False
            answered = self.recorded.take_over(visitor, self._hold)
            if answered:
                visitor.state = State.TALKING
            return answered
        if visitor.kind in COMING and visitor.state != State.LEAVING:
            visitor.state, visitor.speaking = State.TALKING, False
            self._hold(visitor)
            return True
        return False

    def _hold(self, visitor: Visitor) -> None:
        """Stand where they are (a waypoint at their feet)."""
        self.sim.switch_agent_journey(visitor.agent, *self._journey_to(visitor.position))
        visitor.spot = visitor.position

    def release(self, visitor_id: int) -> None:
        """The conversation is over: they leave."""
        if visitor_id in self.visitors:
            self._go(self.visitors[visitor_id])

    def wanting(self) -> list[Visitor]:
        """Those who want the robot now and have not been greeted: waiting in front of it or calling."""
        return [v for v in self.visitors.values()
                if v.wanted_s is not None and not v.greeted_s and v.state in WANTING]

    def people(self) -> list[tuple[Visitor, Person]]:
        """Everyone in the hall as the MuJoCo scene places them (robot start frame), nearest first."""
        shown, recorded = [], []
        for visitor in self.visitors.values():
            if visitor.following:
                recorded.append(visitor)
                continue
            x, y = self.hall.to_robot(visitor.position)
            azimuth = math.degrees(math.atan2(y, x))
            if visitor.state in (State.WAITING, State.CALLING, State.TALKING, State.QUEUED):
                facing = 0.0  # turned to the robot
            else:
                heading = math.degrees(visitor.heading) - self.hall.facing_deg
                facing = pepper.wrap_deg(heading - azimuth - 180.0)
            seated = visitor.state == State.SEATED
            shown.append((visitor, Person(azimuth, math.hypot(x, y), 0.72 * visitor.height_m if seated
                                          else visitor.height_m, visitor.speaking, visitor.build, facing)))
        if recorded:  # many at once: their places in one go, each facing the way they walk
            x, y = self.hall.to_robot(tuple(np.array([v.position for v in recorded]).T))
            azimuth, distance = np.degrees(np.arctan2(y, x)), np.hypot(x, y)
            heading = np.degrees([v.heading for v in recorded]) - self.hall.facing_deg
            facing = pepper.wrap_deg(heading - azimuth - 180.0)
            shown += [(v, Person(float(a), float(d), v.height_m, False, v.build, float(f)))
                      for v, a, d, f in zip(recorded, azimuth, distance, facing, strict=True)]
        return sorted(shown, key=lambda pair: pair[1].distance_m)
