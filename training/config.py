"""Experiment files: TOML tables, each parsed straight into the dataclass that owns it.

    name = "paper_best"            # optional; default: the file's name
    extends = "paper_best.toml"    # optional: start from another file's tables (path relative to this one)

    [algorithm]        TrainConfig: the Double DQN's own settings (the paper's Table III)
    [run]              RunConfig: the run's cadence (periodic evaluations, the best policy, checkpoints)
    [init]             InitConfig: where the run starts (a trained policy's network; default: random)
    [network]          pepper_mj.qnetwork.NetworkConfig: the Q-network's shape and inputs
    [world]            pepper_mj.worlds.panorama.PanoramaConfig: the panorama trained in
    [world.task]       pepper_mj.task.TaskConfig: the reward set, thresholds, the voice cue
    [world.sampler]    pepper_mj.scenes.paper.SamplerConfig: the scenes training draws
    [site]             SiteConfig: a hall whose moments a share of the episodes are (fine-tuning)
    [grid]             "table.key" = [values, ...]: one run per combination (a sweep; Table VI)

stable-baselines3's split (algorithm arguments, ``policy_kwargs``, env
arguments, and the callbacks apart from them) is the model. A file of an old
form (every key at the top; or the cadence and the start among the
algorithm's settings) is refused with a line naming the table each key moved
to; :func:`convert_old` (``pepper-mj train --convert FILE``) rewrites one, and
a checkpoint of an old form is read through it.
See docs/training.md.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pepper_mj_training.old_forms import MOVED, convert_old, moved

from pepper_mj import settings
from pepper_mj.checks import SettingError, in_file, join, read_toml
from pepper_mj.files import existing_file
from pepper_mj.qnetwork import NetworkConfig
from pepper_mj.worlds.panorama import PanoramaConfig

knob = settings.knob
LOSSES = ("mse", "huber")


@dataclass(frozen=True)
class TrainConfig:
    """The Double DQN's own settings (paper Table III unless noted): an experiment's ``[algorithm]``."""

    episodes: int = knob(10_000, low=1, high=100_000_000)
    """Training episodes."""
    learning_rate: float = knob(1e-3, above=0.0)
    """Adam step size."""
    final_learning_rate: float = knob(0.0, low=0.0)
    """Beyond the paper: if > 0, the step size falls linearly to this by the last episode
    (quieter updates late in training; 0 keeps it constant, the paper)."""
    gamma: float = knob(0.9, low=0.0, high=1.0)
    """Discount factor."""
    buffer_size: int = knob(3000, low=1, high=5_000_000)
    """Replay memory capacity."""
    learning_starts: int = knob(3000, low=1, high=5_000_000)
    """Transitions collected before the first update (the paper: when the memory is full)."""
    batch_size: int = knob(128, low=1, high=65_536)
    """Transitions per update."""
    target_update: int = knob(100, low=1, high=100_000_000)
    """Learner updates between copies of the online net into the target net."""
    train_frequency: int = knob(1, low=1, high=100_000)
    """Environment steps per learner update."""
    epsilon_start: float = knob(0.9, low=0.0, high=1.0)
    """Exploration at the start (epsilon_max)."""
    epsilon_end: float = knob(0.05, low=0.0, high=1.0)
    """Exploration floor (epsilon_min)."""
    epsilon_decay_steps: float = knob(10_000.0, above=0.0, high=1e12)
    """Time constant of the exponential decay, in environment steps:
    eps = end + (start - end) * exp(-step / decay); 10 000 steps is about the
    first thousand episodes (see docs/paper-interpretation.md)."""
    loss: str = "mse"
    """TD loss: mse (the paper) or huber."""
    max_grad_norm: float = knob(0.0, low=0.0)
    """Clip the gradient norm to this (0 = no clipping, the paper)."""
    seed: int = knob(0, low=0, high=2**63 - 1)
    """Seeds the network, the exploration and the training scenes."""

    def __post_init__(self) -> None:
        settings.check(self)
        if self.loss not in LOSSES:
            raise SettingError("TrainConfig.loss", f"must be one of {', '.join(LOSSES)}, got {self.loss!r}")
        if self.epsilon_end > self.epsilon_start:
            raise SettingError("TrainConfig", "needs epsilon_end <= epsilon_start")
        if self.learning_starts < self.batch_size or self.buffer_size < self.batch_size:
            raise SettingError("TrainConfig", "needs learning_starts and buffer_size of at least batch_size")


@dataclass(frozen=True)
class RunConfig:
    """The run's cadence around the algorithm (SB3's callbacks): an experiment's ``[run]``."""

    eval_every: int = knob(1000, low=0, high=100_000_000)
    """Greedy evaluation every this many episodes (0 = never)."""
    eval_episodes_per_scenario: int = knob(20, low=1, high=100_000)
    """Episodes per scenario in each periodic evaluation."""
    keep_best: bool = False
    """Beyond the paper: also save ``best.pt``, the policy of the periodic evaluation with the
    highest worst-scenario success (then total; the first of equals). Validation scenes differ
    from test scenes."""
    checkpoint_every: int = knob(1000, low=0, high=100_000_000)
    """Full checkpoint every this many episodes (and at the end)."""

    def __post_init__(self) -> None:
        settings.check(self)


