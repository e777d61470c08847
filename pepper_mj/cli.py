"""The ``pepper-mj`` command.

User mistakes (an unknown policy, a bad number, a missing file) end with one
line on stderr and exit status 2; set ``PEPPER_MJ_DEBUG=1`` to see tracebacks.
Outputs are written only after the work succeeded, each file atomically.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

from pepper_mj.arguments import (
    cases,
    engine,
    engine_arguments,
    episodes,
    positive_int,
    scene_arguments,
    seed,
    world,
    world_arguments,
)
from pepper_mj.checks import shown
from pepper_mj.demo import run_demo
from pepper_mj.engines import Ended
from pepper_mj.evaluation import evaluate
from pepper_mj.files import atomic_write_text, check_output, check_unlocked
from pepper_mj.hall.commands import add_hall_command
from pepper_mj.hall.traffic_command import add_traffic_command
from pepper_mj.hearing_report import add_hearing_command
from pepper_mj.interrupts import Interrupts
from pepper_mj.naoqi.commands import ROBOT_COMMANDS, add_robot_commands
from pepper_mj.policy import load
from pepper_mj.rendering import check_mujoco
from pepper_mj.report import table_v
from pepper_mj.validate import validate
from pepper_mj.worlds import WORLDS

DESCRIPTION = """\
pepper_mj: a Pepper robot that looks for people who want to interact.

A Double DQN policy reads a 6-D state (face and body position in the camera
view, sound direction, sonar distance) and picks one of nine actions (wait,
turn body, turn head, look up/down, reset, interact), after Tseng & Lin,
"Active Perception Interaction System for the Pepper Robot Using Deep
Reinforcement Learning". Policies are named by SPEC: a checkpoint path or
builtin:NAME (builtin:default, builtin:scripted, builtin:basic-awareness,
builtin:random).
"""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pepper-mj", description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_demo(sub)
    _add_evaluate(sub)
    _add_validate(sub)
    _add_train(sub)
    _add_sweep(sub)
    add_hall_command(sub)
    add_traffic_command(sub)
    add_hearing_command(sub)
    add_robot_commands(sub)
    return parser


def _add_demo(sub: Any) -> None:
    """``pepper-mj demo``: the main job."""
    demo = sub.add_parser(
        "demo",
        help="the main job: evaluate the shipped policy in both worlds and write a report",
        description="Evaluate builtin:default and builtin:scripted in the panorama world over the paper's five "
        "scenarios, validate builtin:default in the MuJoCo world (with baselines and videos), and write "
        "DIR/report.md with Table V-style tables, the evaluation JSON, the training curves and a picture of "
        "one episode.",
    )
    demo.add_argument("--out", type=Path, default=Path("out/demo"), help="report folder (default: out/demo)")
    demo.add_argument("--episodes-per-scenario", type=episodes, default=200, metavar="N", help="default 200")
    demo.add_argument("--seed", type=seed, default=0, help="evaluation seed (default 0)")
    demo.add_argument("--no-progress", action="store_true", help="hide progress bars")
    demo.set_defaults(func=_demo)


def _add_evaluate(sub: Any) -> None:
    """``pepper-mj evaluate``: the paper's test protocol."""
    ev = sub.add_parser(
        "evaluate",
        help="run the paper's test protocol for one policy in one world",
        description="Run SPEC over the paper's five scenarios (or a scene file's families), N episodes each "
        "(Section IV.B.3), print a Table V-style table and optionally write the evaluation JSON, whose header "
        "records the world, its options and its config.",
    )
    ev.add_argument("--policy", required=True, metavar="SPEC", help="checkpoint path or builtin:NAME")
    ev.add_argument("--world", choices=WORLDS, default="panorama", help="default panorama")
    ev.add_argument("--episodes-per-scenario", type=episodes, default=200, metavar="N", help="default 200")
    ev.add_argument("--seed", type=seed, default=0, help="evaluation seed (default 0)")
    ev.add_argument("--json", type=Path, metavar="FILE", help="write the evaluation JSON here")
    scene_arguments(ev)
    world_arguments(ev)
    engine_arguments(ev, "serial")
    ev.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    ev.set_defaults(func=_evaluate)


