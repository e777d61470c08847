"""Panorama world speed: raw env steps/s and a 1000-episode scripted evaluation.

Targets: >= 50k steps/s on one core for the raw env, <= 1 s for
`evaluate` of builtin:scripted over 5 x 200 episodes. Gymnasium's CartPole-v1,
a pure-Python env, runs through the same loop as the peer.

    .venv/bin/python benchmarks/panorama_speed.py [--steps 200000] [--repeats 3] [--smoke]

``--smoke`` runs every measurement at a size of seconds (the tests run it); its figures mean nothing.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
from common import machine

from pepper_mj.evaluation import evaluate
from pepper_mj.policy import load
from pepper_mj.worlds import WorldSpec
from pepper_mj.worlds.panorama import PanoramaEnv


def steps_per_second(env: gym.Env, actions: list[int]) -> float:
    env.reset(seed=0)
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return len(actions) / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=200_000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--smoke", action="store_true", help="tiny sizes, to check the script runs")
    args = parser.parse_args()
    episodes = 200
    if args.smoke:
        args.steps, args.repeats, episodes = 2000, 1, 5
    rng = np.random.default_rng(0)
    ours_actions = rng.integers(0, 7, args.steps).tolist()  # no terminal actions: long episodes
    cart_actions = rng.integers(0, 2, args.steps).tolist()
    print(f"machine: {machine()}")
    ours = max(steps_per_second(PanoramaEnv(), ours_actions) for _ in range(args.repeats))
    peer = max(steps_per_second(gym.make("CartPole-v1").unwrapped, cart_actions) for _ in range(args.repeats))
    print(f"panorama raw env     {ours:>10,.0f} steps/s   (target >= 50,000)")
    print(f"CartPole-v1 raw env  {peer:>10,.0f} steps/s   ratio panorama/CartPole = {ours / peer:.2f}")
    walls = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        evaluate(load("builtin:scripted"), WorldSpec("panorama"), episodes, seed=0, progress=False)
        walls.append(time.perf_counter() - start)
    print(f"evaluate builtin:scripted 5 x {episodes} episodes: {min(walls):.3f} s best of {args.repeats} "
          "(target <= 1 s for 5 x 200)")


if __name__ == "__main__":
    main()
