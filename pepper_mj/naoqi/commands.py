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


def _on_sigint(stop: threading.Event) -> Any:
    """Ctrl-C (and SIGTERM) set ``stop`` so the loop can bring the robot to a safe state."""
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    for sig in previous:
        signal.signal(sig, lambda *_: stop.set())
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
    previous = _on_sigint(stop)
    try:
        robot = QiRobot(args.url, config)
        with robot:
            started = time.monotonic()
            print(f"connected to {args.url}; running {policy.name} at {args.rate_hz:g} Hz (Ctrl-C stops)", flush=True)
            summary = run_loop(robot, policy, loop_config, stop)
            summary["policy"] = policy.name
            summary["url"] = args.url
            summary["wall_seconds"] = round(time.monotonic() - started, 3)
    except RobotError as err:
        print(f"pepper-mj: robot: {err}", file=sys.stderr)
        return 1
    finally:
        _restore(previous)
    if args.json is not None:
        atomic_write_text(args.json, json.dumps(summary, indent=2))
    lat = summary["latency_ms"]
    p99 = "n/a" if lat["p99"] is None else f"{lat['p99']:.1f} ms"
    print(f"{summary['steps']} steps, {summary['interactions']} interactions, latency p99 {p99}, "
          f"{len(summary['faults'])} fault entries")
    return 0
