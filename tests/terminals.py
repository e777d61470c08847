"""A command on a real pseudo-terminal: started with it as its controlling terminal, read, hung up."""

from __future__ import annotations

import os
import pty
import select
import subprocess
import sys
import time

TAKE_THE_TERMINAL = ("import fcntl, os, sys, termios; os.setsid(); fcntl.ioctl(0, termios.TIOCSCTTY, 0); "
                     "os.execv(sys.argv[1], sys.argv[1:])")


def on_a_terminal(args: list[str], env: dict, output: bool = False) -> tuple[subprocess.Popen, int]:
    """The command with a pseudo-terminal as its controlling terminal (its stdin too, and with ``output``
    its stdout); returns the process and the terminal's master side."""
    master, slave = pty.openpty()
    # A fresh interpreter takes the terminal, then becomes the command: no preexec_fn, which runs Python in
    # the forked child and can hang there on a lock another of the suite's threads held at the fork.
    proc = subprocess.Popen([sys.executable, "-c", TAKE_THE_TERMINAL, *args], stdin=slave,
                            stdout=slave if output else subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    os.close(slave)
    return proc, master


def read_until(master: int, text: bytes, timeout: float = 60.0) -> bytes:
    """What the terminal showed until ``text``, the timeout, or the process closing it (EIO)."""
    seen, deadline = b"", time.monotonic() + timeout
    while text not in seen and time.monotonic() < deadline:
        if select.select([master], [], [], 0.1)[0]:
            try:
                seen += os.read(master, 1024)
            except OSError:  # the other side is closed: the process has ended
                break
    return seen


def hang_up(proc: subprocess.Popen, master: int) -> None:
    """Close the terminal; a process a failed check left running is killed, not leaked to the next test."""
    os.close(master)
    if proc.poll() is None:
        proc.kill()
    proc.communicate(timeout=30)
