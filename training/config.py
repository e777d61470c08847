"""Experiment configuration: one flat dataclass, read from TOML files in ``training/configs``.

A file holds the fields of :class:`TrainConfig` at top level. A ``[grid]``
table turns it into a sweep: each key lists values, and every combination is
one run (the paper's Table VI is ``hidden`` x ``episodes`` x ``activation``).
"""

from __future__ import annotations

import itertools
import math
import tomllib
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any

from pepper_mj.observation import sonar_state
from pepper_mj.qnetwork import ACTIVATIONS
from pepper_mj.scenarios import DEFAULT_SAMPLER
from pepper_mj.scene_files import check_magnitudes
from pepper_mj.task import DEFAULT_TASK
from pepper_mj.worlds.panorama import PanoramaConfig


@dataclass(frozen=True)
class TrainConfig:
    """Double DQN hyper-parameters (paper Table III unless noted)."""

    name: str = "run"
    """Run name, used in folder names and logs."""
    episodes: int = 10_000
    """Training episodes."""
    hidden: tuple[int, int] = (200, 100)
    """Neurons in the two hidden layers."""
    activation: str = "sigmoid"
    """Hidden activation: sigmoid, relu or leaky_relu (slope 0.01)."""
    dueling: bool = False
    """Beyond the paper: a dueling head (value + advantages)."""
    learning_rate: float = 1e-3
    """Adam step size."""
    final_learning_rate: float = 0.0
    """Beyond the paper: if > 0, the step size falls linearly to this by the last episode
    (quieter updates late in training; 0 keeps it constant, the paper)."""
    gamma: float = 0.9
    """Discount factor."""
    buffer_size: int = 3000
    """Replay memory capacity."""
    learning_starts: int = 3000
    """Transitions collected before the first update (the paper: when the memory is full)."""
    batch_size: int = 128
    """Transitions per update."""
    target_update: int = 100
    """Learner updates between copies of the online net into the target net."""
    train_frequency: int = 1
    """Environment steps per learner update."""
    epsilon_start: float = 0.9
    """Exploration at the start (epsilon_max)."""
    epsilon_end: float = 0.05
    """Exploration floor (epsilon_min)."""
    epsilon_decay_steps: float = 10_000.0
    """Time constant of the exponential decay, in environment steps:
    eps = end + (start - end) * exp(-step / decay); 10 000 steps is about the
    first thousand episodes (see docs/paper-interpretation.md)."""
    loss: str = "mse"
    """TD loss: mse (the paper) or huber."""
    max_grad_norm: float = 0.0
    """Clip the gradient norm to this (0 = no clipping, the paper)."""
    max_episode_steps: int = 300
    """Steps before an episode is truncated."""
    sound_noise_deg: float = 0.0
    """Beyond the paper: train with a noisy held sound bearing (PanoramaConfig.sound_noise_deg)."""
    sound_outlier_probability: float = 0.0
    """Beyond the paper: the share of training episodes whose held sound bearing errs by up to
    ``sound_outlier_deg`` (PanoramaConfig.sound_outlier_probability)."""
    sound_outlier_deg: float = 50.0
    detection_jitter: float = 0.0
    """Beyond the paper: train with jittered face and body offsets (PanoramaConfig.detection_jitter)."""
    start_pitch_steps: int = 0
    """Beyond the paper: half of the training episodes start with the view pitched 1..N LOOK steps
    up or down (PanoramaConfig.start_pitch_steps)."""
    min_height_m: float = 1.5
    """Beyond the paper: the shortest person the scene sampler draws (the paper's scenes are adults;
    1.0 adds children). The tallest stays 1.95 m."""
    near_range_max_m: float = DEFAULT_SAMPLER.near_range_m[1]
    """Beyond the paper: the farthest sonar range of a person drawn within interaction range. The
    paper-faithful sampler keeps 0.15 m clear of the 1.5 m edge on both sides; drawing up to it
    teaches the d <= 0.5 boundary where only the distance tells near from far (a child at 1.45 m)."""
    far_range_min_m: float = DEFAULT_SAMPLER.far_range_m[0]
    """Beyond the paper: the nearest sonar range of a person drawn beyond interaction range."""
    voice_cue: bool = False
    """Beyond the paper: the state carries the voice cue (7 values; ``TaskConfig.voice_cue``), so the
    policy can tell a caller from a noise, and turning to a voice pays."""
    identity_reward: bool = False
    """Beyond the paper: INTERACT and WAIT complete only at the scene's target
    (``TaskConfig.identity_reward``)."""
    localiser_errors: bool = False
    """Beyond the paper, with ``identity_reward``: the rewards allow for a localiser 20-50 deg off
    (``TaskConfig.localiser_errors``)."""
    voice_latch: bool = False
    """Beyond the paper, with ``identity_reward``: once the robot has attended the held voice, the voice
    no longer comes first (``TaskConfig.voice_latch``)."""
    keep_waiting_probability: float = 0.0
    """Beyond the paper: the share of training episodes in which a rightful WAIT does not end the
    episode, as on the robot (``PanoramaConfig.keep_waiting_probability``); for a policy with
    ``last_action_input``, which otherwise never sees a step after that WAIT."""
    reset_sound_threshold_deg: float = DEFAULT_TASK.reset_sound_threshold_deg
    """Training only: RESET at a sound pays within this bearing of the front (Eq. 4's 15 deg by
    default). Smaller keeps a margin inside the 15 deg that evaluation and the robot judge by, so a
    RESET still counts when the robot's next percept of the sound differs by a few degrees."""
    crowd_probability: float = 0.0
    """Beyond the paper: the share of training episodes that are random crowds
    (:mod:`pepper_mj.crowds`) instead of the paper's scenarios; periodic evaluations then add a
    ``crowd`` row."""
    walker_probability: float = 0.0
    """Beyond the paper: the share of training episodes with someone walking up to the robot
    (:func:`pepper_mj.crowds.sample_walker`); periodic evaluations then add a ``walker`` row."""
    close_probability: float = 0.0
    """Beyond the paper: the share of training episodes with someone silent close in front, as at the
    tablet (:func:`pepper_mj.crowds.sample_at_the_tablet`); periodic evaluations add a ``close`` row."""
    body_band: bool = False
    """Beyond the paper: the panorama reports a body at the view's edge while the middle of its torso
    is in view, as the MuJoCo world does (``PanoramaConfig.body_band``)."""
    literal_probability: float = 0.0
    """Beyond the paper: the share of paper-scenario episodes drawn by the paper-literal sampler
    (``PanoramaConfig.literal_probability``: the paper's rules of Section III.C, independently)."""
    range_input: bool = False
    """Beyond the paper: the network also reads whether d is within the interaction range, a flag it
    computes from the state (``QNetwork.range_input``), so Eq. 7's step at d = 0.5 is exact."""
    centred_input: bool = False
    """Beyond the paper: the network also reads whether the face is centred (l_f below Eq. 7's
    threshold), a flag it computes from the state (``QNetwork.centred_input``)."""
    last_action_input: bool = False
    """Beyond the paper: the network also reads its previous action (``QNetwork.last_action``), one
    step of memory: facing a wrong sound bearing with nobody in view, it can keep sweeping the way it
    was turning instead of turning back and forth."""
    last_move_input: bool = False
    """Beyond the paper, with ``last_action_input``: WAIT leaves the remembered action as it was
    (``QNetwork.last_move``), so a WAIT in a world that does not change stays a WAIT. With the last
    action itself, a policy alternated WAIT and a head turn at a far face it was watching, over qi,
    where watching is WAIT after WAIT."""
    eval_every: int = 1000
    """Greedy evaluation every this many episodes (0 = never)."""
    eval_episodes_per_scenario: int = 20
    """Episodes per scenario in each periodic evaluation."""
    keep_best: bool = False
    """Beyond the paper: also save ``best.pt``, the policy of the periodic evaluation with the
    highest worst-scenario success (then total; the first of equals). Validation scenes differ
    from test scenes."""
    checkpoint_every: int = 1000
    """Full checkpoint every this many episodes (and at the end)."""
    seed: int = 0
    """Seeds the network, the exploration and the training scenes."""

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f"config {f.name} must be finite, got {value!r}")
        positive = ("episodes", "buffer_size", "batch_size", "target_update", "train_frequency", "max_episode_steps",
                    "eval_episodes_per_scenario")
        for name in positive:
            if getattr(self, name) < 1:
                raise ValueError(f"config {name} must be at least 1, got {getattr(self, name)!r}")
        if self.activation not in ACTIVATIONS:
            raise ValueError(f"config activation must be one of {', '.join(ACTIVATIONS)}, got {self.activation!r}")
        if self.loss not in ("mse", "huber"):
            raise ValueError(f"config loss must be mse or huber, got {self.loss!r}")
        if len(self.hidden) != 2 or not all(type(n) is int for n in self.hidden) or min(self.hidden) < 1:
            raise ValueError(f"config hidden must be two positive sizes, got {self.hidden!r}")
        if not 0 <= self.epsilon_end <= self.epsilon_start <= 1:
            raise ValueError("config needs 0 <= epsilon_end <= epsilon_start <= 1")
        if self.epsilon_decay_steps <= 0 or self.learning_rate <= 0 or not 0 <= self.gamma <= 1:
            raise ValueError("config needs epsilon_decay_steps > 0, learning_rate > 0 and 0 <= gamma <= 1")
        if self.learning_starts < self.batch_size or self.buffer_size < self.batch_size:
            raise ValueError("config needs learning_starts and buffer_size of at least batch_size")
        for name in ("eval_every", "checkpoint_every", "seed", "max_grad_norm", "sound_noise_deg", "detection_jitter",
                     "start_pitch_steps"):
            if getattr(self, name) < 0:
                raise ValueError(f"config {name} must not be negative")
        for name in ("crowd_probability", "walker_probability", "close_probability", "literal_probability",
                     "sound_outlier_probability", "keep_waiting_probability"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"config {name} must be in [0, 1], got {getattr(self, name)!r}")
        if self.last_move_input and not self.last_action_input:
            raise ValueError("config last_move_input says what the last-action input remembers: set "
                             "last_action_input too")
        if not 0 < self.reset_sound_threshold_deg <= DEFAULT_TASK.reset_sound_threshold_deg:
            raise ValueError("config reset_sound_threshold_deg must be in (0, "
                             f"{DEFAULT_TASK.reset_sound_threshold_deg:g}] deg, got {self.reset_sound_threshold_deg!r}")
        if not 0.5 <= self.min_height_m <= DEFAULT_SAMPLER.height_m[1]:
            raise ValueError(f"config min_height_m must be within [0.5, {DEFAULT_SAMPLER.height_m[1]}] m")
        edge = DEFAULT_TASK.interaction_distance  # Eq. 7, on d = sonar_state(range)
        low, high = DEFAULT_SAMPLER.near_range_m[0], DEFAULT_SAMPLER.far_range_m[1]
        if not (low < self.near_range_max_m and sonar_state(self.near_range_max_m) < edge):
            raise ValueError(f"config near_range_max_m must be above {low} m and keep d below {edge}")
        if not (sonar_state(self.far_range_min_m) > edge and self.far_range_min_m < high):
            raise ValueError(f"config far_range_min_m must give d above {edge} and stay below {high} m")

    def world_config(self) -> PanoramaConfig:
        """The panorama this run trains and is periodically evaluated in."""
        return PanoramaConfig(
            max_episode_steps=self.max_episode_steps,
            sound_noise_deg=self.sound_noise_deg,
            sound_outlier_probability=self.sound_outlier_probability,
            sound_outlier_deg=self.sound_outlier_deg,
            detection_jitter=self.detection_jitter,
            start_pitch_steps=self.start_pitch_steps,
            literal_probability=self.literal_probability,
            keep_waiting_probability=self.keep_waiting_probability,
            body_band=self.body_band,
            task=replace(DEFAULT_TASK, voice_cue=self.voice_cue, identity_reward=self.identity_reward,
                         localiser_errors=self.localiser_errors, voice_latch=self.voice_latch,
                         reset_sound_threshold_deg=self.reset_sound_threshold_deg),
            sampler=replace(
                DEFAULT_SAMPLER,
                height_m=(self.min_height_m, DEFAULT_SAMPLER.height_m[1]),
                near_range_m=(DEFAULT_SAMPLER.near_range_m[0], self.near_range_max_m),
                far_range_m=(self.far_range_min_m, DEFAULT_SAMPLER.far_range_m[1]),
                crowd_probability=self.crowd_probability,
                walker_probability=self.walker_probability,
                close_probability=self.close_probability,
            ),
        )

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        data["hidden"] = list(self.hidden)
        return data


