"""``pepper-mj train`` and ``pepper-mj sweep``: the CLI's side of the trainer (the ``train`` extra)."""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

from pepper_mj_training.config import load_experiment, run_name
from pepper_mj_training.old_forms import convert_file
from pepper_mj_training.sweep import run_sweep
from pepper_mj_training.trainer import Trainer

from pepper_mj.checks import shown
from pepper_mj.engines import Engine
from pepper_mj.files import check_output, check_unlocked
from pepper_mj.policy import checkpoint_file

SITE_RECIPE = Path(__file__).resolve().parent / "configs" / "site.toml"
"""The fine-tuning recipe ``--init``/``--hall`` train with unless ``--config`` names another."""


def train_command(args: argparse.Namespace) -> int:
    if args.convert is not None:
        if args.config is not None or args.resume is not None:
            raise ValueError("--convert prints a converted file and exits: give it alone")
        print(convert_file(args.convert), end="")
        return 0
    check_output(args.out, "--out", folder=True)
    if args.resume is not None:
        given = [flag for flag, value in (("--config", args.config), ("--seed", args.seed), ("--init", args.init),
                                          ("--hall", args.hall)) if value is not None]
        if given:
            raise ValueError(f"--resume continues a run as it was configured; drop {' and '.join(given)}")
        check_unlocked(args.resume)
        trainer = Trainer.resume(args.resume, episodes=args.episodes)
    else:
        site = args.init is not None or args.hall is not None
        config = args.config or (SITE_RECIPE if site else None)
        if config is None:
            raise ValueError("give --config FILE (or --resume DIR, or --init SPEC --hall FILE)")
        runs = load_experiment(config)
        if len(runs) != 1:
            raise ValueError(f"{config} describes {len(runs)} runs ([grid]); use pepper-mj sweep")
        experiment = runs[0]
        if args.hall is not None:  # the trainer reads it, before anything runs
            experiment = replace(experiment, name=run_name(f"{experiment.name}-{Path(args.hall).stem}", "name"))
        given = {"algorithm.seed": args.seed, "algorithm.episodes": args.episodes, "init.policy": args.init,
                 "site.hall": args.hall}
        overrides = {path: value for path, value in given.items() if value is not None}
        if overrides:
            experiment = experiment.with_settings(**overrides)
        if experiment.init.policy:
            checkpoint_file(experiment.init.policy)  # an unknown policy is one line too
        out = args.out or Path("runs") / f"{experiment.name}-seed{experiment.algorithm.seed}"
        check_unlocked(out)
        if (out / "checkpoint.pt").exists():
            raise ValueError(f"{out} already holds a run; use --resume {out} or another --out")
        trainer = Trainer(experiment, out)
    policy = trainer.run(progress=not args.no_progress, tensorboard=not args.no_tensorboard)
    print(f"wrote {shown(policy)} (use: pepper-mj evaluate --policy {shown(policy)})")
    return 0


def check_sweep(args: argparse.Namespace) -> None:
    """Every config of the sweep reads, before any engine starts."""
    for config in args.config:
        load_experiment(config)


def sweep_command(args: argparse.Namespace, engine: Engine) -> int:
    run_sweep(args.config, args.seeds, engine, args.out, args.episodes_per_scenario)
    return 0
