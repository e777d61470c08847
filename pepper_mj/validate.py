"""``pepper-mj validate``: sim-to-sim validation of a policy, panorama against MuJoCo.

The same policy, the same scenes (paper scenarios or a scene file's
families, the same episode seeds) in both worlds; with acoustic hearing, the
MuJoCo world twice, hearing by the model and by its microphones. Beside it the
baselines (scripted, random, basic-awareness) in the MuJoCo world asked for.
Writes ``results.json`` (the evaluations as evaluation JSON,
docs/architecture.md, and the gap),
``baselines.json`` (success and time to interaction of the policy and each
baseline in MuJoCo), ``report.md``, ``report.html`` and the plots.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pepper_mj.engines import Engine
from pepper_mj.evaluation import Evaluation, Record, evaluate
from pepper_mj.files import FolderLock, staged_folder
from pepper_mj.policy import Policy, load
from pepper_mj.report import markdown_html, write_episode_video
from pepper_mj.scenes.cases import Case, episode_seed, paper_cases
from pepper_mj.scenes.scene import SCENARIO_NAMES
from pepper_mj.worlds import WorldSpec

BASELINES = ("builtin:scripted", "builtin:basic-awareness", "builtin:random")
STALE_VIDEOS = ("episode-*.mp4", "episode-*.gif")
"""An earlier report's videos, removed when the new report has none of that name."""
PAPER_TABLE_IX_REAL_S = {1: 29.28, 2: 16.79, 3: 31.46, 4: 16.14}  # the paper's real-robot seconds


