"""The paper's scene rules drawn literally: independent draws, shown as points in the panorama only,
and the oracle holds under them."""

from __future__ import annotations

import numpy as np
import pytest

from pepper_mj.evaluation import evaluate
from pepper_mj.policy import load
from pepper_mj.scenes.literal import FACE_ABOVE_BODY_DEG, FACE_OFF_BODY_DEG, sample_literal
from pepper_mj.scenes.paper import SamplerConfig
from pepper_mj.worlds import WorldSpec
from pepper_mj.worlds.mujoco import MujocoEnv
from pepper_mj.worlds.options import WorldOptions
from pepper_mj.worlds.panorama import PanoramaConfig, PanoramaEnv


def test_the_paper_literal_sampler_draws_the_papers_rules_independently() -> None:
    sampler = SamplerConfig(literal_probability=1.0)
    rng = np.random.default_rng(4)
    env = PanoramaEnv()
    gaps, ds = [], []
    for i in range(400):
        scene = sample_literal(int(rng.integers(1, 6)), rng, sampler)
        assert len(scene.points) == len(scene.people)
        for person, p in zip(scene.people, scene.points, strict=True):
            assert FACE_ABOVE_BODY_DEG[0] <= p.face_y - p.body_y <= FACE_ABOVE_BODY_DEG[1]
            assert abs(p.face_dx) <= FACE_OFF_BODY_DEG and abs(p.body_y - 65.0) <= sampler.body_view_margin_deg
            gaps.append(p.face_y - p.body_y)
            ds.append(person.sonar_range_m / 3.0)
        env.reset(seed=i, options={"scene": scene})  # the panorama shows the drawn points, not figures
        shown = env.snapshot()
        assert [y for _, y in shown["faces"]] == pytest.approx([p.face_y for p in scene.points])
    # independent draws: the face-body gap says nothing about the distance (the project's sampler ties them)
    assert abs(np.corrcoef(gaps, ds)[0, 1]) < 0.15 and min(ds) < 0.05 and max(ds) > 0.95


def test_a_paper_literal_scene_is_refused_by_the_mujoco_world() -> None:
    scene = sample_literal(1, np.random.default_rng(0), SamplerConfig())
    with pytest.raises(ValueError, match="panorama points"):
        MujocoEnv().reset(seed=0, options={"scene": scene})
    with pytest.raises(ValueError, match="paper-literal sampler draws panorama points"):
        WorldSpec("mujoco", options=WorldOptions(sampler="paper-literal"))


@pytest.mark.parametrize("band", [(0.0, 1.0), (0.45, 0.55)])
def test_the_scripted_oracle_holds_under_the_paper_literal_sampler(band) -> None:
    config = PanoramaConfig(sampler=SamplerConfig(literal_d=band))
    world = WorldSpec("panorama", config, WorldOptions(sampler="paper-literal"))
    result = evaluate(load("builtin:scripted"), world, 150, seed=2, progress=False)
    for k, stats in result.scenarios.items():
        assert stats.success_rate >= 0.97, (band, k, stats.outcomes)
