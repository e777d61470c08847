"""Any experiment file either starts a training run or is one ValueError line (hypothesis).

Files are drawn as a careless user or a hostile file could write them: the
tables and keys of the format and wrong ones, the old flat form, huge
integers, NaN, infinities, strings, lists nested thousands deep, grids.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from pepper_mj_training.config import load_experiment
from pepper_mj_training.trainer import Trainer
from test_scene_fuzz import check_one_line, scalars, toml_value

from pepper_mj import settings as owners
from pepper_mj.qnetwork import NetworkConfig
from pepper_mj.scenes.paper import SamplerConfig
from pepper_mj.task import TaskConfig
from pepper_mj.worlds.panorama import PanoramaConfig

JUNK = ["hidden", "episodes", "x", "seed", "rewards"]


class Nested:
    """A number inside ``depth`` lists, written straight as TOML (no recursion to build or write it)."""

    def __init__(self, depth: int) -> None:
        self.depth = depth

    def __repr__(self) -> str:
        return f"Nested({self.depth})"


def value_text(value: object) -> str:
    if isinstance(value, Nested):
        return "[" * value.depth + "1" + "]" * value.depth
    if isinstance(value, list):
        return "[" + ", ".join(value_text(v) for v in value) + "]"
    return toml_value(value)


values = (scalars | st.lists(scalars, max_size=3) | st.integers(1, 3000).map(Nested)
          | st.recursive(scalars, lambda inner: st.lists(inner, max_size=2), max_leaves=8)
          | st.sampled_from([[200, 100], [16, 8], [0, 3], [5000, 10], "sigmoid", "who-to-greet", "mse"]))


def table(keys: list[str]) -> st.SearchStrategy:
    return st.dictionaries(st.sampled_from(keys + JUNK), values, max_size=5)


world = table(owners.settable(PanoramaConfig)).flatmap(lambda w: st.fixed_dictionaries(
    {}, optional={"task": table(owners.settable(TaskConfig)), "sampler": table(owners.settable(SamplerConfig))}
).map(lambda sub: {**w, **sub}))
experiments = st.fixed_dictionaries({}, optional={
    "name": st.sampled_from(["run", "", "a b"]) | scalars,
    "algorithm": table(["episodes", "learning_rate", "buffer_size", "learning_starts", "batch_size", "gamma",
                        "epsilon_start", "epsilon_end", "loss", "eval_every", "seed", "target_update"]),
    "run": table(["eval_every", "checkpoint_every", "keep_best"]),
    "init": table(["policy", "member"]),
    "network": table(owners.settable(NetworkConfig)),
    "world": world,
    "grid": st.dictionaries(st.sampled_from(["network.hidden", "algorithm.episodes", "network.activation", "hidden",
                                             "world.task.rewards"]), st.lists(values, max_size=3), max_size=2),
    "episodes": scalars,  # the old flat form
    "x": values,
})


small = st.integers(-2, 10**4) | st.floats(-1.0, 10.0) | st.sampled_from([0, 1, 10**7, 10**16, -(10**16)])
near_valid = st.fixed_dictionaries({}, optional={
    "algorithm": st.fixed_dictionaries({}, optional={
        "episodes": small, "buffer_size": small, "learning_starts": small, "batch_size": small, "gamma": small,
        "epsilon_start": small, "epsilon_end": small, "epsilon_decay_steps": small, "seed": small}),
    "network": st.fixed_dictionaries({}, optional={
        "hidden": st.lists(st.integers(-1, 5000), min_size=1, max_size=3), "activation": st.sampled_from(
            ["sigmoid", "relu", "leaky_relu", "tanh"]), "last_move": st.booleans(), "last_action": st.booleans(),
        "range_input": st.booleans() | small}),
    "world": st.fixed_dictionaries({}, optional={
        "max_episode_steps": small, "start_pitch_steps": small, "sound_noise_deg": small,
        "task": st.fixed_dictionaries({}, optional={"rewards": st.sampled_from(["paper", "who-to-greet", "x"]),
                                                    "voice_cue": st.booleans() | small}),
        "sampler": st.fixed_dictionaries({}, optional={"height_m": st.lists(small, max_size=3),
                                                       "crowd_probability": small})}),
})


def experiment_text(data: dict) -> str:
    """TOML with the top-level keys first, then each table (and ``world``'s sub-tables)."""
    lines = [f"{k} = {value_text(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for name, inner in data.items():
        if isinstance(inner, dict):
            lines.append(f"[{name}]")
            lines += [f'"{k}" = {value_text(v)}' for k, v in inner.items() if not isinstance(v, dict)]
            for sub, subtable in inner.items():
                if isinstance(subtable, dict):
                    lines.append(f"[{name}.{sub}]")
                    lines += [f'"{k}" = {value_text(v)}' for k, v in subtable.items()]
    return "\n".join(lines) + "\n"


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=experiments | near_valid)
def test_an_experiment_file_starts_a_run_or_is_one_value_error(data: dict) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fuzz.toml"
        path.write_text(experiment_text(data))
        try:
            runs = load_experiment(path)
            Trainer(runs[0], Path(folder) / "run")  # the run starts: networks, replay memory, its world
        except ValueError as err:
            check_one_line(err)
            event("refused")
            return
    event("started")
