"""The nine discrete actions of the paper's Table I and what each one moves."""

from __future__ import annotations

from enum import IntEnum
from typing import NamedTuple

from pepper_mj import pepper

BODY_STEP_DEG = 5.0
HEAD_YAW_STEP_DEG = 1.0
HEAD_PITCH_STEP_DEG = 3.0


class Action(IntEnum):
    WAIT = 0
    BODY_LEFT = 1
    BODY_RIGHT = 2
    HEAD_LEFT = 3
    HEAD_RIGHT = 4
    LOOK_UP = 5
    LOOK_DOWN = 6
    RESET = 7
    INTERACT = 8


N_ACTIONS = len(Action)
NO_ACTION = -1
"""The previous action at an episode's first step (a network reading its last action sees zeros)."""
TERMINAL_ACTIONS = frozenset({Action.RESET, Action.INTERACT})
BODY_TURNS = frozenset({Action.BODY_LEFT, Action.BODY_RIGHT})


class PoseDelta(NamedTuple):
    """Change of (body yaw, head yaw, view elevation) in degrees; positive = left / up."""

    body_yaw: float
    head_yaw: float
    look_up: float


# (body, head yaw, look up) direction of each action
_DIRECTIONS = {
    Action.BODY_LEFT: (1, 0, 0),
    Action.BODY_RIGHT: (-1, 0, 0),
    Action.HEAD_LEFT: (0, 1, 0),
    Action.HEAD_RIGHT: (0, -1, 0),
    Action.LOOK_UP: (0, 0, 1),
    Action.LOOK_DOWN: (0, 0, -1),
}


def pose_delta(
    action: Action,
    body_step_deg: float = BODY_STEP_DEG,
    head_yaw_step_deg: float = HEAD_YAW_STEP_DEG,
    pitch_step_deg: float = HEAD_PITCH_STEP_DEG,
) -> PoseDelta:
    """How one action moves the robot (RESET's return to the start is the world's job)."""
    body, head, up = _DIRECTIONS.get(action, (0, 0, 0))
    return PoseDelta(body * body_step_deg, head * head_yaw_step_deg, up * pitch_step_deg)


def joint_step(
    action: Action,
    body_step_deg: float = BODY_STEP_DEG,
    head_yaw_step_deg: float = HEAD_YAW_STEP_DEG,
    pitch_step_deg: float = HEAD_PITCH_STEP_DEG,
) -> tuple[str, float] | None:
    """The NAOqi joint an action steps and by how many radians, in NAOqi's signs (positive
    ``HeadPitch`` looks down, so LOOK_UP is a negative step); None for WAIT, RESET and INTERACT.
    The MuJoCo world and the qi bridge both command their steps from here."""
    delta = pose_delta(action, body_step_deg, head_yaw_step_deg, pitch_step_deg)
    if delta.body_yaw:
        return "BaseYaw", pepper.rad(delta.body_yaw)
    if delta.head_yaw:
        return "HeadYaw", pepper.rad(delta.head_yaw)
    if delta.look_up:
        return "HeadPitch", pepper.rad(-delta.look_up)
    return None


_BY_INDEX = tuple(Action)


def to_action(value: object) -> Action:
    """Validate anything a caller passes as an action; a clear error otherwise."""
    if type(value) is int and 0 <= value < N_ACTIONS:  # the hot path: a plain int
        return _BY_INDEX[value]
    try:
        index = int(value)  # type: ignore[call-overload]
    except (TypeError, ValueError):
        raise ValueError(f"an action is an integer 0..{N_ACTIONS - 1}, got {value!r}") from None
    if index != value or not 0 <= index < N_ACTIONS:
        raise ValueError(f"an action is an integer 0..{N_ACTIONS - 1}, got {value!r}")
    return _BY_INDEX[index]

