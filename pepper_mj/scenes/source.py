"""Where a world's reset gets its scene: asked for (a paper scenario, a scene), or drawn.

Both worlds and the virtual robot call :func:`episode_scene`, so the same
seed and options give the same scene wherever it is staged.
"""

from __future__ import annotations

import numpy as np

from pepper_mj.scenes.crowds import KINDS
from pepper_mj.scenes.literal import sample_literal
from pepper_mj.scenes.paper import DEFAULT_SAMPLER, SamplerConfig, sample_scene
from pepper_mj.scenes.scene import SCENARIOS, Scene, check_scenario
from pepper_mj.scenes.scene_files import family_from_table

RESET_OPTIONS = ("scenario", "scene")


def scene_from_options(options: dict | None, rng: np.random.Generator, cfg: SamplerConfig = DEFAULT_SAMPLER) -> Scene:
    """The scene a world's ``reset(options=...)`` asks for: ``{"scenario": k}`` (paper scenario k,
    sampled), ``{"scene": Scene | dict}`` (explicit; a dict takes the keys of a scene file), or
    nothing (walkers, people at the tablet, crowds and passers-by in their shares, else a paper scenario drawn
    uniformly, as in the paper's training)."""
    options = dict(options or {})
    unknown = set(options) - set(RESET_OPTIONS)
    if unknown:
        raise ValueError(f"unknown reset option(s) {sorted(unknown)}: use 'scenario' or 'scene'")
    if len(options) > 1:
        raise ValueError("reset options 'scenario' and 'scene' are one or the other: a scene file's family draws a "
                         "paper scenario with scenario = k inside the scene")
    if "scene" in options:
        scene = options["scene"]
        if isinstance(scene, Scene):
            return scene
        return family_from_table(scene, 0, where="scene", named=False).sample(rng)
    scenario = options.get("scenario")
    if scenario is None:
        for kind, share in cfg.kind_shares().items():
            if share and rng.random() < share:
                return KINDS[kind](rng, cfg)
        scenario = int(rng.choice(SCENARIOS))
    return sample_scene(check_scenario(scenario), rng, cfg)


def episode_scene(options: dict | None, rng: np.random.Generator, cfg: SamplerConfig = DEFAULT_SAMPLER) -> Scene:
    """:func:`scene_from_options`, and a paper scenario redrawn by the paper's rules taken literally
    in ``cfg.literal_probability`` of the episodes (no draw where that share is 0)."""
    scene = scene_from_options(options, rng, cfg)
    literal = cfg.literal_probability
    if scene.scenario and literal and rng.random() < literal:
        return sample_literal(scene.scenario, rng, cfg)
    return scene
