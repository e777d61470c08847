"""What a policy is, and what it declares it needs; the head's pose as its own commands moved it."""

from __future__ import annotations

from typing import Any

import numpy as np

from pepper_mj import pepper
from pepper_mj.actions import HEAD_PITCH_STEP_DEG, HEAD_YAW_STEP_DEG, Action
from pepper_mj.observation import FIELDS, cue_options


class Policy:
    """What evaluation, the worlds and the robot loop call, and what a policy declares it needs.

    ``spec`` is what :func:`load` resolves to this policy (a policy made in code has a label there
    that ``load`` does not know, and is evaluated in this process only). ``state`` names the values
    it reads: one of :data:`~pepper_mj.observation.STATES` (the paper's, with the voice cue, with the
    motion cue too), which a world gives when made with ``**policy.world_options``. A policy with
    ``memory`` is asked one state at a time and ``reset`` at every episode start; one without takes a
    (N, len(state)) batch in ``act_batch``.
    """

    spec: str = ""
    state: tuple[str, ...] = FIELDS
    memory: bool = True

    @property
    def world_options(self) -> dict[str, Any]:
        """The world options that give this policy its state (``WorldOptions`` fields)."""
        return cue_options(self.state)

    def reset(self, seed: int | None = None) -> None:
        return None

    def act(self, obs: np.ndarray) -> int:
        raise NotImplementedError

    def act_batch(self, obs: np.ndarray) -> np.ndarray:
        return np.fromiter((self.act(row) for row in np.asarray(obs)), dtype=np.int64, count=len(obs))


class OwnPose:
    """The head's yaw and pitch as a policy's own commands moved them: the state has neither, but a
    robot knows its joint angles. Pitch is kept within Pepper's joint range; RESET and INTERACT
    (the end of an episode) bring both back to zero."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.head_yaw_deg = 0.0
        self.pitch_down_deg = 0.0

    def note(self, action: Action) -> int:
        """Count ``action``'s head step; returns it as the int a world takes."""
        if action is Action.HEAD_LEFT:
            self.head_yaw_deg += HEAD_YAW_STEP_DEG
        elif action is Action.HEAD_RIGHT:
            self.head_yaw_deg -= HEAD_YAW_STEP_DEG
        elif action is Action.LOOK_UP:
            self.pitch_down_deg = max(self.pitch_down_deg - HEAD_PITCH_STEP_DEG, pepper.deg(pepper.HEAD_PITCH_MIN_RAD))
        elif action is Action.LOOK_DOWN:
            self.pitch_down_deg = min(self.pitch_down_deg + HEAD_PITCH_STEP_DEG, pepper.deg(pepper.HEAD_PITCH_MAX_RAD))
        elif action in (Action.RESET, Action.INTERACT):
            self.reset()
        return int(action)

    def can_look_down(self) -> bool:
        return self.pitch_down_deg + HEAD_PITCH_STEP_DEG <= pepper.deg(pepper.HEAD_PITCH_MAX_RAD)

    def can_look_up(self) -> bool:
        return self.pitch_down_deg - HEAD_PITCH_STEP_DEG >= pepper.deg(pepper.HEAD_PITCH_MIN_RAD)
