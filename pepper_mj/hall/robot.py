"""A hall's robot in process: the hall's world behind the Robot protocol, on the simulation's clock.

The service loop (:mod:`pepper_mj.service.loop`) drives it as it drives a
Pepper over qi, one state at a time, and it does what the robot bridge
(:class:`~pepper_mj.naoqi.qi_robot.QiRobot`) makes a Pepper do. INTERACT
greets the person whose face or body the deciding state held; if they came
for the robot, the conversation that follows (:meth:`HallWorld.greet`: the
talk, then the goodbye while they walk off) holds the robot. After INTERACT
and RESET the robot looks ahead from its post again (head neutral, base at the
station's heading) and the held sound is dropped; a held sound expires 15 s
after its last reading. So the same hall served here and behind the virtual
Pepper over qi (``robot serve --hall``) is the same service.
"""

from __future__ import annotations

from pepper_mj.actions import Action
from pepper_mj.hall.hall_files import Hall
from pepper_mj.hall.world import HallWorld
from pepper_mj.observation import Observation
from pepper_mj.service.clock import SimClock
from pepper_mj.service.robot import Reading, SimulatedRobot
from pepper_mj.task import Percept, Pose, greeted
from pepper_mj.worlds import WorldSpec
from pepper_mj.worlds.mujoco import perform

DRAIN_S = 300.0
"""After a shard's time, how long at most those still waiting are served, nobody else coming in."""


class HallRobot(SimulatedRobot):
    """One robot in ``hall``'s ``world`` (a MuJoCo world spec, :func:`~pepper_mj.hall.world.hall_world`),
    from an empty hall at time 0, open for ``seconds`` and then, the doors closed, until nobody who came
    in that time waits for it (or their turn) any more, at most ``drain_s`` longer; ``start_s``: where in
    the hall's recording (if it has one) its time 0 falls."""

    def __init__(self, hall: Hall, world: WorldSpec, seed: int | tuple[int, ...], seconds: float,
                 drain_s: float = DRAIN_S, timeline: bool = False, start_s: float = 0.0) -> None:
        self.config = world.world_config()
        self.world = HallWorld(hall, seed, self.config, timeline, start_s)
        self.sim, self.crowd = self.world.sim, self.world.crowd
        self.clock = SimClock(lambda: self.sim.time, self.sim.run)
        self.seconds, self.drain_s = seconds, drain_s
        self.actions: list[tuple[float, str]] = []
        """What the robot did when (hall time, an action's name or RETURN), for the report."""
        self._percept = Percept(Observation(), Pose())
        self._person: int | None = None
        self._shown: list[int] = []

    def day_over(self) -> bool:
        """The hall has closed and nobody it let in still waits for the robot (or the drain ran out)."""
        sim, end = self.sim, self.seconds
        if sim.time < end:
            return False
        waited_for = bool(self.crowd.wanting() or self.crowd.in_line()) or self.world.talking_with is not None
        return not (sim.time < end + self.drain_s and waited_for)

    def note(self, name: str) -> None:
        """The loop's step, as the report's timeline shows it (when the world samples one)."""
        if self.world.sampling:
            self.actions.append((round(self.world.time_s, 2), name))

    def read(self) -> Reading:
        sim = self.sim
        if sim.fault is not None:
            return Reading(self._percept.obs, sim.time, halt=f"the hall's physics failed: {sim.fault}")
        self.crowd.closed = sim.time >= self.seconds
        sim.localizer.hold.expire(sim.time)
        sensed = sim.sense()
        self._percept, self._person, self._shown = sensed.percept(), sensed.person, list(self.world.shown)
        return Reading(self._percept.obs, sim.time, person=self.world.visitor_in_slot(self._person, self._shown))

    def execute(self, action: Action) -> None:
        sim, world = self.sim, self.world
        if action is Action.INTERACT:
            who = world.visitor_in_slot(greeted(self._percept, self._person), self._shown)
            began = world.time_s
            perform(sim, action, self.config)
            for seconds, then in world.greet(who, began):
                sim.run(seconds)
                then()
        else:
            perform(sim, action, self.config)
        if action in (Action.INTERACT, Action.RESET):  # back to the post
            sim.wrap_base()  # the post is a heading, not a count of turns
            perform(sim, Action.RESET, self.config)
            sim.localizer.hold.clear()
