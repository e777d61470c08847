"""The scripted oracle: the paper's rules written by hand, and the who-to-greet rule."""

from __future__ import annotations

import math

import numpy as np

from pepper_mj.actions import BODY_STEP_DEG, HEAD_YAW_STEP_DEG, Action
from pepper_mj.observation import VOICE_FIELDS, Observation, offset_angles, theta_bearing_deg
from pepper_mj.policy.base import OwnPose, Policy
from pepper_mj.task import DEFAULT_TASK, Percept, Pose, TaskConfig, voice_attended

FAR_BODY_LOW_Y = 0.45
"""The oracle raises the view over a far body until the body is this low in it (B_y, down +): the
face, up to 40 deg above the body, is then in view if the camera can resolve it."""
HEAD_FOLLOW_DEG = 60.0
"""How far from the body's front the oracle turns its head after a far body (Eq. 3 ends at 90)."""
SEARCH_DEG = 30.0
"""How far either side of a voice the oracle looks for a caller it cannot see."""


class ScriptedPolicy(Policy):
    """The oracle: the paper's rules written by hand (Sections III.C-D), and the who-to-greet rule.

    A voice (the 7-D state's cue) from where no face in view is: turn the body
    to it first, for a caller comes before the people in view; once it faces
    the voice (or a face within 15 deg of it), it stays with whom it found;
    facing a voice with nobody in view, it looks 30 deg either side of it first.
    Face seen: centre it, the larger normalised error first, turning the body
    while the horizontal error exceeds half a body step (so the face ends up in
    front of the body, where the sonar looks) and the head for the rest; once
    centred, interact if the sonar says close, else keep watching.
    Body only: beyond the interaction range, centre the body across the view, raise the view over
    it and watch (a face that does not come into view then is too small to find); within it, look
    up for the face, as far as the head goes.
    Sound only: turn the body to face it; if
    nobody is there, return (a noisy bearing can be 15 deg off, so it turns
    all the way rather than stopping at Eq. 4's 15 deg).
    Nothing seen or heard but something within interaction range on the sonar
    (beyond the paper: a child at the tablet is below the view): look down, as
    far as the head goes, then wait. Nothing at all: look level and ahead again (someone looked at
    may have walked on), then wait.
    The head's yaw and pitch come from its own commands (:class:`OwnPose`).
    In the paper's 6-D state there is no voice cue, and the oracle is the
    paper's.
    """

    spec = "builtin:scripted"
    state = VOICE_FIELDS

    def __init__(self, task: TaskConfig = DEFAULT_TASK) -> None:
        self.task = task
        self.pose = OwnPose()
        self.caller_reached = False
        self.search_phase = 0

    def reset(self, seed: int | None = None) -> None:
        self.pose.reset()
        self.caller_reached = False
        self.search_phase = 0

    def _search(self, voice_deg: float) -> Action:
        """Facing a voice with nobody in view: the localiser may be 20-40 deg off, so look
        ``SEARCH_DEG`` to the left of it, then to the right, before giving up on it."""
        if self.search_phase == 0 and voice_deg > -SEARCH_DEG:
            return Action.BODY_LEFT
        self.search_phase = max(self.search_phase, 1)
        if voice_deg < SEARCH_DEG:
            return Action.BODY_RIGHT
        self.search_phase = 2
        return Action.BODY_LEFT  # back towards the voice; the sound rule then returns

    def act(self, obs: np.ndarray) -> int:
        return self.pose.note(self._decide(Observation(*(float(v) for v in obs))))

    def _decide(self, state: Observation) -> Action:
        fx, fy, d = state.fx, state.fy, state.d
        if state.voice_heard and not self.caller_reached:
            # turn to the voice until it is attended, then stay with whom it found: a localiser
            # 20-40 deg off would otherwise pull the body back and forth across the caller
            if voice_attended(Percept(state, Pose(head_yaw=self.pose.head_yaw_deg))):
                self.caller_reached = True
            else:
                return Action.BODY_LEFT if theta_bearing_deg(state.theta) > 0 else Action.BODY_RIGHT
        if state.voice_heard and not (state.face_seen or state.body_seen) and self.search_phase < 2:
            return self._search(theta_bearing_deg(state.theta))
        if state.face_seen:
            if math.hypot(fx, fy) < self.task.centred_threshold:
                return Action.INTERACT if d <= self.task.interaction_distance else Action.WAIT
            if abs(fx) >= abs(fy):
                return self._turn_towards(offset_angles(fx, fy)[0])
            return Action.LOOK_UP if fy < 0 else Action.LOOK_DOWN
        if state.body_seen and d > self.task.interaction_distance:
            # far: centre the body across the view (with the head: people stop in front of the body,
            # walkers pass) and raise the view over it for the face; a face that does not come into
            # view then is too small for the camera to resolve (docs/camera.md) or turned away: watch
            if abs(state.bx) >= self.task.centred_threshold / 2:
                return self._head_towards(offset_angles(state.bx, state.by)[0])
            if state.by < FAR_BODY_LOW_Y and self.pose.can_look_up():
                return Action.LOOK_UP
            return Action.WAIT
        if state.body_seen and self.pose.can_look_up():  # (a back shows no face, however high it looks)
            return Action.LOOK_UP
        if state.sound_heard:
            bearing = theta_bearing_deg(state.theta)
            if abs(bearing) > BODY_STEP_DEG / 2:  # face the sound squarely before giving up on it
                return Action.BODY_LEFT if bearing > 0 else Action.BODY_RIGHT
            return Action.RESET
        if d <= self.task.interaction_distance and self.pose.pitch_down_deg >= 0 and self.pose.can_look_down():
            return Action.LOOK_DOWN  # from level or below: someone small may be under the view
        if self.pose.pitch_down_deg < 0:  # someone looked up at and gone: look level again
            return Action.LOOK_DOWN
        if abs(self.pose.head_yaw_deg) >= HEAD_YAW_STEP_DEG:  # a walker followed out of view: look ahead again
            return self._head_towards(-self.pose.head_yaw_deg)
        return Action.WAIT

    def _head_towards(self, bearing_deg: float) -> Action:
        """A head step towards ``bearing_deg``, or the body's beyond ``HEAD_FOLLOW_DEG`` of the front."""
        left = bearing_deg > 0
        head = self.pose.head_yaw_deg + (HEAD_YAW_STEP_DEG if left else -HEAD_YAW_STEP_DEG)
        if abs(head) <= HEAD_FOLLOW_DEG:
            return Action.HEAD_LEFT if left else Action.HEAD_RIGHT
        return Action.BODY_LEFT if left else Action.BODY_RIGHT

    @staticmethod
    def _turn_towards(bearing_deg: float) -> Action:
        """Body for coarse turns, head for the last few degrees."""
        if abs(bearing_deg) > BODY_STEP_DEG / 2:
            return Action.BODY_LEFT if bearing_deg > 0 else Action.BODY_RIGHT
        return Action.HEAD_LEFT if bearing_deg > 0 else Action.HEAD_RIGHT
