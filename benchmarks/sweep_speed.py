"""Engines side by side: one small sweep and one MuJoCo evaluation on each engine, in one run.

The sweep is 4 runs of ``paper_best`` at 8 000 episodes (seeds 0-3), each
trained and then evaluated over 5 x 50 panorama episodes, run serially, on the
local process pool with 2 workers and on a local Ray instance with 2 workers
(Ray's start-up counted). The evaluations, serially and on 2 workers of each
parallel engine: ``builtin:default`` in MuJoCo over 5 x 200 episodes (five
lockstep blocks), and ``builtin:scripted`` over the lobby's 20 families x 50
episodes (blocks of 25).  Targets
(issue 14): Ray within 10 % of the local pool, the local pool >= 1.6x serial.
Also printed: Ray's start-up and its per-task overhead on empty tasks, the
inputs of the cost model in docs/cluster.md.

    .venv/bin/python benchmarks/sweep_speed.py [--episodes 8000] [--skip-sweep] [--skip-evaluation]
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from common import machine
from pepper_mj_training.config import config_to_toml, load_experiment
from pepper_mj_training.sweep import run_sweep

from pepper_mj.engines import RayEngine, make_engine
from pepper_mj.evaluation import evaluate, family_cases
from pepper_mj.files import atomic_write_text
from pepper_mj.policy import load
from pepper_mj.scene_files import load_scene_file
from pepper_mj.worlds.mujoco import MujocoEnv

ROOT = Path(__file__).resolve().parents[1]


def _empty(_: int) -> int:
    return 0


def ray_overheads(tasks: int = 200) -> tuple[float, float]:
    """Seconds to start a local Ray instance, and seconds per empty task on it."""
    start = time.perf_counter()
    engine = RayEngine(2)
    started = time.perf_counter() - start
    list(engine.map_unordered(_empty, range(4)))  # workers up
    start = time.perf_counter()
    list(engine.map_unordered(_empty, range(tasks)))
    per_task = (time.perf_counter() - start) / tasks
    engine.close()
    return started, per_task


def sweep_wall(engine_name: str, config: Path, folder: Path) -> float:
    start = time.perf_counter()
    with make_engine(engine_name, 2) as engine:
        run_sweep([config], [0, 1, 2, 3], engine, folder, 50)
    return time.perf_counter() - start


def evaluation_wall(engine_name: str, spec: str, episodes: int, cases=None) -> tuple[float, dict]:
    policy = load(spec)
    start = time.perf_counter()
    with make_engine(engine_name, 2) as engine:
        result = evaluate(policy, MujocoEnv, "mujoco", episodes, seed=0, progress=False, engine=engine, cases=cases)
    return time.perf_counter() - start, result.to_json()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=8000, help="training episodes per run (default 8000)")
    parser.add_argument("--skip-evaluation", action="store_true")
    parser.add_argument("--skip-sweep", action="store_true")
    args = parser.parse_args()
    print(f"machine: {machine()}")
    started, per_task = ray_overheads()
    print(f"Ray: local instance up in {started:.2f} s; {1000 * per_task:.2f} ms per empty task")

    if not args.skip_sweep:
        sweeps(args.episodes)
    if not args.skip_evaluation:
        evaluations()


def sweeps(episodes: int) -> None:
    (base,) = load_experiment(ROOT / "training" / "configs" / "paper_best.toml")
    work = Path(tempfile.mkdtemp(prefix="sweep_speed_"))
    try:
        config = work / "small.toml"
        small = replace(base, name="small", episodes=episodes, eval_every=0, checkpoint_every=0)
        atomic_write_text(config, config_to_toml(small))
        walls = {name: sweep_wall(name, config, work / name) for name in ("serial", "local", "ray")}
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"sweep, 4 runs of paper_best at {episodes} episodes (+ 5 x 50 evaluation each):")
    for name, wall in walls.items():
        print(f"  {name:<7} {wall:7.1f} s   serial/this {walls['serial'] / wall:.2f}x")
    print(f"  ratio ray/local {walls['ray'] / walls['local']:.3f} (target <= 1.10); "
          f"local vs serial {walls['serial'] / walls['local']:.2f}x (target >= 1.6x)")


def evaluations() -> None:
    lobby = family_cases(load_scene_file("lobby"))
    for title, spec, episodes, cases in (
        ("builtin:default in MuJoCo, 5 x 200 episodes (5 lockstep blocks of 200)", "builtin:default", 200, None),
        ("builtin:scripted in MuJoCo, lobby 20 x 50 episodes (blocks of 25)", "builtin:scripted", 50, lobby),
    ):
        print(f"evaluation, {title}:")
        serial_wall, serial_json = evaluation_wall("serial", spec, episodes, cases)
        print(f"  serial   {serial_wall:7.1f} s")
        for name in ("local", "ray"):
            wall, result = evaluation_wall(name, spec, episodes, cases)
            same = "same JSON" if result == serial_json else "JSON DIFFERS"
            print(f"  {name:<7}  {wall:7.1f} s   serial/this {serial_wall / wall:.2f}x   {same}")


if __name__ == "__main__":
    main()
