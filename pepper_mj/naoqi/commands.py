"""``pepper-mj robot serve`` and ``pepper-mj robot run``."""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import threading
import time
from dataclasses import replace
from typing import Any

from pepper_mj.files import atomic_write_text, check_output

EXIT_CODES = {"max_seconds": 0, "fault": 1, "fall": 3}
"""``robot run``'s exit code by how it ended; after a signal it is 128 + the signal's number, as a shell's."""


def _on_sigint(stop: threading.Event, received: list[int] | None = None) -> Any:
    """Ctrl-C (and SIGTERM) set ``stop`` so the loop can bring the robot to a safe state; the
    signal's number goes into ``received``."""
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}

    def handler(signum: int, _frame: Any) -> None:
        if received is not None:
            received.append(signum)
        stop.set()

    for sig in previous:
        signal.signal(sig, handler)
    return previous


def _restore(previous: dict) -> None:
    for sig, handler in previous.items():
        signal.signal(sig, handler)


def serve_command(args: argparse.Namespace) -> int:
    from pepper_mj.rendering import check_mujoco

    check_mujoco(render=False)
    check_output(args.json, "--json")
    from pepper_mj.evaluation import family_cases, paper_cases
    from pepper_mj.naoqi.qi_session import close_session, quiet_qi_logs
    from pepper_mj.naoqi.virtual import VirtualConfig, VirtualPepper, episode_summary, serve

    if args.episodes < 0:
        raise ValueError(f"--episodes must not be negative, got {args.episodes}")
    config = VirtualConfig(seed=args.seed, time_factor=args.time_factor, episodes=args.episodes)
    if args.scenes is not None:
        from pepper_mj.scene_files import load_scene_file

        cases = family_cases(load_scene_file(args.scenes, args.family))
    else:
        cases = paper_cases()
    quiet_qi_logs()
    robot = VirtualPepper(cases, config)
    session = serve(robot, args.listen)
    robot.start()
    endpoints = ", ".join(session.endpoints())
    print(f"virtual Pepper listening on {endpoints} (time factor {config.time_factor:g})", flush=True)
    stop = threading.Event()
    previous = _on_sigint(stop)
    seen = 0

    def report() -> int:
        records = robot.memory["PepperMJ/Episodes"]
        for rec in records[seen:]:
            verdict = "ok" if rec["success"] else "FAILED"
            try:
                print(f"scene {rec['scene']}: {rec['outcome']} (expected {rec['expected']}) {verdict}", flush=True)
            except BrokenPipeError:  # nobody reads our output any more: keep serving
                pass
        return len(records)

    try:
        while not stop.is_set() and not robot.finished:
            seen = report()
            stop.wait(0.2)
        report()
    finally:
        _restore(previous)
        robot.stop()
        close_session(session)
    records = list(robot.memory["PepperMJ/Episodes"])
    summary = {"episodes": records, "scenes": episode_summary(records), "said": list(robot.memory["PepperMJ/Said"])}
    if args.json is not None:
        atomic_write_text(args.json, json.dumps(summary, indent=2))
    for scene, row in summary["scenes"].items():
        print(f"scene {scene}: {row['successes']}/{row['episodes']} successful")
    _exit_now(0)


def _exit_now(code: int) -> None:
    """End the server process without the interpreter's teardown. With qi 3.1.5, closing a
    session while a peer is still connected leaves libqi threads that abort the teardown
    ("terminate called without an active exception") about two runs in three; everything is
    written and closed by now."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def run_command(args: argparse.Namespace) -> int:
    """Run the loop on the robot at ``--url``; ends the process with a code saying how the run ended
    (:data:`EXIT_CODES`), after the robot was given back and the summary written."""
    started = time.monotonic()
    from pepper_mj.naoqi.loop import LoopConfig, run_loop
    from pepper_mj.naoqi.qi_robot import QiRobot, QiRobotConfig
    from pepper_mj.naoqi.qi_session import quiet_qi_logs
    from pepper_mj.naoqi.robot import RobotError
    from pepper_mj.policy import load

    check_output(args.json, "--json")  # before anything connects: the summary must have a place to go
    loop_config = LoopConfig(rate_hz=args.rate_hz, max_seconds=args.max_seconds)
    policy = load(args.policy)  # a bad SPEC fails here, before anything connects
    config = QiRobotConfig(force=args.force)
    if args.greeting is not None:
        config = replace(config, greeting=args.greeting)
    quiet_qi_logs()
    stop = threading.Event()
    received: list[int] = []
    previous = _on_sigint(stop, received)
    # --max-seconds bounds the whole command, the start and any call in flight included
    timer = threading.Timer(max(args.max_seconds - (time.monotonic() - started), 0.0), stop.set)
    summary: dict[str, Any] = {"steps": 0, "interactions": 0, "faults": []}
    error = None
    try:
        robot = QiRobot(args.url, config, interrupt=stop)
        if args.max_seconds:
            timer.start()
        with robot:
            print(f"connected to {args.url}; running {policy.name} at {args.rate_hz:g} Hz (Ctrl-C stops)", flush=True)
            summary = run_loop(robot, policy, loop_config, stop)
    except RobotError as err:
        error = str(err)
        if stop.is_set() and not received:
            error = f"the robot was not started within --max-seconds {args.max_seconds:g} ({error})"
        summary["faults"] = [*summary["faults"], {"fault": f"start: {error}", "count": 1}]
    finally:
        _restore(previous)
        timer.cancel()
    if received:
        summary["ended"] = "signal"
    elif error is not None:
        summary["ended"] = "fault"
    elif summary["ended"] == "signal":  # stop was set, but by the timer
        summary["ended"] = "max_seconds"
    summary.update(policy=policy.name, url=args.url, wall_seconds=round(time.monotonic() - started, 3))
    if received:
        summary["signal"] = signal.Signals(received[0]).name
    if args.json is not None:
        atomic_write_text(args.json, json.dumps(summary, indent=2))
    if error is not None:
        print(f"pepper-mj: robot: {error}", file=sys.stderr)
    else:
        lat = summary["latency_ms"]
        p99 = "n/a" if lat["p99"] is None else f"{lat['p99']:.1f} ms"
        print(f"{summary['steps']} steps, {summary['interactions']} interactions, latency p99 {p99}, "
              f"{len(summary['faults'])} fault entries; ended: {summary['ended']}")
    _exit_now(128 + received[0] if received else EXIT_CODES[summary["ended"]])
    return 0  # not reached
