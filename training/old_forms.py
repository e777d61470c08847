"""Experiment files of older forms: where each key went, and conversion to the current tables.

Two old forms are read: the flat one (every key at the top) and the tables of
before the run's cadence and its start had tables of their own (``eval_every``,
``keep_best``, ``checkpoint_every``, ``init`` among ``[algorithm]``'s keys).
A file of either is refused by :mod:`pepper_mj_training.config` with where its
keys went; ``pepper-mj train --convert FILE`` (:func:`convert_file`) rewrites it,
and a checkpoint's metadata of either form is read through :func:`convert_old`.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

from pepper_mj import settings
from pepper_mj.checks import read_toml
from pepper_mj.files import existing_file
from pepper_mj.scenes.paper import DEFAULT_SAMPLER

MOVED = {"algorithm.eval_every": "run.eval_every",
         "algorithm.eval_episodes_per_scenario": "run.eval_episodes_per_scenario",
         "algorithm.keep_best": "run.keep_best", "algorithm.checkpoint_every": "run.checkpoint_every",
         "algorithm.init": "init.policy", "algorithm.init_member": "init.member"}
"""Where the keys of the old tables form (the cadence and the start among the algorithm's settings) went."""
_SAME = {
    "algorithm": ("episodes", "learning_rate", "final_learning_rate", "gamma", "buffer_size", "learning_starts",
                  "batch_size", "target_update", "train_frequency", "epsilon_start", "epsilon_end",
                  "epsilon_decay_steps", "loss", "max_grad_norm", "seed"),
    "run": ("eval_every", "eval_episodes_per_scenario", "keep_best", "checkpoint_every"),
    "network": ("hidden", "activation", "dueling", "range_input", "centred_input"),
    "world": ("max_episode_steps", "sound_noise_deg", "sound_outlier_probability", "sound_outlier_deg",
              "detection_jitter", "start_pitch_steps", "body_band"),
    "world.task": ("voice_cue", "reset_sound_threshold_deg"),
    "world.sampler": ("crowd_probability", "walker_probability", "close_probability", "literal_probability"),
}
FLAT_KEYS: dict[str, str] = {key: f"{table}.{key}" for table, keys in _SAME.items() for key in keys}
"""Where each key of the old flat form went (a path of the tables)."""
FLAT_KEYS.update({
    "last_action_input": "network.last_action",
    "last_move_input": "network.last_move",
    "min_height_m": "world.sampler.height_m",
    "near_range_max_m": "world.sampler.near_range_m",
    "far_range_min_m": "world.sampler.far_range_m",
    "identity_reward": "world.task.rewards",
    "localiser_errors": "world.task.rewards",
    "voice_latch": "world.task.rewards",
})
REWARD_FLAGS = ("identity_reward", "localiser_errors", "voice_latch")


def moved(keys: list[str]) -> str:
    places = ", ".join(
        f"{key} -> [{FLAT_KEYS[key].rsplit('.', 1)[0]}] {FLAT_KEYS[key].rsplit('.', 1)[1]}" if key in FLAT_KEYS
        else f"{key} (not a setting)" for key in keys)
    return (f"keys outside the tables are the old flat form ({places}); `pepper-mj train --convert FILE` prints "
            "the file in tables (docs/training.md)")


def convert_flat(data: dict[str, Any], where: str) -> dict[str, Any]:
    """An experiment file of the old flat form (and its ``[grid]``), as tables."""
    data = dict(data)
    grid = data.pop("grid", None)
    tables: dict[str, Any] = {"name": data.pop("name")} if "name" in data else {}
    if "extends" in data:
        tables["extends"] = data.pop("extends")
    flags = {flag: data.pop(flag) for flag in REWARD_FLAGS if flag in data}
    if any(flags.values()):
        if not all(flags.get(flag) for flag in REWARD_FLAGS):
            raise ValueError(f"{where}: {', '.join(f'{k} = {v}' for k, v in flags.items())} is a reward set no kept "
                             "policy trains with; the kept sets are rewards = \"paper\" (none of the three) and "
                             "\"who-to-greet\" (all three)")
        _put(tables, "world.task.rewards", "who-to-greet")
    waiting = data.pop("keep_waiting_probability", 0.0)
    if waiting:
        raise ValueError(f"{where}: keep_waiting_probability = {waiting} is no longer a training setting (judge "
                         "waiting as on the robot with evaluate --keep-waiting)")
    for key, value in data.items():
        if key not in FLAT_KEYS:
            raise ValueError(f"{where}: unknown key {key!r}")
        _put(tables, FLAT_KEYS[key], _flat_value(key, value))
    if grid is not None:
        if not isinstance(grid, dict):
            raise ValueError(f"{where}: [grid] must be a table")
        tables["grid"] = {FLAT_KEYS.get(key, key): value for key, value in grid.items()}
    return tables


def _flat_value(key: str, value: Any) -> Any:
    """A flat key's value in its new place (the sampler's ranges were given by one end)."""
    if key == "min_height_m":
        return [value, DEFAULT_SAMPLER.height_m[1]]
    if key == "near_range_max_m":
        return [DEFAULT_SAMPLER.near_range_m[0], value]
    if key == "far_range_min_m":
        return [value, DEFAULT_SAMPLER.far_range_m[1]]
    return value


def _put(tables: dict[str, Any], path: str, value: Any) -> None:
    *parents, key = path.split(".")
    for parent in parents:
        tables = tables.setdefault(parent, {})
    tables[key] = value


def convert_old(data: dict[str, Any], where: str) -> dict[str, Any]:
    """An experiment file's data of any old form (flat; the cadence and the start in ``[algorithm]``)
    in the current tables, its ``[grid]`` too; data of the current form comes back as it was."""
    if any(key not in ("name", "extends") and not isinstance(value, dict) for key, value in data.items()):
        data = convert_flat(data, where)  # a key outside the tables: the flat form
    out = copy.deepcopy(data)
    algorithm = out.get("algorithm")
    for path, new in MOVED.items():
        key = path.split(".")[1]
        if isinstance(algorithm, dict) and key in algorithm:
            _put(out, new, algorithm.pop(key))
    grid = out.get("grid")
    if isinstance(grid, dict):
        out["grid"] = {MOVED.get(path, path): value for path, value in _flat_paths(grid).items()}
    return out


def _flat_paths(table: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """A [grid] table (nested or dotted keys) as one value per dotted path."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        if isinstance(value, dict):
            out.update(_flat_paths(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def convert_file(path: Path) -> str:
    """An experiment file of an old form, in the current tables, as TOML text (``pepper-mj train --convert``)."""
    existing_file(path, "config file")
    _, data = read_toml(path)
    tables = convert_old(data, str(path))
    grid = tables.pop("grid", None)
    text = settings.toml_text(tables)
    if grid is not None:
        text += "\n[grid]\n" + "".join(f"{settings.toml_text({key: value})}" for key, value in grid.items())
    return text
