"""The deployment loop: read percepts, decide, command, at a fixed rate, with a watchdog.

Each period: read the robot (the 6-D state built by the functions every
world uses), and unless the watchdog objects, ask the policy and send its
action. After INTERACT or RESET the policy is reset and the loop goes on with
the next stimulus; a robot away from its post with nothing in its state for a
while goes back to it (:mod:`pepper_mj.post`: a RESET, counted as a return).
The watchdog holds the robot (``stop`` once, then WAIT) while the newest
percept timestamp has not advanced for ``stale_after_s``, while a read takes
longer than ``max_read_s`` (its percept is too old to act on), and for a step
in which a memory value is malformed. A lost connection or a call past its
deadline (a stalled link) stops commands at once, with a best-effort
``stop``; the loop reconnects with back-off (the robot re-checks its safety
state before moving again) and gives up after ``give_up_s``. A fall or a
failed move halts the loop.

The summary's ``ended`` says why the loop ended: ``"signal"`` (``stop`` was
set: Ctrl-C, SIGTERM), ``"max_seconds"``, ``"fall"`` (a fall or a failed
move) or ``"fault"`` (the robot could not be reached again).
"""

from __future__ import annotations

import logging
import threading
import time
from array import array
from collections import Counter
from dataclasses import dataclass
from typing import Any

import numpy as np

from pepper_mj.actions import Action
from pepper_mj.naoqi.robot import Disconnected, Interrupted, Robot, RobotError
from pepper_mj.observation import VOICE_FIELDS
from pepper_mj.policy import Policy
from pepper_mj.post import IdleWatch

log = logging.getLogger("pepper_mj.robot")


@dataclass(frozen=True)
class LoopConfig:
    rate_hz: float = 5.0
    """Decisions per second (wall clock)."""
    max_seconds: float = 0.0
    """Stop after this long (0 = until interrupted)."""
    stale_after_s: float = 0.5
    """Hold when no percept timestamp advanced for this long."""
    max_read_s: float = 0.1
    """Hold when reading the percepts took longer than this."""
    backoff_s: tuple[float, float] = (0.2, 2.0)
    """First and longest wait between reconnection attempts."""
    give_up_s: float = 60.0
    """End the run (``"fault"``) when the robot could not be reached again for this long."""

    def __post_init__(self) -> None:
        if not (self.rate_hz > 0 and self.stale_after_s > 0 and self.max_read_s > 0 and self.give_up_s > 0
                and self.max_seconds >= 0):
            raise ValueError("rate, watchdog and give-up times must be positive and max_seconds not negative")


class _Faults:
    """Fault log for the summary: consecutive repeats of one fault are counted, not repeated."""

    def __init__(self, start: float) -> None:
        self.start = start
        self.entries: list[dict[str, Any]] = []

    def add(self, what: str) -> None:
        if self.entries and self.entries[-1]["fault"] == what:
            self.entries[-1]["count"] += 1
            return
        log.warning("%s", what)
        self.entries.append({"t_s": round(time.monotonic() - self.start, 3), "fault": what, "count": 1})


