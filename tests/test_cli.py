"""The pepper-mj command: the evaluation JSON contract, the demo, and clean errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "pepper_mj", *args], capture_output=True, text=True, cwd=cwd, timeout=300
    )


def test_evaluate_writes_the_contract_json(tmp_path: Path) -> None:
    out = tmp_path / "eval.json"
    proc = run("evaluate", "--policy", "builtin:scripted", "--world", "panorama",
               "--episodes-per-scenario", "20", "--seed", "4", "--json", str(out), "--no-progress")
    assert proc.returncode == 0, proc.stderr
    assert "Success Rate (%)" in proc.stdout and "Positive Reward Rate" in proc.stdout
    data = json.loads(out.read_text())
    assert set(data) == {"world", "world_spec", "policy", "seed", "episodes_per_scenario", "scenarios", "total",
                         "positive_reward_rate"}
    assert (data["world"], data["policy"], data["seed"], data["episodes_per_scenario"]) == (
        "panorama", "builtin:scripted", 4, 20)
    # the world as the policy needs it (the oracle reads the voice cue), its config the panorama's own
    assert data["world_spec"] == {"name": "panorama", "options": {"voice_cue": True}, "config": {}}
    assert set(data["scenarios"]) == {"1", "2", "3", "4", "5"}
    for s in data["scenarios"].values():
        assert set(s) == {"episodes", "successes", "success_rate", "mean_steps", "wrong_person"}  # contract + 1
        assert s["episodes"] == 20 and s["success_rate"] == s["successes"] / 20 and s["wrong_person"] == 0
    assert set(data["total"]) == {"episodes", "successes", "success_rate", "wrong_person"}
    assert data["total"]["episodes"] == 100
    assert data["total"]["successes"] == sum(s["successes"] for s in data["scenarios"].values())
    assert 0.0 <= data["positive_reward_rate"] <= 1.0


def test_evaluate_keep_waiting_judges_waiting_as_the_robot_does(tmp_path: Path) -> None:
    """--keep-waiting: nobody there, the oracle's WAIT goes on until time runs out (300 steps) and the
    episode is still a success; the paper's protocol ends at the first WAIT."""
    from pepper_mj import pepper

    steps = {}
    for flag in ((), ("--keep-waiting",)):
        out = tmp_path / f"eval{len(flag)}.json"
        proc = run("evaluate", "--policy", "builtin:scripted", "--episodes-per-scenario", "10", "--seed", "4",
                   "--json", str(out), "--no-progress", *flag)
        assert proc.returncode == 0, proc.stderr
        data = json.loads(out.read_text())
        assert data["total"]["success_rate"] == 1.0, data
        steps[bool(flag)] = data["scenarios"]["5"]["mean_steps"]
    assert steps == {False: 1.0, True: float(pepper.MAX_EPISODE_STEPS)}


def test_evaluation_is_reproducible(tmp_path: Path) -> None:
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    for path in (a, b):
        assert run("evaluate", "--policy", "builtin:random", "--episodes-per-scenario", "10",
                   "--seed", "9", "--json", str(path), "--no-progress").returncode == 0
    assert a.read_text() == b.read_text()


