"""Nobody greeted twice in a row: a robot in service does not greet again the person it greeted last.

The state holds no gaze, so a person who stands close with their face towards
the camera but is not there for the robot (waiting for someone, reading a
sign) looks like a visitor; greeted and not answering, they are still there
when the robot looks ahead again, and the policy would greet them again. The
robot can tell them apart: NAOqi's people perception keeps a person's Id while
it tracks them (a hall knows its visitors), so the loop holds back an INTERACT
at the person it greeted last until it has greeted someone else. One who
leaves the robot's view and comes back is a new person to NAOqi.
"""

from __future__ import annotations

from typing import Any

from pepper_mj.actions import Action


class LastGreeted:
    """Whom the robot greeted last, by their tracking label (None: nobody yet, or a robot that
    cannot tell people apart)."""

    def __init__(self) -> None:
        self.person: Any = None

    def again(self, action: Action, person: Any) -> bool:
        """``action`` would greet ``person`` (whom the state holds) and they were greeted last."""
        return action is Action.INTERACT and person is not None and person == self.person

    def greeted(self, person: Any) -> None:
        """The robot greeted ``person`` (None: someone it cannot label; the next greeting is free)."""
        self.person = person