def run_loop(
    robot: Robot,
    policy: Policy,
    config: LoopConfig | None = None,
    stop: threading.Event | None = None,
) -> dict[str, Any]:
    """Drive ``robot`` (already connected) with ``policy``; returns the run's summary."""
    cfg = config or LoopConfig()
    stop = stop or threading.Event()
    start, start_perf = time.monotonic(), time.perf_counter()
    faults = _Faults(start)
    actions: Counter[str] = Counter()
    # each decision's time since the start and its latency (seconds), 8 bytes a decision: a run of days stays small
    latencies = (array("f"), array("f"))
    steps = interactions = reconnects = 0
    holding = False
    last_stamp: float | None = None
    last_fresh = time.perf_counter()
    period = 1.0 / cfg.rate_hz
    next_tick = time.perf_counter()
    policy.reset()
    idle = IdleWatch()
    halted = None
    ended = None

    def hold() -> None:
        nonlocal holding
        if not holding:
            robot.stop()
            holding = True

    while not stop.is_set() and not (cfg.max_seconds and time.monotonic() - start >= cfg.max_seconds):
        t0 = time.perf_counter()
        name = None  # what the summary counts the step as, when not its action
        try:
            reading = robot.read()
            read_s = time.perf_counter() - t0
            if reading.halt is not None:
                halted, ended = reading.halt, "fall"
                faults.add(f"halt: {reading.halt}")
                _try_stop(robot)
                break
            for fault in reading.faults:
                faults.add(f"{fault}: treated as absent, no command this step")
            if reading.stamp is not None and reading.stamp != last_stamp:
                last_stamp, last_fresh = reading.stamp, t0
            stale = t0 - last_fresh > cfg.stale_after_s
            late = read_s > cfg.max_read_s
            if stale:
                faults.add(f"watchdog: no fresh percept for {cfg.stale_after_s:g} s, holding")
            if late:
                limit_ms = 1000 * cfg.max_read_s
                faults.add(f"watchdog: percepts took {1000 * read_s:.0f} ms to read (> {limit_ms:g}), holding")
            if stale or late or reading.faults:
                hold()
                action, sent = Action.WAIT, time.perf_counter()
            else:
                holding = False
                action = Action(int(policy.act(reading.obs.to_array(policy.state == VOICE_FIELDS))))
                # on the robot's clock (its percepts' stamps), which a virtual Pepper may run faster
                now = reading.stamp if reading.stamp is not None else time.monotonic()
                if idle.step(now, reading.obs, action):
                    action, name = Action.RESET, "RETURN"
                sent = robot.execute(action) or time.perf_counter()
                if action in (Action.INTERACT, Action.RESET):
                    interactions += action is Action.INTERACT
                    policy.reset()
                    idle.at_post()
            latencies[0].append(t0 - start_perf)
            latencies[1].append(sent - t0)
            actions[name or action.name] += 1
            steps += 1
        except Interrupted as err:
            faults.add(f"the run ended {err}")  # what the robot was doing: the while condition says why
            break
        except Disconnected as err:
            faults.add(f"disconnected: {err}")
            _try_stop(robot)
            back = _reconnect(robot, cfg, stop, faults, start)
            if back is None:
                ended = "fault"
                break
            reconnects += back
            last_fresh = next_tick = time.perf_counter()
            holding = False
            continue
        except RobotError as err:
            faults.add(f"robot error: {err}")
            _try_stop(robot)
        next_tick += period
        delay = next_tick - time.perf_counter()
        if delay > 0:
            stop.wait(delay)
        else:
            next_tick = time.perf_counter()
    if ended is None:
        ended = "signal" if stop.is_set() else "max_seconds"
    summary = _summary(steps, interactions, actions, latencies, faults.entries, reconnects, halted, start)
    return {**summary, "ended": ended}


def _try_stop(robot: Robot) -> None:
    """Stop the robot where the link allows (a stalled or lost link fails within its deadline)."""
    try:
        robot.stop()
    except RobotError:
        pass


def _reconnect(robot: Robot, cfg: LoopConfig, stop: threading.Event, faults: _Faults, start: float) -> int | None:
    """1 once reconnected, 0 if the run ended meanwhile, None when it gave up (``give_up_s``)."""
    wait, longest = cfg.backoff_s
    lost = time.monotonic()
    while not stop.is_set() and not (cfg.max_seconds and time.monotonic() - start >= cfg.max_seconds):
        if time.monotonic() - lost >= cfg.give_up_s:
            faults.add(f"gave up: the robot could not be reached for {cfg.give_up_s:g} s")
            return None
        try:
            robot.reconnect()
            faults.add("reconnected")
            return 1
        except Interrupted as err:
            faults.add(f"the run ended {err}")
            return 0
        except RobotError as err:
            faults.add(f"reconnect failed: {err}")
        stop.wait(wait)
        wait = min(2 * wait, longest)
    return 0


def _percentiles(ms: np.ndarray) -> dict[str, float | None]:
    return {"p50": float(np.percentile(ms, 50)) if ms.size else None,
            "p99": float(np.percentile(ms, 99)) if ms.size else None}


def _summary(steps, interactions, actions, latencies, faults, reconnects, halted, start) -> dict[str, Any]:
    when, ms = np.asarray(latencies[0], dtype=float), np.asarray(latencies[1], dtype=float) * 1000.0
    minutes = (when // 60).astype(int)
    by_minute = [{"minute": int(m), "decisions": int((minutes == m).sum()), **_percentiles(ms[minutes == m])}
                 for m in np.unique(minutes)]
    return {
        "steps": steps,
        "interactions": interactions,
        "actions": {a.name: actions.get(a.name, 0) for a in Action},
        "returns": actions.get("RETURN", 0),
        "latency_ms": _percentiles(ms),
        "latency_ms_by_minute": by_minute,
        "faults": faults,
        "reconnects": reconnects,
        "halted": halted,
        "seconds": round(time.monotonic() - start, 3),
    }
