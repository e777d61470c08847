"""The worlds the same policy runs in; ``make_world`` builds one by name."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import gymnasium as gym

WORLDS = ("panorama", "mujoco")


def make_world(name: str, family: Any = None, **kwargs: Any) -> gym.Env:
    """An unwrapped world instance; ``family`` (a scene-file family) sets its sensors and task
    options, ``kwargs`` go to the constructor."""
    if name == "panorama":
        from pepper_mj.worlds.panorama import PanoramaConfig, PanoramaEnv

        if family is not None:
            base = kwargs.pop("config", None) or PanoramaConfig()
            kwargs["config"] = replace(base, task=replace(base.task, wait_ends_episode=not family.keep_waiting))
        return PanoramaEnv(**kwargs)
    if name == "mujoco":
        from pepper_mj.worlds.mujoco import MujocoConfig, MujocoEnv

        if family is not None:
            base = kwargs.pop("config", None) or MujocoConfig()
            task = replace(base.task, wait_ends_episode=not family.keep_waiting)
            kwargs["config"] = replace(base, sim=replace(base.sim, sound=family.sound), task=task)
        return MujocoEnv(**kwargs)
    raise ValueError(f"unknown world {name!r}: use one of {', '.join(WORLDS)}")
