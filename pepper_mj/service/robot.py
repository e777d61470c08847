"""The small Robot protocol the service loop drives, and the errors a robot raises.

A robot reads percepts (already the 6-D state, with the time they were
sensed), executes one of the nine actions, and stops. The loop
(:mod:`pepper_mj.service.loop`) does not know which robot it drives: a Pepper
over qi (:class:`pepper_mj.naoqi.qi_robot.QiRobot`, real or virtual), the
MuJoCo world's episodes in process (:class:`pepper_mj.service.episodes.EpisodeRobot`),
or a hall's world (:class:`pepper_mj.hall.robot.HallRobot`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

from pepper_mj.actions import Action
from pepper_mj.observation import Observation


class RobotError(RuntimeError):
    """A robot refused, failed or could not be reached; the message is for the user (no secrets)."""


class Disconnected(RobotError):
    """The connection to the robot was lost; the loop may reconnect."""


class Stalled(Disconnected):
    """A call to the robot did not answer before its deadline: the link is treated as lost."""


class TakenOver(RobotError):
    """Another controller took the robot over: the run ends and touches nothing (the taker gives it back)."""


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
    person: Any = None
    """Whom the state holds, by a label that stays theirs while they are tracked (NAOqi's person Id, a
    hall's visitor); None for nobody, or a robot that cannot tell people apart."""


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


class SimulatedRobot(Robot):
    """A robot inside a simulation: nothing to connect to or give back, and nothing that moves between
    its actions (each runs to its end in ``execute``), so nothing to stop."""

    def connect(self) -> None:
        pass

    def close(self) -> None:
        pass

    def reconnect(self) -> None:
        pass

    def stop(self) -> None:
        pass
