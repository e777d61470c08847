"""MuJoCo world speed: episodes/s without rendering, and one offscreen 320x240 frame.

Targets: >= 30 episodes/s per core (builtin:scripted over the five
paper scenarios, default sensor noise), a 320 x 240 frame <= 5 ms with
shadows and reflections off. Peers in the same run: the panorama world for
episodes/s, the same frame with shadows and reflections on.

    MUJOCO_GL=egl .venv/bin/python benchmarks/mujoco_speed.py [--episodes-per-scenario 40] [--smoke]

``--smoke`` runs every measurement at a size of seconds (the tests run it); its figures mean nothing.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from common import machine

from pepper_mj.threads import single_thread

single_thread()

import mujoco  # noqa: E402

from pepper_mj.evaluation import evaluate  # noqa: E402
from pepper_mj.policy import load  # noqa: E402
from pepper_mj.worlds import WorldSpec  # noqa: E402
from pepper_mj.worlds.mujoco import MujocoEnv  # noqa: E402


def episodes_per_second(world: str, n: int) -> tuple[float, float]:
    start = time.perf_counter()
    result = evaluate(load("builtin:scripted"), WorldSpec(world), n, seed=0, progress=False)
    return 5 * n / (time.perf_counter() - start), result.success_rate


def frame_ms(shadows: bool, camera: str, batches: int = 10, frames: int = 50) -> float:
    """Median over batches of the mean time per frame (update_scene + render + read back).

    The first frames after a context is made run slower while llvmpipe compiles
    its shaders; they are rendered, untimed, before the batches.
    """
    env = MujocoEnv()
    env.reset(seed=0, options={"scenario": 1})
    renderer = mujoco.Renderer(env.model, 240, 320)
    renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = shadows
    renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = shadows
    for _ in range(frames):
        renderer.update_scene(env.data, camera=camera)
        renderer.render()
    per_frame = []
    for _ in range(batches):
        start = time.perf_counter()
        for _ in range(frames):
            renderer.update_scene(env.data, camera=camera)
            renderer.render()
        per_frame.append(1000 * (time.perf_counter() - start) / frames)
    renderer.close()
    return statistics.median(per_frame)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes-per-scenario", type=int, default=40)
    parser.add_argument("--smoke", action="store_true", help="tiny sizes, to check the script runs")
    args = parser.parse_args()
    batches, frames = (1, 2) if args.smoke else (10, 50)
    if args.smoke:
        args.episodes_per_scenario = 1
    print(f"machine: {machine()}, MuJoCo {mujoco.__version__}, MUJOCO_GL={os.environ.get('MUJOCO_GL')}")
    ours, success = episodes_per_second("mujoco", args.episodes_per_scenario)
    flat, _ = episodes_per_second("panorama", args.episodes_per_scenario)
    print(f"MuJoCo world: {ours:6.1f} episodes/s (target >= 30), scripted success {success:.3f}")
    print(f"panorama:     {flat:6.1f} episodes/s, ratio MuJoCo/panorama {ours / flat:.3f}")
    for camera in ("CameraTop", "overview"):
        off, on = frame_ms(False, camera, batches, frames), frame_ms(True, camera, batches, frames)
        print(f"320x240 frame, {camera:9s}: {off:5.2f} ms shadows/reflections off (target <= 5 ms), "
              f"{on:5.2f} ms on (ratio {on / off:.2f})")


if __name__ == "__main__":
    main()
