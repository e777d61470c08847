"""Fine-tuning to a site: wall time of `pepper-mj train --init builtin:default --hall HALL` (the recipe
training/configs/site.toml) on one core, beside the same recipe without the site (the peer: the
same start and episodes, every scene drawn as the default's training draws them).

Target: the fine-tuning takes at most 15 minutes (two runs side by side on two cores, one each).

    .venv/bin/python benchmarks/site_tuning.py [--hall corridor] [--episodes N] [--smoke]

``--smoke`` runs 150 episodes of each (the tests run it); its figures mean nothing.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from common import machine
from pepper_mj_training.commands import SITE_RECIPE
from pepper_mj_training.config import load_experiment
from pepper_mj_training.trainer import Trainer


def _timed(experiment, out: Path) -> float:
    start = time.perf_counter()
    Trainer(experiment, out).run(progress=False, tensorboard=False)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--hall", default="corridor")
    parser.add_argument("--episodes", type=int, help="episodes of each run (default: the recipe's)")
    parser.add_argument("--smoke", action="store_true", help="150 episodes of each, to check the script runs")
    args = parser.parse_args()
    (recipe,) = load_experiment(SITE_RECIPE)
    episodes = 150 if args.smoke else args.episodes or recipe.algorithm.episodes
    site = recipe.with_settings(**{"site.hall": args.hall, "algorithm.episodes": episodes})
    plain = site.with_settings(**{"site.hall": ""})
    print(f"machine: {machine()}")
    with tempfile.TemporaryDirectory() as folder:
        tuned = _timed(site, Path(folder) / "site")
        peer = _timed(plain, Path(folder) / "plain")
    full = tuned * recipe.algorithm.episodes / episodes
    print(f"{episodes} episodes from {recipe.init.policy}, {site.site.share:.0%} of them {args.hall}'s moments")
    print(f"site ({args.hall}): {tuned:7.1f} s wall (the recipe's {recipe.algorithm.episodes} episodes: "
          f"{full / 60:.1f} min; target <= 15)")
    print(f"plain:          {peer:7.1f} s wall")
    print(f"ratio site/plain: {tuned / peer:.2f}")


if __name__ == "__main__":
    main()
