"""The service loop on every robot that is not a Pepper over qi: the MuJoCo world's episodes, a hall's
robot on the simulation's clock, and the clocks themselves."""

from __future__ import annotations

from pathlib import Path

import pytest

from pepper_mj.actions import Action
from pepper_mj.observation import Observation
from pepper_mj.policy import Policy, load
from pepper_mj.service.clock import SimClock
from pepper_mj.service.episodes import EpisodeRobot
from pepper_mj.service.loop import SIMULATED, LoopConfig, run_loop
from pepper_mj.service.robot import Reading, SimulatedRobot


def test_the_loop_completes_the_mujoco_worlds_episodes_one_after_another() -> None:
    robot = EpisodeRobot(seed=3)
    with robot:
        summary = run_loop(robot, load("builtin:scripted"), LoopConfig(rate_hz=None),
                           until=lambda: len(robot.records) >= 5)
    assert summary["ended"] == "until" and [r["scene"] for r in robot.records] == ["1", "2", "3", "4", "5"]
    assert sum(r["success"] for r in robot.records) >= 4
    assert summary["steps"] == sum(summary["actions"].values()) > 0
    assert summary["interactions"] == summary["actions"]["INTERACT"] >= 1


class _Ticking(SimulatedRobot):
    """A robot on a simulated clock whose actions take 0.3 s each and whose percept is empty."""

    def __init__(self) -> None:
        self.time = 0.0
        self.clock = SimClock(lambda: self.time, self._advance)
        self.waited: list[float] = []

    def _advance(self, seconds: float) -> None:
        self.waited.append(seconds)
        self.time += seconds

    def read(self) -> Reading:
        return Reading(Observation(), self.time)

    def execute(self, action: Action) -> None:
        self.time += 0.3



class _Waits(Policy):
    def act(self, obs) -> int:
        return int(Action.WAIT)


def test_a_simulated_clock_steps_the_simulation_to_the_next_decision_instead_of_sleeping() -> None:
    robot = _Ticking()
    summary = run_loop(robot, _Waits(), LoopConfig(rate_hz=2.0, max_seconds=10.0), clock=robot.clock)
    # each decision takes 0.3 s of the 0.5 s period; the clock runs the other 0.2 s; 20 periods in 10 s
    assert summary["ended"] == "max_seconds" and summary["steps"] == 20
    assert robot.waited == pytest.approx([0.2] * 20) and robot.time == pytest.approx(10.0)
    robot = _Ticking()
    summary = run_loop(robot, _Waits(), SIMULATED, clock=robot.clock, until=lambda: robot.time >= 2.9)
    assert robot.waited == [] and summary["steps"] == 10 and summary["ended"] == "until"  # no pacing: 0.3 s each


@pytest.fixture
def visitor_hall(tmp_path: Path):
    pytest.importorskip("jupedsim")
    from test_hall import _only

    from pepper_mj.hall.halls import load_hall

    return load_hall(_only("visitor", tmp_path, 60))


def test_a_halls_robot_on_the_loop_greets_the_visitor_talks_and_closes_once_nobody_waits(visitor_hall) -> None:
    from pepper_mj.hall.robot import HallRobot
    from pepper_mj.hall.world import FAREWELL_S, hall_world

    robot = HallRobot(visitor_hall, hall_world(visitor_hall), seed=3, seconds=120.0, timeline=True)
    summary = run_loop(robot, load("builtin:scripted"), SIMULATED, clock=robot.clock, until=robot.day_over,
                       watch=robot.note)
    records = robot.world.records()
    greeted = [g for g in records["greetings"] if g["answered"]]
    assert summary["ended"] == "until" and summary["interactions"] >= 1 and greeted
    assert [name for _, name in robot.actions].count("INTERACT") == summary["interactions"]
    # the conversation held the robot: the greeted visitor left after talking and the goodbye
    first = greeted[0]
    visitor = next(v for v in records["visitors"] if v["id"] == first["visitor"])
    low, _ = visitor_hall.traffic.conversation_s
    assert visitor["left_s"] - first["time_s"] >= low + FAREWELL_S
    # the day ends after the doors close once nobody waits: everyone who wanted the robot is served or gone
    assert robot.sim.time >= 120.0 and not robot.crowd.wanting() and robot.world.talking_with is None


def test_the_loop_keeps_a_few_numbers_a_minute_not_every_decision() -> None:
    """A day at 200 Hz is 17 million decisions: the loop keeps each minute's figures and a histogram."""
    import numpy as np

    from pepper_mj.service.loop import _Latencies

    latencies = _Latencies()
    ms = np.random.default_rng(0).lognormal(0.0, 0.6, 60_000)  # five minutes at 200 Hz
    for i, value in enumerate(ms):
        latencies.add(i * 0.005, value / 1000.0)
        assert len(latencies.current) <= 12_000, "no more than a minute of decisions held at once"
    overall = latencies.overall()
    for q, key in ((50, "p50"), (99, "p99")):
        assert overall[key] == pytest.approx(np.percentile(ms, q), rel=0.01)
    assert [m["minute"] for m in latencies.by_minute] == [0, 1, 2, 3, 4]
    assert latencies.by_minute[0]["p99"] == pytest.approx(np.percentile(ms[:12_000], 99), rel=1e-5)


def test_a_virtual_pepper_remembers_its_latest_calls_only() -> None:
    pytest.importorskip("qi")
    from pepper_mj.naoqi.virtual import VirtualPepper
    from pepper_mj.naoqi.virtual.robot import LOG_LENGTH

    robot = VirtualPepper()
    for _ in range(LOG_LENGTH + 500):
        robot.before_call("ALMemory.getListData")
    robot.awake = True
    for _ in range(LOG_LENGTH + 500):
        robot.command("ALMotion.setAngles")
    assert len(robot.call_log) == len(robot.motion_log) == LOG_LENGTH


def test_a_run_keeps_the_busiest_window_of_its_hours_not_every_hours_samples() -> None:
    from pepper_mj.hall.timeline import WINDOW_S, busier, busiest

    def hour(crowded_from: float) -> list:
        """An hour sampled every 0.5 s, five people near Pepper from ``crowded_from`` for ten minutes."""
        return [(t / 2, 0.0, [(i, "visitor", "waiting", 0.0, 1.0 if crowded_from <= t / 2 < crowded_from + WINDOW_S
                                else 9.0) for i in range(5)]) for t in range(7200)]

    quiet, busy = busiest(hour(5000.0)[:100], [(1.0, "WAIT")]), busiest(hour(1200.0), [(1300.0, "INTERACT")], 3600)
    kept = busier(busier(None, quiet), busy)
    assert kept is busy and len(kept["samples"]) <= WINDOW_S / 0.5 + 1
    assert kept["samples"][0][0] == pytest.approx(3600 + 1200.0, abs=0.5)  # the busy ten minutes, on the run's clock
    assert kept["actions"] == [(3600 + 1300.0, "INTERACT")]
