"""The rows of an evaluation and the seed of each episode: the same scenes for every policy and engine.

A :class:`Case` is one row: a paper scenario, a scene file's family, or a kind
of random scene. Episode ``i`` of a case is reset with :func:`episode_seed`
from (evaluation seed, case, i), so every policy, world, engine and the
virtual robot's staging meet the same scenes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from pepper_mj.scenes.crowds import KINDS, CrowdFamily
from pepper_mj.scenes.paper import DEFAULT_SAMPLER, SamplerConfig
from pepper_mj.scenes.scene import SCENARIOS


def episode_seed(seed: int, scenario: int, index: int) -> int:
    """Reset seed of episode ``index`` of ``scenario`` in an evaluation seeded ``seed``."""
    return int(np.random.SeedSequence([seed, scenario, index]).generate_state(1)[0])


@dataclass(frozen=True)
class Case:
    """One row of an evaluation: a paper scenario, or a family of scenes (a scene file's
    :class:`~pepper_mj.scenes.scene_files.SceneFamily`, a :class:`~pepper_mj.scenes.crowds.CrowdFamily`)."""

    key: int | str
    seed_key: int
    family: Any = None

    def options(self, episode_seed_: int) -> dict[str, Any]:
        """The reset options of the episode seeded ``episode_seed_``."""
        if self.family is None:
            return {"scenario": self.key}
        return {"scene": self.family.sample(np.random.default_rng(episode_seed_))}


def paper_cases(scenarios: Sequence[int] = SCENARIOS) -> list[Case]:
    return [Case(k, k) for k in scenarios]


def family_cases(families: Sequence[Any]) -> list[Case]:
    """Cases of a scene file's families; each family's world gets its sensors and task options."""
    return [Case(f.name, 1000 + i, f) for i, f in enumerate(families)]


def crowd_case(sampler: SamplerConfig = DEFAULT_SAMPLER, kind: str = "crowd") -> Case:
    """An evaluation row of random scenes of ``kind`` (its episodes seeded apart from the paper's
    scenarios and from the other kinds)."""
    return Case(kind, 900 + list(KINDS).index(kind), CrowdFamily(sampler, kind))
