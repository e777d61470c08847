"""Double DQN on the panorama world (the paper's Algorithm 1, Table III).

Read top to bottom: ``Trainer.run`` is the whole algorithm. Per step:
epsilon-greedy action, environment step, store the transition, and once the
memory holds ``learning_starts`` transitions one update per
``train_frequency`` steps: the online net picks the next action, the target
net values it (Double DQN), MSE between Q(s, a) and the target, one Adam step
(``training/learner.py``); every ``target_update`` updates the target net
copies the online net.

A run folder holds ``checkpoint.pt`` (everything needed to resume
bit-identically: networks, optimizer, replay, RNG states, counters),
``policy.pt`` (the greedy policy alone), ``metrics.csv``, ``curves.png``,
``config.toml`` and TensorBoard event files.

Beyond the paper, a run may start from a trained policy's weights (``[algorithm] init``) and draw
a share of its episodes from a hall's moments (``[site]``, :mod:`pepper_mj.hall.moments`): the
shipped default fine-tuned to one site.
"""

from __future__ import annotations

import csv
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import torch
from pepper_mj_training.config import Experiment, TrainConfig, experiment_from_meta, experiment_toml
from pepper_mj_training.curves import plot_curves
from pepper_mj_training.learner import DoubleDQNLearner
from pepper_mj_training.replay import ReplayBuffer
from tqdm.auto import tqdm

from pepper_mj.actions import N_ACTIONS, NO_ACTION
from pepper_mj.evaluation import evaluate
from pepper_mj.files import FolderLock, atomic_write_text
from pepper_mj.hall.hall_files import Hall
from pepper_mj.hall.halls import load_hall
from pepper_mj.policy import DQNPolicy, checkpoint_file
from pepper_mj.qnetwork import all_finite, load_checkpoint, networks_from_checkpoint, save_checkpoint
from pepper_mj.scenes.cases import Case, crowd_case, paper_cases
from pepper_mj.scenes.crowds import KINDS
from pepper_mj.threads import single_thread
from pepper_mj.worlds import WorldSpec

CSV_COLUMNS = ("episode", "global_step", "scenario", "return", "steps", "success", "outcome", "epsilon", "loss")
EVAL_SEED_OFFSET = 1_000_003  # periodic evaluations use scenes the training stream never draws
SITE_CASE_SEED = 950  # the site's row of the periodic evaluation, seeded apart from the others


class TrainingDiverged(ValueError):
    """The weights or the loss stopped being finite: the run cannot produce a policy."""


def epsilon(cfg: TrainConfig, step: int) -> float:
    """Exponential decay from epsilon_start to epsilon_end (paper Eq. 9), by environment step."""
    return cfg.epsilon_end + (cfg.epsilon_start - cfg.epsilon_end) * math.exp(-step / cfg.epsilon_decay_steps)


class Played(NamedTuple):
    """One training episode, as the metrics record it."""

    scenario: int
    episode_return: float
    steps: int
    success: bool
    outcome: str
    epsilon: float
    losses: list[float]


class _EpisodeLog:
    """Where a run's episodes are recorded: metrics.csv, TensorBoard and the progress bar."""

    def __init__(self, trainer: Trainer, progress: bool, tensorboard: bool) -> None:
        self.trainer = trainer
        self.csv_file, self.writer = trainer._open_csv()
        self.board = _tensorboard(trainer.out) if tensorboard else None
        self.recent = np.zeros(100, dtype=bool)  # success of the last 100 episodes
        self.bar = tqdm(total=trainer.cfg.episodes, initial=trainer.episode, desc=trainer.experiment.name, unit="ep",
                        disable=None if progress else True)
        self.started = time.perf_counter()

    def record(self, played: Played) -> None:
        episode, step, board = self.trainer.episode, self.trainer.global_step, self.board
        self.recent[episode % 100] = played.success
        loss = float(np.mean(played.losses)) if played.losses else math.nan
        self.writer.writerow([episode, step, played.scenario, played.episode_return, played.steps,
                              int(played.success), played.outcome, played.epsilon, loss])
        if board is not None:
            board.add_scalar("charts/episodic_return", played.episode_return, step)
            board.add_scalar("charts/episodic_length", played.steps, step)
            board.add_scalar("charts/epsilon", played.epsilon, step)
            if played.losses:
                board.add_scalar("losses/td_loss", loss, step)
        if episode % 100 == 0:
            rate = self.recent[: min(episode, 100)].mean()
            sps = step / max(time.perf_counter() - self.started, 1e-9)
            self.bar.set_postfix(success=f"{rate:.2f}", ret=f"{played.episode_return:.0f}", eps=f"{played.epsilon:.2f}")
            if board is not None:
                board.add_scalar("charts/success_rate", rate, step)
                board.add_scalar("charts/SPS", sps, step)
        self.bar.update()

    def flush(self) -> None:
        self.csv_file.flush()

    def close(self) -> None:
        self.bar.close()
        self.csv_file.close()
        if self.board is not None:
            self.board.close()


