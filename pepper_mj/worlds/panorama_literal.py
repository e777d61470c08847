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
drawn sonar range; the panorama shows the drawn points
(:class:`~pepper_mj.worlds.panorama.Target`).
"""

from __future__ import annotations

import numpy as np

from pepper_mj import spec
from pepper_mj.scenarios import Person, SamplerConfig, Scene, axis_distance_m, sample_scene

FACE_ABOVE_BODY_DEG = (6.0, 40.0)
"""F_y - B_y."""
FACE_OFF_BODY_DEG = 2.0
"""|F_x - B_x| at most."""
STATURE_M = 1.7
"""The scene person's nominal stature (only their bearing and sonar range matter to the rule)."""


def sample_literal(scenario: int, rng: np.random.Generator, config) -> tuple[Scene, tuple]:
    """Paper scenario ``scenario`` with its people drawn literally; ``config`` is the panorama's
    (its sampler's bearings and body margin, its ``literal_d``). Returns the scene and the people's
    panorama targets."""
    from pepper_mj.worlds.panorama import Target

    targets: list[Target] = []

    def draw_person(rng: np.random.Generator, azimuth: float, cfg: SamplerConfig, speaking: bool) -> Person:
        d = float(rng.uniform(*config.literal_d))
        body_y = spec.VIEW_REFERENCE_Y_DEG + float(rng.uniform(-cfg.body_view_margin_deg, cfg.body_view_margin_deg))
        face_y = body_y + float(rng.uniform(*FACE_ABOVE_BODY_DEG))
        face_dx = float(rng.uniform(-FACE_OFF_BODY_DEG, FACE_OFF_BODY_DEG))
        axis = axis_distance_m(d * spec.SONAR_NORMALISER_M, STATURE_M)
        person = Person(azimuth_deg=azimuth, distance_m=axis, height_m=STATURE_M, speaking=speaking)
        targets.append(Target(azimuth, face_y, body_y, person.sonar_range_m, True, face_dx))
        return person

    scene = sample_scene(scenario, rng, config.sampler, draw_person)
    return scene, tuple(targets)
