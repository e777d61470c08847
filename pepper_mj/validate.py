"""``pepper-mj validate``: sim-to-sim validation of a policy, panorama against MuJoCo.

The same policy, the same scenes (paper scenarios or a scene file's
families, the same episode seeds) in both worlds; beside it the baselines
(scripted, random, basic-awareness) in MuJoCo. Writes ``results.json``
(both evaluations as evaluation JSON, docs/architecture.md, and the gap),
``baselines.json`` (success and time to interaction of the policy and each
baseline in MuJoCo), ``report.md``, ``report.html`` and the plots.
"""

from __future__ import annotations

import functools
import html
import io
import json
import math
from pathlib import Path
from typing import Any

from pepper_mj.engines import Engine
from pepper_mj.evaluation import Evaluation, evaluate, family_cases, paper_cases, world_options
from pepper_mj.files import FolderLock, staged_folder
from pepper_mj.policy import load
from pepper_mj.scenarios import SCENARIO_NAMES
from pepper_mj.worlds import make_world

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
    policy_spec: str,
    out: Path,
    episodes_per_scenario: int = 100,
    seed: int = 0,
    scenes: Path | None = None,
    baselines: tuple[str, ...] = BASELINES,
    progress: bool = True,
    families: list[str] | None = None,
    engine: Engine | None = None,
) -> dict[str, Any]:
    """Run the validation and write its files into ``out``; returns results.json's content.
    ``scenes`` is a scene file or a bundled name; ``families`` keeps some of its families."""
    if scenes is not None:
        from pepper_mj.scene_files import load_scene_file

        cases = family_cases(load_scene_file(scenes, families))
    else:
        cases = paper_cases()

    def run(spec: str, world: str) -> Evaluation:
        return evaluate(load(spec), functools.partial(make_world, world), world, episodes_per_scenario,
                        seed, progress=progress, cases=cases, engine=engine)

    with FolderLock(out), staged_folder(out, stale=STALE_VIDEOS, last=("report.md", "report.html")) as stage:
        panorama = run(policy_spec, "panorama")
        mujoco = run(policy_spec, "mujoco")
        others = [run(spec, "mujoco") for spec in baselines if spec != policy_spec]
        gap = {str(k): panorama.scenarios[k].success_rate - mujoco.scenarios[k].success_rate
               for k in panorama.scenarios}
        gap["total"] = panorama.success_rate - mujoco.success_rate
        results = {"panorama": panorama.to_json(), "mujoco": mujoco.to_json(), "gap": gap}
        baselines_json = {e.policy: _comparison_row(e) for e in [mujoco, *others]}
        videos = _videos(policy_spec, cases, seed, stage)
        markdown = _markdown(policy_spec, panorama, mujoco, others, gap, videos)
        (stage / "success.png").write_bytes(_plot(panorama, mujoco, others))
        (stage / "results.json").write_text(json.dumps(results, indent=2) + "\n")
        (stage / "baselines.json").write_text(json.dumps(baselines_json, indent=2) + "\n")
        (stage / "report.md").write_text(markdown)
        (stage / "report.html").write_text(_html(markdown))
    return results


def _label(key: Any) -> str:
    return f"{key}: {SCENARIO_NAMES[key]}" if isinstance(key, int) else str(key)


def _videos(spec: str, cases, seed: int, out: Path) -> dict[Any, tuple[str, int]]:
    """One MuJoCo video per case: its first evaluation episode."""
    from pepper_mj.evaluation import episode_seed
    from pepper_mj.report import write_episode_video

    videos = {}
    policy = load(spec)
    for case in cases:
        env = make_world("mujoco", render_mode="rgb_array", **world_options(policy))
        try:
            s = episode_seed(seed, case.seed_key, 0)
            path = out / f"episode-{case.key}.mp4"
            frames = write_episode_video(path, env, policy, s, case.options(s))
            name = path.name if path.exists() else path.with_suffix(".gif").name
            videos[case.key] = (name, frames)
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
    spec: str, panorama: Evaluation, mujoco: Evaluation, others: list[Evaluation], gap: dict, videos: dict
) -> str:
    lines = [
        f"# Sim-to-sim validation of `{spec}`",
        "",
        f"{panorama.episodes_per_scenario} episodes per scenario, evaluation seed {panorama.seed}; the same scenes "
        "in both worlds. Success with its 95 % Wilson interval.",
        "",
        "## Success, panorama against MuJoCo",
        "",
        "| scenario | panorama | MuJoCo | gap (points) | MuJoCo mean steps | MuJoCo robot seconds "
        "| paper Table IX real robot |",
        "|---|---|---|---|---|---|---|",
    ]
    for key, p in panorama.scenarios.items():
        m = mujoco.scenarios[key]
        real = PAPER_TABLE_IX_REAL_S.get(key) if isinstance(key, int) else None
        lines.append(
            f"| {_label(key)} | {_rate(p)} | {_rate(m)} | {100 * gap[str(key)]:+.1f} | {m.mean_steps:.1f} | "
            f"{m.mean_robot_seconds:.1f} s | {f'{real:.1f} s' if real else '—'} |"
        )
    lines.append(
        f"| **total** | {100 * panorama.success_rate:.1f} % | {100 * mujoco.success_rate:.1f} % | "
        f"{100 * gap['total']:+.1f} | | | |"
    )
    lines += ["", "![success](success.png)", "", "## One episode per scenario in MuJoCo", ""]
    lines += [f"- {_label(key)}: [{name}]({name}) ({frames} frames)" for key, (name, frames) in videos.items()]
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


def _html(markdown: str) -> str:
    """A self-contained HTML page of the Markdown report (tables and images; no external assets)."""
    body, table = [], []

    def flush() -> None:
        if table:
            rows = [r for r in table if not set(r.replace("|", "").strip()) <= {"-"}]
            cells = [[html.escape(c.strip()).replace("`", "") for c in r.strip().strip("|").split("|")] for r in rows]
            head = "".join(f"<th>{c}</th>" for c in cells[0])
            rest = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in cells[1:])
            body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{rest}</tbody></table>")
            table.clear()

    for line in markdown.splitlines():
        if line.startswith("|"):
            table.append(line)
            continue
        flush()
        if line.startswith("# "):
            body.append(f"<h1>{html.escape(line[2:]).replace('`', '')}</h1>")
        elif line.startswith("## "):
            body.append(f"<h2>{html.escape(line[3:])}</h2>")
        elif line.startswith("!["):
            alt, src = line[2:].split("](")
            body.append(f'<img alt="{html.escape(alt)}" src="{html.escape(src.rstrip(")"))}">')
        elif line.strip():
            body.append(f"<p>{html.escape(line)}</p>")
    flush()
    style = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto}table{border-collapse:collapse}"
             "td,th{border:1px solid #ccc;padding:3px 8px}img{max-width:100%}")
    return f"<!doctype html><html><head><meta charset='utf-8'><title>validation</title><style>{style}</style>" \
           f"</head><body>{''.join(body)}</body></html>\n"


def _plot(panorama: Evaluation, mujoco: Evaluation, others: list[Evaluation]) -> bytes:
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    keys = list(panorama.scenarios)
    series = [("panorama", panorama), ("MuJoCo", mujoco)] + [(f"{e.policy} (MuJoCo)", e) for e in others]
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
