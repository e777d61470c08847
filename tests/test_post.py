"""Going back to the post: after nothing in the state for IDLE_RETURN_S, or watching someone out of
reach for WATCH_RETURN_S, a robot that has moved goes back (hand-timed cases), in the deployment
loop on the robot's clock too."""

from __future__ import annotations

import numpy as np

from pepper_mj.actions import Action
from pepper_mj.observation import Observation
from pepper_mj.policy import Policy
from pepper_mj.post import IDLE_RETURN_S, WATCH_RETURN_S, IdleWatch
from pepper_mj.service.loop import LoopConfig, run_loop
from pepper_mj.service.robot import Reading

NOTHING = Observation()
FACE = Observation(fx=0.1, fy=0.0, bx=0.1, by=0.2, d=0.4)
SOUND = Observation(theta=0.5)
FAR_FACE = Observation(fx=0.1, fy=0.0, bx=0.1, by=0.2, d=0.7)  # watched: the sonar finds nobody within 1.5 m
FAR_CALLER = Observation(fx=0.1, fy=0.0, bx=0.1, by=0.2, theta=0.05, d=0.7)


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


def test_a_robot_that_turned_to_watch_someone_out_of_reach_goes_back_unless_they_come_or_call() -> None:
    idle = IdleWatch()
    assert not idle.step(0.0, FAR_FACE, Action.HEAD_LEFT)  # turned to someone 2 m off, watching from 0 s
    assert not idle.step(WATCH_RETURN_S - 0.01, FAR_FACE, Action.WAIT)
    assert idle.step(WATCH_RETURN_S, FAR_FACE, Action.WAIT)
    idle.at_post()
    assert not any(idle.step(t, FAR_FACE, Action.WAIT) for t in np.arange(10.0, 30.0, 0.2))  # at the post: watches
    assert not idle.step(30.0, FAR_FACE, Action.BODY_LEFT)  # away again, watching from 30 s
    assert not idle.step(33.0, FACE, Action.WAIT)  # they came within range: not out of reach
    assert not idle.step(33.2, FAR_FACE, Action.WAIT)  # out of reach again from 33.2 s
    assert not idle.step(33.2 + WATCH_RETURN_S - 0.01, FAR_CALLER, Action.WAIT)  # they call: not only watched
    assert not idle.step(33.2 + WATCH_RETURN_S, FAR_FACE, Action.WAIT)  # watched afresh from here
    assert idle.step(33.2 + 2 * WATCH_RETURN_S, FAR_FACE, Action.WAIT)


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


class _Faces:
    """A robot that shows a close face, held under the label each read gives; what it was told to do."""

    def __init__(self, labels: list[str]) -> None:
        self.labels, self.stamp, self.done = labels, 0.0, []

    def read(self) -> Reading:
        self.stamp += 0.2
        return Reading(FACE, round(self.stamp, 6), person=self.labels[len(self.done)])

    def execute(self, action: Action) -> None:
        self.done.append(action)

    def stop(self) -> None:
        pass


class _AlwaysGreet(Policy):
    spec = "greet"
    resets = 0

    def reset(self) -> None:
        self.resets += 1

    def act(self, obs: np.ndarray) -> int:
        return int(Action.INTERACT)


def test_the_loop_does_not_greet_the_person_it_greeted_last_until_it_greeted_someone_else() -> None:
    """Someone greeted who stays in view is not greeted again (a WAIT at the post, the policy afresh);
    someone else is, and after them the first person may be greeted again."""
    robot, policy = _Faces(["a", "a", "a", "b", "a", None, None]), _AlwaysGreet()
    summary = run_loop(robot, policy, LoopConfig(rate_hz=None, max_seconds=0.0),
                       until=lambda: len(robot.done) == len(robot.labels))
    assert robot.done == [Action.INTERACT, Action.WAIT, Action.WAIT, Action.INTERACT, Action.INTERACT,
                          Action.INTERACT, Action.INTERACT]  # someone it cannot label: nothing to hold back
    assert summary["not_again"] == 2 and summary["interactions"] == 5
    assert policy.resets == 1 + 7  # the run's start, every greeting and every held-back one


class _Script(Policy):
    spec = "script"

    def __init__(self, actions: list[Action]) -> None:
        self.actions = list(actions)

    def reset(self) -> None:
        pass

    def act(self, obs: np.ndarray) -> int:
        return int(self.actions.pop(0))


def test_a_robot_away_from_its_post_goes_back_instead_of_greeting_the_same_person_again() -> None:
    robot = _Faces(["a", "a", "a"])
    summary = run_loop(robot, _Script([Action.INTERACT, Action.BODY_LEFT, Action.INTERACT]),
                       LoopConfig(rate_hz=None), until=lambda: len(robot.done) == 3)
    assert robot.done == [Action.INTERACT, Action.BODY_LEFT, Action.RESET] and summary["not_again"] == 1