@pytest.mark.parametrize(
    "args, message",
    [
        (["evaluate", "--policy", "builtin:nope"], "unknown policy"),
        (["evaluate", "--policy", "builtin:scripted", "--episodes-per-scenario", "0"], "positive integer"),
        (["evaluate", "--policy", "builtin:scripted", "--episodes-per-scenario", "ten"], "positive integer"),
        (["evaluate", "--policy", "builtin:scripted", "--seed", "-3"], "seed"),
        (["evaluate", "--policy", "builtin:scripted", "--world", "moon"], "invalid choice"),
    ],
)
def test_bad_input_is_one_clear_line_and_writes_nothing(tmp_path: Path, args: list[str], message: str) -> None:
    out = tmp_path / "never.json"
    proc = run(*args, "--json", str(out), "--no-progress")
    assert proc.returncode != 0
    assert message in proc.stderr
    assert "Traceback" not in proc.stderr
    error_lines = [line for line in proc.stderr.splitlines() if "error" in line]
    assert len(error_lines) == 1
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_demo_writes_a_report_with_table_and_picture(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    proc = run("demo", "--out", str(out), "--episodes-per-scenario", "10", "--no-progress")
    assert proc.returncode == 0, proc.stderr
    report = (out / "report.md").read_text()
    assert "| Scenario |" in report and "paper Table V" in report and "![one episode](episode.png)" in report
    assert (out / "episode.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    data = json.loads((out / "evaluation-scripted.json").read_text())
    assert data["total"]["episodes"] == 50
    assert "validation/report.md" in report and (out / "validation" / "results.json").is_file()
    assert (out / "validation" / "episode-1.mp4").is_file() or (out / "validation" / "episode-1.gif").is_file()


def test_help_explains_every_command() -> None:
    proc = run("--help")
    assert proc.returncode == 0 and "demo" in proc.stdout and "evaluate" in proc.stdout
    for command in ("demo", "evaluate", "validate", "train", "sweep"):
        sub = run(command, "--help")
        assert sub.returncode == 0 and "--seed" in sub.stdout, command


def test_evaluate_over_a_scene_file(tmp_path: Path) -> None:
    out = tmp_path / "scenes.json"
    root = Path(__file__).resolve().parent.parent
    proc = run("evaluate", "--policy", "builtin:scripted", "--world", "mujoco", "--scenes",
               str(root / "scenarios/harder.toml"), "--episodes-per-scenario", "2", "--json", str(out), "--no-progress")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(out.read_text())
    assert "walk-in" in data["scenarios"] and data["total"]["episodes"] == 2 * len(data["scenarios"])


def test_a_malformed_scene_file_names_line_and_key_and_runs_nothing(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('[[scene]]\nname = "x"\n[[scene.people]]\nazimuth_deg = 0\ndistance_m = 1\nheight = 2\n')
    out = tmp_path / "never.json"
    proc = run("evaluate", "--policy", "builtin:scripted", "--scenes", str(bad), "--json", str(out), "--no-progress")
    assert proc.returncode == 2 and f"{bad}:6: scene[0].people[0].height: unknown key" in proc.stderr
    assert "Traceback" not in proc.stderr and not out.exists() and "evaluate" not in proc.stdout


# imageio-ffmpeg's reader (used here only to count the frames) sometimes leaves its pipe to ffmpeg for
# the garbage collector; that third-party leak is not what this test checks
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_validate_writes_results_and_reports(tmp_path: Path) -> None:
    out = tmp_path / "val"
    proc = run("validate", "--policy", "builtin:scripted", "--episodes-per-scenario", "2", "--out", str(out),
               "--no-progress")
    assert proc.returncode == 0, proc.stderr
    results = json.loads((out / "results.json").read_text())
    assert set(results) == {"panorama", "mujoco", "gap"}
    assert set(results["mujoco"]["scenarios"]) == {"1", "2", "3", "4", "5"}
    for k, gap in results["gap"].items():
        if k != "total":
            panorama, mujoco = (results[w]["scenarios"][k]["success_rate"] for w in ("panorama", "mujoco"))
            assert gap == panorama - mujoco
    report = (out / "report.md").read_text()
    assert "builtin:basic-awareness" in report and "Table IX" in report and "failure taxonomy" in report
    page = (out / "report.html").read_text()
    assert '<img alt="success" src="success.png"' in page and "<table>" in page
    assert (out / "success.png").read_bytes()[:4] == b"\x89PNG"
    import re

    import imageio.v2 as imageio

    videos = re.findall(r"after (\d+) steps, a (?:success|failure): \[(episode-\d\.(?:mp4|gif))\]\(\2\)", report)
    assert len(videos) == 5
    for steps, name in videos:
        frames = int(steps) + 1  # the start and one per step
        with imageio.get_reader(out / name) as reader:
            assert reader.count_frames() == frames, name
            assert reader.get_data(frames - 1).shape == (544, 640, 3), "the last frame decodes"
