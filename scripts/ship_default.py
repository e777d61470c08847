"""Ship trained runs as builtin:default: an ensemble of their policies, configs, curves, evaluation.

    .venv/bin/python scripts/ship_default.py RUN_DIR [RUN_DIR ...] [--checkpoint best.pt] [--seed 2027]

Each RUN_DIR/CHECKPOINT (one architecture) becomes a member of
pepper_mj/policies/default.pt, whose policy averages the members' Q-values;
RUN_DIR/config.toml and RUN_DIR/curves.png are copied beside it as
default-N.toml and default-N-curves.png (default-curves.png is the first
run's). The shipped file is then evaluated over the paper's protocol
(5 x 200 episodes) on evaluation seed SEED, which neither training nor
checkpoint selection used, into default.json.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from pepper_mj.evaluation import evaluate
from pepper_mj.files import atomic_write_text
from pepper_mj.policy import SHIPPED, load
from pepper_mj.qnetwork import load_checkpoint, save_checkpoint
from pepper_mj.report import table_v
from pepper_mj.worlds.panorama import PanoramaEnv


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", type=Path, nargs="+")
    parser.add_argument("--checkpoint", default="best.pt")
    parser.add_argument("--seed", type=int, default=2027)
    parser.add_argument("--out", type=Path, default=SHIPPED, help="where to write (default: the package's policies/)")
    args = parser.parse_args()
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    members, metas = [], []
    for i, run in enumerate(args.runs, start=1):
        tensors, meta = load_checkpoint(run / args.checkpoint)
        members.append(tensors["q"])
        metas.append({"run": run.name, "checkpoint": args.checkpoint, "episodes": meta["episodes"],
                      "config": meta["config"]})
        shutil.copyfile(run / "config.toml", out / f"default-{i}.toml")
        shutil.copyfile(run / "curves.png", out / f"default-{i}-curves.png")
    architectures = {json.dumps(load_checkpoint(r / args.checkpoint)[1]["architecture"]) for r in args.runs}
    if len(architectures) != 1:
        raise SystemExit("the members must share one architecture")
    shutil.copyfile(args.runs[0] / "curves.png", out / "default-curves.png")
    meta = {"kind": "policy", "architecture": json.loads(architectures.pop()), "members": metas}
    save_checkpoint(out / "default.pt", {"ensemble": members}, meta)
    result = evaluate(load(str(out / "default.pt")), PanoramaEnv, "panorama", 200, seed=args.seed, progress=False)
    atomic_write_text(out / "default.json", json.dumps(result.to_json(), indent=2) + "\n")
    print(table_v(result))


if __name__ == "__main__":
    main()