_TYPES = {f.name: f.type for f in fields(TrainConfig)}


def config_from_dict(data: dict[str, Any], where: str = "config") -> TrainConfig:
    """Build a config from plain data, naming the key at fault on any error."""
    defaults = TrainConfig()
    values: dict[str, Any] = {}
    for key, value in data.items():
        if key not in _TYPES:
            raise ValueError(f"{where}: unknown key {key!r}")
        default = getattr(defaults, key)
        try:
            if isinstance(default, bool):
                if not isinstance(value, bool):
                    raise TypeError
                values[key] = value
            elif isinstance(default, tuple):
                if not isinstance(value, (list, tuple)) or not all(isinstance(v, int) for v in value):
                    raise TypeError
                values[key] = tuple(value)
            elif isinstance(default, int):
                if isinstance(value, bool) or not isinstance(value, int):
                    raise TypeError
                values[key] = value
            elif isinstance(default, float):
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise TypeError
                values[key] = float(value)
            else:
                if not isinstance(value, str):
                    raise TypeError
                values[key] = value
        except TypeError:
            raise ValueError(f"{where}: key {key!r} must be like {default!r}, got {value!r}") from None
    try:
        return replace(defaults, **values)
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None


def _run_name(base: str, combo: dict[str, Any]) -> str:
    parts = []
    for key, value in combo.items():
        text = "-".join(str(v) for v in value) if isinstance(value, (list, tuple)) else str(value)
        parts.append(f"{key}{text}" if key != "activation" else text)
    return "_".join([base, *parts])


