"""Engines side by side: one small sweep and one MuJoCo evaluation on each engine, in one run.

The sweep is 4 runs of ``paper_best`` at 8 000 episodes (seeds 0-3), each
trained and then evaluated over 5 x 50 panorama episodes, run serially, on the
local process pool with 2 workers and on a local Ray instance with 2 workers.
Each engine is started once and serves the sweep and the evaluations; Ray's
start-up is printed on its own. The evaluations, serially and on 2 workers of each
parallel engine: ``builtin:default`` in MuJoCo over 5 x 200 episodes (blocks
of 25: it has memory), and ``builtin:scripted`` over the lobby's 20 families x
50 episodes. Targets: Ray within 10 % of the local pool, the local pool >= 1.6x
serial.
Also printed: Ray's start-up and its per-task overhead on empty tasks, the
inputs of the cost model in docs/cluster.md.

    .venv/bin/python benchmarks/sweep_speed.py [--episodes 8000] [--skip-sweep] [--skip-evaluation] [--smoke]

``--smoke`` runs every measurement at a size of seconds (the tests run it); its figures mean nothing.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

from common import machine
from pepper_mj_training.config import experiment_toml, load_experiment
from pepper_mj_training.sweep import run_sweep

from pepper_mj.engines import Engine, RayEngine, make_engine
from pepper_mj.evaluation import evaluate
from pepper_mj.files import atomic_write_text
from pepper_mj.policy import load
from pepper_mj.scenes.cases import family_cases
from pepper_mj.scenes.scene_files import load_scene_file
from pepper_mj.worlds import WorldSpec

ROOT = Path(__file__).resolve().parents[1]


def _empty(_: int) -> int:
    return 0


def ray_overheads(tasks: int) -> tuple[RayEngine, float, float]:
    """A local Ray instance of 2 CPUs, the seconds it took to start, and seconds per empty task on it."""
    start = time.perf_counter()
    engine = RayEngine(2)
    started = time.perf_counter() - start
    list(engine.map_unordered(_empty, range(4)))  # workers up
    start = time.perf_counter()
    list(engine.map_unordered(_empty, range(tasks)))
    return engine, started, (time.perf_counter() - start) / tasks


def sweep_wall(engine: Engine, config: Path, folder: Path, evaluation_episodes: int) -> float:
    start = time.perf_counter()
    run_sweep([config], [0, 1, 2, 3], engine, folder, evaluation_episodes)
    return time.perf_counter() - start


def evaluation_wall(engine: Engine, spec: str, episodes: int, cases=None) -> tuple[float, dict]:
    policy = load(spec)
    start = time.perf_counter()
    result = evaluate(policy, WorldSpec("mujoco"), episodes, seed=0, progress=False, engine=engine, cases=cases)
    return time.perf_counter() - start, result.to_json()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=8000, help="training episodes per run (default 8000)")
    parser.add_argument("--skip-evaluation", action="store_true")
    parser.add_argument("--skip-sweep", action="store_true")
    parser.add_argument("--smoke", action="store_true", help="tiny sizes, to check the script runs")
    args = parser.parse_args()
    print(f"machine: {machine()}")
    ray, started, per_task = ray_overheads(20 if args.smoke else 200)
    print(f"Ray: local instance up in {started:.2f} s; {1000 * per_task:.2f} ms per empty task")
    engines = {"serial": make_engine("serial"), "local": make_engine("local", 2), "ray": ray}
    try:
        if not args.skip_sweep:
            sweeps(engines, 20 if args.smoke else args.episodes, 1 if args.smoke else 50)
        if not args.skip_evaluation:
            evaluations(engines, 1 if args.smoke else 200, 1 if args.smoke else 50)
    finally:
        for engine in engines.values():
            engine.close()


def sweeps(engines: dict[str, Engine], episodes: int, evaluation_episodes: int) -> None:
    (base,) = load_experiment(ROOT / "training" / "configs" / "paper_best.toml")
    work = Path(tempfile.mkdtemp(prefix="sweep_speed_"))
    try:
        config = work / "small.toml"
        small = base.with_settings(name="small", **{"algorithm.episodes": episodes, "run.eval_every": 0,
                                                    "run.checkpoint_every": 0})
        atomic_write_text(config, experiment_toml(small))
        walls = {name: sweep_wall(engine, config, work / name, evaluation_episodes) for name, engine in engines.items()}
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"sweep, 4 runs of paper_best at {episodes} episodes (+ 5 x {evaluation_episodes} evaluation each):")
    for name, wall in walls.items():
        print(f"  {name:<7} {wall:7.1f} s   serial/this {walls['serial'] / wall:.2f}x")
    print(f"  ratio ray/local {walls['ray'] / walls['local']:.3f} (target <= 1.10); "
          f"local vs serial {walls['serial'] / walls['local']:.2f}x (target >= 1.6x)")


def evaluations(engines: dict[str, Engine], paper_episodes: int, lobby_episodes: int) -> None:
    lobby = family_cases(load_scene_file("lobby"))
    for title, spec, episodes, cases in (
        (f"builtin:default in MuJoCo, 5 x {paper_episodes} episodes", "builtin:default", paper_episodes, None),
        (f"builtin:scripted in MuJoCo, lobby 20 x {lobby_episodes} episodes (blocks of 25)", "builtin:scripted",
         lobby_episodes, lobby),
    ):
        print(f"evaluation, {title}:")
        serial_wall, serial_json = evaluation_wall(engines["serial"], spec, episodes, cases)
        print(f"  serial   {serial_wall:7.1f} s")
        for name in ("local", "ray"):
            wall, result = evaluation_wall(engines[name], spec, episodes, cases)
            same = "same JSON" if result == serial_json else "JSON DIFFERS"
            print(f"  {name:<7}  {wall:7.1f} s   serial/this {serial_wall / wall:.2f}x   {same}")


if __name__ == "__main__":
    main()
