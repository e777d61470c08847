"""Ship trained runs as builtin:default: an ensemble of their policies, configs, curves, evaluation.

    .venv/bin/python scripts/ship_default.py SOURCE [SOURCE ...] [--checkpoint best.pt] [--seed 2027] [--out DIR]

A SOURCE is a run folder, whose CHECKPOINT becomes one member, or a policy
file written by this script (a shipped ensemble), whose members are all kept.
The members (one architecture) make up DIR/default.pt (default: the package's
pepper_mj/policies/), whose policy averages their Q-values. Each member's
config and curves go beside it as default-N.toml and default-N-curves.png
(default-curves.png is the first member's). The file is then evaluated over
the paper's protocol (5 x 200 episodes) on evaluation seed SEED, which neither
training nor checkpoint selection used, into default.json.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from pathlib import Path

from pepper_mj_training.config import experiment_from_meta, experiment_toml

from pepper_mj.evaluation import evaluate
from pepper_mj.files import atomic_write_bytes, atomic_write_text
from pepper_mj.policy import SHIPPED, load
from pepper_mj.qnetwork import load_checkpoint, save_checkpoint
from pepper_mj.report import table_v
from pepper_mj.worlds import WorldSpec


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("sources", type=Path, nargs="+", help="run folders or shipped policy files")
    parser.add_argument("--checkpoint", default="best.pt")
    parser.add_argument("--seed", type=int, default=2027)
    parser.add_argument("--out", type=Path, default=SHIPPED, help="where to write (default: the package's policies/)")
    args = parser.parse_args()
    members = [member for source in args.sources for member in _members(source, args.checkpoint)]
    if len({json.dumps(m.architecture) for m in members}) != 1:
        raise SystemExit("the members must share one architecture")
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    for i, member in enumerate(members, start=1):  # written before default.pt: a source may live in out
        recipe = experiment_from_meta(member.meta["config"], f"member {i}")
        atomic_write_text(out / f"default-{i}.toml", experiment_toml(recipe))
        atomic_write_bytes(out / f"default-{i}-curves.png", member.curves)
    atomic_write_bytes(out / "default-curves.png", members[0].curves)
    for stale in (*out.glob("default-*.toml"), *out.glob("default-*-curves.png")):  # a larger ensemble's
        if int(stale.name.split("-")[1].split(".")[0]) > len(members):
            stale.unlink()
    meta = {"kind": "policy", "architecture": members[0].architecture, "members": [m.meta for m in members]}
    save_checkpoint(out / "default.pt", {"ensemble": [m.weights for m in members]}, meta)
    shipped = load("builtin:default" if out.resolve() == SHIPPED else str(out / "default.pt"))
    result = evaluate(shipped, WorldSpec("panorama"), 200, seed=args.seed, progress=False)
    atomic_write_text(out / "default.json", json.dumps(result.to_json(), indent=2) + "\n")
    print(table_v(result))


@dataclass
class Member:
    weights: dict
    architecture: dict
    meta: dict  # run, checkpoint, episodes, config
    curves: bytes  # the run's curves.png


def _members(source: Path, checkpoint: str) -> list[Member]:
    if source.is_dir():
        tensors, meta = load_checkpoint(source / checkpoint)
        info = {"run": source.name, "checkpoint": checkpoint, "episodes": meta["episodes"], "config": meta["config"]}
        return [Member(tensors["q"], meta["architecture"], info, _curves(source / "curves.png"))]
    tensors, meta = load_checkpoint(source)
    if "ensemble" not in tensors:
        raise SystemExit(f"{source} is neither a run folder nor a policy file written by this script")
    return [
        Member(weights, meta["architecture"], info, _curves(source.parent / f"default-{i}-curves.png"))
        for i, (weights, info) in enumerate(zip(tensors["ensemble"], meta["members"], strict=True), start=1)
    ]


def _curves(path: Path) -> bytes:
    if not path.is_file():
        raise SystemExit(f"{path} is missing: each member ships with its training curves")
    return path.read_bytes()


if __name__ == "__main__":
    main()
