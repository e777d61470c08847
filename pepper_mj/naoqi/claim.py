"""Whose run holds a robot: a claim in ALMemory, so that two runs never drive one Pepper unknowingly.

A run that takes a robot quiets Autonomous Life and BasicAwareness and must give back what it found.
A second run that started on a robot already held would find Life disabled, save that as the state to
give back, and leave the robot disabled for good; the first run's give-back would unsubscribe the
extractors under the second. So the holder writes a claim under :data:`HELD_KEY`: who it is, the state
it found (which whoever ends last gives back), and a beat it counts up every :data:`BEAT_S` while it
runs. ALMemory has no compare-and-set: of two runs that write a claim within the same moment, the one
overwritten learns it at its next beat and ends.

A run that finds a claim watches its beat. A beat that moves is a live run: refused, unless the new run
takes over knowingly (``--take-over``), adopting the state the holder saved; the holder sees a claim not
its own at its next beat and ends touching nothing. A beat that stands still longer than the holder's
longest blocking call is a run that ended without giving the robot back (killed): its saved state is
adopted, never the state found now.
"""

from __future__ import annotations

import json
import logging
import os
import socket
import threading
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from pepper_mj.checks import shown
from pepper_mj.service.robot import Disconnected, Interrupted, RobotError, TakenOver

log = logging.getLogger("pepper_mj.robot")

HELD_KEY = "PepperMJ/HeldBy"
"""The ALMemory key of the claim: a JSON object, or "" when nobody holds the robot."""
BEAT_S = 1.0
"""The holder counts its beat up this often (robot seconds do not matter: the newcomer's clock watches)."""
WATCH_POLL_S = 0.2


class HeldElsewhere(RobotError):
    """Another run holds the robot: this one is refused before it changes anything."""


@dataclass
class Claim:
    """This run's claim: its holder name and its beat."""

    holder: str = field(default_factory=lambda: f"{socket.gethostname()}:{os.getpid()}:{uuid.uuid4().hex[:8]}")
    beat: int = 0
    restore: dict[str, Any] = field(default_factory=dict)

    def text(self) -> str:
        return json.dumps({"holder": self.holder, "beat": self.beat, "restore": self.restore})

    def who(self) -> str:
        """The holder without its token: host:pid, for messages."""
        return shown(self.holder.rsplit(":", 1)[0])


def parse(value: Any) -> dict[str, Any] | None:
    """A claim read from ALMemory; None for no claim ("" or a value that is not one of ours)."""
    if not isinstance(value, str) or not value:
        return None
    try:
        found = json.loads(value)
    except ValueError:
        return None
    if not isinstance(found, dict) or not isinstance(found.get("holder"), str):
        return None
    return found


def is_alive(read: Callable[[], dict[str, Any] | None], found: dict[str, Any], stale_s: float,
             interrupt: threading.Event) -> bool:
    """Whether the run behind ``found`` still beats: True as soon as its beat or holder changes, False
    after ``stale_s`` with the claim unchanged. ``read`` returns the claim now (parsed)."""
    deadline = time.monotonic() + stale_s
    while time.monotonic() < deadline and not interrupt.is_set():
        interrupt.wait(WATCH_POLL_S)
        now = read()
        if now is None:
            return False  # given back meanwhile: free
        if (now.get("holder"), now.get("beat")) != (found.get("holder"), found.get("beat")):
            return True
    return False


LIFE_STATES = ("solitary", "interactive", "disabled", "safeguard")


def saved_state(found: dict[str, Any]) -> dict[str, Any] | None:
    """The state a holder found and saved to give back; None when the claim holds none that makes sense."""
    restore = found.get("restore")
    if not isinstance(restore, dict) or restore.get("life") not in LIFE_STATES:
        return None
    return {"life": restore["life"], "awareness": bool(restore.get("awareness", True))}


def refusal(found: dict[str, Any]) -> str:
    holder = Claim(found["holder"]).who()
    return (f"the robot is held by another pepper-mj run ({holder}); wait for it to end, "
            "or pass --take-over to take the robot from it")


class Hold:
    """One run's hold on a robot over its qi link (``link.call(service, method, *args, ...)``): taken
    before anything on the robot changes, beaten while the run reads, checked before giving back."""

    def __init__(self, link: Any, stale_s: float, interrupt: threading.Event, take_over: bool) -> None:
        self.link, self.stale_s, self.interrupt, self.take_over = link, stale_s, interrupt, take_over
        self.claim = Claim()
        self.claimed = False
        """This run's claim was written: from then on it has something to give back."""
        self.taken_by: str | None = None
        """Who took the robot from this run (then it touches nothing)."""
        self._next_beat = 0.0

    def take(self, found_now: Callable[[], dict[str, Any]], restore: dict[str, Any]) -> dict[str, Any]:
        """Claim the robot; returns the state to give back: the first holder's, else ``restore`` (this
        run's, kept over a reconnect), else ``found_now()``. A live holder is refused unless taking over."""
        found = self.read()
        if found is not None and found["holder"] != self.claim.holder:
            if self.claimed:  # reconnecting: another run took the robot while the link was down
                self._taken(found)
            alive = is_alive(self.read, found, self.stale_s, self.interrupt)
            if self.interrupt.is_set():
                raise Interrupted("while another run's claim on the robot was watched")
            if alive and not self.take_over:
                raise HeldElsewhere(refusal(found))
            restore = saved_state(found) or restore
            log.warning("%s the robot from %s; on leaving, Autonomous Life goes back to %r",
                        "took" if alive else "found a claim no run holds; took", Claim(found["holder"]).who(),
                        restore.get("life", "what is found now"))
        if "life" not in restore:
            restore = found_now()
        self.claim.restore = restore
        self.link.call("ALMemory", "insertData", HELD_KEY, self.claim.text())
        self.claimed = True
        self._next_beat = time.monotonic() + BEAT_S
        return restore

    def read(self, **call: Any) -> dict[str, Any] | None:
        try:
            return parse(self.link.call("ALMemory", "getData", HELD_KEY, **call))
        except RobotError as err:
            if isinstance(err, Disconnected):
                raise
            return None  # no such key: nobody ever held this robot

    def beat(self) -> None:
        """Every BEAT_S: this run still holds the robot (or it was taken over: :class:`TakenOver`)."""
        if time.monotonic() < self._next_beat:
            return
        found = self.read()
        if found is not None and found["holder"] != self.claim.holder:
            self._taken(found)
        self.claim.beat += 1
        self.link.call("ALMemory", "insertData", HELD_KEY, self.claim.text())
        self._next_beat = time.monotonic() + BEAT_S

    def lost(self, timeout_s: float) -> bool:
        """Whether another run took the robot since the last beat (then nothing is given back)."""
        try:
            found = self.read(timeout_s=timeout_s, interruptible=False)
        except RobotError:
            return False  # no answer: give back what can be given
        if found is not None and found["holder"] != self.claim.holder:
            self.taken_by = Claim(found["holder"]).who()
        return self.taken_by is not None

    def _taken(self, found: dict[str, Any]) -> None:
        self.taken_by = Claim(found["holder"]).who()
        raise TakenOver(f"another pepper-mj run ({self.taken_by}) took the robot over; it gives it back")

    def release_step(self) -> tuple[str, str, tuple]:
        """The give-back call that clears the claim: the robot is nobody's again."""
        return ("ALMemory", "insertData", (HELD_KEY, ""))

    def given_to(self) -> str:
        return f"taken over by another run ({self.taken_by}), which gives it back"
