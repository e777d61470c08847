"""A day in the hall: hours of service as independent seeded shards, on any engine, summed in order.

Each hour starts from an empty hall with its own seed (the run's seed and the
hour), so the JSON is the same on every engine and an hour's figures do not
depend on how many hours run. Every policy compared serves the same arrivals:
the crowd's generator is seeded apart from the robot's.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from tqdm import tqdm

from pepper_mj.engines import Engine
from pepper_mj.hall.figures import combined, per_hour
from pepper_mj.hall.hall_files import load_hall
from pepper_mj.hall.service import serve_hour
from pepper_mj.policy import load

_POLICIES: dict[str, Any] = {}
"""Policies a worker process loaded once (a checkpoint is read once per process, not per hour)."""


@dataclass(frozen=True)
class Shard:
    """One hour of one policy in one hall (what a worker needs; it pickles)."""

    hall: str
    policy: str
    seed: int
    hour: int
    seconds: float
    hearing: str
    timeline: bool


def serve_shard(shard: Shard) -> dict[str, Any]:
    policy = _POLICIES.get(shard.policy) or _POLICIES.setdefault(shard.policy, load(shard.policy))
    result = serve_hour(load_hall(shard.hall), policy, shard.seed, shard.hour, shard.seconds, shard.hearing,
                        shard.timeline)
    return {"policy": shard.policy, **result}


def run_hall(hall: str, policies: list[str], hours: float, seed: int, engine: Engine, hearing: str = "model",
             progress: bool = True) -> tuple[dict[str, Any], dict[str, list]]:
    """The hall's figures for each policy (the first is the one the JSON's ``summary`` is of), and the
    first policy's timeline (who was where, what the robot did) for the report's pictures."""
    whole, rest = int(hours), hours - int(hours)
    lengths = [3600.0] * whole + ([rest * 3600.0] if rest > 1e-9 else [])
    shards = [Shard(hall, spec, seed, hour, seconds, hearing, i == 0)
              for i, spec in enumerate(policies) for hour, seconds in enumerate(lengths)]
    results: list[dict[str, Any]] = []
    with tqdm(total=len(shards), desc="simulated hours", unit="h", disable=not progress) as bar:
        for result in engine.map_unordered(serve_shard, shards):
            results.append(result)
            bar.update()
    by_policy = {spec: sorted((r for r in results if r["policy"] == spec), key=lambda r: r["hour"])
                 for spec in policies}
    main = by_policy[policies[0]]
    hall_data = load_hall(hall)
    timeline = {"samples": [x for shard in main for x in shard["timeline"]["samples"]],
                "actions": [x for shard in main for x in shard["timeline"]["actions"]]}
    return {
        "hall": hall_data.name,
        "hall_file": hall,
        "policy": policies[0],
        "seed": seed,
        "hearing": hearing,
        "summary": combined(main),
        "per_hour": per_hour(main),
        "compared": {spec: combined(by_policy[spec]) for spec in policies[1:]},
        "visitors": [v for shard in main for v in shard["visitors"]],
        "greetings": [g for shard in main for g in shard["greetings"]],
    }, timeline