class Trainer:
    """One training run; ``Trainer(experiment, out).run()`` or ``Trainer.resume(out).run()``."""

    def __init__(self, experiment: Experiment, out: Path) -> None:
        single_thread()
        self.experiment = experiment
        self.cfg = cfg = experiment.algorithm
        self.world = WorldSpec("panorama", experiment.world)
        self.out = Path(out)
        torch.manual_seed(cfg.seed)
        task = experiment.world.task
        inputs = len(task.state)
        self.q, self.target = experiment.network.build(inputs, task), experiment.network.build(inputs, task)
        if experiment.init.policy:
            self.q.load_state_dict(_initial_weights(experiment.init.policy, experiment.init.member,
                                                    self.q.architecture()))
            self.target.load_state_dict(self.q.state_dict())
        self.replay = ReplayBuffer(cfg.buffer_size, self.q.features)  # holds what the network reads
        # the memo of target values pays when fewer slots exist than rows are sampled between syncs
        memo = self.replay.next_obs if cfg.buffer_size < cfg.batch_size * cfg.target_update else None
        self.learner = DoubleDQNLearner(
            self.q, self.target, cfg.learning_rate, cfg.gamma, cfg.loss, cfg.max_grad_norm, memo_storage=memo
        )
        self.rng = np.random.default_rng(cfg.seed)
        self.env = self.world.make()
        self.env.reset(seed=cfg.seed)  # seeds the scene stream; every episode below resets unseeded
        self.policy = DQNPolicy(self.q, spec=f"{experiment.name} (training)")
        self.site_rng = np.random.default_rng([cfg.seed, 1])
        site = experiment.site
        hall = load_hall(site.hall) if site.hall else None  # read once: a bad hall file fails here
        self.moments = _hall_moments(hall, cfg.seed, site.seconds)
        self._eval_moments = _hall_moments(hall, EVAL_SEED_OFFSET + cfg.seed, site.seconds)
        """The periodic evaluation's moments: another stretch of the hall's traffic."""
        self.episode = 0
        self.global_step = 0
        self.learner_steps = 0
        self.evaluations: list[dict[str, Any]] = []
        self.best_score: list[float] | None = None

    # -- the algorithm -----------------------------------------------------------------
    def run(
        self, progress: bool = True, tensorboard: bool = True, callback: Callable[[Trainer], bool] | None = None
    ) -> Path:
        """Train until ``cfg.episodes`` (or until ``callback(self)``, called after each episode, says stop).

        Returns the path of ``policy.pt``.
        """
        with FolderLock(self.out):  # one writer per run folder (a second run into it stops at once)
            return self._run(progress, tensorboard, callback)

    def _run(self, progress: bool, tensorboard: bool, callback: Callable[[Trainer], bool] | None) -> Path:
        cfg, run = self.cfg, self.experiment.run
        atomic_write_text(self.out / "config.toml", experiment_toml(self.experiment))
        log = _EpisodeLog(self, progress, tensorboard)
        try:
            while self.episode < cfg.episodes:
                if cfg.final_learning_rate > 0:
                    progress_fraction = self.episode / max(cfg.episodes - 1, 1)
                    self.learner.learning_rate = cfg.learning_rate + progress_fraction * (
                        cfg.final_learning_rate - cfg.learning_rate
                    )
                played = self.play_episode()
                self.episode += 1
                log.record(played)
                if run.eval_every and self.episode % run.eval_every == 0:
                    self._periodic_eval(log.board)
                stop = callback is not None and callback(self)
                if stop or self.episode == cfg.episodes or (
                    run.checkpoint_every and self.episode % run.checkpoint_every == 0
                ):
                    log.flush()
                    self.save()
                if stop:
                    break
        finally:
            log.close()
        self.save_policy(self.out / "policy.pt")
        plot_curves(self.out / "metrics.csv", self.out / "curves.png", title=self.experiment.name)
        return self.out / "policy.pt"

    def play_episode(self) -> Played:
        """One episode of Algorithm 1: epsilon-greedy steps, each transition stored, and once the memory
        holds ``learning_starts`` transitions an update every ``train_frequency`` steps."""
        cfg = self.cfg
        obs, info = self.env.reset(options=self._site_scene())
        last = NO_ACTION
        obs = self.q.network_input(obs, [last])[0]
        scenario = info["scenario"]
        episode_return, steps, losses = 0.0, 0, []
        while True:
            eps = epsilon(cfg, self.global_step)
            if self.rng.random() < eps:
                action = int(self.rng.integers(N_ACTIONS))
            else:
                action = self.learner.greedy_action(obs)
            next_obs, reward, terminated, truncated, info = self.env.step(action)
            last = self.q.remember(last, action)
            next_obs = self.q.network_input(next_obs, [last])[0]
            self.replay.add(obs, action, reward, next_obs, terminated)
            self.global_step += 1
            if self.replay.size >= cfg.learning_starts and self.global_step % cfg.train_frequency == 0:
                losses.append(self.update())
            obs = next_obs
            episode_return += reward
            steps += 1
            if terminated or truncated:
                break
        if losses and not math.isfinite(sum(losses)):
            raise TrainingDiverged(f"training diverged in episode {self.episode}: the loss is "
                                   f"{sum(losses) / len(losses)} (try a lower learning_rate); {self.out} "
                                   "keeps the last checkpoint written before it")
        return Played(scenario, episode_return, steps, bool(info["is_success"]), info["outcome"], eps, losses)

    def update(self) -> float:
        """One Double DQN gradient step on a uniform minibatch; returns the loss."""
        loss = self.learner.update(*self.replay.sample(self.cfg.batch_size, self.rng))
        self.learner_steps += 1
        if self.learner_steps % self.cfg.target_update == 0:
            self.learner.sync_target()
        return loss

    def _site_scene(self) -> dict[str, Any] | None:
        """A hall's moment in ``[site] share`` of the episodes (None: the world draws as configured)."""
        if self.moments is None or not self.site_rng.random() < self.experiment.site.share:
            return None
        return {"scene": self.moments.sample(self.site_rng)}

    # -- evaluation and files ------------------------------------------------------------
    def _periodic_eval(self, board: Any) -> None:
        result = evaluate(
            self.policy,
            self.world,
            self.experiment.run.eval_episodes_per_scenario,
            seed=EVAL_SEED_OFFSET + self.cfg.seed,
            progress=False,
            cases=paper_cases() + self._scene_rows(),
        )
        entry = {"episode": self.episode, "success_rate": result.success_rate}
        entry.update({f"scenario_{k}": s.success_rate for k, s in result.scenarios.items()})
        score = (min(s.success_rate for s in result.scenarios.values()), result.success_rate)
        if self.experiment.run.keep_best and (self.best_score is None or score > tuple(self.best_score)):
            self.best_score = list(score)
            self.save_policy(self.out / "best.pt")
            entry["best"] = True
        self.evaluations.append(entry)
        if board is not None:
            for key, value in entry.items():
                if key != "episode":
                    board.add_scalar(f"eval/{key}", value, self.global_step)

    def _scene_rows(self) -> list:
        """The periodic evaluation's rows beyond the paper's scenarios: the random scenes trained on, and
        the site's moments."""
        sampler = self.experiment.world.sampler
        shares = sampler.kind_shares()
        rows = [crowd_case(sampler, kind) for kind in KINDS if shares[kind]]
        return rows + ([Case("site", SITE_CASE_SEED, self._eval_moments)] if self._eval_moments else [])

    def _open_csv(self):
        path = self.out / "metrics.csv"
        rows: list[list[str]] = []
        if self.episode > 0 and path.is_file():  # resuming: keep the rows up to the checkpoint
            with path.open(newline="") as handle:
                rows = list(csv.reader(handle))[1 : self.episode + 1]
        handle = path.open("w", newline="")
        writer = csv.writer(handle)
        writer.writerow(CSV_COLUMNS)
        writer.writerows(rows)
        return handle, writer

    def _refuse_non_finite(self) -> None:
        if not all_finite(self.q):
            raise TrainingDiverged(f"training diverged by episode {self.episode}: the Q-network's weights are "
                                   "not finite (try a lower learning_rate); nothing was written")

    def save_policy(self, path: Path) -> None:
        """The greedy policy alone: weights, architecture and the config that trained it."""
        self._refuse_non_finite()
        meta = {
            "kind": "policy",
            "architecture": self.q.architecture(),
            "config": self.experiment.to_tables(),
            "episodes": self.episode,
            "global_step": self.global_step,
        }
        save_checkpoint(path, {"q": self.q.state_dict()}, meta)

    def save(self) -> None:
        """Everything needed to continue this run bit-identically."""
        self._refuse_non_finite()
        tensors = {
            "q": self.q.state_dict(),
            "target": self.target.state_dict(),
            "learner": {k: torch.from_numpy(v.copy()) for k, v in self.learner.state().items()},
            "replay": {k: torch.from_numpy(v.copy()) for k, v in self.replay.arrays().items()},
            "torch_rng": torch.get_rng_state(),
        }
        meta = {
            "kind": "trainer",
            "architecture": self.q.architecture(),
            "config": self.experiment.to_tables(),
            "episode": self.episode,
            "global_step": self.global_step,
            "learner_steps": self.learner_steps,
            "adam_step": self.learner.adam_step,
            "epsilon": epsilon(self.cfg, self.global_step),
            "replay_position": self.replay.position,
            "replay_size": self.replay.size,
            "rng": self.rng.bit_generator.state,
            "env_rng": self.env.np_random.bit_generator.state,
            "site_rng": self.site_rng.bit_generator.state,
            "evaluations": self.evaluations,
            "best_score": self.best_score,
        }
        save_checkpoint(self.out / "checkpoint.pt", tensors, meta)

    @classmethod
    def resume(cls, out: Path, episodes: int | None = None) -> Trainer:
        """Continue the run in ``out`` from its checkpoint (optionally to a new episode count)."""
        tensors, meta = load_checkpoint(Path(out) / "checkpoint.pt")
        if meta.get("kind") != "trainer":
            raise ValueError(f"{out}/checkpoint.pt is not a trainer checkpoint")
        experiment = experiment_from_meta(meta["config"], f"{out}/checkpoint.pt")
        if episodes is not None:
            experiment = experiment.with_settings(**{"algorithm.episodes": episodes})
        self = cls(experiment, out)
        self.q.load_state_dict(tensors["q"])
        self.target.load_state_dict(tensors["target"])
        learner = tensors["learner"] if "learner" in tensors else tensors["adam"]  # "adam" before the memo
        self.learner.restore({k: v.numpy() for k, v in learner.items()}, meta["adam_step"])
        self.replay.restore(
            {k: v.numpy() for k, v in tensors["replay"].items()}, meta["replay_position"], meta["replay_size"]
        )
        torch.set_rng_state(tensors["torch_rng"])
        self.rng.bit_generator.state = meta["rng"]
        self.env.np_random.bit_generator.state = meta["env_rng"]
        if "site_rng" in meta:
            self.site_rng.bit_generator.state = meta["site_rng"]
        self.episode, self.global_step = meta["episode"], meta["global_step"]
        self.learner_steps = meta["learner_steps"]
        self.evaluations = list(meta["evaluations"])
        self.best_score = meta.get("best_score")
        return self


def _initial_weights(spec: str, member: int, architecture: dict[str, Any]) -> dict[str, torch.Tensor]:
    """The weights of network ``member`` of policy ``spec``, which must be of ``architecture``."""
    nets, _ = networks_from_checkpoint(checkpoint_file(spec))
    if member > len(nets):
        raise ValueError(f"[init] policy {spec!r} holds {len(nets)} network(s); member {member} is not one")
    net = nets[member - 1]
    if net.architecture() != architecture:
        raise ValueError(f"[init] policy {spec!r} is a network {net.architecture()}, not this experiment's "
                         f"[network] {architecture}")
    return net.state_dict()


def _hall_moments(hall: Hall | None, seed: int, seconds: float):
    """The site's moments (None without a site); the hall extra (JuPedSim) runs them."""
    if hall is None:
        return None
    from pepper_mj.hall.moments import HallMoments

    return HallMoments(hall, seed, seconds)


def _tensorboard(out: Path):
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:  # tensorboard is an optional extra
        return None
    return SummaryWriter(str(out))
