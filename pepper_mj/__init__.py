"""pepper_mj: a Pepper robot that looks for people who want to interact and greets them.

Importing the package registers the Gymnasium environments:
``pepper_mj/Panorama-v0`` (the paper's 2-D world) and ``pepper_mj/Mujoco-v0``
(the 3-D MuJoCo scene).
"""

from __future__ import annotations

import os

# Offscreen rendering through EGL unless the user chose otherwise (MUJOCO_GL=osmesa, glfw);
# it must be set before mujoco is first imported, so it is set here, on the package's import.
os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402

__version__ = "0.1.0"

gym.register(
    id="pepper_mj/Panorama-v0",
    entry_point="pepper_mj.worlds.panorama:PanoramaEnv",
    max_episode_steps=300,
)
gym.register(
    id="pepper_mj/Mujoco-v0",
    entry_point="pepper_mj.worlds.mujoco:MujocoEnv",
    max_episode_steps=300,
)
