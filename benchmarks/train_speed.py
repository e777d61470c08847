"""Training speed: our Double DQN trainer against stable-baselines3's DQN, one after the other.

Same env (the panorama, 300-step limit), same network (6-200-100-9, sigmoid)
and Table III's hyper-parameters (Adam 1e-3, gamma 0.9, replay 3000, learning
from 3000 transitions, batch 128, target copy every 100 updates, one update per
env step). SB3's DQN target is plain DQN (max over the target net), one fewer
forward pass per update than Double DQN. Both run with one torch thread and
one BLAS thread.

Prints, for each: env steps/s while learning, updates/s of the update alone (a fresh minibatch each),
and wall time (and env steps) until a greedy evaluation (20 episodes per
scenario, evaluated every --eval-every env steps, evaluation time excluded)
reaches 95 % success; then the ratios. Finally the wall time of `paper_best`
(10 000 episodes) with our trainer.

    .venv/bin/python benchmarks/train_speed.py [--budget-steps 150000] [--skip-paper-best] [--smoke]

``--smoke`` runs every measurement at a size of seconds (the tests run it); its figures mean nothing.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from common import machine

from pepper_mj.threads import single_thread

single_thread()

import gymnasium as gym  # noqa: E402
import torch  # noqa: E402
from pepper_mj_training.config import Experiment, load_experiment  # noqa: E402
from pepper_mj_training.trainer import Trainer  # noqa: E402

from pepper_mj.evaluation import evaluate  # noqa: E402
from pepper_mj.policy import Policy  # noqa: E402
from pepper_mj.qnetwork import QNetwork  # noqa: E402
from pepper_mj.worlds import WorldSpec  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
TARGET = 0.95
EVAL_SEED = 777


def greedy_success(policy: Policy, episodes: int) -> float:
    return evaluate(policy, WorldSpec("panorama"), episodes, seed=EVAL_SEED, progress=False).success_rate


class SB3Policy(Policy):
    """An SB3 model (deterministic predict) as our Policy: the paper's state, no memory."""

    spec = "sb3-dqn"
    memory = False

    def __init__(self, model) -> None:
        self.model = model

    def act(self, obs):
        return int(self.model.predict(obs, deterministic=True)[0])

    def act_batch(self, obs):
        return self.model.predict(obs, deterministic=True)[0]


def ours(experiment: Experiment, budget: int, eval_every: int, eval_episodes: int) -> dict:
    """Our trainer, evaluated greedily every ``eval_every`` env steps (evaluation time excluded)."""
    cfg = experiment.algorithm
    trainer = Trainer(experiment.with_settings(**{"algorithm.episodes": 10**8}), Path(tempfile.mkdtemp()))
    clock = {"eval": 0.0, "next_eval": eval_every, "reached": None, "learn_start": None}
    started = time.perf_counter()

    def after_episode(t: Trainer) -> bool:
        now = time.perf_counter()
        if clock["learn_start"] is None and t.learner_steps > 0:
            clock["learn_start"] = (now - started - clock["eval"], t.global_step)
        if t.global_step >= clock["next_eval"]:
            clock["next_eval"] += eval_every
            success = greedy_success(t.policy, eval_episodes)
            clock["eval"] += time.perf_counter() - now
            if success >= TARGET:
                clock["reached"] = (now - started - clock["eval"], t.global_step)
                return True
        return t.global_step >= budget

    trainer.run(progress=False, tensorboard=False, callback=after_episode)
    train_wall = time.perf_counter() - started - clock["eval"]
    learn_wall = train_wall - clock["learn_start"][0]
    learn_steps = trainer.global_step - clock["learn_start"][1]
    start = time.perf_counter()
    for _ in range(500):  # as in training: a fresh minibatch each time, a target sync every 100
        trainer.update()
    update_rate = 500 / (time.perf_counter() - start)
    batch = trainer.replay.sample(cfg.batch_size, trainer.rng)[:5]
    return {
        "steps_per_s": learn_steps / learn_wall,
        "updates_per_s": update_rate,
        "reached": clock["reached"],
        "torch_updates_per_s": torch_autograd_updates_per_s(experiment, batch),
    }


def sb3(experiment: Experiment, budget: int, eval_every: int, eval_episodes: int) -> dict:
    from stable_baselines3 import DQN

    cfg = experiment.algorithm
    env = gym.wrappers.TimeLimit(WorldSpec("panorama", experiment.world).make(), experiment.world.max_episode_steps)
    model = DQN(
        "MlpPolicy",
        env,
        learning_rate=cfg.learning_rate,
        buffer_size=cfg.buffer_size,
        learning_starts=cfg.learning_starts,
        batch_size=cfg.batch_size,
        gamma=cfg.gamma,
        train_freq=1,
        gradient_steps=1,
        target_update_interval=cfg.target_update,  # SB3 counts env steps; at one update per step the same
        exploration_initial_eps=cfg.epsilon_start,
        exploration_final_eps=cfg.epsilon_end,
        exploration_fraction=min(1.0, 5 * cfg.epsilon_decay_steps / budget),  # linear; SB3 has no exponential
        policy_kwargs=dict(net_arch=list(experiment.network.hidden), activation_fn=torch.nn.Sigmoid),
        seed=cfg.seed,
        device="cpu",
        verbose=0,
    )
    wall, learn_time, learn_steps, reached, done = 0.0, 0.0, 0, None, 0
    while done < budget:
        start = time.perf_counter()
        model.learn(eval_every, reset_num_timesteps=False)
        elapsed = time.perf_counter() - start
        done += eval_every
        wall += elapsed
        if done > cfg.learning_starts + eval_every:
            learn_time += elapsed
            learn_steps += eval_every
        if greedy_success(SB3Policy(model), eval_episodes) >= TARGET:
            reached = (wall, done)
            break
    start = time.perf_counter()
    model.train(gradient_steps=500, batch_size=cfg.batch_size)
    update_rate = 500 / (time.perf_counter() - start)
    return {"steps_per_s": learn_steps / max(learn_time, 1e-9), "updates_per_s": update_rate, "reached": reached}


