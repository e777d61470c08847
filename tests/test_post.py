"""Going back to the post: after nothing in the state for IDLE_RETURN_S, a robot that has moved
goes back (hand-timed cases), in the deployment loop on the robot's clock too."""

from __future__ import annotations

import numpy as np

from pepper_mj.actions import Action
from pepper_mj.observation import Observation
from pepper_mj.policy import Policy
from pepper_mj.post import IDLE_RETURN_S, IdleWatch
from pepper_mj.service.loop import LoopConfig, run_loop
from pepper_mj.service.robot import Reading

NOTHING = Observation()
FACE = Observation(fx=0.1, fy=0.0, bx=0.1, by=0.2, d=0.4)
SOUND = Observation(theta=0.5)


def test_a_robot_at_its_post_never_goes_back_however_long_it_waits() -> None:
    idle = IdleWatch()
    assert not any(idle.step(t, NOTHING, Action.WAIT) for t in np.arange(0.0, 60.0, 0.2))


def test_a_robot_that_moved_goes_back_after_the_quiet_time_and_a_percept_restarts_it() -> None:
    idle = IdleWatch()
    assert not idle.step(0.0, FACE, Action.BODY_LEFT)  # turned to someone, who then went
    assert not idle.step(1.0, NOTHING, Action.WAIT)  # quiet from 1.0 s
    assert not idle.step(1.0 + IDLE_RETURN_S - 0.01, NOTHING, Action.LOOK_UP)
    assert not idle.step(4.0, SOUND, Action.WAIT)  # a sound: not quiet any more
    assert not idle.step(4.25, NOTHING, Action.WAIT)  # quiet again from 4.25 s
    assert not idle.step(4.25 + IDLE_RETURN_S - 0.01, NOTHING, Action.WAIT)
    assert idle.step(4.25 + IDLE_RETURN_S, NOTHING, Action.WAIT)
    idle.at_post()
    assert not idle.step(20.0, NOTHING, Action.WAIT) and not idle.step(40.0, NOTHING, Action.WAIT)


class _Clockwork:
    """A robot whose percepts show nothing, stamped 0.2 s of robot time apart (a virtual Pepper at
    ten times real time would stamp its percepts so), recording what it was told to do."""

    def __init__(self) -> None:
        self.stamp, self.done = 0.0, []

    def read(self) -> Reading:
        self.stamp += 0.2
        return Reading(NOTHING, round(self.stamp, 6))

    def execute(self, action: Action) -> None:
        self.done.append((round(self.stamp, 6), action))

    def stop(self) -> None:
        pass


class _TurnOnceThenWait(Policy):
    spec = "turn once, then wait"

    def __init__(self) -> None:
        self.turned = False

    def reset(self) -> None:
        pass

    def act(self, obs: np.ndarray) -> int:
        first, self.turned = not self.turned, True
        return int(Action.BODY_LEFT if first else Action.WAIT)


def test_the_loop_goes_back_to_the_post_on_the_robots_clock() -> None:
    robot = _Clockwork()
    summary = run_loop(robot, _TurnOnceThenWait(), LoopConfig(rate_hz=200.0, max_seconds=1.0))
    returns = [t for t, action in robot.done if action is Action.RESET]
    assert summary["returns"] == len(returns) == 1 and summary["actions"]["RESET"] == 0
    assert returns[0] == round(0.2 + IDLE_RETURN_S, 6)  # quiet from the first read, the turn made there
