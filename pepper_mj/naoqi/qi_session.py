"""What every qi session here needs, in one place: the client authenticator, quiet logs, a bounded close.

This module imports nothing from pepper_mj but itself, so the peer check
(:mod:`pepper_mj.naoqi.probe`) can use it in a child process that loads no
more than it needs.
"""

from __future__ import annotations

import threading
import time
from typing import Any

CLOSE_GRACE_S = 0.3
CLOSE_TIMEOUT_S = 0.3


class _UserPassword:
    """NAOqi 2.9's client authenticator: sends user and token once."""

    def __init__(self, user: str, password: str) -> None:
        self._data = {"user": user, "token": password}

    def initialAuthData(self) -> dict[str, str]:
        return self._data

    def _processAuth(self, data: Any) -> dict[str, str]:
        return {}


class _UserPasswordFactory:
    def __init__(self, user: str, password: str) -> None:
        self._user, self._password = user, password

    def newAuthenticator(self) -> _UserPassword:
        return _UserPassword(self._user, self._password)

    def authVersionMajor(self) -> int:
        return 1

    def authVersionMinor(self) -> int:
        return 0


def new_session(credentials: tuple[str, str] | None) -> Any:
    """A client session, with NAOqi 2.9's user/password authentication when ``credentials`` are given."""
    import qi

    session = qi.Session()
    if credentials is not None:
        session.setClientAuthenticatorFactory(_UserPasswordFactory(*credentials))
    return session


def quiet_qi_logs() -> None:
    """libqi logs every connection at info level, on stdout; keep its warnings and errors, less the
    one about running without a qi.Application (we use bare sessions on purpose)."""
    import qi

    qi.logging.setLevel(qi.logging.WARNING)
    qi.logging.setFilters("-qi.path.sdklayout")


def error_reason(err: BaseException) -> str:
    """The robot's own message in a qi error: the text before the remote traceback ("At: file(line)"),
    without the remote exception's type name."""
    lines = [line.strip() for line in str(err).strip().splitlines()]
    if "At:" in lines:
        lines = lines[: lines.index("At:")]
    lines = [line for line in lines if line]
    if not lines:
        return type(err).__name__
    return lines[-1].removeprefix("RuntimeError: ")


def close_session(session: Any) -> None:
    """Close a qi session, waiting at most ``CLOSE_TIMEOUT_S`` (a stalled peer can hold ``close``),
    then give libqi's threads a moment to finish with it: a process that exits right after ``close``
    can abort in teardown ("terminate called without an active exception"; seen with qi 3.1.5 about
    one run in three, never with this grace)."""

    def close() -> None:
        try:
            session.close()
        except RuntimeError:
            pass

    closer = threading.Thread(target=close, name="qi-close", daemon=True)
    closer.start()
    closer.join(CLOSE_TIMEOUT_S)
    time.sleep(CLOSE_GRACE_S)
