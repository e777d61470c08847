"""The ``pepper-mj`` command.

User mistakes (an unknown policy, a bad number, a missing file) end with one
line on stderr and exit status 2; set ``PEPPER_MJ_DEBUG=1`` to see tracebacks.
Outputs are written only after the work succeeded, each file atomically.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import sys
from pathlib import Path

DESCRIPTION = """\
pepper_mj: a Pepper robot that looks for people who want to interact.

A Double DQN policy reads a 6-D state (face and body position in the camera
view, sound direction, sonar distance) and picks one of nine actions (wait,
turn body, turn head, look up/down, reset, interact), after Tseng & Lin,
"Active Perception Interaction System for the Pepper Robot Using Deep
Reinforcement Learning". Policies are named by SPEC: a checkpoint path or
builtin:NAME (builtin:scripted, builtin:random).
"""


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


MAX_SEED = 2**63 - 1  # what torch and numpy take as a seed
MAX_EPISODES = 10_000_000


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer seed, got {text!r}") from None
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"expected a seed in 0..2**63-1, got {text!r}")
    return value


def _episodes(text: str) -> int:
    value = _positive_int(text)
    if value > MAX_EPISODES:
        raise argparse.ArgumentTypeError(f"expected at most {MAX_EPISODES:,} episodes, got {text!r}")
    return value


SCENES_HELP = ("a scene file (docs/scene-files.md) or the name of a bundled one: lobby, harder, "
               "sensor-sweeps, close-range, paper")
FAMILY_HELP = "only this family of --scenes (repeat for more; default all)"


def _engine_arguments(parser: argparse.ArgumentParser, default: str) -> None:
    from pepper_mj.engines import ENGINES

    parser.add_argument("--engine", choices=ENGINES, default=default,
                        help=f"where the work runs: here (serial), a process pool (local) or Ray (ray); "
                        f"default {default} (docs/cluster.md)")
    parser.add_argument("--workers", type=_positive_int, default=os.cpu_count() or 1, metavar="N",
                        help="processes or Ray CPUs (default: this machine's cores)")
    parser.add_argument("--address", metavar="ADDR",
                        help="with --engine ray: join the cluster at HOST:PORT (default: start a local Ray)")


def _engine(args: argparse.Namespace):
    """The engine the flags ask for; checked (Ray installed, the cluster reachable) before any work."""
    from pepper_mj.engines import make_engine

    return make_engine(args.engine, args.workers, args.address)


def build_parser() -> argparse.ArgumentParser:
    from pepper_mj.worlds import WORLDS

    parser = argparse.ArgumentParser(
        prog="pepper-mj", description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    demo = sub.add_parser(
        "demo",
        help="the main job: evaluate the shipped policy in both worlds and write a report",
        description="Evaluate builtin:default and builtin:scripted in the panorama world over the paper's five "
        "scenarios, validate builtin:default in the MuJoCo world (with baselines and videos), and write "
        "DIR/report.md with Table V-style tables, the evaluation JSON, the training curves and a picture of "
        "one episode.",
    )
    demo.add_argument("--out", type=Path, default=Path("out/demo"), help="report folder (default: out/demo)")
    demo.add_argument("--episodes-per-scenario", type=_episodes, default=200, metavar="N", help="default 200")
    demo.add_argument("--seed", type=_seed, default=0, help="evaluation seed (default 0)")
    demo.add_argument("--no-progress", action="store_true", help="hide progress bars")
    demo.set_defaults(func=_demo)

    ev = sub.add_parser(
        "evaluate",
        help="run the paper's test protocol for one policy in one world",
        description="Run SPEC over the paper's five scenarios, N episodes each (Section IV.B.3), "
        "print a Table V-style table and optionally write the evaluation JSON.",
    )
    ev.add_argument("--policy", required=True, metavar="SPEC", help="checkpoint path or builtin:NAME")
    ev.add_argument("--world", choices=WORLDS, default="panorama", help="default panorama")
    ev.add_argument("--episodes-per-scenario", type=_episodes, default=200, metavar="N", help="default 200")
    ev.add_argument("--seed", type=_seed, default=0, help="evaluation seed (default 0)")
    ev.add_argument("--json", type=Path, metavar="FILE", help="write the evaluation JSON here")
    ev.add_argument("--scenes", type=Path, metavar="FILE",
                    help=SCENES_HELP + ": evaluate its families instead of the paper's five scenarios")
    ev.add_argument("--family", action="append", metavar="NAME", help=FAMILY_HELP)
    ev.add_argument("--sampler", choices=("project", "paper-literal"), default="project",
                    help="how the panorama draws the paper's scenarios: the project's figures (default), or the "
                    "paper's rules of Section III.C taken literally and independently (docs/paper-interpretation.md)")
    ev.add_argument("--literal-d", type=float, nargs=2, default=(0.0, 1.0), metavar=("LOW", "HIGH"),
                    help="the paper-literal sampler's range of the sonar state d (default 0 1)")
    ev.add_argument("--keep-waiting", action="store_true",
                    help="judge waiting as the robot does: a rightful WAIT (watching a far face, or nothing there) "
                    "never ends the episode, which succeeds if the robot is still rightly waiting when time runs "
                    "out. The paper ends the episode at that WAIT; a policy with memory can pass there and still "
                    "drift off a person it was watching")
    _engine_arguments(ev, "serial")
    ev.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    ev.set_defaults(func=_evaluate)

    va = sub.add_parser(
        "validate",
        help="sim-to-sim: the policy in the panorama and in MuJoCo, with baselines, as a report",
        description="Evaluate SPEC on the same scenes in the panorama and in the MuJoCo world, and the "
        "baselines (scripted, basic-awareness, random) in MuJoCo; write DIR/results.json, DIR/baselines.json "
        "(success and time to interaction of each), DIR/report.md, "
        "DIR/report.html and DIR/success.png.",
    )
    va.add_argument("--policy", required=True, metavar="SPEC", help="checkpoint path or builtin:NAME")
    va.add_argument("--out", type=Path, default=Path("out/validate"), help="report folder (default out/validate)")
    va.add_argument("--episodes-per-scenario", type=_episodes, default=100, metavar="N", help="default 100")
    va.add_argument("--seed", type=_seed, default=0, help="evaluation seed (default 0)")
    va.add_argument("--scenes", type=Path, metavar="FILE", help=SCENES_HELP + " instead of the paper's scenarios")
    va.add_argument("--family", action="append", metavar="NAME", help=FAMILY_HELP)
    _engine_arguments(va, "serial")
    va.add_argument("--no-progress", action="store_true", help="hide progress bars")
    va.set_defaults(func=_validate)

    tr = sub.add_parser(
        "train",
        help="train a Double DQN policy in the panorama world",
        description="Train a Double DQN (the paper's Algorithm 1) from a TOML config in training/configs. "
        "The run folder gets checkpoint.pt (resumable), policy.pt (for --policy), metrics.csv, curves.png "
        "and TensorBoard logs (tensorboard --logdir DIR).",
    )
    tr.add_argument("--config", type=Path, metavar="FILE", help="experiment TOML (one run)")
    tr.add_argument("--out", type=Path, metavar="DIR", help="run folder (default runs/NAME-seedN)")
    tr.add_argument("--seed", type=_seed, help="override the config's seed")
    tr.add_argument("--episodes", type=_positive_int, metavar="N", help="override the number of episodes")
    tr.add_argument("--resume", type=Path, metavar="DIR", help="continue the run in DIR from its checkpoint")
    tr.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    tr.add_argument("--no-tensorboard", action="store_true", help="skip TensorBoard event files")
    tr.set_defaults(func=_train)

    sw = sub.add_parser(
        "sweep",
        help="train every run of a config (a [grid]) for several seeds on a process pool, then evaluate each",
        description="Train each run of each FILE for each seed (one process per core), evaluate each final "
        "policy over the paper's protocol on seeds never trained on (10 000 + seed), and write DIR/RUN/"
        "evaluation.json and DIR/summary.json. Finished runs are skipped, so an interrupted sweep resumes.",
    )
    sw.add_argument("--config", type=Path, required=True, nargs="+", metavar="FILE",
                    help="experiment TOMLs (each may hold a [grid]); equal runs are trained once")
    sw.add_argument("--seeds", type=_seed, nargs="+", default=[0, 1, 2], metavar="S", help="default 0 1 2")
    _engine_arguments(sw, "local")
    sw.add_argument("--out", type=Path, metavar="DIR", help="sweep folder (default results/NAME)")
    sw.add_argument("--episodes-per-scenario", type=_episodes, default=200, metavar="N",
                    help="final evaluation episodes per scenario (default 200)")
    sw.set_defaults(func=_sweep)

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
        "--episodes scenes are judged.",
    )
    rs.add_argument("--listen", default="tcp://127.0.0.1:9559", metavar="URL", help="default tcp://127.0.0.1:9559")
    rs.add_argument("--scenes", type=Path, metavar="FILE", help=SCENES_HELP + " instead of the paper's scenarios")
    rs.add_argument("--family", action="append", metavar="NAME", help=FAMILY_HELP)
    rs.add_argument("--time-factor", type=float, default=1.0, metavar="X", help="robot seconds per second (default 1)")
    rs.add_argument("--seed", type=_seed, default=0, help="scene seed (default 0)")
    rs.add_argument("--episodes", type=int, default=0, metavar="N", help="stop after N judged scenes (default: never)")
    rs.add_argument("--json", type=Path, metavar="FILE", help="write the scene records and success per scene here")
    rs.set_defaults(func=_robot_serve)
    rr = robot_sub.add_parser(
        "run",
        help="the deployment loop: percepts -> policy -> commands at a fixed rate, with a watchdog",
        description="Connect to a Pepper (or a virtual one), quiet Autonomous Life and BasicAwareness, stand up, "
        "and act at --rate-hz; continue with the next stimulus after each INTERACT or RESET. For tcps:// the "
        "user and password come from PEPPER_USER (default nao) and PEPPER_PASSWORD, or a prompt. Ctrl-C stops "
        "the robot, turns the head to neutral and gives Autonomous Life back, within 2 s; every call to the robot "
        "has a deadline. Exit status: 0 after --max-seconds, 1 fault (start failed, robot unreachable), 3 a fall "
        "or a failed move, 128+N after signal N.",
    )
    rr.add_argument("--url", required=True, metavar="URL", help="tcp://HOST:9559 (NAOqi 2.5) or tcps://HOST:9503 (2.9)")
    rr.add_argument("--policy", default="builtin:default", metavar="SPEC", help="default builtin:default")
    rr.add_argument("--max-seconds", type=float, default=0.0, metavar="N",
                    help="end the run after N seconds, the start included (default: never)")
    rr.add_argument("--rate-hz", type=float, default=5.0, metavar="HZ", help="decisions per second (default 5)")
    rr.add_argument("--json", type=Path, metavar="FILE", help="write the run summary here")
    rr.add_argument("--greeting", metavar="TEXT", help="what INTERACT says (ALAnimatedSpeech text)")
    rr.add_argument("--force", action="store_true", help="move even with external collision protection off")
    rr.set_defaults(func=_robot_run)
    return parser


def _robot_serve(args: argparse.Namespace) -> int:
    from pepper_mj.naoqi.commands import serve_command

    return serve_command(args)


def _robot_run(args: argparse.Namespace) -> int:
    from pepper_mj.naoqi.commands import run_command

    return run_command(args)


def _evaluate(args: argparse.Namespace) -> int:
    from pepper_mj.evaluation import evaluate
    from pepper_mj.files import atomic_write_text, check_output
    from pepper_mj.policy import load
    from pepper_mj.rendering import check_mujoco
    from pepper_mj.report import table_v
    from pepper_mj.worlds import make_world

    check_output(args.json, "--json")
    if args.world == "mujoco":
        check_mujoco(render=False)
    cases = None
    if args.scenes is not None:
        from pepper_mj.evaluation import family_cases
        from pepper_mj.scene_files import load_scene_file

        cases = family_cases(load_scene_file(args.scenes, args.family))
    elif args.family:
        raise ValueError("--family picks families of a scene file: give --scenes too")
    policy = load(args.policy)
    world_config: dict[str, object] = {}
    if args.sampler == "paper-literal":
        if args.world != "panorama" or cases is not None or args.engine != "serial":
            raise ValueError("--sampler paper-literal draws the paper's scenarios in the panorama: use it with "
                             "--world panorama, without --scenes, on the serial engine")
        low, high = args.literal_d
        if not 0.0 <= low <= high <= 1.0:
            raise ValueError(f"--literal-d needs 0 <= LOW <= HIGH <= 1, got {low:g} {high:g}")
        world_config.update(literal_probability=1.0, literal_d=(low, high))
    if args.keep_waiting:
        world_config.update(keep_waiting_probability=1.0)
    factory = functools.partial(make_world, args.world)
    if world_config:
        factory = functools.partial(make_world, args.world, config=_world_config(args.world, world_config))
    with _engine(args) as engine:
        result = evaluate(
            policy,
            factory,
            args.world,
            episodes_per_scenario=args.episodes_per_scenario,
            seed=args.seed,
            progress=not args.no_progress,
            cases=cases,
            engine=engine,
        )
    print(table_v(result))
    if args.json is not None:
        atomic_write_text(args.json, json.dumps(result.to_json(), indent=2) + "\n")
        print(f"wrote {args.json}")
    return 0


def _world_config(world: str, values: dict[str, object]) -> object:
    """The config of ``world`` (the panorama's or the MuJoCo world's) with ``values`` set."""
    if world == "panorama":
        from pepper_mj.worlds.panorama import PanoramaConfig

        return PanoramaConfig(**values)
    from pepper_mj.worlds.mujoco import MujocoConfig

    return MujocoConfig(**values)


def _validate(args: argparse.Namespace) -> int:
    from pepper_mj.files import check_output, check_unlocked
    from pepper_mj.policy import load
    from pepper_mj.rendering import check_mujoco
    from pepper_mj.validate import validate

    check_output(args.out, "--out", folder=True)
    check_unlocked(args.out)
    check_mujoco(render=True)  # the report's videos: fail now, not after every evaluation has run
    load(args.policy)  # a bad SPEC fails here, before any work
    if args.scenes is not None:
        from pepper_mj.scene_files import load_scene_file

        load_scene_file(args.scenes, args.family)
    elif args.family:
        raise ValueError("--family picks families of a scene file: give --scenes too")
    with _engine(args) as engine:
        results = validate(args.policy, args.out, args.episodes_per_scenario, args.seed, args.scenes,
                           progress=not args.no_progress, families=args.family, engine=engine)
    print(f"panorama {100 * results['panorama']['total']['success_rate']:.1f} %, "
          f"MuJoCo {100 * results['mujoco']['total']['success_rate']:.1f} %; wrote {args.out / 'report.md'}")
    return 0


def _trainer_modules() -> None:
    """The trainer needs the ``train`` extra (numba, tensorboard); a robot install has neither."""
    try:
        import numba  # noqa: F401
        import pepper_mj_training  # noqa: F401
    except ModuleNotFoundError as err:
        raise ValueError(f"training needs the train extra ({err.name} is missing): "
                         "pip install -c constraints.txt 'pepper_mj[train]'") from None


def _train(args: argparse.Namespace) -> int:
    _trainer_modules()
    from pepper_mj_training.config import load_experiment
    from pepper_mj_training.trainer import Trainer

    from pepper_mj.files import check_output, check_unlocked

    check_output(args.out, "--out", folder=True)

    if args.resume is not None:
        if args.config is not None or args.seed is not None:
            raise ValueError("--resume continues a run as it was configured; drop --config and --seed")
        check_unlocked(args.resume)
        trainer = Trainer.resume(args.resume, episodes=args.episodes)
    else:
        if args.config is None:
            raise ValueError("give --config FILE (or --resume DIR)")
        runs = load_experiment(args.config)
        if len(runs) != 1:
            raise ValueError(f"{args.config} describes {len(runs)} runs ([grid]); use pepper-mj sweep")
        cfg = runs[0]
        overrides = {k: v for k, v in (("seed", args.seed), ("episodes", args.episodes)) if v is not None}
        if overrides:
            from dataclasses import replace

            cfg = replace(cfg, **overrides)
        out = args.out or Path("runs") / f"{cfg.name}-seed{cfg.seed}"
        check_unlocked(out)
        if (out / "checkpoint.pt").exists():
            raise ValueError(f"{out} already holds a run; use --resume {out} or another --out")
        trainer = Trainer(cfg, out)
    policy = trainer.run(progress=not args.no_progress, tensorboard=not args.no_tensorboard)
    print(f"wrote {policy} (use: pepper-mj evaluate --policy {policy})")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    _trainer_modules()
    from pepper_mj_training.config import load_experiment
    from pepper_mj_training.sweep import run_sweep

    from pepper_mj.files import check_output

    check_output(args.out, "--out", folder=True)
    for config in args.config:  # a bad config fails here, before any engine starts
        load_experiment(config)
    with _engine(args) as engine:
        run_sweep(args.config, args.seeds, engine, args.out, args.episodes_per_scenario)
    return 0


def _demo(args: argparse.Namespace) -> int:
    from pepper_mj.demo import run_demo
    from pepper_mj.files import check_output
    from pepper_mj.rendering import check_mujoco

    check_output(args.out, "--out", folder=True)
    check_mujoco(render=True)
    run_demo(args.out, episodes_per_scenario=args.episodes_per_scenario, seed=args.seed, progress=not args.no_progress)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("pepper-mj: interrupted", file=sys.stderr)
        return 130
    except (ValueError, OSError) as exc:
        if os.environ.get("PEPPER_MJ_DEBUG"):
            raise
        print(f"pepper-mj: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
