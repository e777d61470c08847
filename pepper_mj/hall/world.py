"""A hall as a world: the crowd shown in the MuJoCo scene's person slots tick by tick, and the greetings.

The robot is the MuJoCo world's (:class:`~pepper_mj.worlds.pepper_sim.PepperSim`):
bodies, faces, sonar and sound come from physics as in the episodes. Every
20 ms tick the crowd (:mod:`pepper_mj.hall.crowd`) moves and the people who
can be sensed take the scene's four person slots: the nearest four, a speaking
caller always among them (the camera sees bodies to 3.5 m and the sonar
reaches 2.5 m, so whoever is left out is out of reach; the share of ticks with
more than four people within the camera's range is reported as
``pool_overflow``). A greeting that is answered is followed by a conversation
(:meth:`HallWorld.greet`: the talk, then the goodbye while the person walks
off), which two drivers play: the hall's robot in process
(:mod:`pepper_mj.hall.robot`), stepping the simulation through it, and the
virtual Pepper over qi (``robot serve --hall``), on its physics thread's clock.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from pepper_mj.hall.crowd import Crowd
from pepper_mj.hall.hall_files import Hall
from pepper_mj.hall.timeline import SAMPLE_S
from pepper_mj.hall.visitors import Kind
from pepper_mj.scenes.scene import Scene
from pepper_mj.sensors import body_in_range
from pepper_mj.worlds import WorldSpec
from pepper_mj.worlds.mujoco import MujocoConfig
from pepper_mj.worlds.pepper_sim import PepperSim

SLOTS = 4
FAREWELL_S = 3.0
"""A conversation ends with the person walking off while the robot says goodbye."""


@dataclass
class Greeting:
    time_s: float
    visitor: int | None
    kind: Kind | None
    answered: bool
    wrong: bool
    """Someone else (or nobody) was greeted while a visitor or caller was waiting."""
    waiting: list[int]

    def record(self, offset_s: float = 0.0) -> dict[str, Any]:
        return {"time_s": round(self.time_s + offset_s, 2), "visitor": self.visitor, "kind": self.kind,
                "answered": self.answered, "wrong": self.wrong, "waiting": self.waiting}


Phase = tuple[float, Callable[[], None]]
"""A part of a conversation: how long it lasts, and what ends it."""


def hall_world(hall: Hall, base: MujocoConfig | None = None) -> WorldSpec:
    """The MuJoCo world of a hall: ``base``'s (the defaults) in the hall's room, callers heard whenever
    they speak (a scene's sound lasts its first second). Options (hearing, the voice cue) and a room
    of the user's go on top of it, as on any world."""
    base = base or MujocoConfig()
    sim = replace(base.sim, sound=replace(base.sim.sound, speech_s=1e9), room=hall.room)
    return WorldSpec("mujoco", replace(base, sim=sim))


class HallWorld:
    """One hall around one simulated robot, from an empty hall at time 0; ``seed`` seeds the arrivals,
    the crowd's other draws, the robot's sensors and the conversations, apart. ``timeline``: sample who
    was where for the report (a server that runs for days does not); ``start_s``: where in the hall's
    recording (if it has one) its time 0 falls."""

    def __init__(self, hall: Hall, seed: int | tuple[int, ...], config: MujocoConfig, timeline: bool = False,
                 start_s: float = 0.0) -> None:
        self.hall, self.config, self.sampling = hall, config, timeline
        arrivals, behaviour, sensors, self.rng = (np.random.default_rng(s) for s in
                                                  np.random.SeedSequence(seed).spawn(4))
        self.sim = PepperSim(config.sim)
        self.sim.stage(Scene(), sensors)
        self.crowd = Crowd(hall, arrivals, behaviour, start_s)
        self.greetings: list[Greeting] = []
        self.timeline: list[tuple[float, float, list[tuple[int, str, str, float, float]]]] = []
        self.shown: list[int] = []
        """Whose figures the person slots hold, slot by slot (visitor ids)."""
        self.talking_with: int | None = None
        """Whom the robot is talking to (a conversation, its goodbye included)."""
        self._ticks = self._crowded = 0
        self._next_sample = 0.0
        self.sim.on_tick = self._tick

    @property
    def time_s(self) -> float:
        return self.crowd.time_s

    def gaze_deg(self) -> float:
        base, yaw, _ = self.sim.joint_angles()
        return math.degrees(base + yaw)

    def _tick(self, dt: float) -> None:
        self.crowd.tick(dt, self.gaze_deg(), busy=self.talking_with is not None)
        people = self.crowd.people()
        self._ticks += 1
        self._crowded += sum(body_in_range(p.distance_m) for _, p in people) > SLOTS
        chosen = people[:SLOTS]
        caller = next(((v, p) for v, p in people if p.speaking), None)
        if caller is not None and caller not in chosen:
            chosen = [*chosen[: SLOTS - 1], caller]
        # who stays in view keeps their order, newcomers come after: a slot takes a new figure only
        # when its occupant changes
        by_id = {v.id: p for v, p in chosen}
        slots = [vid for vid in self.shown if vid in by_id] + [v.id for v, _ in chosen if v.id not in self.shown]
        reshaped = [i >= len(self.shown) or self.shown[i] != vid for i, vid in enumerate(slots)]
        self.shown = slots
        self.sim.show(tuple(by_id[vid] for vid in slots), reshaped)
        now = self.crowd.time_s
        if self.sampling and now >= self._next_sample:
            self._next_sample += SAMPLE_S
            self.timeline.append((round(now, 1), round(self.gaze_deg(), 1), [
                (v.id, v.kind, v.state, round(p.azimuth_deg, 1), round(p.distance_m, 2)) for v, p in people]))

    def visitor_in_slot(self, slot: int | None, shown: list[int] | None = None) -> int | None:
        """The visitor whose figure slot ``slot`` held (in ``shown``, the slots as they were then)."""
        shown = self.shown if shown is None else shown
        return None if slot is None or slot >= len(shown) else shown[slot]

    def greet(self, visitor_id: int | None, began_s: float) -> tuple[Phase, ...]:
        """The robot greeted ``visitor_id`` (None: nobody in view) in a greeting that began at ``began_s``;
        returns the conversation that follows, phase by phase: the talk, which ends with the person
        walking off, and the goodbye while they go, which ends with the robot free (none: nobody
        answered). Who was waiting is judged at ``began_s``: someone who came to stand in front while
        the robot's greeting was under way did not wait for it."""
        waiting = [v.id for v in self.crowd.wanting() if v.wanted_s <= began_s]
        visitor = None if visitor_id is None else self.crowd.visitors.get(visitor_id)
        answered = visitor is not None and self.crowd.greet(visitor.id, began_s)
        self.greetings.append(Greeting(began_s, visitor_id, None if visitor is None else visitor.kind, answered,
                                       bool(waiting) and visitor_id not in waiting, waiting))
        if not answered:
            return ()
        self.talking_with = visitor_id
        talk_s = float(self.rng.uniform(*self.hall.traffic.conversation_s))
        return ((talk_s, self._say_goodbye), (FAREWELL_S, self._conversation_over))

    def _say_goodbye(self) -> None:
        """The talk is over: the person walks off (for ``FAREWELL_S``, the goodbye)."""
        if self.talking_with is not None:
            self.crowd.release(self.talking_with)

    def _conversation_over(self) -> None:
        self.talking_with = None

    def records(self, offset_s: float = 0.0) -> dict[str, Any]:
        """Everyone who came, every greeting, on a clock starting at ``offset_s``."""
        visitors = [*self.crowd.gone, *self.crowd.visitors.values()]
        return {
            "visitors": [v.record(offset_s) for v in sorted(visitors, key=lambda v: v.id)],
            "greetings": [g.record(offset_s) for g in self.greetings],
            "seconds": round(self.time_s, 2),
            "pool_overflow": self._crowded / max(self._ticks, 1),
        }
