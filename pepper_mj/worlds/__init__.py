"""The worlds the same policy runs in, and the one way a world is named: a :class:`WorldSpec`.

A world spec is the world's name, its config and its options (the voice and motion cues,
waiting judged as on the robot, the paper-literal sampler). Every engine of an
evaluation, ``validate``, ``demo``, training and the virtual robot build their
worlds from one, and the evaluation JSON records it, so two evaluations that
differ in anything differ in their header.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym

from pepper_mj import settings
from pepper_mj.worlds.options import WorldOptions
from pepper_mj.worlds.panorama import PanoramaConfig, PanoramaEnv

WORLDS = ("panorama", "mujoco")


def world_classes(name: str) -> tuple[type[gym.Env], type]:
    """The env class and the config class of the world called ``name`` (the MuJoCo world imports
    mujoco)."""
    if name == "panorama":
        return PanoramaEnv, PanoramaConfig
    if name == "mujoco":
        from pepper_mj.worlds.mujoco import MujocoConfig, MujocoEnv

        return MujocoEnv, MujocoConfig
    raise ValueError(f"unknown world {name!r}: use one of {', '.join(WORLDS)}")


@dataclass(frozen=True)
class WorldSpec:
    """A world by name, with its config (None: the world's defaults) and its options; picklable.

    ``WorldSpec("mujoco", options=WorldOptions(keep_waiting=True)).make()`` is a MuJoCo world
    that judges waiting as the robot does; ``spec.for_policy(policy)`` adds what a policy needs
    (its ``world_options``).
    """

    name: str = "panorama"
    config: Any = None
    options: WorldOptions = field(default_factory=WorldOptions)

    def __post_init__(self) -> None:
        cls = world_classes(self.name)[1]
        if self.config is None:
            object.__setattr__(self, "config", cls())
        elif not isinstance(self.config, cls):
            raise ValueError(f"the {self.name} world takes a {cls.__name__}, got {type(self.config).__name__}")
        self.world_config()  # options the world cannot take are refused now, not in a worker

    def world_config(self) -> Any:
        """The config the world is built with: ``config`` with the options applied."""
        return self.options.apply(self.config)

    def make(self, render_mode: str | None = None) -> gym.Env:
        """A new (unwrapped) instance of this world."""
        return world_classes(self.name)[0](self.world_config(), render_mode=render_mode)

    def with_options(self, **options: Any) -> WorldSpec:
        """This world with ``options`` (``WorldOptions`` fields) set too."""
        return dataclasses.replace(self, options=dataclasses.replace(self.options, **options))

    def for_policy(self, policy: Any) -> WorldSpec:
        """This world as ``policy`` needs it: with its ``world_options`` (the cues its state holds)."""
        return self.with_options(**policy.world_options)

    def to_json(self) -> dict[str, Any]:
        """The world's name, its options and its config as far as either differs from the defaults."""
        return {"name": self.name, "options": settings.changed(self.options), "config": settings.changed(self.config)}
