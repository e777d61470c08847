"""``pepper-mj robot serve`` and ``pepper-mj robot run``."""

from __future__ import annotations

import argparse
import json
import os
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from pepper_mj.arguments import (
    cases,
    episodes,
    hearing_arguments,
    hearing_world,
    rate,
    scene_arguments,
    seconds,
    seed,
)
from pepper_mj.checks import SettingError, shown
from pepper_mj.files import atomic_write_text, check_output
from pepper_mj.hall.figures import combined
from pepper_mj.hall.halls import load_hall
from pepper_mj.interrupts import Interrupts
from pepper_mj.naoqi.qi_robot import QiRobot, QiRobotConfig
from pepper_mj.naoqi.qi_session import close_session, quiet_qi_logs
from pepper_mj.policy import load
from pepper_mj.rendering import check_mujoco
from pepper_mj.scenes.cases import paper_cases
from pepper_mj.service.loop import LoopConfig, run_loop
from pepper_mj.service.robot import Interrupted, RobotError

EXIT_CODES = {"max_seconds": 0, "fault": 1, "fall": 3, "taken_over": 4}
"""``robot run``'s exit code by how it ended; after a signal it is 128 + the signal's number, as a shell's."""


def add_robot_commands(sub: Any) -> None:
    """``pepper-mj robot serve`` and ``pepper-mj robot run``, on the command's subparsers."""
    ro = sub.add_parser(
        "robot",
        help="deployment: run a policy on a Pepper over NAOqi, or serve a MuJoCo-backed virtual Pepper",
        description="Drive a real Pepper (NAOqi 2.5 over tcp://HOST:9559, 2.9 over tcps://HOST:9503) with a "
        "policy, or host a virtual Pepper that speaks the same qi protocol. See docs/deployment.md.",
    )
    robot_sub = ro.add_subparsers(dest="robot_command", required=True, metavar="ACTION")
    rs = robot_sub.add_parser(
        "serve",
        help="host a virtual Pepper (NAOqi services backed by the MuJoCo world)",
        description="Serve ALMotion, ALMemory, the perception extractors, speech, posture, Autonomous Life and "
        "BasicAwareness on a qi standalone session, backed by the MuJoCo scene stepping in real time (or "
        "--time-factor times faster). Stages the paper's five scenarios in turn (or the families of --scenes), "
        "a new one after each INTERACT or RESET, and reports each scene's outcome. Runs until Ctrl-C or "
        "--episodes scenes are judged. Exit status: 0 once --episodes are judged, 128+N after signal N "
        "(the --json summary written first, as robot run does).",
    )
    rs.add_argument("--listen", default="tcp://127.0.0.1:9559", metavar="URL", help="default tcp://127.0.0.1:9559")
    scene_arguments(rs)
    rs.add_argument("--hall", metavar="FILE", help="stand in a hall (a hall file or shop, corridor, museum) for the "
                    "whole run, people coming and going, instead of staging scenes (docs/hall-files.md); --json "
                    "then writes every visitor's record, every greeting and the owner's figures")
    hearing_arguments(rs)
    rs.add_argument("--time-factor", type=rate, default=1.0, metavar="X", help="robot seconds per second (default 1)")
    rs.add_argument("--seed", type=seed, default=0, help="scene seed (default 0)")
    rs.add_argument("--episodes", type=episodes, metavar="N", help="stop after N judged scenes (default: never)")
    rs.add_argument("--json", type=Path, metavar="FILE", help="write the scene records and success per scene here")
    rs.add_argument("--inject", action="append", metavar="SPEC",
                    help="faults to rehearse: CALL=KIND[@START][+FOR], comma-separated or repeated; KIND "
                    "fail[:MESSAGE], hang, short or nan; START and FOR in seconds (e.g. "
                    "wakeUp=fail,getListData=hang@10s+5s; docs/deployment.md)")
    rs.set_defaults(func=serve_command)
    rr = robot_sub.add_parser(
        "run",
        help="the deployment loop: percepts -> policy -> commands at a fixed rate, with a watchdog",
        description="Connect to a Pepper (or a virtual one), quiet Autonomous Life and BasicAwareness, stand up, "
        "and act at --rate-hz; continue with the next stimulus after each INTERACT or RESET. For tcps:// the "
        "user and password come from PEPPER_USER (default nao) and PEPPER_PASSWORD, or a prompt. Ctrl-C stops "
        "the robot, turns the head to neutral and gives Autonomous Life back, within 2 s; every call to the robot "
        "has a deadline. One run holds a robot at a time: a second is refused, unless it passes --take-over. "
        "Exit status: 0 after --max-seconds, 1 fault (start failed, robot unreachable, held by another run), "
        "3 a fall or a failed move, 4 taken over by another run, 128+N after signal N.",
    )
    rr.add_argument("--url", required=True, metavar="URL", help="tcp://HOST:9559 (NAOqi 2.5) or tcps://HOST:9503 (2.9)")
    rr.add_argument("--policy", default="builtin:default", metavar="SPEC", help="default builtin:default")
    rr.add_argument("--max-seconds", type=seconds, metavar="N",
                    help="end the run after N seconds, the start included (default: never)")
    rr.add_argument("--rate-hz", type=rate, default=5.0, metavar="HZ", help="decisions per second (default 5)")
    rr.add_argument("--json", type=Path, metavar="FILE", help="write the run summary here")
    rr.add_argument("--greeting", metavar="TEXT", help="what INTERACT says (ALAnimatedSpeech text)")
    rr.add_argument("--force", action="store_true", help="move even with external collision protection off")
    rr.add_argument("--take-over", action="store_true",
                    help="take the robot from another pepper-mj run that holds it: that run ends touching nothing, "
                         "and this one gives back the state the first run found")
    rr.set_defaults(func=run_command)


