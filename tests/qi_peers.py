"""Peers for the bridge's tests, all on loopback: the virtual Pepper in this process, a QiRobot
that counts its reads, the control loop in a thread, and its log lines as they come."""

from __future__ import annotations

import logging
import socket
import subprocess
import sys
import threading
import time
from contextlib import contextmanager

from pepper_mj.hearing import Room
from pepper_mj.naoqi.qi_robot import QiRobot
from pepper_mj.naoqi.qi_session import close_session, quiet_qi_logs
from pepper_mj.naoqi.virtual import VirtualConfig, VirtualPepper, serve
from pepper_mj.policy import load
from pepper_mj.service.loop import LoopConfig, run_loop
from pepper_mj.worlds import WorldSpec
from pepper_mj.worlds.mujoco import MujocoConfig
from pepper_mj.worlds.options import WorldOptions
from pepper_mj.worlds.sim_config import SimConfig

quiet_qi_logs()
PEPPER_MJ = [sys.executable, "-m", "pepper_mj"]
ACOUSTIC_ARGS = ["--hearing", "acoustic", "--room", "size_m = [12, 10, 3], rt60_s = 0.6, noise_db = 45"]
ACOUSTIC_WORLD = WorldSpec("mujoco", MujocoConfig(sim=SimConfig(room=Room((12.0, 10.0, 3.0), 0.6, 45.0))),
                           WorldOptions(hearing="acoustic"))
"""The virtual Pepper hearing through its microphones in a reverberant room, as flags and as a world."""


@contextmanager
def virtual_pepper(cases=None, **config):
    robot = VirtualPepper(cases, VirtualConfig(**{"time_factor": 4.0, **config}))
    session = serve(robot, "tcp://127.0.0.1:0")
    robot.start()
    try:
        yield robot, session.endpoints()[0]
    finally:
        robot.stop()
        close_session(session)


def end_of(proc, timeout: float = 60.0) -> str:
    """The process's end (killed if it hangs: a failed check must not leak it); its stderr."""
    try:
        _, stderr = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, stderr = proc.communicate(timeout=30)
    return stderr


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(predicate, timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.02)
    return predicate()


@contextmanager
def loop_in_thread(robot, policy_spec="builtin:default", **config):
    """Run the control loop on ``robot`` (connected here) in a thread; yields (result dict, stop, start)."""
    stop = threading.Event()
    result: dict = {}
    started = time.monotonic()

    def body():
        with robot:
            result.update(run_loop(robot, load(policy_spec), LoopConfig(**{"rate_hz": 20.0, **config}), stop))

    thread = threading.Thread(target=body, daemon=True)
    thread.start()
    try:
        yield result, stop, started
    finally:
        stop.set()
        thread.join(timeout=20)
        assert not thread.is_alive(), "the control loop did not stop"


def commands_between(robot: VirtualPepper, start: float, end: float) -> list[str]:
    """Motion commands the virtual robot accepted in a window of (monotonic) time."""
    return [name for when, name in robot.motion_log if start < when < end]


class CountingQiRobot(QiRobot):
    """QiRobot that counts its reads, so a test can wait for the loop to go round, not for the clock."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.reads = 0
        self.closing_at: float | None = None
        """When close() began: its head-to-neutral is the one command allowed after a halt."""

    def close(self) -> None:
        self.closing_at = time.monotonic()
        super().close()

    def read(self):
        try:
            return super().read()
        finally:
            self.reads += 1  # every attempt: a faulty robot's reads raise

    def wait_reads(self, more: int, timeout: float = 60.0) -> bool:
        """Wait until the loop has read the robot ``more`` times from now."""
        target = self.reads + more
        return wait_for(lambda: self.reads >= target, timeout)


@contextmanager
def loop_log():
    """The control loop's log lines as they come: ``first(text, after)`` waits for one containing
    ``text`` logged at or after the monotonic time ``after`` and returns when it was logged."""
    lines: list[tuple[float, str]] = []

    class Catch(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            lines.append((time.monotonic(), record.getMessage()))

    handler = Catch(logging.WARNING)
    logger = logging.getLogger("pepper_mj.robot")
    logger.addHandler(handler)

    def first(text: str, after: float, timeout: float = 30.0) -> float:
        def found() -> list[float]:
            return [when for when, line in list(lines) if text in line and when >= after]

        assert wait_for(lambda: bool(found()), timeout), (text, lines)
        return found()[0]

    try:
        yield first
    finally:
        logger.removeHandler(handler)


