"""``pepper-mj demo``: the main job, end to end, on what ships with the package."""

from __future__ import annotations

import json
import platform
import time
from pathlib import Path

from pepper_mj import __version__
from pepper_mj.checks import shown
from pepper_mj.evaluation import evaluate
from pepper_mj.files import FolderLock, atomic_write_bytes
from pepper_mj.policy import SHIPPED, load
from pepper_mj.report import comparison_markdown, demo_episode_png, table_v
from pepper_mj.validate import validate
from pepper_mj.worlds import WorldSpec

DEMO_POLICIES = ("builtin:default", "builtin:scripted")
DEMO_EPISODE_SCENARIO = 1
VALIDATION_EPISODES = 20


def run_demo(out: Path, episodes_per_scenario: int = 200, seed: int = 0, progress: bool = True) -> Path:
    """Evaluate the demo policies in the panorama, validate builtin:default in MuJoCo (a short
    sim-to-sim run with baselines and videos, in ``out/validation``) and write ``out/report.md``,
    holding ``out``'s lock throughout (another command writing there stops at once)."""
    with FolderLock(out):
        return _run_demo(out, episodes_per_scenario, seed, progress)


def _run_demo(out: Path, episodes_per_scenario: int, seed: int, progress: bool) -> Path:
    started = time.perf_counter()
    policies = [load(spec) for spec in DEMO_POLICIES]
    evaluations = []
    for policy in policies:
        evaluation = evaluate(policy, WorldSpec("panorama"), episodes_per_scenario, seed, progress=progress)
        print(table_v(evaluation), end="\n\n")
        evaluations.append(evaluation)
    episode_png = demo_episode_png(WorldSpec("panorama"), policies[0], DEMO_EPISODE_SCENARIO, seed)
    validation = validate(policies[0], out / "validation", VALIDATION_EPISODES, seed, progress=progress)
    elapsed = time.perf_counter() - started
    files: dict[str, bytes] = {"episode.png": episode_png, "default-curves.png": (SHIPPED / "default-curves.png")
                               .read_bytes()}
    for evaluation in evaluations:
        name = evaluation.policy.removeprefix("builtin:").replace("/", "_")
        files[f"evaluation-{name}.json"] = (json.dumps(evaluation.to_json(), indent=2) + "\n").encode()
    headline = (f"pepper_mj {__version__}, Python {platform.python_version()}, seed {seed}, "
                f"{episodes_per_scenario} episodes per scenario, {elapsed:.1f} s.")
    files["report.md"] = _report(headline, comparison_markdown(evaluations), validation).encode()
    for name, data in files.items():
        atomic_write_bytes(out / name, data)
    path = out / "report.md"
    print(f"wrote {shown(path)}")
    return path


def _report(headline: str, comparison: str, validation: dict) -> str:
    """The demo's report.md: the panorama's table, the training curves, the MuJoCo validation, one episode."""
    return "\n".join(
        [
            "# pepper_mj demo report",
            "",
            headline,
            "",
            "## Success per scenario (the paper's test protocol, Section IV.B.3)",
            "",
            comparison,
            "",
            "The paper's Table V column is its best DQN (200-100 neurons, sigmoid, 10 000 episodes).",
            "`builtin:default` is the Double DQN shipped with pepper_mj (docs/default-policy.md);",
            "`builtin:scripted` is the hand-written oracle that follows the paper's rules.",
            "",
            "## How `builtin:default` learned (the paper's Fig. 10 panels)",
            "",
            "![training curves](default-curves.png)",
            "",
            "## The same policy in the MuJoCo world (sim-to-sim)",
            "",
            f"{VALIDATION_EPISODES} episodes per scenario in each world, with the baselines, videos and a failure "
            "taxonomy: [validation/report.md](validation/report.md) ([HTML](validation/report.html)). Total "
            f"success: panorama {100 * validation['panorama']['total']['success_rate']:.1f} %, MuJoCo "
            f"{100 * validation['mujoco']['total']['success_rate']:.1f} %.",
            "",
            "Video of scenario 1 in MuJoCo (head camera, overview, panorama): "
            "[validation/episode-1.mp4](validation/episode-1.mp4)",
            "",
            f"## One episode: scenario {DEMO_EPISODE_SCENARIO}, `{DEMO_POLICIES[0]}`",
            "",
            "The panorama in the robot's body frame (the paper's Fig. 2): the blue rectangle is the camera view, "
            "dashed lines the head limits, grey dots faces, green dots bodies, the yellow line the sound's bearing.",
            "",
            "![one episode](episode.png)",
            "",
        ]
    )
