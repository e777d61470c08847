"""Continuous service: Pepper runs its policy in a hall for a whole simulated period.

The robot is the MuJoCo world's (:class:`~pepper_mj.worlds.pepper_sim.PepperSim`):
bodies, faces, sonar and sound come from physics as in the episodes. Every
20 ms tick the crowd (:mod:`pepper_mj.hall.crowd`) moves and the people who
can be sensed take the scene's four person slots: the nearest four, a calling
caller always among them (the camera sees bodies to 3.5 m and the sonar to
2.5 m, so whoever is left out is out of reach; the share of ticks with more
than four people within the camera's range is reported as ``pool_overflow``).

The policy acts as the deployment loop drives it, one state at a time. After
INTERACT the greeted person (the one whose face or body the deciding state
held) answers if they came for the robot: a conversation holds the robot for a
drawn time, then they leave; a greeting nobody answers takes the greeting's
own time. After a conversation and after RESET the robot returns to its
station's heading; the policy's memory is reset and the held sound dropped,
as the robot bridge does after INTERACT and RESET, and a held sound expires
15 s after its last reading, as there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from pepper_mj.actions import Action
from pepper_mj.hall.crowd import Crowd
from pepper_mj.hall.hall_files import Hall
from pepper_mj.observation import VOICE_FIELDS
from pepper_mj.policy import Policy
from pepper_mj.scenes.scene import Scene
from pepper_mj.sensors import SoundModel, body_in_range
from pepper_mj.task import greeted
from pepper_mj.worlds.mujoco import MujocoConfig, perform
from pepper_mj.worlds.pepper_sim import JOINTS, WAVE_S, PepperSim
from pepper_mj.worlds.sim_config import SimConfig

SOUND_HOLD_S = 15.0
"""A held sound expires this long after its last reading (the robot bridge's ``sound_hold_s``)."""
SLOTS = 4
SAMPLE_S = 1.0
"""How often the timeline is sampled."""


@dataclass
class Greeting:
    time_s: float
    visitor: int | None
    kind: str | None
    answered: bool
    wrong: bool
    """Someone else (or nobody) was greeted while a visitor or caller was waiting."""
    waiting: list[int]

    def record(self) -> dict[str, Any]:
        return {"time_s": round(self.time_s, 2), "visitor": self.visitor, "kind": self.kind,
                "answered": self.answered, "wrong": self.wrong, "waiting": self.waiting}


class HallService:
    """One hall, one robot, one policy, from an empty hall at time 0."""

    def __init__(self, hall: Hall, policy: Policy, seed: int | tuple[int, ...], hearing: str = "model") -> None:
        self.hall, self.policy = hall, policy
        rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(4)]
        self.rng = rngs[0]
        sound = SoundModel(speech_s=1e9)  # callers speak whenever they speak, not for the first second
        voice = policy.state == VOICE_FIELDS
        self.config = MujocoConfig(sim=SimConfig(sound=sound, hearing=hearing, room=hall.room))
        self.sim = PepperSim(self.config.sim)
        self.sim.stage(Scene(), rngs[1])
        self.crowd = Crowd(hall, rngs[2], rngs[3])
        self.voice = voice
        self.greetings: list[Greeting] = []
        self.timeline: list[tuple[float, float, list[tuple[int, str, str, float, float]]]] = []
        self.actions: list[tuple[float, str]] = []
        self._shown: list[int] = []
        self._ticks = self._crowded = 0
        self._next_sample = 0.0
        self.sim.on_tick = self._tick

    # -- the world, tick by tick -----------------------------------------------------------------
    def _gaze_deg(self) -> float:
        base, yaw, _ = self.sim.joint_angles()
        return math.degrees(base + yaw)

    def _tick(self, dt: float) -> None:
        self.crowd.tick(dt, self._gaze_deg())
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
        slots = [vid for vid in self._shown if vid in by_id] + [v.id for v, _ in chosen if v.id not in self._shown]
        reshaped = [i >= len(self._shown) or self._shown[i] != vid for i, vid in enumerate(slots)]
        self._shown = slots
        self.sim.show(tuple(by_id[vid] for vid in slots), reshaped)
        now = self.crowd.time_s
        if now >= self._next_sample:
            self._next_sample += SAMPLE_S
            self.timeline.append((round(now, 1), round(self._gaze_deg(), 1), [
                (v.id, v.kind, v.state, round(p.azimuth_deg, 1), round(p.distance_m, 2)) for v, p in people]))

    # -- the robot ---------------------------------------------------------------------------------
    def run(self, seconds: float) -> None:
        """Serve for ``seconds`` of robot time."""
        sim, policy = self.sim, self.policy
        policy.reset()
        end = sim.time + seconds
        while sim.time < end and sim.fault is None:
            hold = sim.localizer.hold
            if hold.last_s is not None and sim.time - hold.last_s > SOUND_HOLD_S:
                hold.clear()
            sensed = sim.sense()
            percept, shown = sensed.percept(), list(self._shown)
            action = Action(int(policy.act(percept.obs.to_array(self.voice))))
            self.actions.append((round(sim.time, 2), action.name))
            if action is Action.INTERACT:
                seen = greeted(percept, sensed.person)
                perform(sim, action, self.config)
                self._greet(None if seen is None or seen >= len(shown) else shown[seen])
            else:
                perform(sim, action, self.config)
            if action in (Action.INTERACT, Action.RESET):
                self._back_to_station()
        if sim.fault is not None:
            raise RuntimeError(f"the hall's physics failed: {sim.fault}")

    def _greet(self, visitor_id: int | None) -> None:
        now = self.crowd.time_s - WAVE_S  # the greeting began with the wave
        waiting = [v.id for v in self.crowd.wanting()]
        visitor = None if visitor_id is None else self.crowd.visitors.get(visitor_id)
        answered = visitor is not None and self.crowd.greet(visitor.id, now)
        self.greetings.append(Greeting(now, visitor_id, None if visitor is None else visitor.kind, answered,
                                       bool(waiting) and visitor_id not in waiting, waiting))
        if answered:
            self.sim.run(float(self.rng.uniform(*self.hall.traffic.conversation_s)))
            self.crowd.release(visitor.id)

    def _back_to_station(self) -> None:
        for joint in JOINTS:
            self.sim.set_joint_target(joint, 0.0)
        self.sim.move(self.config.max_motion_s)
        self.policy.reset()
        self.sim.localizer.hold.clear()

    # -- what happened -------------------------------------------------------------------------------
    def records(self, offset_s: float = 0.0) -> dict[str, Any]:
        """Everyone who came, every greeting, on a clock starting at ``offset_s``."""
        visitors = [*self.crowd.gone, *self.crowd.visitors.values()]
        shift = lambda r: {**r, **{k: (None if r[k] is None else round(r[k] + offset_s, 2))  # noqa: E731
                                   for k in ("entered_s", "wanted_s", "left_s")},
                           "greeted_s": [round(t + offset_s, 2) for t in r["greeted_s"]]}
        return {
            "visitors": [shift(v.record()) for v in sorted(visitors, key=lambda v: v.id)],
            "greetings": [{**g.record(), "time_s": round(g.time_s + offset_s, 2)} for g in self.greetings],
            "seconds": round(self.sim.time, 2),
            "pool_overflow": self._crowded / max(self._ticks, 1),
        }


def serve_hour(hall: Hall, policy: Policy, seed: int, hour: int, seconds: float = 3600.0,
               hearing: str = "model", timeline: bool = False) -> dict[str, Any]:
    """One hour of service (an independent shard, from an empty hall), its clock from ``hour`` * 1 h;
    with ``timeline``, the samples of who was where and what the robot did, for the report."""
    service = HallService(hall, policy, (seed, hour), hearing)
    service.run(seconds)
    result = {"hour": hour, **service.records(hour * 3600.0)}
    if timeline:
        offset = hour * 3600.0
        result["timeline"] = {"samples": [(t + offset, gaze, people) for t, gaze, people in service.timeline],
                              "actions": [(t + offset, name) for t, name in service.actions]}
    return result