@dataclass(frozen=True)
class InitConfig:
    """Where a run starts: an experiment's ``[init]``."""

    policy: str = ""
    """Beyond the paper: the policy whose Q-network the run starts from (a checkpoint or
    ``builtin:NAME``, of this experiment's ``[network]``; empty: random weights, the paper)."""
    member: int = knob(1, low=1, high=64)
    """Which of ``policy``'s networks, when it is an ensemble (1 = the first)."""

    def __post_init__(self) -> None:
        settings.check(self)


@dataclass(frozen=True)
class SiteConfig:
    """Fine-tuning to one site: an experiment's ``[site]``."""

    hall: str = ""
    """A hall file or a bundled hall's name (docs/hall-files.md); empty: no site."""
    share: float = knob(0.5, low=0.0, high=1.0)
    """The share of training episodes that are the hall's moments (:mod:`pepper_mj.hall.moments`);
    the others are drawn as ``[world.sampler]`` says, so the rest is not forgotten."""
    seconds: float = knob(3600.0, above=0.0, high=86_400.0)
    """How much of the hall's traffic is run (beside a stand-in for the robot at its post) to draw the
    moments from."""

    def __post_init__(self) -> None:
        settings.check(self)


TABLES = {"algorithm": TrainConfig, "run": RunConfig, "init": InitConfig, "network": NetworkConfig,
          "world": PanoramaConfig, "site": SiteConfig}


@dataclass(frozen=True)
class Experiment:
    """One training run: its name and the owners of its settings."""

    name: str = "run"
    algorithm: TrainConfig = field(default_factory=TrainConfig)
    run: RunConfig = field(default_factory=RunConfig)
    init: InitConfig = field(default_factory=InitConfig)
    network: NetworkConfig = field(default_factory=NetworkConfig)
    world: PanoramaConfig = field(default_factory=PanoramaConfig)
    site: SiteConfig = field(default_factory=SiteConfig)

    def with_settings(self, **values: Any) -> Experiment:
        """This experiment with settings changed by path: ``with_settings(**{"algorithm.seed": 3})``."""
        tables = self.to_tables()
        for path, value in values.items():
            *parents, key = path.split(".")
            table = tables
            for parent in parents:
                table = table[parent]
            table[key] = list(value) if isinstance(value, tuple) else value
        return experiment_from_tables(tables, "experiment")

    def to_tables(self) -> dict[str, Any]:
        """Every setting, as the tables of an experiment file (and of a checkpoint's metadata)."""
        return {"name": self.name, **{table: settings.to_table(getattr(self, table)) for table in TABLES}}


def _refuse_old(data: dict[str, Any], where: str, allowed: tuple[str, ...] = ()) -> None:
    """Refuse a file of an old form, naming where each key went."""
    flat = [key for key in data if key not in ("name", *TABLES, *allowed)]
    if flat:
        raise SettingError(join(where, flat[0]), moved(flat))
    algorithm = data.get("algorithm", {})
    keys = algorithm if isinstance(algorithm, dict) else {}
    old = [f"algorithm.{key}" for key in keys if f"algorithm.{key}" in MOVED]
    if old:
        places = ", ".join("[{}] {} -> [{}] {}".format(*path.split("."), *MOVED[path].split(".")) for path in old)
        raise SettingError(join(where, old[0]), f"the run's cadence and its start have tables of their own "
                           f"({places}); `pepper-mj train --convert FILE` prints the file in the current tables "
                           "(docs/training.md)")


def experiment_from_tables(data: dict[str, Any], where: str = "") -> Experiment:
    """An experiment from an experiment file's tables (``extends`` and ``[grid]`` already resolved); a
    mistake is a :class:`~pepper_mj.checks.SettingError` at its key path under ``where``."""
    _refuse_old(data, where)
    name = run_name(data.get("name", "run"), join(where, "name"))
    tables = {table: settings.from_table(cls, data.get(table, {}), join(where, table)) for table, cls in TABLES.items()}
    return Experiment(name, **tables)


MAX_NAME_CHARS = 120
"""A run's folder is runs/NAME-seedN: a name stays well inside a file system's 255 bytes."""