def serve_command(args: argparse.Namespace) -> int:
    interrupts = adopted(args)
    stop = interrupts.event
    check_mujoco(render=False)
    check_output(args.json, "--json")
    from pepper_mj.naoqi.virtual import VirtualPepper, serve
    from pepper_mj.naoqi.virtual.faults import parse_faults, schedule

    config = _virtual_config(args)
    quiet_qi_logs()
    robot = VirtualPepper(cases(args) or paper_cases(), config)
    faults = [fault for spec in args.inject or () for fault in parse_faults(spec, robot)]
    session = serve(robot, args.listen)
    robot.start()
    timers = schedule(faults, robot)
    _say(f"virtual Pepper listening on {', '.join(session.endpoints())} (time factor {config.time_factor:g})")
    try:
        seen = 0
        while not stop.is_set() and not robot.finished:
            seen = _report_scenes(robot, seen)
            stop.wait(0.2)
        _report_scenes(robot, seen)
    finally:  # the ending signals stay caught until the summary is written: a second one must not lose it
        for timer in timers:
            timer.cancel()
        robot.stop()
        close_session(session)
    summary = _served(robot, config, args.seed)
    if args.json is not None:
        atomic_write_text(args.json, json.dumps(summary, indent=2))
    _tell_served(summary, config)
    _exit_now(128 + interrupts.received[0] if interrupts.received else 0)


def _virtual_config(args: argparse.Namespace) -> Any:
    """The virtual Pepper the flags ask for: scenes in turn, or a hall for the whole run."""
    from pepper_mj.naoqi.virtual import VirtualConfig

    hall, base = None, None
    if args.hall is not None:
        if args.scenes is not None or args.episodes is not None:
            raise ValueError("--hall stands the robot in a hall for the whole run: it takes no --scenes or --episodes")
        from pepper_mj.hall.world import hall_world  # JuPedSim (the hall extra)

        hall = load_hall(args.hall)
        base = hall_world(hall).config
    return VirtualConfig(seed=args.seed, time_factor=args.time_factor, episodes=args.episodes or 0,
                         world=hearing_world(args, base), hall=hall)


def _report_scenes(robot: Any, seen: int) -> int:
    """Print the scenes judged since the first ``seen``; returns how many are judged now."""
    records = robot.memory["PepperMJ/Episodes"]
    for rec in records[seen:]:
        verdict = "ok" if rec["success"] else "FAILED"
        _say(f"scene {rec['scene']}: {rec['outcome']} (expected {rec['expected']}) {verdict}")
    return len(records)


def _served(robot: Any, config: Any, seed: int) -> dict[str, Any]:
    """What the server writes to --json: every judged scene, or a hall's records and figures."""
    from pepper_mj.naoqi.virtual import episode_summary

    records = list(robot.memory["PepperMJ/Episodes"])
    if config.hall is None:
        return {"episodes": records, "scenes": episode_summary(records), "said": list(robot.memory["PepperMJ/Said"])}
    day = robot.stager.hall_records()
    return {"hall": config.hall.name, "seed": seed, "world_spec": config.world.to_json(),
            "summary": combined([{"hour": 0, **day}]), **day}


def _tell_served(summary: dict[str, Any], config: Any) -> None:
    if config.hall is not None:
        _say(f"hall {config.hall.name}: {summary['summary']['wanted']} wanted the robot, "
             f"{summary['summary']['greetings']} greetings")
    for scene, row in summary.get("scenes", {}).items():
        _say(f"scene {scene}: {row['successes']}/{row['episodes']} successful")


def _say(*values: object, file: Any = None, flush: bool = True) -> None:
    """Print, as long as someone reads: a terminal that closed (EIO) or a pipe nobody reads (EPIPE) must not
    end a run that still has the robot to give back and its summary to write."""
    try:
        print(*values, file=file or sys.stdout, flush=flush)
    except OSError:
        pass


