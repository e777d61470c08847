"""The paper's five scenarios (Section III.C) and the project's sampler of them (Section IV.B.2).

A person's body is inside the view when the robot faces them (B_y within
mu_y +- 22), the face sits above the body, and a person who is present with a
sound is aligned with it. The project draws a person by stature and distance,
so face height, body height and sonar reading follow from two numbers; the
paper-literal sampler (:mod:`pepper_mj.scenes.literal`) draws them independently
over the same five structures (:func:`sample_scene`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pepper_mj import pepper, settings
from pepper_mj.checks import SettingError
from pepper_mj.observation import sonar_state
from pepper_mj.scenes.people import Person, Sound, axis_distance_m
from pepper_mj.scenes.projection import panorama_body
from pepper_mj.scenes.scene import Scene, expected_outcome
from pepper_mj.task import DEFAULT_TASK, Outcome

knob = settings.knob


@dataclass(frozen=True)
class SamplerConfig:
    """How a world draws the scenes nobody asked for, and the paper's scenarios (uniform ranges)."""

    near_range_m: tuple[float, float] = knob((0.55, 1.35), above=0.0, ordered=True)
    """Sonar range (see Person.sonar_range_m) within interaction range (d < 0.5 is r < 1.5 m),
    kept clear of the 1.5 m edge."""
    far_range_m: tuple[float, float] = knob((1.65, 2.8), above=0.0, ordered=True)
    """Sonar range beyond interaction range (past 2.5 m the sonar reads nothing)."""
    near_probability: float = knob(0.5, low=0.0, high=1.0)
    height_m: tuple[float, float] = knob((1.5, 1.95), low=0.5, high=2.5, ordered=True)
    """Statures of the paper's people (adults); crowds add seated adults and children."""
    front_bearing_deg: float = knob(20.0, above=0.0, high=180.0)
    """A person 'in front' (scenarios 2, 4) stands within this bearing."""
    off_view_deg: float = knob(30.0, above=0.0, high=180.0)
    """Scenario 1's speaker and scenario 2's sound are at least this far from the front / person."""
    body_view_margin_deg: float = knob(21.0, above=0.0, high=90.0)
    """|B_y - 65| stays within this (the paper's rule is mu_y +- 22; the view half-height is 21.85)."""
    walker_probability: float = knob(0.0, low=0.0, high=1.0)
    """Beyond the paper: the share of episodes whose scene is not asked for with someone walking up
    to the robot (:func:`pepper_mj.scenes.crowds.sample_walker`), drawn first."""
    close_probability: float = knob(0.0, low=0.0, high=1.0)
    """Beyond the paper: likewise, someone silent close in front, as at the tablet
    (:func:`pepper_mj.scenes.crowds.sample_at_the_tablet`), drawn after walkers."""
    crowd_probability: float = knob(0.0, low=0.0, high=1.0)
    """Beyond the paper: likewise, a random crowd (:func:`pepper_mj.scenes.crowds.sample_crowd`),
    drawn after people at the tablet."""
    passer_probability: float = knob(0.0, low=0.0, high=1.0)
    """Beyond the paper: likewise, someone walking past close by without stopping, not to be greeted
    (:func:`pepper_mj.scenes.crowds.sample_passer`), drawn after crowds; the rest are the paper's
    five scenarios."""
    passer_speed_mps: tuple[float, float] = knob((0.5, 1.55), above=0.0, high=3.0, ordered=True)
    """How fast passers-by walk: from a stroll to the calibrated halls' walkers."""
    literal_probability: float = knob(0.0, low=0.0, high=1.0)
    """Beyond the project's own figures: the share of paper scenarios (drawn, or asked for by
    ``{"scenario": k}``) whose people are drawn by the paper's rules taken literally and
    independently (:mod:`pepper_mj.scenes.literal`); 1 = always. Such scenes are panorama points,
    so only the panorama draws them."""
    literal_d: tuple[float, float] = knob((0.0, 1.0), low=0.0, high=1.0, ordered=True)
    """The paper-literal sampler's range of d (the paper: uniform over [0, 1])."""

    def kind_shares(self) -> dict[str, float]:
        """The random scenes' kinds (``pepper_mj.scenes.crowds.KINDS``) and their shares, in the order
        they are drawn."""
        return {"walker": self.walker_probability, "close": self.close_probability,
                "crowd": self.crowd_probability, "passer": self.passer_probability}

    def __post_init__(self) -> None:
        settings.check(self)
        edge = DEFAULT_TASK.interaction_distance  # Eq. 7, on d = sonar_state(range)
        if not sonar_state(self.near_range_m[1]) < edge:
            raise SettingError("SamplerConfig.near_range_m", f"must keep d below {edge} (a sonar range under "
                             f"{edge * pepper.SONAR_NORMALISER_M:g} m), got {self.near_range_m!r}")
        if not sonar_state(self.far_range_m[0]) > edge:
            raise SettingError("SamplerConfig.far_range_m", f"must keep d above {edge} (a sonar range over "
                             f"{edge * pepper.SONAR_NORMALISER_M:g} m), got {self.far_range_m!r}")