def wilson(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The 95 % Wilson score interval of a success rate."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def _rate(stats) -> str:
    low, high = wilson(stats.successes, stats.episodes)
    return f"{100 * stats.success_rate:.1f} % [{100 * low:.1f}, {100 * high:.1f}]"


def validate(
    policy: Policy,
    out: Path,
    episodes_per_scenario: int = 100,
    seed: int = 0,
    cases: Sequence[Case] | None = None,
    world: WorldSpec | None = None,
    baselines: tuple[str, ...] = BASELINES,
    progress: bool = True,
    engine: Engine | None = None,
) -> dict[str, Any]:
    """Run the validation of ``policy`` over ``cases`` (default: the paper's scenarios) in the MuJoCo
    ``world`` (default: its defaults) and the panorama with the same options, and write its files
    into ``out``; returns results.json's content."""
    cases = list(cases) if cases is not None else paper_cases()
    mujoco_world = world or WorldSpec("mujoco")
    acoustic = mujoco_world.options.hearing == "acoustic"
    model_options = dataclasses.replace(mujoco_world.options, hearing="model")
    panorama_world = WorldSpec("panorama", options=model_options)

    def run(subject: Policy, world: WorldSpec) -> Evaluation:
        return evaluate(subject, world, episodes_per_scenario, seed, progress=progress, cases=cases, engine=engine)

    with FolderLock(out), staged_folder(out, stale=STALE_VIDEOS, last=("report.md", "report.html")) as stage:
        panorama = run(policy, panorama_world)
        model = run(policy, dataclasses.replace(mujoco_world, options=model_options)) if acoustic else None
        mujoco = run(policy, mujoco_world)
        others = [run(load(spec), mujoco_world) for spec in baselines if spec != policy.spec]
        gap = {str(k): panorama.scenarios[k].success_rate - mujoco.scenarios[k].success_rate
               for k in panorama.scenarios}
        gap["total"] = panorama.success_rate - mujoco.success_rate
        results = {"panorama": panorama.to_json(), "mujoco": mujoco.to_json(), "gap": gap}
        if model is not None:
            results["mujoco_model_hearing"] = model.to_json()
        baselines_json = {e.policy: _comparison_row(e) for e in [mujoco, *others]}
        videos = episode_videos(policy, mujoco_world, cases, seed, stage)
        markdown = _markdown(policy.spec, panorama, mujoco, others, gap, videos, model)
        (stage / "success.png").write_bytes(_plot(panorama, mujoco, others, model))
        (stage / "results.json").write_text(json.dumps(results, indent=2) + "\n")
        (stage / "baselines.json").write_text(json.dumps(baselines_json, indent=2) + "\n")
        (stage / "report.md").write_text(markdown)
        (stage / "report.html").write_text(markdown_html(markdown, f"Sim-to-sim validation of {policy.spec}"))
    return results


def _label(key: Any) -> str:
    return f"{key}: {SCENARIO_NAMES[key]}" if isinstance(key, int) else str(key)


def episode_videos(policy: Policy, world: WorldSpec, cases: Sequence[Case], seed: int, out: Path
                   ) -> dict[Any, tuple[str, Record]]:
    """One MuJoCo video per case, of its evaluation episode 0: the same world spec and seed, replayed
    with a camera (one renderer for all). Returns each case's file name and the replayed record."""
    videos = {}
    env = world.for_policy(policy).make(render_mode="rgb_array")
    try:
        for case in cases:
            s = episode_seed(seed, case.seed_key, 0)
            path, record = write_episode_video(out / f"episode-{case.key}.mp4", env, policy, s, case.options(s))
            videos[case.key] = (path.name, record)
    finally:
        env.close()
    return videos


def pooled_time_to_interaction(evaluation: Evaluation) -> float | None:
    """Mean robot seconds to a right interaction, over every such episode of every scenario."""
    stats = evaluation.scenarios.values()
    count = sum(s.interactions for s in stats)
    return sum(s.interaction_seconds for s in stats) / count if count else None


def _comparison_row(evaluation: Evaluation) -> dict[str, Any]:
    return {
        "success_rate": evaluation.success_rate,
        "interactions": sum(s.interactions for s in evaluation.scenarios.values()),
        "mean_time_to_interaction_s": pooled_time_to_interaction(evaluation),
        "scenarios": {
            str(k): {"success_rate": s.success_rate, "mean_time_to_interaction_s": s.mean_time_to_interaction}
            for k, s in evaluation.scenarios.items()
        },
    }


def _seconds(value: float | None) -> str:
    return "—" if value is None else f"{value:.1f} s"


def _against_basic_awareness(mujoco: Evaluation, aware: Evaluation) -> list[str]:
    """The comparison a Pepper owner cares about: ours against what Pepper does by itself."""
    lines = [
        "",
        f"## `{mujoco.policy}` against `builtin:basic-awareness` (what Pepper does by itself)",
        "",
        "Same scenes in MuJoCo. Time to interaction: robot seconds from the start of an episode to the greeting, "
        "over the episodes that rightly ended in one.",
        "",
        "| scenario | success, ours | success, basic awareness | time to interaction, ours | "
        "time to interaction, basic awareness | better |",
        "|---|---|---|---|---|---|",
    ]

    def verdict(ours_rate, their_rate, ours_t, their_t) -> str:
        if abs(ours_rate - their_rate) > 1e-9:
            return "ours" if ours_rate > their_rate else "basic awareness"
        if ours_t is None or their_t is None or abs(ours_t - their_t) < 0.05:
            return "tie"
        return "ours (faster)" if ours_t < their_t else "basic awareness (faster)"

    for key, ours in mujoco.scenarios.items():
        theirs = aware.scenarios[key]
        ours_t, their_t = ours.mean_time_to_interaction, theirs.mean_time_to_interaction
        lines.append(
            f"| {_label(key)} | {_rate(ours)} | {_rate(theirs)} | {_seconds(ours_t)} | {_seconds(their_t)} | "
            f"{verdict(ours.success_rate, theirs.success_rate, ours_t, their_t)} |"
        )
    ours_t, their_t = pooled_time_to_interaction(mujoco), pooled_time_to_interaction(aware)
    lines.append(
        f"| **total** | {100 * mujoco.success_rate:.1f} % | {100 * aware.success_rate:.1f} % | {_seconds(ours_t)} | "
        f"{_seconds(their_t)} | {verdict(mujoco.success_rate, aware.success_rate, ours_t, their_t)} |"
    )
    return lines


def _markdown(
    spec: str, panorama: Evaluation, mujoco: Evaluation, others: list[Evaluation], gap: dict, videos: dict,
    model: Evaluation | None = None,
) -> str:
    """``model``: the MuJoCo world with model hearing, when ``mujoco`` hears acoustically."""
    name = "MuJoCo, acoustic hearing" if model is not None else "MuJoCo"
    lines = [
        f"# Sim-to-sim validation of `{spec}`",
        "",
        f"{panorama.episodes_per_scenario} episodes per scenario, evaluation seed {panorama.seed}; the same scenes "
        "in every world. Success with its 95 % Wilson interval.",
        "",
        "## Success, panorama against MuJoCo",
        "",
        f"| scenario | panorama |{' MuJoCo, model hearing |' if model is not None else ''} {name} | gap (points) "
        "| MuJoCo mean steps | MuJoCo robot seconds | paper Table IX real robot |",
        "|---|---|---|---|---|---|---|" + ("---|" if model is not None else ""),
    ]
    for key, p in panorama.scenarios.items():
        m = mujoco.scenarios[key]
        real = PAPER_TABLE_IX_REAL_S.get(key) if isinstance(key, int) else None
        middle = f" {_rate(model.scenarios[key])} |" if model is not None else ""
        lines.append(
            f"| {_label(key)} | {_rate(p)} |{middle} {_rate(m)} | {100 * gap[str(key)]:+.1f} | {m.mean_steps:.1f} | "
            f"{m.mean_robot_seconds:.1f} s | {f'{real:.1f} s' if real else '—'} |"
        )
    middle = f" {100 * model.success_rate:.1f} % |" if model is not None else ""
    lines.append(
        f"| **total** | {100 * panorama.success_rate:.1f} % |{middle} {100 * mujoco.success_rate:.1f} % | "
        f"{100 * gap['total']:+.1f} | | | |"
    )
    lines += ["", "![success](success.png)", "", "## One episode per scenario in MuJoCo", "",
              "Each scenario's first evaluation episode, replayed with a camera.", ""]
    lines += [f"- {_label(key)}: {record[2]} after {record[0]} steps, {'a success' if record[3] else 'a failure'}: "
              f"[{name}]({name})" for key, (name, record) in videos.items()]
    lines += ["", "## Baselines in MuJoCo", ""]
    header = ["scenario", f"`{spec}`", *[f"`{e.policy}`" for e in others]]
    lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for key, m in mujoco.scenarios.items():
        cells = [_label(key), f"{_rate(m)}, {m.mean_robot_seconds:.1f} s"]
        cells += [f"{_rate(e.scenarios[key])}, {e.scenarios[key].mean_robot_seconds:.1f} s" for e in others]
        lines.append("| " + " | ".join(cells) + " |")
    total_cells = ["**total**", f"{100 * mujoco.success_rate:.1f} %"]
    total_cells += [f"{100 * e.success_rate:.1f} %" for e in others]
    lines += ["| " + " | ".join(total_cells) + " |"]
    aware = next((e for e in others if e.policy == "builtin:basic-awareness"), None)
    if aware is not None:
        lines += _against_basic_awareness(mujoco, aware)
    lines += ["", "## How episodes ended in MuJoCo (failure taxonomy)", ""]
    outcomes = sorted({o for s in mujoco.scenarios.values() for o in s.outcomes})
    lines += ["| scenario | " + " | ".join(str(o) for o in outcomes) + " |", "|" + "---|" * (len(outcomes) + 1)]
    for key, m in mujoco.scenarios.items():
        lines.append(f"| {_label(key)} | " + " | ".join(str(m.outcomes.get(o, 0)) for o in outcomes) + " |")
    return "\n".join(lines) + "\n"


def _plot(panorama: Evaluation, mujoco: Evaluation, others: list[Evaluation], model: Evaluation | None = None) -> bytes:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    keys = list(panorama.scenarios)
    series = [("panorama", panorama)]
    if model is not None:
        series += [("MuJoCo, model hearing", model), ("MuJoCo, acoustic hearing", mujoco)]
    else:
        series += [("MuJoCo", mujoco)]
    series += [(f"{e.policy} (MuJoCo)", e) for e in others]
    fig = Figure(figsize=(10, 4), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    width = 0.8 / len(series)
    x = np.arange(len(keys))
    for i, (label, evaluation) in enumerate(series):
        rates = [100 * evaluation.scenarios[k].success_rate for k in keys]
        ax.bar(x + (i - (len(series) - 1) / 2) * width, rates, width, label=label)
    ax.set_xticks(x, [str(k) for k in keys], rotation=20 if any(isinstance(k, str) for k in keys) else 0, fontsize=8)
    ax.set_ylabel("success (%)")
    ax.set_ylim(0, 105)
    ax.legend(fontsize=8, loc="lower left")
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return buffer.getvalue()
