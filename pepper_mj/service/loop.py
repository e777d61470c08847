"""The service loop: read percepts, decide, command, on a clock, with a watchdog; any robot, any policy.

Each period: read the robot (the 6-D state built by the functions every
world uses), and unless the watchdog objects, ask the policy and send its
action. After INTERACT or RESET the policy is reset and the loop goes on with
the next stimulus; a robot away from its post with nothing in its state for a
while, or watching someone out of reach, goes back to it (:mod:`pepper_mj.post`:
a RESET, counted as a return). An INTERACT at the person greeted last is held
back (:mod:`pepper_mj.service.greeted`: a WAIT at the post, a return away from
it; counted as ``not_again``).
The watchdog holds the robot (``stop`` once, then WAIT) while the newest
percept timestamp has not advanced for ``stale_after_s``, while a read takes
longer than ``max_read_s`` (its percept is too old to act on), and for a step
in which a memory value is malformed. A lost connection or a call past its
deadline (a stalled link) stops commands at once, with a best-effort
``stop``; the loop reconnects with back-off (the robot re-checks its safety
state before moving again) and gives up after ``give_up_s``. A fall, a failed
move or a simulation's fault halts the loop.

The clock (:mod:`pepper_mj.service.clock`) is the wall clock for a Pepper over
qi and the simulation's for a hall: the same loop serves both.

The summary's ``ended`` says why the loop ended: ``"signal"`` (``stop`` was
set: Ctrl-C, SIGTERM), ``"max_seconds"``, ``"until"`` (the caller's ``until``
said so: a hall's day is over), ``"fall"`` (a fall, a failed move, a fault of
the physics) or ``"fault"`` (the robot could not be reached again).
"""

from __future__ import annotations

import logging
import threading
from array import array
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from pepper_mj import settings
from pepper_mj.actions import Action
from pepper_mj.policy import Policy
from pepper_mj.post import IdleWatch
from pepper_mj.service.clock import WallClock
from pepper_mj.service.greeted import LastGreeted
from pepper_mj.service.robot import Disconnected, Interrupted, Reading, Robot, RobotError, TakenOver

log = logging.getLogger("pepper_mj.robot")
knob = settings.knob
TERMINAL = (Action.INTERACT, Action.RESET)
"""The actions after which the robot is back at its post and the policy starts afresh."""


@dataclass(frozen=True)
class LoopConfig:
    """How the loop paces and guards a robot (seconds of its clock)."""

    rate_hz: float | None = knob(5.0, above=0.0, high=1000.0)
    """Decisions per second (None: each as soon as the last action ended, as in the episodes)."""
    max_seconds: float = knob(0.0, low=0.0)
    """Stop after this long (0 = until interrupted)."""
    stale_after_s: float = knob(0.5, above=0.0)
    """Hold when no percept timestamp advanced for this long."""
    max_read_s: float = knob(0.1, above=0.0)
    """Hold when reading the percepts took longer than this."""
    backoff_s: tuple[float, float] = knob((0.2, 2.0), above=0.0, ordered=True)
    """First and longest wait between reconnection attempts."""
    give_up_s: float = knob(60.0, above=0.0)
    """End the run (``"fault"``) when the robot could not be reached again for this long."""

    def __post_init__(self) -> None:
        settings.check(self)


SIMULATED = LoopConfig(rate_hz=None)
"""A simulated robot's loop: each decision as soon as the last action ended (the simulation's clock
moves only as the robot acts), as in the episodes."""


