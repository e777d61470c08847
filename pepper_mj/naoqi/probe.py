"""The peer check, run in a child process: does ``URL`` complete qi's handshake in time?

libqi can abort the whole process (``Fatal Python error: Aborted``) on a peer
that is not NAOqi (an HTTP server, bytes without qi's magic), and a peer that
accepts and never answers holds ``Session.connect``. So the control process
first lets this child connect: a crash or a hang here is a one-line error
there (:func:`pepper_mj.naoqi.reach.check_peer`), and the robot is left
untouched.

Protocol: ``python -m pepper_mj.naoqi.probe URL TIMEOUT_S``; the credentials
come as one JSON line on stdin (``null`` or ``["user", "password"]``), never in
the arguments or the environment. The child prints ``ok`` or one line saying
what went wrong, and ends without the interpreter's teardown.
"""

from __future__ import annotations

import json
import os
import sys
import time

from pepper_mj.naoqi.qi_session import error_reason, new_session, quiet_qi_logs


def probe(url: str, timeout_s: float, credentials: tuple[str, str] | None) -> str:
    """Connect and list the services (the service directory answers: this is a qi peer)."""
    quiet_qi_logs()
    deadline = time.monotonic() + timeout_s
    session = new_session(credentials)
    try:
        for call in (lambda: session.connect(url, _async=True), lambda: session.services(_async=True)):
            future = call()
            future.wait(max(1, int(1000 * (deadline - time.monotonic()))))
            if not future.isFinished():  # (value() or hasError() would block)
                return f"no qi answer within {timeout_s:g} s"
            future.value()
    except RuntimeError as err:
        return error_reason(err)
    return "ok"


def main() -> None:
    url, timeout_s = sys.argv[1], float(sys.argv[2])
    given = json.loads(sys.stdin.readline() or "null")
    print(probe(url, timeout_s, tuple(given) if given else None), flush=True)
    os._exit(0)


if __name__ == "__main__":
    main()