DEFAULT_SAMPLER = SamplerConfig()


def _uniform(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    return float(rng.uniform(bounds[0], bounds[1]))


def _bearing_outside(rng: np.random.Generator, centre: float, exclusion: float) -> float:
    """A bearing uniform on the circle except within ``exclusion`` deg of ``centre``."""
    return pepper.wrap_deg(centre + float(rng.choice((-1.0, 1.0))) * float(rng.uniform(exclusion, 180.0)))


def sample_person(rng: np.random.Generator, azimuth: float, cfg: SamplerConfig, speaking: bool) -> Person:
    """A person at ``azimuth``, within or beyond interaction range, whose body the view holds at the start."""
    near = rng.random() < cfg.near_probability
    for _ in range(1000):
        height = _uniform(rng, cfg.height_m)
        sonar_range = _uniform(rng, cfg.near_range_m if near else cfg.far_range_m)
        person = Person(azimuth_deg=azimuth, distance_m=axis_distance_m(sonar_range, height), height_m=height,
                        speaking=speaking)
        if abs(panorama_body(person)[1] - pepper.VIEW_REFERENCE_Y_DEG) <= cfg.body_view_margin_deg:
            return person
    raise ValueError(f"no person of height {cfg.height_m} m fits the view at the sampled distances")


PersonSampler = Callable[[np.random.Generator, float, SamplerConfig, bool], Person]


def sample_scene(
    scenario: int, rng: np.random.Generator, cfg: SamplerConfig = DEFAULT_SAMPLER,
    draw_person: PersonSampler = sample_person,
) -> Scene:
    """Draw one episode's scene for paper scenario 1..5; ``draw_person(rng, azimuth, cfg, speaking)``
    draws its people (the paper-literal sampler brings its own)."""
    if scenario == 1:
        person = draw_person(rng, _bearing_outside(rng, 0.0, cfg.off_view_deg), cfg, speaking=True)
        return Scene(people=(person,), expected=expected_outcome(person), scenario=1, target=0)
    if scenario == 2:
        person = draw_person(rng, _uniform(rng, (-cfg.front_bearing_deg, cfg.front_bearing_deg)), cfg, speaking=False)
        sound = Sound(_bearing_outside(rng, person.azimuth_deg, cfg.off_view_deg))
        return Scene(people=(person,), sounds=(sound,), expected=expected_outcome(person), scenario=2, target=0)
    if scenario == 3:
        sound = Sound(_uniform(rng, (-180.0, 180.0)))
        return Scene(sounds=(sound,), expected=Outcome.RETURNED, scenario=3)
    if scenario == 4:
        person = draw_person(rng, _uniform(rng, (-cfg.front_bearing_deg, cfg.front_bearing_deg)), cfg, speaking=False)
        return Scene(people=(person,), expected=expected_outcome(person), scenario=4, target=0)
    if scenario == 5:
        return Scene(expected=Outcome.IDLE, scenario=5)
    raise ValueError(f"unknown scenario {scenario!r}: the paper's scenarios are 1..5")
