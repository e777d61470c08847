"""Models of Pepper's sensors that every simulated world shares.

These turn geometric truth (what is really there) into what Pepper's hardware
would report; the 6-D state is then built from the reports by
:mod:`pepper_mj.observation`, exactly as on the robot.
"""

from __future__ import annotations

from pepper_mj import spec


def sonar_reading_m(true_range_m: float | None) -> float | None:
    """Front-sonar report for the nearest surface in its cone.

    Beyond the 2.5 m operational range (or nothing in the cone) there is no
    reading; surfaces closer than about 0.3 m read 0.3 m.
    """
    if true_range_m is None or true_range_m > spec.SONAR_MAX_RANGE_M:
        return None
    return max(true_range_m, spec.SONAR_TOO_CLOSE_READING_M)