def load_experiment(path: str | Path) -> list[TrainConfig]:
    """All runs a TOML file describes: one, or one per ``[grid]`` combination."""
    file = Path(path)
    if not file.is_file():
        raise ValueError(f"config file {file} does not exist")
    try:
        data = tomllib.loads(file.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{file}: {exc}") from None
    try:
        check_magnitudes(data, "")
    except ValueError as exc:
        raise ValueError(f"{file}: {exc}") from None
    grid = data.pop("grid", None)
    data.setdefault("name", file.stem)
    if grid is None:
        return [config_from_dict(data, str(file))]
    if not isinstance(grid, dict) or not grid or not all(isinstance(v, list) and v for v in grid.values()):
        raise ValueError(f"{file}: [grid] must map keys to non-empty lists of values")
    runs = []
    for values in itertools.product(*grid.values()):
        combo = dict(zip(grid, values, strict=False))
        runs.append(config_from_dict({**data, **combo, "name": _run_name(data["name"], combo)}, f"{file} [grid]"))
    return runs


def config_to_toml(cfg: TrainConfig) -> str:
    """The config as a TOML file that :func:`load_experiment` reads back."""
    lines = []
    for key, value in cfg.to_dict().items():
        if isinstance(value, bool):
            text = "true" if value else "false"
        elif isinstance(value, str):
            text = f'"{value}"'
        elif isinstance(value, list):
            text = "[" + ", ".join(str(v) for v in value) + "]"
        else:
            text = repr(value)
        lines.append(f"{key} = {text}")
    return "\n".join(lines) + "\n"
