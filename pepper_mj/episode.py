"""An episode's task state in one object (dm_control's ``Task``): whom the scene concerns, the task it
is judged by, its steps, the voice latch, its ending.

Both worlds step one (:meth:`Episode.step`); the virtual Pepper, which ends its
scenes by robot time rather than by steps, asks the same object for its
verdicts (:meth:`Episode.verdict`, :meth:`Episode.success`). What is judged is
:mod:`pepper_mj.rewards` and :mod:`pepper_mj.task`: pure functions of
percepts, the same in every world.
"""

from __future__ import annotations

from typing import Any

from pepper_mj.actions import Action
from pepper_mj.rewards import judge
from pepper_mj.scenes.scene import Scene
from pepper_mj.task import (
    WAITING,
    Outcome,
    Percept,
    Pose,
    StepResult,
    TaskConfig,
    faced_the_voice,
    greeted,
    is_success,
    out_of_bounds,
)

FAULT = StepResult(0.0, True, Outcome.FAULT, "boundary")
"""The verdict on a step in which the world failed (physics diverged)."""


class Episode:
    """One episode of ``scene``, judged by ``task`` as the scene asks (its waiting rule), ended by time
    after ``max_steps`` steps."""

    def __init__(self, scene: Scene, task: TaskConfig, max_steps: int) -> None:
        self.scene = scene
        self.task = scene.task(task)
        self.max_steps = max_steps
        self.steps = 0
        self.voice_faced = False
        """The robot has attended the held voice earlier in this episode (the who-to-greet rewards read it)."""
        self.ended = False

    def step(self, prev: Percept, prev_seen: int | None, action: Action, cur: Percept | None
             ) -> tuple[StepResult, bool, dict[str, Any]]:
        """Taking ``action`` in ``prev`` (whose face or body was person ``prev_seen``'s) and arriving at
        ``cur`` (None: the world failed): the verdict, whether time ran out, and the step's ``info``."""
        faced = greeted(prev, prev_seen)
        self.steps += 1
        if cur is None:
            result = FAULT
        else:
            result = judge(prev, action, cur, self.task, faced == self.scene.target, self.voice_faced)
            self.voice_faced = faced_the_voice(self.voice_faced, prev)
        truncated, info = self._end(result, faced)
        self.ended = result.terminated or truncated
        return result, truncated, info

    def _end(self, result: StepResult, faced: int | None) -> tuple[bool, dict[str, Any]]:
        """Truncation and the ``info`` of one judged step: the one place an episode ends.

        ``info`` carries the reward terms, the scenario, the outcome and the reward mode. At the end
        it adds whom the robot faced when it decided (``greeted``: the index of the person whose face
        the deciding state held, None if no face), whom the scene concerns (``target``) and
        ``is_success``: the right outcome for the right person. Time running out truncates the
        episode; its outcome is TIMEOUT unless the robot was rightly waiting then (scenes where
        waiting does not end the episode).
        """
        truncated = not result.terminated and self.steps >= self.max_steps
        outcome = Outcome.TIMEOUT if truncated and result.outcome not in WAITING else result.outcome
        info: dict[str, Any] = result.reward_terms()
        info.update(scenario=self.scene.scenario, outcome=outcome, mode=result.mode)  # compares as its str value
        if result.terminated or truncated:
            info.update(greeted=faced, target=self.scene.target, is_success=self.success(outcome, faced))
        return truncated, info

    def verdict(self, percept: Percept, seen: int | None, action: Action) -> tuple[StepResult, int | None]:
        """Taking ``action`` in ``percept``, judged on that percept alone (a robot judged by its clock: the
        state it decided in is the state it ends in), and whom it faced then."""
        faced = greeted(percept, seen)
        return judge(percept, action, percept, self.task, faced == self.scene.target, self.voice_faced), faced

    def out_of_bounds(self, pose: Pose) -> bool:
        return out_of_bounds(pose, self.task)

    def success(self, outcome: Outcome, faced: int | None) -> bool:
        """The episode ended the way its scene calls for, with the person it concerns."""
        return is_success(outcome, self.scene.expected) and faced == self.scene.target
