"""A world's options: the few switches that change what its episodes are, each onto one config field.

Every world takes them as keyword arguments (``gym.make("pepper_mj/Mujoco-v1",
voice_cue=True)``), a :class:`~pepper_mj.worlds.WorldSpec` carries them, and
the evaluation JSON records them. The config owns each knob; an option is how
a user (or a policy, through ``policy.world_options``) asks for it by name.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from pepper_mj import settings
from pepper_mj.hearing import HEARINGS

SAMPLERS = ("project", "paper-literal")


@dataclass(frozen=True)
class WorldOptions:
    """``voice_cue``: the state carries the seventh value (``TaskConfig.voice_cue``).
    ``motion_cue``: and the eighth, the held person's motion (``TaskConfig.motion_cue``).
    ``keep_waiting``: a rightful WAIT never ends the episode, as on the robot
    (``TaskConfig.wait_ends_episode`` off). ``sampler = "paper-literal"``: every paper scenario's
    people are drawn by the paper's rules taken literally (``SamplerConfig.literal_probability``
    1, d within the config's ``SamplerConfig.literal_d``; the panorama's only). ``hearing =
    "acoustic"``: sound located from simulated microphones in a room (``SimConfig.hearing``; the
    MuJoCo world's only). ``ideal_camera``: faces and bodies seen at any distance, as in the
    paper (``camera_range`` off: the MuJoCo world's v0)."""

    voice_cue: bool = False
    motion_cue: bool = False
    keep_waiting: bool = False
    sampler: str = "project"
    hearing: str = "model"
    ideal_camera: bool = False

    def __post_init__(self) -> None:
        settings.check(self)
        if self.sampler not in SAMPLERS:
            raise ValueError(f"unknown sampler {self.sampler!r}: use one of {', '.join(SAMPLERS)}")
        if self.hearing not in HEARINGS:
            raise ValueError(f"unknown hearing {self.hearing!r}: use one of {', '.join(HEARINGS)}")

    def apply(self, config: Any) -> Any:
        """``config`` (a world's) with these options set; options left at their defaults change nothing."""
        task = config.task
        if self.voice_cue or self.motion_cue:
            task = replace(task, voice_cue=self.voice_cue or task.voice_cue,
                           motion_cue=self.motion_cue or task.motion_cue)
        if self.keep_waiting:
            task = replace(task, wait_ends_episode=False)
        sampler = config.sampler
        if self.sampler == "paper-literal":
            sampler = replace(sampler, literal_probability=1.0)
        changed = {}
        if self.hearing != "model":
            if not hasattr(config, "sim"):
                raise ValueError(f"{self.hearing} hearing simulates Pepper's microphones, which only the MuJoCo world "
                                 "has: the panorama hears the paper's exact bearings")
            changed["sim"] = replace(config.sim, hearing=self.hearing)
        if self.ideal_camera:
            if hasattr(config, "sim"):
                changed["sim"] = replace(changed.get("sim", config.sim), camera_range=False)
            else:
                changed["camera_range"] = False
        if task is not config.task:
            changed["task"] = task
        if sampler is not config.sampler:
            changed["sampler"] = sampler
        return replace(config, **changed) if changed else config
