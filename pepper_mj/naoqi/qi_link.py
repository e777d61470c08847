"""A qi session to a Pepper: its services, and every call with a deadline, cut short when the run ends.

Calls go out as qi futures and are waited on in slices of ``POLL_S``: a call
past its deadline raises :class:`~pepper_mj.service.robot.Stalled`, one whose
wait the ``interrupt`` event cuts short :class:`~pepper_mj.service.robot.Interrupted`,
and a lost session :class:`~pepper_mj.service.robot.Disconnected`. The robot
(:class:`~pepper_mj.naoqi.qi_robot.QiRobot`) says what to call; this module says
how a call reaches it.
"""

from __future__ import annotations

import threading
import time
from typing import Any

from pepper_mj.naoqi import keys
from pepper_mj.naoqi.qi_session import close_session, error_reason, new_session
from pepper_mj.naoqi.reach import POLL_S, PORT_HINT
from pepper_mj.service.robot import Disconnected, Interrupted, RobotError, Stalled

SERVICES = ("ALMotion", "ALMemory", "ALRobotPosture", "ALAnimatedSpeech", "ALAutonomousLife", "ALBasicAwareness",
            *keys.EXTRACTORS)


class QiLink:
    """The session to the robot at ``url`` (``credentials`` for tcps://), its deadlines from ``config``
    (a :class:`~pepper_mj.naoqi.qi_robot.QiRobotConfig`)."""

    def __init__(self, url: str, credentials: Any, config: Any, interrupt: threading.Event) -> None:
        self.url, self.credentials, self.config, self.interrupt = url, credentials, config, interrupt
        self.session: Any = None
        self.services: dict[str, Any] = {}

    def open(self, connect_s: float, lookup_s: float, interruptible: bool = True) -> None:
        """A session to the robot with its services looked up, each step with a deadline."""
        session = new_session(self.credentials)
        self.session = session  # from here on, the robot's close() gives back whatever the start changed
        try:
            self.wait(session.connect(self.url, _async=True), "connecting", connect_s, interruptible)
        except Stalled:
            raise Stalled(f"cannot connect to {self.url}: no qi answer within {connect_s:g} s ({PORT_HINT})") from None
        for name in SERVICES:
            self.services[name] = self.wait(session.service(name, _async=True), f"looking up {name}", lookup_s,
                                            interruptible)

    def drop(self) -> None:
        """Close the session (it may be lost already)."""
        if self.session is not None:
            close_session(self.session)
        self.session = None
        self.services = {}

    def _error(self, err: RuntimeError) -> RobotError:
        if not self.services:  # still connecting
            return Disconnected(f"cannot connect to {self.url}: {error_reason(err)}")
        if self.session is None or not self.session.isConnected():
            return Disconnected(f"lost the robot: {error_reason(err)}")
        return RobotError(error_reason(err))

    def wait(self, future: Any, what: str, timeout_s: float | None = None, interruptible: bool = True) -> Any:
        """The future's value, waited on in slices of ``POLL_S``: :class:`Stalled` past the deadline
        (default ``call_timeout_s``), :class:`Interrupted` as soon as the run ends."""
        timeout_s = self.config.call_timeout_s if timeout_s is None else timeout_s
        deadline = time.monotonic() + timeout_s
        while not future.isFinished():  # (value() or hasError() on an unfinished future would block)
            if interruptible and self.interrupt.is_set():
                raise Interrupted(f"while waiting for {what}")
            left = deadline - time.monotonic()
            if left <= 0:
                raise Stalled(f"{what} did not answer within {timeout_s:g} s")
            future.wait(max(1, int(1000 * min(left, POLL_S))))
        try:
            return future.value()
        except RuntimeError as err:
            raise self._error(err) from None

    def send(self, service: str, method: str, *args: Any) -> Any:
        """Send ``service.method(*args)`` to the robot; returns its future."""
        if self.session is None:
            raise Disconnected("not connected")
        try:
            return getattr(self.services[service], method)(*args, _async=True)
        except RuntimeError as err:
            raise self._error(err) from None

    def call(self, service: str, method: str, *args: Any, timeout_s: float | None = None,
             interruptible: bool = True) -> Any:
        """``service.method(*args)`` on the robot, with a deadline."""
        return self.wait(self.send(service, method, *args), f"{service}.{method}", timeout_s, interruptible)

    def motion(self, service: str, method: str, *args: Any) -> float:
        """A blocking motion or speech call; returns the ``time.perf_counter()`` at which it went out."""
        future = self.send(service, method, *args)
        sent = time.perf_counter()
        self.wait(future, f"{service}.{method}", self.config.motion_timeout_s)
        return sent