def _add_validate(sub: Any) -> None:
    """``pepper-mj validate``: sim-to-sim, as a report."""
    va = sub.add_parser(
        "validate",
        help="sim-to-sim: the policy in the panorama and in MuJoCo, with baselines, as a report",
        description="Evaluate SPEC on the same scenes in the panorama and in the MuJoCo world, and the "
        "baselines (scripted, basic-awareness, random) in MuJoCo; write DIR/results.json, DIR/baselines.json "
        "(success and time to interaction of each), DIR/report.md, DIR/report.html (with the videos) and "
        "DIR/success.png. Takes evaluate's options; the paper-literal sampler is the panorama's alone, so it "
        "cannot be compared here.",
    )
    va.add_argument("--policy", required=True, metavar="SPEC", help="checkpoint path or builtin:NAME")
    va.add_argument("--out", type=Path, default=Path("out/validate"), help="report folder (default out/validate)")
    va.add_argument("--episodes-per-scenario", type=episodes, default=100, metavar="N", help="default 100")
    va.add_argument("--seed", type=seed, default=0, help="evaluation seed (default 0)")
    scene_arguments(va)
    world_arguments(va)
    engine_arguments(va, "serial")
    va.add_argument("--no-progress", action="store_true", help="hide progress bars")
    va.set_defaults(func=_validate)


def _add_train(sub: Any) -> None:
    """``pepper-mj train``: one run (the train extra)."""
    tr = sub.add_parser(
        "train",
        help="train a Double DQN policy in the panorama world",
        description="Train a Double DQN (the paper's Algorithm 1) from an experiment TOML (training/configs, "
        "docs/training.md). The run folder gets checkpoint.pt (resumable), policy.pt (for --policy), "
        "metrics.csv, curves.png and TensorBoard logs (tensorboard --logdir DIR). --convert FILE prints an "
        "experiment file of the old flat form in tables. --init SPEC --hall FILE fine-tunes a trained policy "
        "to one hall (the recipe training/configs/site.toml unless --config says otherwise).",
    )
    tr.add_argument("--config", type=Path, metavar="FILE", help="experiment TOML (one run)")
    tr.add_argument("--init", metavar="SPEC", help="start from this policy's weights (override [algorithm] init)")
    tr.add_argument("--hall", metavar="FILE", help="fine-tune to this hall (override [site] hall; a hall file or "
                    "one of corridor, museum, shop)")
    tr.add_argument("--out", type=Path, metavar="DIR", help="run folder (default runs/NAME-seedN)")
    tr.add_argument("--seed", type=seed, help="override [algorithm] seed")
    tr.add_argument("--episodes", type=positive_int, metavar="N", help="override [algorithm] episodes")
    tr.add_argument("--resume", type=Path, metavar="DIR", help="continue the run in DIR from its checkpoint")
    tr.add_argument("--convert", type=Path, metavar="FILE", help="print FILE (the old flat form) in tables, and exit")
    tr.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    tr.add_argument("--no-tensorboard", action="store_true", help="skip TensorBoard event files")
    tr.set_defaults(func=_train)


def _add_sweep(sub: Any) -> None:
    """``pepper-mj sweep``: every run of configs for several seeds."""
    sw = sub.add_parser(
        "sweep",
        help="train every run of a config (a [grid]) for several seeds on a process pool, then evaluate each",
        description="Train each run of each FILE for each seed (one process per core), evaluate each final "
        "policy over the paper's protocol on seeds never trained on (10 000 + seed), and write DIR/RUN/"
        "evaluation.json and DIR/summary.json. Finished runs are skipped, so an interrupted sweep resumes.",
    )
    sw.add_argument("--config", type=Path, required=True, nargs="+", metavar="FILE",
                    help="experiment TOMLs (each may hold a [grid]); equal runs are trained once")
    sw.add_argument("--seeds", type=seed, nargs="+", default=[0, 1, 2], metavar="S", help="default 0 1 2")
    engine_arguments(sw, "local")
    sw.add_argument("--out", type=Path, metavar="DIR", help="sweep folder (default results/NAME)")
    sw.add_argument("--episodes-per-scenario", type=episodes, default=200, metavar="N",
                    help="final evaluation episodes per scenario (default 200)")
    sw.set_defaults(func=_sweep)


