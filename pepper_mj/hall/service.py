"""Continuous service in process: Pepper runs its policy in a hall for a whole simulated period.

The policy acts as the deployment loop drives it, one state at a time, and the
robot does what the robot bridge (:class:`~pepper_mj.naoqi.qi_robot.QiRobot`)
makes a Pepper do. After INTERACT the greeted person (the one whose face or
body the deciding state held) answers if they came for the robot: a
conversation holds the robot for a drawn time, then they walk off while it
says goodbye. After INTERACT and RESET the robot looks ahead from its post
again (head neutral, base at the station's heading), its policy's memory is
reset and the held sound dropped; a held sound expires 15 s after its last
reading; a robot away from its post with nothing in its state for a while goes
back to it (:mod:`pepper_mj.post`, recorded as RETURN). So the same hall run
here and behind the virtual Pepper over qi (``robot serve --hall``) is the
same service.
"""

from __future__ import annotations

from typing import Any

from pepper_mj.actions import Action
from pepper_mj.hall.hall_files import Hall
from pepper_mj.hall.scene import FAREWELL_S, HallScene, hall_config
from pepper_mj.observation import VOICE_FIELDS
from pepper_mj.policy import Policy
from pepper_mj.post import IdleWatch
from pepper_mj.task import greeted
from pepper_mj.worlds.mujoco import perform

DRAIN_S = 300.0
"""After a shard's time, how long at most those still waiting are served, nobody else coming in."""


class HallService:
    """One hall, one robot, one policy, from an empty hall at time 0."""

    def __init__(self, hall: Hall, policy: Policy, seed: int | tuple[int, ...], hearing: str = "model") -> None:
        self.policy = policy
        self.config = hall_config(hall, hearing)
        self.scene = HallScene(hall, seed, self.config)
        self.sim, self.crowd = self.scene.sim, self.scene.crowd
        self.voice = policy.state == VOICE_FIELDS
        self.actions: list[tuple[float, str]] = []

    def run(self, seconds: float, drain_s: float = DRAIN_S) -> None:
        """Serve for ``seconds`` of robot time, then, the doors closed, until nobody who came in that
        time waits for the robot (or their turn) any more (at most ``drain_s``), so that every arrival
        is served or gives up."""
        sim, policy, scene = self.sim, self.policy, self.scene
        policy.reset()
        idle = IdleWatch()
        end = sim.time + seconds
        while sim.fault is None and (sim.time < end or (sim.time < end + drain_s and self._waited_for())):
            self.crowd.closed = sim.time >= end
            sim.localizer.hold.expire(sim.time)
            sensed = sim.sense()
            percept, shown = sensed.percept(), list(scene.shown)
            action = Action(int(policy.act(percept.obs.to_array(self.voice))))
            back = idle.step(sim.time, percept.obs, action)
            self.actions.append((round(scene.time_s, 2), "RETURN" if back else action.name))
            if back:
                action = Action.RESET  # the return is a RESET's motion
            if action is Action.INTERACT:
                who = scene.visitor_in_slot(greeted(percept, sensed.person), shown)
                began = scene.time_s
                perform(sim, action, self.config)
                talk = scene.greet(who, began)
                if talk:
                    sim.run(talk)
                    scene.say_goodbye()
                    sim.run(FAREWELL_S)
                    scene.conversation_over()
            else:
                perform(sim, action, self.config)
            if action in (Action.INTERACT, Action.RESET):
                sim.wrap_base()  # the post is a heading, not a count of turns
                perform(sim, Action.RESET, self.config)
                policy.reset()
                sim.localizer.hold.clear()
                idle.at_post()
        if sim.fault is not None:
            raise RuntimeError(f"the hall's physics failed: {sim.fault}")


    def _waited_for(self) -> bool:
        return bool(self.crowd.wanting() or self.crowd.in_line()) or self.scene.talking_with is not None


def serve_hour(hall: Hall, policy: Policy, seed: int, hour: int, seconds: float = 3600.0,
               hearing: str = "model", timeline: bool = False) -> dict[str, Any]:
    """One hour of service (an independent shard, from an empty hall), its clock from ``hour`` * 1 h;
    with ``timeline``, the samples of who was where and what the robot did, for the report."""
    service = HallService(hall, policy, (seed, hour), hearing)
    service.run(seconds)
    result = {"hour": hour, **service.scene.records(hour * 3600.0), "seconds": seconds}
    if timeline:
        offset = hour * 3600.0
        result["timeline"] = {"samples": [(t + offset, gaze, people) for t, gaze, people in service.scene.timeline],
                              "actions": [(t + offset, name) for t, name in service.actions]}
    return result
