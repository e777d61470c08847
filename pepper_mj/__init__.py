"""pepper_mj: a Pepper robot that looks for people who want to interact and greets them.

Importing the package registers the Gymnasium environments:
``pepper_mj/Panorama-v0`` (the paper's 2-D world).
"""

from __future__ import annotations

import gymnasium as gym

__version__ = "0.1.0"

gym.register(
    id="pepper_mj/Panorama-v0",
    entry_point="pepper_mj.worlds.panorama:PanoramaEnv",
    max_episode_steps=300,
)