def _evaluate(args: argparse.Namespace) -> int:
    check_output(args.json, "--json")
    if args.world == "mujoco":
        check_mujoco(render=False)
    spec = world(args, args.world)
    rows = cases(args)
    policy = load(args.policy)
    with engine(args) as pool:
        result = evaluate(policy, spec, args.episodes_per_scenario, args.seed, progress=not args.no_progress,
                          cases=rows, engine=pool)
    print(table_v(result))
    if args.json is not None:
        atomic_write_text(args.json, json.dumps(result.to_json(), indent=2) + "\n")
        print(f"wrote {shown(args.json)}")
    return 0


def _validate(args: argparse.Namespace) -> int:
    check_output(args.out, "--out", folder=True)
    check_unlocked(args.out)
    check_mujoco(render=True)  # the report's videos: fail now, not after every evaluation has run
    mujoco_world = world(args, "mujoco")  # options the MuJoCo world cannot take fail now
    rows = cases(args)
    policy = load(args.policy)
    with engine(args) as pool:
        results = validate(policy, args.out, args.episodes_per_scenario, args.seed, rows, mujoco_world,
                           progress=not args.no_progress, engine=pool)
    print(f"panorama {100 * results['panorama']['total']['success_rate']:.1f} %, "
          f"MuJoCo {100 * results['mujoco']['total']['success_rate']:.1f} %; wrote {shown(args.out / 'report.md')}")
    return 0


def _training_commands():
    """The trainer needs the ``train`` extra (numba, tensorboard); a robot install has neither."""
    try:
        from pepper_mj_training import commands
    except ModuleNotFoundError as err:
        raise ValueError(f"training needs the train extra ({err.name} is missing): "
                         "pip install -c constraints.txt 'pepper_mj[train]'") from None
    return commands


def _train(args: argparse.Namespace) -> int:
    return _training_commands().train_command(args)


def _sweep(args: argparse.Namespace) -> int:
    commands = _training_commands()
    check_output(args.out, "--out", folder=True)
    commands.check_sweep(args)  # a bad config fails here, before any engine starts
    with engine(args) as pool:
        return commands.sweep_command(args, pool)


def _demo(args: argparse.Namespace) -> int:
    check_output(args.out, "--out", folder=True)
    check_unlocked(args.out)
    check_mujoco(render=True)
    run_demo(args.out, episodes_per_scenario=args.episodes_per_scenario, seed=args.seed, progress=not args.no_progress)
    return 0


def main(argv: list[str] | None = None, held: Interrupts | None = None) -> int:
    """Run the command; ``held``: the ending signals the entry point held while the program loaded,
    which a robot command adopts and every other command releases (a signal received meanwhile acts
    now)."""
    if sys.stderr is None:  # started with standard error closed (2>&-): errors and progress go nowhere
        sys.stderr = open(os.devnull, "w")  # kept open for the life of the process
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if held is not None:
            if args.func in ROBOT_COMMANDS:
                args.interrupts = held
            else:
                held.release()
        return args.func(args)
    except KeyboardInterrupt:
        print("pepper-mj: interrupted", file=sys.stderr)
        return 130
    except Ended as ended:  # its workers are stopped already; nothing half-written is left
        print(f"pepper-mj: {ended}", file=sys.stderr)
        return 128 + ended.signum
    except (ValueError, OSError) as exc:
        if os.environ.get("PEPPER_MJ_DEBUG"):
            raise
        print(f"pepper-mj: error: {shown(exc)}", file=sys.stderr)
        return 2
    finally:  # a robot command that returns (a mistake refused before it ran) leaves no handler behind
        adopted = getattr(args, "interrupts", None)
        if adopted is not None:
            adopted.restore()

