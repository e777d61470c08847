"""A hall as a MuJoCo scene: the crowd shown in the person slots tick by tick, and the greetings.

The robot is the MuJoCo world's (:class:`~pepper_mj.worlds.pepper_sim.PepperSim`):
bodies, faces, sonar and sound come from physics as in the episodes. Every
20 ms tick the crowd (:mod:`pepper_mj.hall.crowd`) moves and the people who
can be sensed take the scene's four person slots: the nearest four, a speaking
caller always among them (the camera sees bodies to 3.5 m and the sonar
reaches 2.5 m, so whoever is left out is out of reach; the share of ticks with
more than four people within the camera's range is reported as
``pool_overflow``). Two drivers hold one: the in-process service
(:mod:`pepper_mj.hall.service`) and the virtual Pepper over qi
(``robot serve --hall``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from pepper_mj.hall.crowd import Crowd
from pepper_mj.hall.hall_files import Hall
from pepper_mj.scenes.scene import Scene
from pepper_mj.sensors import body_in_range
from pepper_mj.worlds.mujoco import MujocoConfig
from pepper_mj.worlds.pepper_sim import PepperSim

SLOTS = 4
FAREWELL_S = 3.0
"""A conversation ends with the person walking off while the robot says goodbye."""
SAMPLE_S = 0.5
"""How often the timeline is sampled (the report's plot and its top-down video)."""


@dataclass
class Greeting:
    time_s: float
    visitor: int | None
    kind: str | None
    answered: bool
    wrong: bool
    """Someone else (or nobody) was greeted while a visitor or caller was waiting."""
    waiting: list[int]

    def record(self, offset_s: float = 0.0) -> dict[str, Any]:
        return {"time_s": round(self.time_s + offset_s, 2), "visitor": self.visitor, "kind": self.kind,
                "answered": self.answered, "wrong": self.wrong, "waiting": self.waiting}


def hall_config(hall: Hall, hearing: str = "model", base: MujocoConfig | None = None) -> MujocoConfig:
    """The MuJoCo world of a hall: ``base``'s (the defaults) in the hall's room, callers heard whenever
    they speak (a scene's sound lasts its first second)."""
    base = base or MujocoConfig()
    sim = replace(base.sim, sound=replace(base.sim.sound, speech_s=1e9), hearing=hearing, room=hall.room)
    return replace(base, sim=sim)


class HallScene:
    """One hall around one simulated robot, from an empty hall at time 0; ``seed`` seeds the arrivals,
    the crowd's other draws, the robot's sensors and the conversations, apart."""

    def __init__(self, hall: Hall, seed: int | tuple[int, ...], config: MujocoConfig) -> None:
        self.hall, self.config = hall, config
        arrivals, behaviour, sensors, self.rng = (np.random.default_rng(s) for s in
                                                  np.random.SeedSequence(seed).spawn(4))
        self.sim = PepperSim(config.sim)
        self.sim.stage(Scene(), sensors)
        self.crowd = Crowd(hall, arrivals, behaviour)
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
        if now >= self._next_sample:
            self._next_sample += SAMPLE_S
            self.timeline.append((round(now, 1), round(self.gaze_deg(), 1), [
                (v.id, v.kind, v.state, round(p.azimuth_deg, 1), round(p.distance_m, 2)) for v, p in people]))

    def visitor_in_slot(self, slot: int | None, shown: list[int] | None = None) -> int | None:
        """The visitor whose figure slot ``slot`` held (in ``shown``, the slots as they were then)."""
        shown = self.shown if shown is None else shown
        return None if slot is None or slot >= len(shown) else shown[slot]

    def greet(self, visitor_id: int | None, began_s: float) -> float:
        """The robot greeted ``visitor_id`` (None: nobody in view) in a greeting that began at ``began_s``;
        returns how long the conversation that follows holds the robot before its goodbye (0: nobody
        answered). Who was waiting is judged at ``began_s``: someone who came to stand in front while the
        robot's greeting was under way did not wait for it."""
        waiting = [v.id for v in self.crowd.wanting() if v.wanted_s <= began_s]
        visitor = None if visitor_id is None else self.crowd.visitors.get(visitor_id)
        answered = visitor is not None and self.crowd.greet(visitor.id, began_s)
        self.greetings.append(Greeting(began_s, visitor_id, None if visitor is None else visitor.kind, answered,
                                       bool(waiting) and visitor_id not in waiting, waiting))
        if not answered:
            return 0.0
        self.talking_with = visitor_id
        return float(self.rng.uniform(*self.hall.traffic.conversation_s))

    def say_goodbye(self) -> None:
        """The conversation is over: the person walks off (for ``FAREWELL_S``, the goodbye)."""
        if self.talking_with is not None:
            self.crowd.release(self.talking_with)

    def conversation_over(self) -> None:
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
