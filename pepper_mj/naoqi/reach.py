"""Reaching a Pepper: its URL, the credentials of NAOqi 2.9, and a qi handshake before libqi sees it.

Before libqi connects to a peer, a child process completes the qi handshake
with it (:mod:`pepper_mj.naoqi.probe`), so a peer that never answers, an HTTP
server or a wrong service on the port is a one-line error and never hangs or
aborts this process. Credentials for ``tcps://`` come from ``PEPPER_USER``
(default ``nao``) and ``PEPPER_PASSWORD``, or a prompt; they are never logged,
and reach the child through a pipe, not its arguments or environment.
"""

from __future__ import annotations

import json
import os
import select
import subprocess
import sys
import termios
import threading
import time
from urllib.parse import urlsplit

from pepper_mj.service.robot import Disconnected, Interrupted, RobotError

POLL_S = 0.02
"""How often a wait on a call looks at its deadline and the interrupt."""
PORT_HINT = "is this NAOqi's port? 9559 for NAOqi 2.5 (tcp://), 9503 for 2.9 (tcps://)"


def check_url(url: str) -> str:
    """A qi URL without credentials in it: ``tcp://host:port`` or ``tcps://host:port``."""
    if not url.isprintable() or url != url.strip():
        raise RobotError(f"robot URL holds a control character or blank: {_masked(url)!r}")
    try:
        parts = urlsplit(url)
    except ValueError as err:  # an unmatched bracket: urllib reads an IPv6 address
        raise RobotError(f"robot URL {_masked(url)!r} cannot be read ({err})") from None
    if parts.scheme not in ("tcp", "tcps") or not parts.hostname:
        raise RobotError("robot URL must look like tcp://HOST:9559 (NAOqi 2.5) or tcps://HOST:9503 (2.9), "
                         f"got {_masked(url)!r}")
    if parts.username or parts.password:
        raise RobotError("put no credentials in the robot URL: use PEPPER_USER and PEPPER_PASSWORD")
    if ":" in parts.hostname:
        raise RobotError("IPv6 addresses are not supported (libqi takes IPv4 addresses and host names), "
                         f"got {_masked(url)!r}")
    try:
        port = parts.port
    except ValueError:
        port = None
    if port is None:
        raise RobotError(f"robot URL needs a port (9559 for tcp, 9503 for tcps), got {_masked(url)!r}")
    return url


def _masked(url: str) -> str:
    """``url`` as a message may show it: whatever stands before an ``@`` (credentials) is hidden."""
    scheme, sep, rest = url.rpartition("://") if "://" in url else ("", "", url)
    if "@" in rest:
        rest = "***@" + rest.rsplit("@", 1)[1]
    return f"{scheme}{sep}{rest}"


def credentials(interrupt: threading.Event | None = None) -> tuple[str, str]:
    """User and password for tcps, from the environment or a prompt on the terminal (never echoed,
    never logged); the prompt gives up as soon as ``interrupt`` is set (Ctrl-C, --max-seconds). An
    empty password is refused wherever it comes from."""
    user = os.environ.get("PEPPER_USER", "nao")
    password = os.environ.get("PEPPER_PASSWORD")
    if password is None:
        if not sys.stdin.isatty():
            raise RobotError("tcps:// needs a password: set PEPPER_PASSWORD (and PEPPER_USER, default nao)")
        password = ask(f"password for {user} on the robot: ", interrupt or threading.Event())
    if not password:
        raise RobotError("the password is empty: give the robot's (PEPPER_PASSWORD, or at the prompt); nothing "
                         "was sent to the robot")
    return user, password


def ask(prompt: str, interrupt: threading.Event) -> str:
    """One line from the terminal without echo, polled so that it gives up as soon as ``interrupt``
    is set; the terminal is left as it was."""
    try:
        tty = os.open("/dev/tty", os.O_RDWR | os.O_NOCTTY)
    except OSError:
        raise RobotError("no terminal to ask the password on: set PEPPER_PASSWORD") from None
    before = termios.tcgetattr(tty)
    quiet = termios.tcgetattr(tty)
    quiet[3] &= ~termios.ECHO  # local modes: no echo; the line discipline still makes Ctrl-C a SIGINT
    try:
        termios.tcsetattr(tty, termios.TCSAFLUSH, quiet)
        os.write(tty, prompt.encode())
        answer = b""
        while b"\n" not in answer:
            if interrupt.is_set():
                raise Interrupted("at the password prompt; nothing was sent to the robot")
            if select.select([tty], [], [], POLL_S)[0]:
                try:
                    chunk = os.read(tty, 1024)
                except OSError:  # the terminal closed (its SIGHUP ends the run)
                    if interrupt.wait(POLL_S):
                        raise Interrupted("at the password prompt; nothing was sent to the robot") from None
                    raise RobotError("the terminal closed at the password prompt; nothing was sent to the robot") \
                        from None
                if not chunk:  # Ctrl-D
                    raise RobotError("no password given; nothing was sent to the robot")
                answer += chunk
        return answer.split(b"\n")[0].decode("utf-8", "replace").rstrip("\r")
    finally:  # the terminal as it was, where it is still there (a closed one answers EIO)
        try:
            termios.tcsetattr(tty, termios.TCSAFLUSH, before)
            os.write(tty, b"\n")
        except (termios.error, OSError):
            pass
        os.close(tty)


def check_peer(url: str, credentials: tuple[str, str] | None, timeout_s: float,
               interrupt: threading.Event) -> None:
    """Let a child process complete qi's handshake with ``url`` (see :mod:`pepper_mj.naoqi.probe`);
    raises :class:`Disconnected` saying why when it does not, :class:`Interrupted` when the run ends."""
    child = subprocess.Popen(
        [sys.executable, "-m", "pepper_mj.naoqi.probe", url, str(timeout_s)],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        child.stdin.write(json.dumps(credentials) + "\n")
        child.stdin.close()
        deadline = time.monotonic() + timeout_s + 5.0  # the child's own start (imports) on a busy machine
        while child.poll() is None:
            if interrupt.is_set():
                raise Interrupted(f"while checking {url}")
            if time.monotonic() > deadline:
                raise Disconnected(f"cannot connect to {url}: no qi answer within {timeout_s:g} s ({PORT_HINT})")
            time.sleep(POLL_S)
        said = child.stdout.read() + child.stderr.read()  # libqi logs on stdout; the answer is the last line
        lines = said.strip().splitlines()
        answer = lines[-1].strip() if lines else ""
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
        for stream in (child.stdout, child.stderr):
            stream.close()
    if answer == "ok":
        return
    if "Incorrect magic" in said or child.returncode:
        why = "the peer does not speak qi"
        if child.returncode:
            why += " (libqi aborted on its reply)"
        raise Disconnected(f"cannot connect to {url}: {why}; {PORT_HINT}")
    if answer.startswith("no qi answer") or answer in ("disconnected", ""):
        raise Disconnected(f"cannot connect to {url}: {answer or 'the peer closed the connection'} ({PORT_HINT})")
    raise Disconnected(f"cannot connect to {url}: {answer}")
