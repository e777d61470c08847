"""The robot's post: when a robot in continuous service goes back to it by itself.

After INTERACT and RESET the robot looks ahead from its post again (the bridge
and a hall both do it). Beyond those, a robot that has moved away and then for
``IDLE_RETURN_S`` has had nothing in its state (no face, no body, no sound;
the sonar cannot say where anyone is) goes back too, as ALBasicAwareness goes
back when a stimulus shows no human: the paper's state holds no pose, so a
policy that waits, or searches, with nothing in view cannot tell its post from
a heading that shows nobody, while someone may stand in front of the post.
"""

from __future__ import annotations

from pepper_mj.actions import Action
from pepper_mj.observation import Observation

IDLE_RETURN_S = 5.0
"""How long a robot away from its post waits with nothing in its state before it goes back."""


class IdleWatch:
    """Says when to go back to the post, step by step (times in seconds of any one clock)."""

    def __init__(self, after_s: float = IDLE_RETURN_S) -> None:
        self.after_s = after_s
        self.away = False
        self.quiet_since: float | None = None

    def at_post(self) -> None:
        """The robot is back at its post (after INTERACT, RESET or a return)."""
        self.away, self.quiet_since = False, None

    def step(self, now_s: float, obs: Observation, action: Action) -> bool:
        """``action`` was chosen in ``obs`` at ``now_s``; True: go back to the post now instead."""
        quiet = not (obs.face_seen or obs.body_seen or obs.sound_heard)
        self.quiet_since = (self.quiet_since if self.quiet_since is not None else now_s) if quiet else None
        if self.away and quiet and now_s - self.quiet_since >= self.after_s:
            return True
        self.away = self.away or action not in (Action.WAIT, Action.INTERACT, Action.RESET)
        return False
