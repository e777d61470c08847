"""The signals that end a run (Ctrl-C, ``kill``, a closing terminal's SIGHUP), caught as events.

``robot run`` and ``robot serve`` must give the robot back however they end, so
they do not let a signal raise in the middle of a qi call: :class:`Interrupts`
records it and sets an event the run waits on. The ``pepper-mj`` command holds
them from its first line (:func:`hold`), before the program loads: the package's
``__init__`` starts holding when the process is the command (``python -m pepper_mj``
or the ``pepper-mj`` script), since it is imported before ``pepper_mj.__main__``.
A signal that comes while it loads is not lost; a robot
command adopts what is held, every other command :meth:`~Interrupts.release`\\ s
it and a signal that came meanwhile acts as it would have.
"""

from __future__ import annotations

import os
import signal
import threading
from typing import Any

ENDING = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class Interrupts:
    """While installed, SIGINT, SIGTERM and SIGHUP set ``event`` and are recorded in ``received``."""

    def __init__(self) -> None:
        self.event = threading.Event()
        self.received: list[int] = []
        self._previous: dict[int, Any] = {}

    def install(self) -> Interrupts:
        """Catch the ending signals, but one this process was told to ignore (``nohup`` ignores SIGHUP)."""
        for sig in ENDING:
            if sig in self._previous:
                continue
            previous = signal.getsignal(sig)
            if previous is signal.SIG_IGN:
                continue
            self._previous[sig] = signal.signal(sig, self._handler)
        return self

    def _handler(self, signum: int, _frame: Any) -> None:
        self.received.append(signum)
        self.event.set()

    @property
    def signal_name(self) -> str | None:
        """The first signal received (``"SIGHUP"``), None if none."""
        return signal.Signals(self.received[0]).name if self.received else None

    def restore(self) -> None:
        """Put back the handlers there were before."""
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()

    def release(self) -> None:
        """Back to the handlers there were before; a signal received meanwhile acts now as it would
        have then (Ctrl-C raises KeyboardInterrupt, SIGTERM and SIGHUP end the process)."""
        self.restore()
        if not self.received:
            return
        first = self.received[0]
        if first == signal.SIGINT:
            raise KeyboardInterrupt
        os.kill(os.getpid(), first)


_held: Interrupts | None = None


def hold() -> Interrupts:
    """Start holding the ending signals (the command's first step); once per process."""
    global _held
    if _held is None:
        _held = Interrupts().install()
    return _held


def launched_as_command(argv: list[str]) -> bool:
    """Whether this process is the ``pepper-mj`` command: ``python -m pepper_mj`` (argv[0] is
    ``-m`` while the package is imported) or the console script."""
    return bool(argv) and (argv[0] == "-m" or os.path.basename(argv[0]) == "pepper-mj")
