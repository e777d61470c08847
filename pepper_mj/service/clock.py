"""The clocks a robot in service runs on: the wall clock of a Pepper over qi, or a simulation's.

The loop asks a clock what time it is and waits on it until the next decision
is due. On the wall clock waiting sleeps (cut short when the run ends); on a
simulated clock time is the simulation's, and waiting steps the simulation for
that long instead of sleeping, so an hour of a hall takes what its physics
takes, not an hour.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable


class WallClock:
    """Seconds of ``time.perf_counter``; waits end early when ``stop`` is set."""

    def __init__(self, stop: threading.Event | None = None) -> None:
        self.stop = stop or threading.Event()

    def now(self) -> float:
        return time.perf_counter()

    def wait(self, seconds: float) -> None:
        self.stop.wait(seconds)


class SimClock:
    """A simulation's seconds (``now``), moved on by ``advance`` (a simulator's ``run``)."""

    def __init__(self, now: Callable[[], float], advance: Callable[[float], None]) -> None:
        self.now = now
        self._advance = advance

    def wait(self, seconds: float) -> None:
        self._advance(seconds)
