"""pepper_mj: a Pepper robot that looks for people who want to interact and greets them.

Importing the package registers the Gymnasium environments:
``pepper_mj/Panorama-v0`` (the paper's 2-D world) and ``pepper_mj/Mujoco-v1``
(the 3-D MuJoCo scene, whose camera resolves faces only so far; ``Mujoco-v0`` sees
them at any distance). Each world ends its own episodes at its config's
``max_episode_steps`` (300, the paper's limit), so no ``TimeLimit`` is registered.
"""

from __future__ import annotations

import os
import sys

from pepper_mj import interrupts

if interrupts.launched_as_command(sys.argv):  # before anything heavy loads (pepper_mj.interrupts)
    interrupts.hold()

import gymnasium as gym  # noqa: E402


def _default_offscreen_gl() -> None:
    """Render offscreen through EGL on a Linux machine without a display, unless the user chose
    (MUJOCO_GL=osmesa, glfw, ...). Elsewhere (macOS, Windows, a desktop) MuJoCo picks its own
    backend: it rejects egl there. Must run before mujoco is first imported."""
    has_display = bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    if sys.platform.startswith("linux") and not has_display:
        os.environ.setdefault("MUJOCO_GL", "egl")


_default_offscreen_gl()

__version__ = "0.1.0"

gym.register(id="pepper_mj/Panorama-v0", entry_point="pepper_mj.worlds.panorama:PanoramaEnv")
gym.register(id="pepper_mj/Mujoco-v1", entry_point="pepper_mj.worlds.mujoco:MujocoEnv")
# v0: the camera sees faces and bodies at any distance, as the paper's panorama does
gym.register(id="pepper_mj/Mujoco-v0", entry_point="pepper_mj.worlds.mujoco:MujocoEnv", kwargs={"ideal_camera": True})
