"""A training run small enough for a test, and variants of it."""

from __future__ import annotations

from pepper_mj_training.config import Experiment, experiment_from_tables

TINY = experiment_from_tables({
    "name": "tiny",
    "algorithm": {"episodes": 60, "buffer_size": 500, "learning_starts": 64, "batch_size": 32, "target_update": 20,
                  "epsilon_decay_steps": 300.0},
    "run": {"eval_every": 0, "checkpoint_every": 30},
    "network": {"hidden": [32, 16]},
}, "tiny")


def tiny(**settings: object) -> Experiment:
    """TINY with settings changed by path, ``__`` for the dots (``tiny(algorithm__episodes=30)``)."""
    return TINY.with_settings(**{path.replace("__", "."): value for path, value in settings.items()})
