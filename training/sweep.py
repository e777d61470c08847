"""Sweeps: every run of a config for several seeds on an engine (a local process pool by default,
or Ray), each evaluated.

Each task trains one (run, seed) with one compute thread, then evaluates the
final greedy policy over the paper's protocol (5 x N episodes) with evaluation
seed ``EVAL_SEED_BASE + seed``: scenes the training stream never drew. A run
whose ``evaluation.json`` exists is not repeated, so an interrupted sweep
resumes where it stopped; a run that had begun resumes from its last
checkpoint (bit-identically), which is also what a Ray retry of a task whose
worker died does. Every file of a run is written atomically. Sweeps go to
``results/NAME`` by default; the small files (evaluation.json, curves.png,
config.toml) are meant to be committed.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pepper_mj_training.config import Experiment, experiment_from_meta, load_experiment
from pepper_mj_training.trainer import Trainer
from tqdm.auto import tqdm

from pepper_mj.checks import read_toml, shown
from pepper_mj.engines import Engine
from pepper_mj.evaluation import evaluate
from pepper_mj.files import FolderLock, atomic_write_text
from pepper_mj.work import Loaded, run_work
from pepper_mj.worlds import WorldSpec

EVAL_SEED_BASE = 10_000


@dataclass(frozen=True)
class TrainingRun:
    """One run of a sweep, trained into ``out`` and then evaluated: a unit of work."""

    experiment: Experiment
    out: Path
    episodes_per_scenario: int

    def run(self, loaded: Loaded) -> dict[str, Any]:
        return train_and_evaluate(self.experiment, self.out, self.episodes_per_scenario, loaded)


def train_and_evaluate(experiment: Experiment, out: Path, episodes_per_scenario: int, loaded: Loaded) -> dict[str, Any]:
    """Train one run into ``out`` and evaluate its final policy; returns the summary row (also written
    to ``out/evaluation.json``)."""
    cfg = experiment.algorithm
    started = time.perf_counter()
    resuming = (out / "checkpoint.pt").exists()
    trainer = Trainer.resume(out, cfg.episodes) if resuming else Trainer(experiment, out)
    policy_path = trainer.run(progress=False, tensorboard=False)
    wall = time.perf_counter() - started
    eval_seed = EVAL_SEED_BASE + cfg.seed
    policy = loaded.policy(str(policy_path))
    result = evaluate(policy, WorldSpec("panorama"), episodes_per_scenario, eval_seed, progress=False)
    row = {
        "name": experiment.name,
        "seed": cfg.seed,
        "hidden": list(experiment.network.hidden),
        "activation": experiment.network.activation,
        "episodes": cfg.episodes,
        "train_wall_s": wall,
        "env_steps": trainer.global_step,
        "evaluation": result.to_json(),
    }
    atomic_write_text(out / "evaluation.json", json.dumps(row, indent=2) + "\n")
    return row


def _run_key(experiment: Experiment) -> str:
    """What makes two runs the same run: every setting but the name."""
    return json.dumps({**experiment.to_tables(), "name": None}, sort_keys=True)


def _finished_runs(out: Path) -> dict[str, Path]:
    """Runs already finished in ``out`` (an evaluation.json beside its config.toml), by run key, so
    that a run another sweep stored under another name is not trained again."""
    finished = {}
    for done in sorted(out.glob("*/evaluation.json")):
        try:  # a run's config.toml, written by the trainer of its day: of any form
            cfg = experiment_from_meta(read_toml(done.parent / "config.toml")[1], str(done.parent))
        except (ValueError, OSError):
            continue  # not a run folder of ours: leave it alone
        finished.setdefault(_run_key(cfg), done.parent)
    return finished


def run_sweep(
    configs: list[Path], seeds: list[int], engine: Engine, out: Path | None, episodes_per_scenario: int
) -> Path:
    """Train and evaluate every run of ``configs`` for every seed.

    Runs are queued config by config (cheapest first within a config); a run equal
    to one already queued (same hyper-parameters and seed, another name) runs once.
    """
    out = out or Path("results") / Path(configs[0]).stem
    with FolderLock(out):  # one driver per sweep folder
        return _run_sweep(configs, seeds, engine, out, episodes_per_scenario)


def _run_sweep(configs: list[Path], seeds: list[int], engine: Engine, out: Path, episodes_per_scenario: int) -> Path:
    finished = _finished_runs(out)
    jobs, queued = [], set()
    for config in configs:
        runs = sorted(load_experiment(config), key=lambda run: run.algorithm.episodes)
        for experiment in runs:
            for seed in seeds:
                run = experiment.with_settings(**{"algorithm.seed": seed})
                key = _run_key(run)
                if key not in queued:
                    queued.add(key)
                    jobs.append((run, finished.get(key, out / f"{run.name}-seed{seed}")))
    rows: list[dict[str, Any]] = []
    todo = []
    for cfg, folder in jobs:
        done = folder / "evaluation.json"
        if done.is_file():
            rows.append(json.loads(done.read_text()))
        else:
            todo.append((cfg, folder))
    names = ", ".join(str(c) for c in configs)
    print(f"sweep {names}: {len(jobs)} runs ({len(rows)} already done) on {engine.name} with {engine.workers} "
          f"workers, folder {out}")
    with tqdm(total=len(todo), desc="sweep", unit="run", disable=None) as bar:
        for row in engine.map_unordered(run_work, [TrainingRun(cfg, folder, episodes_per_scenario)
                                                   for cfg, folder in todo]):
            rows.append(row)
            bar.set_postfix(last=f"{row['name']} s{row['seed']}: {row['evaluation']['total']['success_rate']:.3f}")
            bar.update()
    rows.sort(key=lambda r: (r["name"], r["seed"]))
    summary = out / "summary.json"
    atomic_write_text(summary, json.dumps({"configs": [str(c) for c in configs], "runs": rows}, indent=2) + "\n")
    print(f"wrote {shown(summary)}")
    return summary