def _exit_now(code: int) -> None:
    """End the server process without the interpreter's teardown. With qi 3.1.5, closing a
    session while a peer is still connected leaves libqi threads that abort the teardown
    ("terminate called without an active exception") about two runs in three; everything is
    written and closed by now."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def adopted(args: argparse.Namespace) -> Interrupts:
    """The ending signals, caught from now on (and those the command held while it loaded); kept on
    ``args`` so that the entry point puts the handlers back should the command return or raise."""
    args.interrupts = (getattr(args, "interrupts", None) or Interrupts()).install()
    return args.interrupts


def run_command(args: argparse.Namespace) -> int:
    """Run the loop on the robot at ``--url``; ends the process with a code saying how the run ended
    (:data:`EXIT_CODES`), after the robot was given back and the summary written. A signal at any
    moment (SIGINT, SIGTERM, a closing terminal's SIGHUP) ends the run the same way."""
    started = time.monotonic()
    interrupts = adopted(args)
    stop, received = interrupts.event, interrupts.received
    check_output(args.json, "--json")  # before anything connects: the summary must have a place to go
    loop_config = LoopConfig(rate_hz=args.rate_hz, max_seconds=args.max_seconds or 0.0)
    config = QiRobotConfig(force=args.force, take_over=args.take_over)
    if args.greeting is not None:
        try:
            config = replace(config, greeting=args.greeting)
        except SettingError as err:  # the flag the user typed, not the config's field
            raise ValueError(f"--greeting: {err.reason}") from None
    quiet_qi_logs()
    # --max-seconds bounds the whole command, the start and any call in flight included
    timer = threading.Timer(max((args.max_seconds or 0.0) - (time.monotonic() - started), 0.0), stop.set)
    summary: dict[str, Any] = {"steps": 0, "interactions": 0, "faults": []}
    error, robot, policy = None, None, None
    try:
        if args.max_seconds:
            timer.start()
        if not stop.is_set():  # a signal while the program loaded: no network to load for nothing
            policy = load(args.policy)  # a bad SPEC fails here, before anything connects
        if stop.is_set():
            raise Interrupted("before the robot was reached")
        robot = QiRobot(args.url, config, interrupt=stop)  # asks for the password of tcps://
        with robot:
            _say(f"connected to {args.url}; running {policy.spec} at {args.rate_hz:g} Hz (Ctrl-C stops)")
            summary = run_loop(robot, policy, loop_config, stop)
    except RobotError as err:
        error = str(err)
        if stop.is_set() and not received:
            error = f"the robot was not started within --max-seconds {args.max_seconds:g} ({error})"
        summary["faults"] = [*summary["faults"], {"fault": f"start: {error}", "count": 1}]
    finally:  # the ending signals stay caught until the process ends: a second one must not lose the summary
        timer.cancel()
    given_back = [] if robot is None else robot.give_back_faults
    _end_summary(summary, args, interrupts, error, given_back, policy, started)
    code = 128 + received[0] if received else EXIT_CODES[summary["ended"]]
    _exit_now(code or (EXIT_CODES["fault"] if given_back else 0))
    return 0  # not reached


def _end_summary(summary: dict[str, Any], args: argparse.Namespace, interrupts: Interrupts, error: str | None,
                 given_back: list[str], policy: Any, started: float) -> None:
    """How the run ended and what could not be given back, into the summary, --json and the terminal."""
    if interrupts.received:
        summary["ended"] = "signal"
    elif error is not None:
        summary["ended"] = "fault"
    elif summary["ended"] == "signal":  # stop was set, but by the timer
        summary["ended"] = "max_seconds"
    summary["faults"] = [*summary["faults"], *({"fault": f"give back: {f}", "count": 1} for f in given_back)]
    summary.update(gave_back=not given_back, policy=args.policy if policy is None else policy.spec, url=args.url,
                   wall_seconds=round(time.monotonic() - started, 3))
    if interrupts.received:
        summary["signal"] = interrupts.signal_name
    if args.json is not None:
        atomic_write_text(args.json, json.dumps(summary, indent=2))
    if error is not None:
        _say(f"pepper-mj: robot: {shown(error)}", file=sys.stderr)
    else:
        lat = summary["latency_ms"]
        p99 = "n/a" if lat["p99"] is None else f"{lat['p99']:.1f} ms"
        _say(f"{summary['steps']} steps, {summary['interactions']} interactions, latency p99 {p99}, "
             f"{len(summary['faults'])} fault entries; ended: {summary['ended']}")
    if given_back:
        _say(f"pepper-mj: robot: could not give the robot back: {shown('; '.join(given_back))}", file=sys.stderr)


ROBOT_COMMANDS = (serve_command, run_command)
"""The commands that adopt the ending signals held while the program loaded."""
