"""The paper's Table V as committed is what the code trains: ``paper_best`` seed 0, retrained from
its config, gives its committed evaluation (slow: a 10 000-episode run, about two minutes)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
COMMITTED = ROOT / "results" / "paper_best_10seeds" / "paper_best-seed0" / "evaluation.json"


@pytest.mark.slow
def test_paper_best_seed_0_retrains_to_its_committed_evaluation(tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, "-m", "pepper_mj", "sweep", "--config",
                           str(ROOT / "training" / "configs" / "paper_best.toml"), "--seeds", "0", "--engine",
                           "serial", "--out", str(tmp_path)], capture_output=True, text=True, timeout=1800)
    assert done.returncode == 0, done.stderr[-3000:]
    retrained = json.loads((tmp_path / "paper_best-seed0" / "evaluation.json").read_text())
    committed = json.loads(COMMITTED.read_text())
    assert retrained["env_steps"] == committed["env_steps"]
    for key in ("scenarios", "total", "positive_reward_rate", "seed", "episodes_per_scenario"):
        assert retrained["evaluation"][key] == committed["evaluation"][key], key
