"""Two things every qi session here needs, in one place."""

from __future__ import annotations

import time
from typing import Any

CLOSE_GRACE_S = 0.3


def quiet_qi_logs() -> None:
    """libqi logs every connection at info level, on stdout; keep its warnings and errors, less the
    one about running without a qi.Application (we use bare sessions on purpose)."""
    import qi

    qi.logging.setLevel(qi.logging.WARNING)
    qi.logging.setFilters("-qi.path.sdklayout")


def close_session(session: Any) -> None:
    """Close a qi session and give libqi's threads a moment to finish with it: a process that
    exits right after ``close`` can abort in teardown ("terminate called without an active
    exception"; seen with qi 3.1.5 about one run in three, never with this grace)."""
    try:
        session.close()
    except RuntimeError:
        pass
    time.sleep(CLOSE_GRACE_S)
