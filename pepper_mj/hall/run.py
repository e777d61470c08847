"""A day in the hall: hours of service as independent seeded shards, on any engine, summed in order.

Each hour starts from an empty hall with its own seed (the run's seed and the
hour), so the JSON is the same on every engine and an hour's figures do not
depend on how many hours run. Every policy compared serves the same arrivals:
the crowd's generator is seeded apart from the robot's. A shard carries the
hall as it was read and the world as the command named it, so no worker reads
the hall file again.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from tqdm import tqdm

from pepper_mj.engines import Engine
from pepper_mj.hall.figures import combined, per_hour
from pepper_mj.hall.hall_files import Hall
from pepper_mj.hall.robot import HallRobot
from pepper_mj.hall.timeline import busier, busiest
from pepper_mj.policy import Policy
from pepper_mj.service.loop import SIMULATED, run_loop
from pepper_mj.work import Loaded, run_work
from pepper_mj.worlds import WorldSpec


@dataclass(frozen=True)
class Shard:
    """One hour of one policy in one hall: a unit of work."""

    hall: Hall
    world: WorldSpec
    policy: str
    seed: int
    hour: int
    seconds: float
    timeline: bool

    def run(self, loaded: Loaded) -> dict[str, Any]:
        return {"policy": self.policy, **serve_hour(self.hall, self.world, loaded.policy(self.policy), self.seed,
                                                    self.hour, self.seconds, self.timeline)}


def serve_hour(hall: Hall, world: WorldSpec, policy: Policy, seed: int, hour: int, seconds: float = 3600.0,
               timeline: bool = False) -> dict[str, Any]:
    """One hour of service (an independent shard, from an empty hall), its clock from ``hour`` * 1 h;
    with ``timeline``, the samples of who was where and what the robot did, for the report. A hall's
    recording plays on from the hour's start (looped, if the hall says so)."""
    offset = hour * 3600.0
    robot = HallRobot(hall, world.for_policy(policy), (seed, hour), seconds, timeline=timeline, start_s=offset)
    summary = run_loop(robot, policy, SIMULATED, clock=robot.clock, until=robot.day_over, watch=robot.note)
    if summary["halted"] is not None:
        raise RuntimeError(summary["halted"])
    result = {"hour": hour, **robot.world.records(offset), "seconds": seconds}
    if timeline:  # the hour's busiest ten minutes: what the report may show of it
        result["timeline"] = busiest(robot.world.timeline, robot.actions, offset)
    return result


def run_hall(hall: Hall, hall_file: str, world: WorldSpec, policies: list[str], hours: float, seed: int,
             engine: Engine, progress: bool = True) -> tuple[dict[str, Any], dict[str, list]]:
    """The hall's figures for each policy (the first is the one the JSON's ``summary`` is of), and the
    first policy's timeline (who was where, what the robot did) for the report's pictures; ``hall_file``
    is how the user named the hall."""
    whole, rest = int(hours), hours - int(hours)
    lengths = [3600.0] * whole + ([rest * 3600.0] if rest > 1e-9 else [])
    shards = [Shard(hall, world, spec, seed, hour, seconds, i == 0)
              for i, spec in enumerate(policies) for hour, seconds in enumerate(lengths)]
    results: list[dict[str, Any]] = []
    window = None
    with tqdm(total=len(shards), desc="simulated hours", unit="h", disable=not progress) as bar:
        for result in engine.map_unordered(run_work, shards):
            if "timeline" in result:  # the run keeps its busiest window, not every hour's samples
                window = busier(window, result.pop("timeline"))
            results.append(result)
            bar.update()
    by_policy = {spec: sorted((r for r in results if r["policy"] == spec), key=lambda r: r["hour"])
                 for spec in policies}
    main = by_policy[policies[0]]
    timeline = {"samples": window["samples"], "actions": window["actions"]} if window else {"samples": [],
                                                                                          "actions": []}
    return {
        "hall": hall.name,
        "hall_file": hall_file,
        "policy": policies[0],
        "seed": seed,
        "hearing": world.options.hearing,
        "world_spec": world.to_json(),
        "summary": combined(main),
        "per_hour": per_hour(main),
        "compared": {spec: combined(by_policy[spec]) for spec in policies[1:]},
        "visitors": [v for shard in main for v in shard["visitors"]],
        "greetings": [g for shard in main for g in shard["greetings"]],
    }, timeline
