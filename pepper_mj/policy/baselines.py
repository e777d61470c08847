"""The baselines: what NAOqi's ALBasicAwareness documents that Pepper does by itself, and chance."""

from __future__ import annotations

import math

import numpy as np

from pepper_mj.actions import BODY_STEP_DEG, HEAD_YAW_STEP_DEG, N_ACTIONS, Action
from pepper_mj.observation import Observation, offset_angles, theta_bearing_deg
from pepper_mj.policy.base import OwnPose, Policy
from pepper_mj.task import DEFAULT_TASK, TaskConfig


class BasicAwarenessPolicy(Policy):
    """What Pepper does by itself: NAOqi ALBasicAwareness's documented behaviour, in our actions.

    Stimuli in priority order people > sound (there is no touch or movement in
    the state). A sound is *looked at*: the head turns towards it (1 deg a
    step, the way ALBasicAwareness moves the head first), and the base rotates
    only for what lies beyond the head's reach. A person found is *tracked* in
    BodyRotation mode: the base turns to bring the head back to the front
    while the head keeps the face centred. The person is *engaged* (greeted)
    once tracked and inside engagement zone 1 (1.5 m, d <= 0.5); a person
    further away is watched. Nobody at the stimulus: go back (RESET).
    The head's yaw is not in the state, so the controller counts its own
    head and base steps, as ALBasicAwareness knows its joint angles.
    """

    spec = "builtin:basic-awareness"

    def __init__(self, task: TaskConfig = DEFAULT_TASK) -> None:
        self.task = task
        self.pose = OwnPose()

    @property
    def head_yaw(self) -> float:
        return self.pose.head_yaw_deg

    def reset(self, seed: int | None = None) -> None:
        self.pose.reset()

    def _do(self, action: Action) -> int:
        return self.pose.note(action)

    def _look(self, left: bool) -> int:
        """Turn the head one step, or the base where the head has reached its limit."""
        step = HEAD_YAW_STEP_DEG if left else -HEAD_YAW_STEP_DEG
        if abs(self.head_yaw + step) <= self.task.head_yaw_limit_deg:
            return self._do(Action.HEAD_LEFT if left else Action.HEAD_RIGHT)
        return self._do(Action.BODY_LEFT if left else Action.BODY_RIGHT)

    def act(self, obs: np.ndarray) -> int:
        state = Observation(*(float(v) for v in obs))
        fx, fy, d = state.fx, state.fy, state.d
        if state.face_seen:  # a person: track and engage
            error_x = offset_angles(fx, fy)[0]  # face bearing from the view centre, left +
            if abs(self.head_yaw) > BODY_STEP_DEG / 2 and abs(error_x) < 2.0:
                # BodyRotation: turn the base towards where the head looks; the face then moves
                # across the view and the head follows it on the next steps
                return self._do(Action.BODY_LEFT if self.head_yaw > 0 else Action.BODY_RIGHT)
            if abs(error_x) >= 1.0:
                return self._look(left=error_x > 0)
            if math.hypot(fx, fy) >= self.task.centred_threshold:
                return self._do(Action.LOOK_UP if fy < 0 else Action.LOOK_DOWN)
            return self._do(Action.INTERACT if d <= self.task.interaction_distance else Action.WAIT)
        if state.body_seen:  # a body: look up at where the face must be
            return self._do(Action.LOOK_UP)
        if state.sound_heard:  # a sound: look at it, head first
            gaze_error = theta_bearing_deg(state.theta) - self.head_yaw
            if abs(gaze_error) > 2.0:
                return self._look(left=gaze_error > 0)
            return self._do(Action.RESET)  # looked at the source: nobody there, go back
        return self._do(Action.WAIT)


class RandomPolicy(Policy):
    """Uniform over the nine actions; seeded per episode by ``reset``."""

    spec = "builtin:random"

    def __init__(self, seed: int | None = None) -> None:
        self._rng = np.random.default_rng(seed)

    def reset(self, seed: int | None = None) -> None:
        if seed is not None:
            self._rng = np.random.default_rng(seed)

    def act(self, obs: np.ndarray) -> int:
        return int(self._rng.integers(N_ACTIONS))