def torch_autograd_updates_per_s(experiment: Experiment, batch, updates: int = 500) -> float:
    """The same Double DQN update with torch autograd and torch.optim.Adam, for reference."""
    import torch.nn.functional as F

    cfg, net = experiment.algorithm, experiment.network
    online, target = QNetwork(net.hidden, net.activation), QNetwork(net.hidden, net.activation)
    optimizer = torch.optim.Adam(online.parameters(), lr=cfg.learning_rate)
    obs, actions, rewards, next_obs, terminals = (torch.from_numpy(np.asarray(a)) for a in batch)

    def update() -> None:
        with torch.no_grad():
            next_actions = online(next_obs).argmax(1, keepdim=True)
            y = rewards + cfg.gamma * (1 - terminals) * target(next_obs).gather(1, next_actions).squeeze(1)
        loss = F.mse_loss(online(obs).gather(1, actions.unsqueeze(1)).squeeze(1), y)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()

    for _ in range(20):
        update()
    start = time.perf_counter()
    for _ in range(updates):
        update()
    return updates / (time.perf_counter() - start)


PRODUCT = """
import sys, time
import numpy as np
from threadpoolctl import threadpool_limits
threadpool_limits(1)
if sys.argv[1] == "warm":
    from pepper_mj.threads import _warm_up_openblas
    _warm_up_openblas()
h, w = np.ones((256, 200), np.float32), np.ones((200, 100), np.float32)
for _ in range(50):
    h @ w
start = time.perf_counter()
for _ in range(2000):
    h @ w
print((time.perf_counter() - start) / 2000 * 1e6)
"""


def openblas_product_us(mode: str) -> float:
    """The learner's largest product (256 x 200 x 100, float32, one thread) in a fresh process."""
    done = subprocess.run([sys.executable, "-c", PRODUCT, mode], capture_output=True, text=True, check=True)
    return float(done.stdout)


def _reached(r) -> str:
    return "not within budget" if r is None else f"{r[0]:.0f} s wall, {r[1]:,} env steps"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--budget-steps", type=int, default=150_000, help="env steps per learner (default 150k)")
    parser.add_argument("--eval-every", type=int, default=5000, help="env steps between greedy evaluations")
    parser.add_argument("--skip-paper-best", action="store_true", help="skip the 10 000-episode paper_best run")
    parser.add_argument("--smoke", action="store_true", help="tiny sizes, to check the script runs")
    args = parser.parse_args()
    eval_episodes = 20
    (paper_best,) = load_experiment(ROOT / "training/configs/paper_best.toml")
    cfg = paper_best.with_settings(**{"run.eval_every": 0, "run.checkpoint_every": 0})
    if args.smoke:  # learning starts after 3000 steps: a budget just past it, one evaluation
        args.budget_steps, args.eval_every, args.skip_paper_best, eval_episodes = 5000, 1000, True, 1
    print(f"machine: {machine()}; torch {torch.__version__}, 1 thread")
    cold, warm = openblas_product_us("cold"), openblas_product_us("warm")
    print(f"256x200x100 float32 product, fresh process: {cold:.0f} us; after threads._warm_up_openblas: "
          f"{warm:.0f} us ({cold / warm:.2f}x)")
    mine = ours(cfg, args.budget_steps, args.eval_every, eval_episodes)
    print(f"ours (Double DQN):  {mine['steps_per_s']:8.0f} env steps/s learning, "
          f"{mine['updates_per_s']:7.0f} updates/s, to {TARGET:.0%}: {_reached(mine['reached'])}")
    print(f"  the same update with torch autograd + torch.optim.Adam: {mine['torch_updates_per_s']:7.0f} updates/s")
    theirs = sb3(cfg, args.budget_steps, args.eval_every, eval_episodes)
    print(f"SB3 DQN:            {theirs['steps_per_s']:8.0f} env steps/s learning, "
          f"{theirs['updates_per_s']:7.0f} updates/s, to {TARGET:.0%}: {_reached(theirs['reached'])}")
    print(f"ratio ours/SB3: env steps/s {mine['steps_per_s'] / theirs['steps_per_s']:.2f}x (target >= 3x), "
          f"updates/s {mine['updates_per_s'] / theirs['updates_per_s']:.2f}x")
    if mine["reached"] and theirs["reached"]:
        print(f"ratio SB3/ours wall time to {TARGET:.0%}: {theirs['reached'][0] / mine['reached'][0]:.2f}x")
    if not args.skip_paper_best:
        start = time.perf_counter()
        trainer = Trainer(cfg, Path(tempfile.mkdtemp()))
        trainer.run(progress=False, tensorboard=False)
        wall = time.perf_counter() - start
        print(f"paper_best (10 000 episodes, {trainer.global_step:,} env steps, {trainer.learner_steps:,} updates): "
              f"{wall:.0f} s wall (target <= 120 s)")


if __name__ == "__main__":
    main()
