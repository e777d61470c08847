"""Render assets/pepper_mjcf/preview.png offscreen: Pepper close up, and in a scene with people.

    MUJOCO_GL=egl .venv/bin/python scripts/render_model_preview.py
"""

from __future__ import annotations

import io

import matplotlib.image  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from pepper_mj.files import atomic_write_bytes  # first: pepper_mj selects the offscreen GL backend
from pepper_mj.worlds.mjcf import asset_dir  # noqa: E402
from pepper_mj.worlds.mujoco import MujocoEnv  # noqa: E402


def main() -> None:
    env = MujocoEnv()
    env.reset(seed=0, options={"scene": {"people": [
        {"azimuth_deg": 25, "distance_m": 1.4, "height_m": 1.75, "speaking": True},
        {"azimuth_deg": -40, "distance_m": 2.4, "height_m": 1.15},
    ]}})
    env.sim.set_arm_targets((-0.9, -0.6, 0.9))  # mid-wave
    for _ in range(200):
        mujoco.mj_step(env.model, env.data)
    renderer = mujoco.Renderer(env.model, 480, 480)
    camera = mujoco.MjvCamera()
    frames = []
    for lookat, distance, azimuth, elevation in (((0, 0, 0.7), 2.2, 150, -12), ((0.8, 0, 0.8), 4.8, 205, -22)):
        camera.lookat[:] = lookat
        camera.distance, camera.azimuth, camera.elevation = distance, azimuth, elevation
        renderer.update_scene(env.data, camera=camera)
        frames.append(renderer.render())
    renderer.update_scene(env.data, camera="CameraTop")
    head = renderer.render()
    image = np.concatenate([*frames, head], axis=1)
    buffer = io.BytesIO()
    matplotlib.image.imsave(buffer, image, format="png")
    atomic_write_bytes(asset_dir() / "preview.png", buffer.getvalue())
    print(f"wrote {asset_dir() / 'preview.png'}")


if __name__ == "__main__":
    main()
