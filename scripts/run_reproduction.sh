#!/usr/bin/env bash
# The runs behind docs/reproduction.md (3 seeds each), the paper's headline tables first;
# resumable: finished runs are skipped.   bash scripts/run_reproduction.sh [WORKERS]
set -euo pipefail
cd "$(dirname "$0")/.."
configs=training/configs
.venv/bin/pepper-mj sweep --seeds 0 1 2 --workers "${1:-2}" --out results/reproduction \
  --config $configs/paper_best.toml $configs/paper_table7_relu.toml $configs/paper_table10_leaky.toml \
           $configs/paper_table11_activations.toml $configs/paper_grid.toml
.venv/bin/python -m pepper_mj_training.reproduction --sweeps results/paper_best_10seeds results/reproduction --out docs/reproduction.md