def run_loop(
    robot: Robot,
    policy: Policy,
    config: LoopConfig | None = None,
    stop: threading.Event | None = None,
    clock: Any = None,
    until: Callable[[], bool] | None = None,
    watch: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Drive ``robot`` (already connected) with ``policy`` on ``clock`` (the wall clock by default)
    until ``stop`` is set, ``max_seconds`` pass or ``until()`` holds; ``watch`` is told each step's
    name (its action's, or RETURN) before it is carried out. Returns the run's summary."""
    stop = stop or threading.Event()
    return _Run(robot, policy, config or LoopConfig(), stop, clock or WallClock(stop), until, watch).run()


class _Latencies:
    """Each decision's latency, kept as its minute's figures once the minute is over and as a histogram of
    the whole run (bins 0.9 % wide): a run of days holds a few numbers a minute, not every decision."""

    EDGES_MS = np.geomspace(1e-3, 1e5, 2001)

    def __init__(self) -> None:
        self.minute: int | None = None
        self.current = array("f")
        self.by_minute: list[dict[str, Any]] = []
        self.counts = np.zeros(len(self.EDGES_MS) + 1, dtype=np.int64)

    def add(self, since_start_s: float, seconds: float) -> None:
        minute = int(since_start_s // 60)
        if minute != self.minute:
            self._close_minute()
            self.minute = minute
        self.current.append(1000.0 * seconds)

    def _close_minute(self) -> None:
        if self.minute is None or not self.current:
            return
        ms = np.asarray(self.current, dtype=float)
        self.by_minute.append({"minute": self.minute, "decisions": int(ms.size), **_percentiles(ms)})
        self.counts += np.bincount(np.searchsorted(self.EDGES_MS, ms), minlength=self.counts.size)
        self.current = array("f")

    def overall(self) -> dict[str, float | None]:
        """The whole run's p50 and p99, from the histogram (to the width of a bin)."""
        self._close_minute()
        self.minute = None
        total = int(self.counts.sum())
        if not total:
            return {"p50": None, "p99": None}
        cumulative = np.cumsum(self.counts)
        centres = np.sqrt(self.EDGES_MS[:-1] * self.EDGES_MS[1:])
        mids = np.concatenate([[self.EDGES_MS[0]], centres, [self.EDGES_MS[-1]]])

        def at(q: float) -> float:
            return float(mids[int(np.searchsorted(cumulative, q * total))])

        return {"p50": at(0.5), "p99": at(0.99)}


class _Faults:
    """Fault log for the summary: consecutive repeats of one fault are counted, not repeated."""

    def __init__(self, clock: Any) -> None:
        self.clock, self.start = clock, clock.now()
        self.entries: list[dict[str, Any]] = []

    def add(self, what: str) -> None:
        if self.entries and self.entries[-1]["fault"] == what:
            self.entries[-1]["count"] += 1
            return
        log.warning("%s", what)
        self.entries.append({"t_s": round(self.clock.now() - self.start, 3), "fault": what, "count": 1})


class _Run:
    """One run of the loop: its counters, its watchdog's state and its idle watch."""

    def __init__(self, robot: Robot, policy: Policy, cfg: LoopConfig, stop: threading.Event, clock: Any,
                 until: Callable[[], bool] | None, watch: Callable[[str], None] | None) -> None:
        self.robot, self.policy, self.cfg, self.stop, self.clock = robot, policy, cfg, stop, clock
        self.until, self.watch = until, watch
        self.state = policy.state
        self.start = clock.now()
        self.faults = _Faults(clock)
        self.actions: Counter[str] = Counter()
        self.latencies = _Latencies()
        self.steps = self.interactions = self.reconnects = 0
        self.holding = False
        self.last_stamp: float | None = None
        self.last_fresh = self.start
        self.idle = IdleWatch()
        self.last_greeted = LastGreeted()
        self.halted: str | None = None
        self.ended: str | None = None

    def running(self) -> bool:
        cfg = self.cfg
        if self.until is not None and self.until():
            self.ended = "until"
            return False
        return not self.stop.is_set() and not (cfg.max_seconds and self.clock.now() - self.start >= cfg.max_seconds)

    def run(self) -> dict[str, Any]:
        period = 1.0 / self.cfg.rate_hz if self.cfg.rate_hz else 0.0
        next_tick = self.clock.now()
        self.policy.reset()
        while self.running():
            try:
                if not self.step():
                    break
            except Interrupted as err:
                self.faults.add(f"the run ended {err}")  # what the robot was doing: running() says why
                break
            except TakenOver as err:
                self.faults.add(str(err))
                self.ended = "taken_over"
                break
            except Disconnected as err:
                if not self.recover(err):
                    break
                next_tick = self.clock.now()
                continue
            except RobotError as err:
                self.faults.add(f"robot error: {err}")
                _try_stop(self.robot)
            next_tick += period
            delay = next_tick - self.clock.now()
            if delay > 0:
                self.clock.wait(delay)
            else:
                next_tick = self.clock.now()
        if self.ended is None:
            self.ended = "signal" if self.stop.is_set() else "max_seconds"
        return {**self.summary(), "ended": self.ended}

    def step(self) -> bool:
        """One period: read, guard, decide, act; False when the robot halted."""
        t0 = self.clock.now()
        reading = self.robot.read()
        read_s = self.clock.now() - t0
        if reading.halt is not None:
            self.halted, self.ended = reading.halt, "fall"
            self.faults.add(f"halt: {reading.halt}")
            _try_stop(self.robot)
            return False
        name = None  # what the summary counts the step as, when not its action
        if self.guard(reading, t0, read_s):
            action, sent = Action.WAIT, self.clock.now()
        else:
            action, name = self.decide(reading)
            if self.watch is not None:
                self.watch(name or action.name)
            sent = self.robot.execute(action) or self.clock.now()
            if action is Action.INTERACT:
                self.last_greeted.greeted(reading.person)
            if action in TERMINAL or name == "NOT_AGAIN":  # at the post: the policy starts afresh
                self.interactions += action is Action.INTERACT
                self.policy.reset()
                self.idle.at_post()
        self.latencies.add(t0 - self.start, sent - t0)
        self.actions[name or action.name] += 1
        self.steps += 1
        return True

    def guard(self, reading: Reading, t0: float, read_s: float) -> bool:
        """The watchdog: True holds the robot this step (a stale, late or malformed percept)."""
        cfg, faults = self.cfg, self.faults
        for fault in reading.faults:
            faults.add(f"{fault}: treated as absent, no command this step")
        if reading.stamp is not None and reading.stamp != self.last_stamp:
            self.last_stamp, self.last_fresh = reading.stamp, t0
        stale = t0 - self.last_fresh > cfg.stale_after_s
        late = read_s > cfg.max_read_s
        if stale:
            faults.add(f"watchdog: no fresh percept for {cfg.stale_after_s:g} s, holding")
        if late:
            faults.add(f"watchdog: percepts took {1000 * read_s:.0f} ms to read (> {1000 * cfg.max_read_s:g}), holding")
        if stale or late or reading.faults:
            if not self.holding:
                self.robot.stop()
                self.holding = True
            return True
        self.holding = False
        return False

    def decide(self, reading: Reading) -> tuple[Action, str | None]:
        """The policy's action; a RESET counted as RETURN when the idle watch sends the robot back; for
        an INTERACT at the person greeted last, NOT_AGAIN: a WAIT at the post, a RESET away from it."""
        action = Action(int(self.policy.act(reading.obs.to_array(self.state))))
        # on the robot's clock (its percepts' stamps), which a virtual Pepper may run faster
        now = reading.stamp if reading.stamp is not None else self.clock.now()
        if self.last_greeted.again(action, reading.person):
            away = self.idle.away
            self.idle.step(now, reading.obs, Action.WAIT)
            return (Action.RESET if away else Action.WAIT), "NOT_AGAIN"
        if self.idle.step(now, reading.obs, action):
            return Action.RESET, "RETURN"
        return action, None

    def recover(self, err: Disconnected) -> bool:
        """After a lost link: stop, reconnect with back-off; False when the run ends instead."""
        self.faults.add(f"disconnected: {err}")
        _try_stop(self.robot)
        back = self.reconnect()
        if back is None:
            self.ended = self.ended or "fault"
            return False
        self.reconnects += back
        self.last_fresh = self.clock.now()
        self.holding = False
        return True

    def reconnect(self) -> int | None:
        """1 once reconnected, 0 if the run ended meanwhile, None when it gave up (``give_up_s``)."""
        cfg, clock = self.cfg, self.clock
        wait, longest = cfg.backoff_s
        lost = clock.now()
        while not self.stop.is_set() and not (cfg.max_seconds and clock.now() - self.start >= cfg.max_seconds):
            if clock.now() - lost >= cfg.give_up_s:
                self.faults.add(f"gave up: the robot could not be reached for {cfg.give_up_s:g} s")
                return None
            try:
                self.robot.reconnect()
                self.faults.add("reconnected")
                return 1
            except Interrupted as err:
                self.faults.add(f"the run ended {err}")
                return 0
            except TakenOver as err:
                self.faults.add(str(err))
                self.ended = "taken_over"
                return None
            except RobotError as err:
                self.faults.add(f"reconnect failed: {err}")
            clock.wait(wait)
            wait = min(2 * wait, longest)
        return 0

    def summary(self) -> dict[str, Any]:
        overall = self.latencies.overall()
        return {
            "steps": self.steps,
            "interactions": self.interactions,
            "actions": {a.name: self.actions.get(a.name, 0) for a in Action},
            "returns": self.actions.get("RETURN", 0),
            "not_again": self.actions.get("NOT_AGAIN", 0),
            "latency_ms": overall,
            "latency_ms_by_minute": list(self.latencies.by_minute),
            "faults": self.faults.entries,
            "reconnects": self.reconnects,
            "halted": self.halted,
            "seconds": round(self.clock.now() - self.start, 3),
        }


def _try_stop(robot: Robot) -> None:
    """Stop the robot where the link allows (a stalled or lost link fails within its deadline)."""
    try:
        robot.stop()
    except RobotError:
        pass


def _percentiles(ms: np.ndarray) -> dict[str, float | None]:
    return {"p50": float(np.percentile(ms, 50)) if ms.size else None,
            "p99": float(np.percentile(ms, 99)) if ms.size else None}
