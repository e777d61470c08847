"""The robot's post: when a robot in continuous service goes back to it by itself.

After INTERACT and RESET the robot looks ahead from its post again (the bridge
and a hall both do it). Beyond those, a robot that has moved away goes back
too when

* for ``IDLE_RETURN_S`` it has had nothing in its state (no face, no body, no
  sound; the sonar cannot say where anyone is), as ALBasicAwareness goes back
  when a stimulus shows no human: the paper's state holds no pose, so a policy
  that waits, or searches, with nothing in view cannot tell its post from a
  heading that shows nobody, while someone may stand in front of the post;
* for ``WATCH_RETURN_S`` it has watched someone beyond its interaction range
  who neither came closer nor called (Eq. 7's watching, which in the paper's
  static scenes ends the episode): in a hall someone may stand for minutes a
  few metres off, and a robot that only watches them does not see the
  visitors who stop in front of its post.
"""

from __future__ import annotations

from pepper_mj import pepper
from pepper_mj.actions import Action
from pepper_mj.observation import Observation

IDLE_RETURN_S = 5.0
"""How long a robot away from its post waits with nothing in its state before it goes back."""
WATCH_RETURN_S = 6.0
"""How long a robot away from its post watches someone out of reach (nobody within the sonar's
interaction range, no sound) before it goes back: a glance at a stranger, not a vigil; a visitor
walking up from the camera's 3.5 m is within reach in 2-3 s."""


class IdleWatch:
    """Says when to go back to the post, step by step (times in seconds of any one clock)."""

    def __init__(self, after_s: float = IDLE_RETURN_S, watch_s: float = WATCH_RETURN_S) -> None:
        self.after_s, self.watch_s = after_s, watch_s
        self.away = False
        self.quiet_since: float | None = None
        self.watching_since: float | None = None

    def at_post(self) -> None:
        """The robot is back at its post (after INTERACT, RESET or a return)."""
        self.away, self.quiet_since, self.watching_since = False, None, None

    def step(self, now_s: float, obs: Observation, action: Action) -> bool:
        """``action`` was chosen in ``obs`` at ``now_s``; True: go back to the post now instead."""
        seen = obs.face_seen or obs.body_seen
        quiet = not (seen or obs.sound_heard)
        watching = seen and not obs.sound_heard and obs.d > pepper.INTERACTION_DISTANCE
        self.quiet_since = _since(self.quiet_since, now_s, quiet)
        self.watching_since = _since(self.watching_since, now_s, watching)
        if self.away and ((quiet and now_s - self.quiet_since >= self.after_s)
                          or (watching and now_s - self.watching_since >= self.watch_s)):
            return True
        self.away = self.away or action not in (Action.WAIT, Action.INTERACT, Action.RESET)
        return False


def _since(start_s: float | None, now_s: float, holds: bool) -> float | None:
    """When a condition that holds now began (None while it does not hold)."""
    return (start_s if start_s is not None else now_s) if holds else None
