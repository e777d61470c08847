"""The owner's figures of a day in the hall, from every visitor's record and every greeting.

Who wanted the robot is the hall's ground truth (docs/hall-files.md): a person
who stopped facing it within the interaction range, or who called it (their
``wanted_s``), and a visitor the robot greeted as they walked up to stop in
front of it. A greeting is wrong when someone else (or nobody) was greeted
while a visitor or caller was waiting as it began. A person's wait runs from
their ``wanted_s`` to their first greeting; it includes the time the robot
talked to someone else while they stood in front of it or called. Who came
while the robot was talking, or while others waited their turn, stood in line
first (:mod:`pepper_mj.hall.crowd`); the wait with the line runs from joining
it, the owner's whole wait. The response is the robot's own part of the wait,
the time it was free. The recording's people (a hall with a ``[recording]``) are
counted apart from JuPedSim's passers-by: ``recorded``, those who came within
the camera's reach of the station, and ``recorded_greeted``, the share of them
greeted while they did not want the robot.
"""

from __future__ import annotations

from itertools import pairwise
from typing import Any

import numpy as np

from pepper_mj import pepper
from pepper_mj.hall.visitors import COMING, Kind

NEAR_M = pepper.PEOPLE_PERCEPTION_MAX_RANGE_M
"""A recorded person who came this close to the station came within the robot's reach."""


def wanted(visitor: dict[str, Any]) -> bool:
    return visitor["wanted_s"] is not None or (visitor["kind"] in COMING and bool(visitor["greeted_s"]))


def wait_s(visitor: dict[str, Any]) -> float:
    """From stopping or the first call to the first greeting; for one greeted from the line before they
    stepped up, from joining it (they stood there waiting); 0 for one greeted while walking up."""
    start = next((visitor[k] for k in ("wanted_s", "queued_s") if visitor[k] is not None), visitor["greeted_s"][0])
    return max(visitor["greeted_s"][0] - start, 0.0)


def wait_with_line_s(visitor: dict[str, Any]) -> float:
    """From joining the line (or, for one who never stood in it, as :func:`wait_s`) to the first greeting."""
    if visitor["queued_s"] is None:
        return wait_s(visitor)
    return max(visitor["greeted_s"][0] - visitor["queued_s"], 0.0)


def summary(visitors: list[dict[str, Any]], greetings: list[dict[str, Any]], hours: float) -> dict[str, Any]:
    """The figures of one run (or one hour of it)."""
    want = [v for v in visitors if wanted(v)]
    greeted = [v for v in want if v["greeted_s"]]
    waits = np.array([wait_s(v) for v in greeted])
    responses = np.array([min(v["response_s"], wait_s(v)) for v in greeted])
    with_line = np.array([wait_with_line_s(v) for v in greeted])
    lined = [v for v in visitors if v["queued_s"] is not None]
    passers = [v for v in visitors if v["kind"] == Kind.PASSER_BY]
    recorded = [v for v in visitors if v["kind"] == Kind.RECORDED and v["closest_m"] <= NEAR_M]
    return {
        "hours": hours,
        "visitors": len(visitors),
        "wanted": len(want),
        "greeted_wanted": len(greeted) / len(want) if want else None,
        "wait_p50_s": float(np.percentile(waits, 50)) if waits.size else None,
        "wait_p90_s": float(np.percentile(waits, 90)) if waits.size else None,
        "response_p50_s": float(np.percentile(responses, 50)) if responses.size else None,
        "response_p90_s": float(np.percentile(responses, 90)) if responses.size else None,
        "stood_in_line": len(lined),
        "left_the_line": sum(v["wanted_s"] is None and not v["greeted_s"] for v in lined),
        "wait_with_line_p50_s": float(np.percentile(with_line, 50)) if with_line.size else None,
        "wait_with_line_p90_s": float(np.percentile(with_line, 90)) if with_line.size else None,
        "left_ungreeted": len(want) - len(greeted),
        "passers_by": len(passers),
        "passers_by_greeted": sum(bool(v["greeted_s"]) for v in passers) / len(passers) if passers else None,
        "recorded": len(recorded),
        "recorded_greeted": sum(v["bothered"] > 0 for v in recorded) / len(recorded) if recorded else None,
        "greetings": len(greetings),
        "greetings_of_nobody": sum(g["visitor"] is None for g in greetings),
        "wrong_person": sum(g["wrong"] for g in greetings) / len(greetings) if greetings else None,
        "greeted_twice": sum(len(v["greeted_s"]) > 1 for v in visitors),
        "greeted_twice_in_a_row": _in_a_row(greetings),
    }


def _in_a_row(greetings: list[dict[str, Any]]) -> int:
    """Consecutive greetings of one person (within one hour's greetings)."""
    return sum(a["visitor"] is not None and a["visitor"] == b["visitor"] for a, b in pairwise(greetings))


def per_hour(shards: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [{"hour": s["hour"], **summary(s["visitors"], s["greetings"], round(s["seconds"] / 3600.0, 4))}
            for s in shards]


def combined(shards: list[dict[str, Any]]) -> dict[str, Any]:
    """The figures of every shard together, summed in hour order (an hour's visitors are numbered from
    0, so greetings in a row are counted hour by hour)."""
    shards = sorted(shards, key=lambda s: s["hour"])
    visitors = [v for s in shards for v in s["visitors"]]
    greetings = [g for s in shards for g in s["greetings"]]
    hours = round(sum(s["seconds"] for s in shards) / 3600.0, 4)
    return {**summary(visitors, greetings, hours),
            "greeted_twice_in_a_row": sum(_in_a_row(s["greetings"]) for s in shards),
            "pool_overflow": float(np.mean([s["pool_overflow"] for s in shards])) if shards else None}
