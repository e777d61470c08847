"""The small Robot protocol the control loop drives, and its in-process MuJoCo backend.

A backend reads percepts (already the 6-D state, with the time they were
sensed), executes one of the nine actions, and stops. The control loop
(:mod:`pepper_mj.naoqi.loop`) does not know which backend it drives: the qi
one (:class:`pepper_mj.naoqi.qi_robot.QiRobot`) for a real or virtual
Pepper, or :class:`MujocoRobot` here, which runs the MuJoCo world in the
same process and stages its next scene after every INTERACT or RESET.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

from pepper_mj.actions import Action
from pepper_mj.observation import Observation
from pepper_mj.scenes.cases import Case, episode_seed, paper_cases
from pepper_mj.worlds import WorldSpec


class RobotError(RuntimeError):
    """A robot refused, failed or could not be reached; the message is for the user (no secrets)."""


class Disconnected(RobotError):
    """The connection to the robot was lost; the loop may reconnect."""


class Stalled(Disconnected):
    """A call to the robot did not answer before its deadline: the link is treated as lost."""


class Interrupted(RobotError):
    """A wait on the robot was cut short because the run is ending (a signal, --max-seconds)."""


@dataclass
class Reading:
    """One read of the robot's percepts."""

    obs: Observation
    stamp: float | None
    """The newest robot timestamp among the percepts (robot clock, seconds), None if none carries one."""
    faults: list[str] = field(default_factory=list)
    """Malformed or non-finite values, treated as absent."""
    halt: str | None = None
    """Set when the robot reports a fall or a failed move: the loop must stop."""


class Robot(Protocol):
    """What the control loop needs from a robot."""

    def connect(self) -> None: ...

    def close(self) -> None: ...

    def reconnect(self) -> None:
        """Connect again after :class:`Disconnected`, re-checking the robot's state before moving."""
        ...

    def read(self) -> Reading: ...

    def execute(self, action: Action) -> float | None:
        """Send the action's commands and wait for blocking ones; returns the ``time.perf_counter()``
        at which the command went out (None: nothing sent)."""
        ...

    def stop(self) -> None:
        """Stop every motion now and hold."""
        ...

    def __enter__(self) -> Robot:
        """Backends that subclass Robot get connect-on-enter, close-on-exit from here; a start that
        fails half-way is closed too, so whatever it had changed on the robot is given back."""
        try:
            self.connect()
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class MujocoRobot(Robot):
    """The MuJoCo world as a Robot, in process: each action is one world step."""

    def __init__(self, cases: list[Case] | None = None, seed: int = 0, world: WorldSpec | None = None) -> None:
        self.cases = cases or paper_cases()
        self.seed = seed
        self.env = (world or WorldSpec("mujoco")).make()
        self.records: list[dict] = []
        self._index = -1
        self._counts = [0] * len(self.cases)

    def connect(self) -> None:
        self._next_scene()

    def close(self) -> None:
        self.env.close()

    def reconnect(self) -> None:
        pass

    def _next_scene(self) -> None:
        self._index = (self._index + 1) % len(self.cases)
        case = self.cases[self._index]
        seed = episode_seed(self.seed, case.seed_key, self._counts[self._index])
        self._counts[self._index] += 1
        self.env.reset(seed=seed, options=case.options(seed))

    def read(self) -> Reading:
        return Reading(self.env.percept.obs, self.env.sim.time)

    def execute(self, action: Action) -> None:
        _, _, terminated, truncated, info = self.env.step(int(action))
        if terminated or truncated:
            scene = str(self.cases[self._index].key)
            self.records.append({"scene": scene, "outcome": str(info["outcome"]), "success": info["is_success"]})
            self._next_scene()

    def stop(self) -> None:
        pass
