"""The held bearing's error under acoustic hearing, as a table the panorama can draw from.

``held_errors.json`` (made by ``scripts/calibrate_hearing.py``, provenance inside)
gives, per room and per 30-degree bin of the caller's bearing from the robot's
heading, the quantiles of the error of the bearing the state holds after a
one-second call heard by the simulated microphones, the robot still. The
panorama's ``sound_error_table`` names a room of it; each episode's held error
is then drawn from that bin's distribution (inverse CDF between quantiles), so
a policy trained in the panorama hears as the 3-D world does.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

TABLE = Path(__file__).with_name("held_errors.json")
BIN_DEG = 30.0


@cache
def table() -> dict[str, Any]:
    return json.loads(TABLE.read_text())


def rooms() -> list[str]:
    return list(table()["rooms"])


def check_room(name: str) -> None:
    if name not in table()["rooms"]:
        raise ValueError(f"unknown sound error table {name!r}: use one of {', '.join(rooms())}")


def azimuth_bin(azimuth_deg: float) -> int:
    """The bin of a bearing from the heading (0 for [-180, -150), ..., 11 for [150, 180))."""
    return int(((azimuth_deg + 180.0) % 360.0) // BIN_DEG)


def draw_error_deg(name: str, azimuth_deg: float, rng: np.random.Generator) -> float:
    """One held error (deg) of a caller at ``azimuth_deg`` in room ``name``."""
    quantiles = table()["rooms"][name]["quantiles_deg"][azimuth_bin(azimuth_deg)]
    levels = np.linspace(0.0, 1.0, len(quantiles))
    return float(np.interp(rng.random(), levels, quantiles))
