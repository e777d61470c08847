"""Acoustic hearing's cost: MuJoCo episodes/s of builtin:default with acoustic hearing beside model hearing.

Targets: acoustic hearing at least 0.4x the model's rate, and at least 20 episodes/s per core, over the
paper's five scenarios in a reverberant room (12 x 10 x 3 m, RT60 0.6 s, 45 dB(A)). Both run in this
process on one core, in turns, ``--repeats`` times each; the best pass of each is reported (as timeit
does: a slower pass measures the machine's other work, not the code).

    .venv/bin/python benchmarks/hearing_speed.py [--episodes-per-scenario 60] [--repeats 3] [--smoke]

``--smoke`` runs two episodes per scenario (the tests run it); its figures mean nothing.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

from common import machine

from pepper_mj.threads import single_thread

single_thread()

from pepper_mj.evaluation import evaluate  # noqa: E402
from pepper_mj.hearing import Room  # noqa: E402
from pepper_mj.policy import load  # noqa: E402
from pepper_mj.worlds import WorldSpec  # noqa: E402
from pepper_mj.worlds.mujoco import MujocoConfig  # noqa: E402
from pepper_mj.worlds.options import WorldOptions  # noqa: E402

ROOM = Room((12.0, 10.0, 3.0), rt60_s=0.6, noise_db=45.0)
POLICY = load("builtin:default")


def world(hearing: str) -> WorldSpec:
    config = MujocoConfig()
    config = dataclasses.replace(config, sim=dataclasses.replace(config.sim, room=ROOM))
    return WorldSpec("mujoco", config, WorldOptions(hearing=hearing)).for_policy(POLICY)


def rate(spec: WorldSpec, n: int) -> tuple[float, float]:
    """Episodes/s and success of builtin:default over the paper's scenarios, n episodes each."""
    start = time.perf_counter()
    result = evaluate(POLICY, spec, n, seed=0, progress=False)
    return 5 * n / (time.perf_counter() - start), result.success_rate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes-per-scenario", type=int, default=60)
    parser.add_argument("--repeats", type=int, default=3, help="passes of each hearing, in turns (best reported)")
    parser.add_argument("--smoke", action="store_true", help="two episodes per scenario, to check the script runs")
    args = parser.parse_args()
    n, repeats = (2, 1) if args.smoke else (args.episodes_per_scenario, args.repeats)
    print(f"machine: {machine()}")
    worlds = {hearing: world(hearing) for hearing in ("model", "acoustic")}
    for spec in worlds.values():
        evaluate(POLICY, spec, 1, seed=1, progress=False)  # warm: the localiser's banks, numpy's first calls
    passes: dict[str, list[tuple[float, float]]] = {hearing: [] for hearing in worlds}
    for _ in range(repeats):
        for hearing, spec in worlds.items():
            passes[hearing].append(rate(spec, n))
    (model, model_success), (acoustic, acoustic_success) = (max(passes[h]) for h in ("model", "acoustic"))
    print(f"model hearing:    {model:6.1f} episodes/s (success {100 * model_success:.1f} %)")
    print(f"acoustic hearing: {acoustic:6.1f} episodes/s (success {100 * acoustic_success:.1f} %)")
    print(f"ratio acoustic/model: {acoustic / model:.2f} (target >= 0.4; acoustic target >= 20 episodes/s)")


if __name__ == "__main__":
    main()
