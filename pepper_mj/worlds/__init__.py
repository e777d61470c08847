"""The worlds the same policy runs in; ``make_world`` builds one by name."""

from __future__ import annotations

from typing import Any

import gymnasium as gym

WORLDS = ("panorama", "mujoco")


def make_world(name: str, voice_cue: bool = False, **kwargs: Any) -> gym.Env:
    """An unwrapped world instance; ``kwargs`` go to the constructor, and ``voice_cue`` gives its
    states the seventh value (``TaskConfig.voice_cue``). A scene brings its own sensors and waiting
    rule, so one world serves every scene family."""
    if name == "panorama":
        from pepper_mj.worlds.panorama import PanoramaEnv

        return PanoramaEnv(voice_cue=voice_cue, **kwargs)
    if name == "mujoco":
        from pepper_mj.worlds.mujoco import MujocoEnv

        return MujocoEnv(voice_cue=voice_cue, **kwargs)
    raise ValueError(f"unknown world {name!r}: use one of {', '.join(WORLDS)}")
