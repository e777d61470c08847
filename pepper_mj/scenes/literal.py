"""The paper's scene rules (Section III.C, Fig. 2) taken literally: an option beside the project's sampler.

The project's sampler places a person by stature and distance, so their face
height, body height and sonar reading all follow from two numbers. The paper
draws its panorama points by rules, and read literally those rules are
independent: the body's height anywhere within the view, the face 6-40 deg
above the body whatever the distance, the face's x within 2 deg of the body's,
and d uniform over [0, 1]. A policy that learned the project's surface (the
body's height standing in for "close", or for "face centred") fails here; one
that reads the state as the paper defines it does not.

The scene's person (for the who-to-greet rule and the judge) carries the
drawn sonar range; the drawn points ride along as ``Scene.points``, which only
the panorama can show.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from pepper_mj import pepper
from pepper_mj.scenes.paper import SamplerConfig, sample_scene
from pepper_mj.scenes.people import Person, axis_distance_m
from pepper_mj.scenes.scene import PanoramaPoints, Scene

FACE_ABOVE_BODY_DEG = (6.0, 40.0)
"""F_y - B_y."""
FACE_OFF_BODY_DEG = 2.0
"""|F_x - B_x| at most."""
STATURE_M = 1.7
"""The scene person's nominal stature (only their bearing and sonar range matter to the rule)."""


def sample_literal(scenario: int, rng: np.random.Generator, sampler: SamplerConfig) -> Scene:
    """Paper scenario ``scenario`` with its people drawn literally, d within ``sampler.literal_d``."""
    points: list[PanoramaPoints] = []

    def draw_person(rng: np.random.Generator, azimuth: float, cfg: SamplerConfig, speaking: bool) -> Person:
        d = float(rng.uniform(*cfg.literal_d))
        body_y = pepper.VIEW_REFERENCE_Y_DEG + float(rng.uniform(-cfg.body_view_margin_deg, cfg.body_view_margin_deg))
        face_y = body_y + float(rng.uniform(*FACE_ABOVE_BODY_DEG))
        face_dx = float(rng.uniform(-FACE_OFF_BODY_DEG, FACE_OFF_BODY_DEG))
        axis = axis_distance_m(d * pepper.SONAR_NORMALISER_M, STATURE_M)
        points.append(PanoramaPoints(face_y, body_y, face_dx))
        return Person(azimuth_deg=azimuth, distance_m=axis, height_m=STATURE_M, speaking=speaking)

    scene = sample_scene(scenario, rng, sampler, draw_person)
    return replace(scene, points=tuple(points))
