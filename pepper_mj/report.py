"""Tables, pictures and Markdown reports of evaluations."""

from __future__ import annotations

import html
import io
from collections.abc import Sequence
from pathlib import Path
from xml.etree import ElementTree

import markdown
import numpy as np
from markdown.extensions import Extension
from markdown.treeprocessors import Treeprocessor

from pepper_mj import pepper
from pepper_mj.evaluation import Evaluation, Record, run_episode
from pepper_mj.policy import Policy
from pepper_mj.scenes.cases import episode_seed
from pepper_mj.scenes.scene import SCENARIO_NAMES
from pepper_mj.worlds import WorldSpec
from pepper_mj.worlds.panorama_drawing import PanoramaFigure

_SCENARIO_RATES, _TOTAL, _POSITIVE = pepper.PAPER_TABLE_V
PAPER_TABLE_V = {
    **{k: rate / 100 for k, rate in enumerate(_SCENARIO_RATES, start=1)},
    "total": _TOTAL / 100,
    "positive_reward_rate": _POSITIVE / 100,
}


def table_v(evaluation: Evaluation) -> str:
    """A plain-text table in the layout of the paper's Table V."""
    lines = [
        f"{evaluation.policy} in {evaluation.world.name} (seed {evaluation.seed})",
    ]
    width = max(10, *(len(str(k)) + 2 for k in evaluation.scenarios))
    lines.append(f"{'Scenario':<{width}}{'Success Counts':>16}{'Success Rate (%)':>18}{'Mean Steps':>12}")
    for k, s in evaluation.scenarios.items():
        counts = f"{s.successes}/{s.episodes}"
        lines.append(f"{k!s:<{width}}{counts:>16}{100 * s.success_rate:>18.1f}{s.mean_steps:>12.1f}")
    total = f"{evaluation.successes}/{evaluation.episodes}"
    lines.append(f"{'Total':<{width}}{total:>16}{100 * evaluation.success_rate:>18.1f}")
    lines.append(f"Positive Reward Rate (%): {100 * evaluation.positive_reward_rate:.1f}")
    return "\n".join(lines)


def comparison_markdown(evaluations: Sequence[Evaluation], paper: dict | None = PAPER_TABLE_V) -> str:
    """A Markdown table: success rate per scenario for several policies (and the paper's Table V)."""
    header = ["Scenario", *[f"`{e.policy}` ({e.world.name})" for e in evaluations]]
    if paper is not None:
        header.append("paper Table V")
    rows = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for k in sorted(evaluations[0].scenarios):
        cells = [f"{k}: {SCENARIO_NAMES.get(k, '')}"]
        for e in evaluations:
            s = e.scenarios[k]
            cells.append(f"{s.successes}/{s.episodes} ({100 * s.success_rate:.1f}%), {s.mean_steps:.1f} steps")
        if paper is not None:
            cells.append(f"{100 * paper[k]:.1f}%")
        rows.append("| " + " | ".join(cells) + " |")
    total = ["**Total**", *[f"{e.successes}/{e.episodes} ({100 * e.success_rate:.1f}%)" for e in evaluations]]
    prr = ["Positive reward rate", *[f"{100 * e.positive_reward_rate:.1f}%" for e in evaluations]]
    if paper is not None:
        total.append(f"{100 * paper['total']:.1f}%")
        prr.append(f"{100 * paper['positive_reward_rate']:.1f}%")
    rows += ["| " + " | ".join(total) + " |", "| " + " | ".join(prr) + " |"]
    return "\n".join(rows)


def episode_frames(env, policy: Policy, scenario: int, seed: int) -> list[np.ndarray]:
    """Play one episode in an ``rgb_array`` env and return a frame per step (and the start)."""
    frames: list[np.ndarray] = []
    run_episode(env, policy, seed, {"scenario": scenario}, watch=lambda: frames.append(env.render()))
    return frames


def filmstrip_png(frames: Sequence[np.ndarray], columns: int = 2, max_frames: int = 6) -> bytes:
    """Evenly spaced frames of an episode (always the first and the last) tiled into one PNG."""
    import matplotlib.image

    picks = sorted(set(np.linspace(0, len(frames) - 1, min(max_frames, len(frames))).round().astype(int).tolist()))
    tiles = [frames[i] for i in picks]
    rows = -(-len(tiles) // columns)
    blank = np.full_like(tiles[0], 255)
    tiles += [blank] * (rows * columns - len(tiles))
    grid = np.concatenate([np.concatenate(tiles[r * columns : (r + 1) * columns], axis=1) for r in range(rows)])
    buffer = io.BytesIO()
    matplotlib.image.imsave(buffer, grid, format="png")
    return buffer.getvalue()


def demo_episode_png(world: WorldSpec, policy: Policy, scenario: int, seed: int) -> bytes:
    """The filmstrip of one evaluation episode (the same scene the evaluation used)."""
    env = world.for_policy(policy).make(render_mode="rgb_array")
    try:
        return filmstrip_png(episode_frames(env, policy, scenario, episode_seed(seed, scenario, 0)))
    finally:
        env.close()


def write_episode_video(path: Path, env, policy: Policy, seed: int, options: dict, fps: int = 4
                        ) -> tuple[Path, Record]:
    """Play one episode in a MuJoCo ``rgb_array`` env, as an evaluation plays it
    (:func:`~pepper_mj.evaluation.run_episode`), and write it as MP4 (GIF if ffmpeg is missing):
    head camera and overview on top, the panorama drawing with the state and the action below.
    Returns the file written and the episode's record."""
    import imageio.v2 as imageio

    figure = PanoramaFigure(size_in=(6.4, 3.04))
    frames: list[np.ndarray] = []

    def film() -> None:
        top = env.render()
        bottom = figure.draw(env.snapshot())
        frames.append(np.concatenate([top, bottom[:, : top.shape[1]]], axis=0))

    try:
        record = run_episode(env, policy, seed, options, watch=film)
    finally:
        figure.close()
    target = path
    try:
        with imageio.get_writer(str(target), fps=fps, codec="libx264", macro_block_size=16, quality=7) as writer:
            for frame in frames:
                writer.append_data(frame)
    except (ImportError, OSError, RuntimeError):
        target = path.with_suffix(".gif")
        imageio.mimsave(str(target), frames, duration=1 / fps)
    return target, record


class _VideoLinks(Treeprocessor):
    """A link to an ``.mp4`` becomes a ``<video>`` that plays in the page (a ``.gif`` an image)."""

    def run(self, root: ElementTree.Element) -> None:
        for link in root.iter("a"):
            href = link.get("href", "")
            if href.endswith(".mp4"):
                link.tag, link.text = "video", None
                link.attrib = {"src": href, "controls": "controls", "preload": "metadata", "width": "640"}
            elif href.endswith(".gif"):
                link.tag, link.text = "img", None
                link.attrib = {"src": href, "alt": href}


class _VideoExtension(Extension):
    def extendMarkdown(self, md: markdown.Markdown) -> None:  # noqa: N802 (Python-Markdown's name)
        md.treeprocessors.register(_VideoLinks(md), "video_links", 0)


REPORT_STYLE = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto}table{border-collapse:collapse}"
                "td,th{border:1px solid #ccc;padding:3px 8px}img,video{max-width:100%}")


def markdown_html(text: str, title: str) -> str:
    """A self-contained HTML page of a Markdown report (Python-Markdown, tables; video links play)."""
    body = markdown.markdown(text, extensions=["tables", _VideoExtension()])
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
            f"<style>{REPORT_STYLE}</style></head><body>{body}</body></html>\n")