def run_name(name: Any, path: str) -> str:
    """``name`` if it can name a run's folder inside ``runs/``: a printable string, no path of its own."""
    if not isinstance(name, str) or not name:
        raise SettingError(path, f"must be a non-empty string, got {name!r}")
    if not name.isprintable() or len(name) > MAX_NAME_CHARS:
        raise SettingError(path, f"must be printable and at most {MAX_NAME_CHARS} characters, got {name[:40]!r}")
    if "/" in name or "\\" in name or name.startswith("."):
        raise SettingError(path, f"names the run's folder inside runs/: no '/', '\\' or leading '.', got {name!r}")
    return name


def load_experiment(path: str | Path) -> list[Experiment]:
    """All runs an experiment file describes: one, or one per ``[grid]`` combination; a mistake is one
    line naming the file (or the file it extends), the line and the key."""
    file = Path(path)
    sources: list[tuple[Path, str]] = []
    data = _read(file, (), sources)
    try:
        return _runs(data, file.stem)
    except SettingError as exc:
        raise in_file(exc, sources) from None


def _runs(data: dict[str, Any], stem: str) -> list[Experiment]:
    data.setdefault("name", stem)
    _refuse_old(data, "", allowed=("grid",))
    run_name(data["name"], "name")
    grid = data.pop("grid", None)
    if grid is None:
        return [experiment_from_tables(data)]
    axes = _grid_axes(grid)
    runs = []
    for values in itertools.product(*axes.values()):
        combo = dict(zip(axes, values, strict=True))
        tables = _with_paths(data, combo)
        tables["name"] = _run_name(data["name"], combo)
        runs.append(experiment_from_tables(tables))
    return runs


def _read(file: Path, seen: tuple[Path, ...], sources: list[tuple[Path, str]]) -> dict[str, Any]:
    """A file's tables, on top of the file it ``extends``; each file's text goes into ``sources``."""
    existing_file(file, "config file")
    if file.resolve() in seen:
        raise ValueError(f"{file}: extends itself (through {' -> '.join(str(s) for s in seen)})")
    text, data = read_toml(file)
    sources.append((file, text))
    base = data.pop("extends", None)
    if base is None:
        return data
    if not isinstance(base, str):
        raise in_file(SettingError("extends", f"must be the path of another experiment file, got {base!r}"),
                      [(file, text)])
    parent = _read(file.parent / base, (*seen, file.resolve()), sources)
    parent.pop("name", None)
    return _merged(parent, data)


def _merged(base: dict[str, Any], top: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in top.items():
        out[key] = _merged(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def _grid_axes(grid: Any) -> dict[str, list[Any]]:
    """``[grid]``'s axes by path (``"network.hidden"``), in the file's order."""
    if not isinstance(grid, dict) or not grid:
        raise SettingError("grid", "must map setting paths to non-empty lists of values")
    axes: dict[str, list[Any]] = {}

    def walk(table: dict[str, Any], prefix: str) -> None:
        for key, value in table.items():
            path = f"{prefix}{key}"
            if isinstance(value, dict):
                walk(value, path + ".")
            elif isinstance(value, list) and value:
                axes[path] = value
            else:
                raise SettingError(f"grid.{path}", f"must be a non-empty list of values, got {value!r}")

    walk(grid, "")
    for path in axes:
        if path.split(".")[0] not in TABLES or "." not in path:
            raise SettingError(f"grid.{path}", "names no setting: use a path such as \"network.hidden\" "
                               f"(tables: {', '.join(TABLES)})")
    return axes


def _with_paths(data: dict[str, Any], combo: dict[str, Any]) -> dict[str, Any]:
    tables = _merged(data, {})
    for path, value in combo.items():
        *parents, key = path.split(".")
        table = tables
        for parent in parents:
            table = table.setdefault(parent, {})
            if not isinstance(table, dict):
                raise SettingError(f"grid.{path}", f"{parent} is not a table")
        table[key] = value
    return tables


def _run_name(base: str, combo: dict[str, Any]) -> str:
    parts = []
    for path, value in combo.items():
        key = path.split(".")[-1]
        text = "-".join(str(v) for v in value) if isinstance(value, (list, tuple)) else str(value)
        parts.append(f"{key}{text}" if key != "activation" else text)
    return "_".join([base, *parts])


def experiment_toml(experiment: Experiment) -> str:
    """The experiment as an experiment file that :func:`load_experiment` reads back."""
    return settings.toml_text(experiment.to_tables())


def experiment_from_meta(data: dict[str, Any], where: str) -> Experiment:
    """The experiment a checkpoint's metadata (or a run folder's config.toml) records, of any form
    (an old one is read through :func:`convert_old`); ``where`` names the checkpoint in a mistake."""
    try:
        return experiment_from_tables(convert_old(data, where))
    except SettingError as exc:
        raise ValueError(f"{where}: {exc}") from None

