"""Input a careless or hostile user gives: each is one line naming what is wrong, before any work,
never a traceback or a half-written result."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pepper_mj.scenes.scene_files import load_scene_file
from pepper_mj.worlds.panorama import PanoramaEnv

PEPPER_MJ = [sys.executable, "-m", "pepper_mj"]


def _one_line(done: subprocess.CompletedProcess, text: str) -> None:
    assert done.returncode == 2, (done.returncode, done.stderr[-2000:])
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr and text in done.stderr, done.stderr


@pytest.mark.parametrize("hidden, text", [
    ("[100000000, 100000000]", "network.hidden[0]: must be within [1, 4096]"),
    ("[5000, 10]", "network.hidden[0]: must be within [1, 4096]"),
])
def test_a_network_too_big_to_build_or_to_load_is_refused_with_the_config(tmp_path: Path, hidden: str,
                                                                          text: str) -> None:
    config = tmp_path / "big.toml"
    config.write_text(f"[algorithm]\nepisodes = 5\n[network]\nhidden = {hidden}\n")
    for command in (["train", "--config", str(config), "--out", str(tmp_path / "run")],
                    ["sweep", "--config", str(config), "--seeds", "0", "--out", str(tmp_path / "sweep")]):
        _one_line(subprocess.run([*PEPPER_MJ, *command], capture_output=True, text=True, timeout=120), text)
    assert not (tmp_path / "run").exists() and not (tmp_path / "sweep").exists()


@pytest.mark.parametrize("key, value", [("buffer_size", 10**12), ("batch_size", 10**9), ("episodes", 10**12)])
def test_a_training_setting_too_big_to_hold_is_refused_with_the_config(tmp_path: Path, key: str, value: int) -> None:
    config = tmp_path / "big.toml"
    config.write_text(f"[algorithm]\n{key} = {value}\n")
    done = subprocess.run([*PEPPER_MJ, "train", "--config", str(config), "--out", str(tmp_path / "run")],
                          capture_output=True, text=True, timeout=120)
    _one_line(done, f"big.toml:2: algorithm.{key}: must be within")


def _deep(levels: int) -> str:
    return "[" * levels + "1" + "]" * levels


@pytest.mark.parametrize("levels", [40, 3000])
def test_arrays_nested_thousands_deep_are_one_line_in_configs_and_scene_files(tmp_path: Path, levels: int) -> None:
    config = tmp_path / "deep.toml"
    config.write_text(f"[network]\nhidden = {_deep(levels)}\n")
    done = subprocess.run([*PEPPER_MJ, "train", "--config", str(config)], capture_output=True, text=True, timeout=120)
    _one_line(done, "nests deeper than 32 levels")
    scenes = tmp_path / "deep_scenes.toml"
    scenes.write_text(f'[[scene]]\nname = "deep"\nexpected = "idle"\nextra = {_deep(levels)}\n')
    done = subprocess.run([*PEPPER_MJ, "evaluate", "--policy", "builtin:scripted", "--scenes", str(scenes)],
                          capture_output=True, text=True, timeout=120)
    _one_line(done, "nests deeper than 32 levels")


def test_a_scene_dict_nested_thousands_deep_is_a_value_error() -> None:
    nested: object = 1.0
    for _ in range(3000):
        nested = [nested]
    with pytest.raises(ValueError, match="nests deeper than 32 levels"):
        PanoramaEnv().reset(seed=0, options={"scene": {"people": [{"azimuth_deg": nested, "distance_m": 1.0}]}})


def test_strings_are_refused_as_sensor_numbers_in_a_file_and_a_dict(tmp_path: Path) -> None:
    scenes = tmp_path / "strings.toml"
    scenes.write_text('[[scene]]\nname = "quoted"\nexpected = "idle"\n[scene.sensors]\nsound_noise_deg = "10"\n')
    where = r"strings.toml:5: scene\[0\].sensors.sound_noise_deg"
    with pytest.raises(ValueError, match=where + r": must be a number or \[low, high\]"):
        load_scene_file(scenes)
    with pytest.raises(ValueError, match="sensors.sound_noise_deg: must be a number"):
        PanoramaEnv().reset(seed=0, options={"scene": {"sensors": {"sound_noise_deg": "10"}}})


def test_a_scene_that_cannot_be_won_is_refused_and_one_that_names_its_target_is_not(tmp_path: Path) -> None:
    """A walker who comes in from behind, ``expected = "interacted"`` and no target: the rule finds
    nobody at the start, so no policy could succeed; with ``target = 0`` the walker is judged."""
    walker = ('[[scene]]\nname = "walks-in"\nexpected = "interacted"\nkeep_waiting = true\n{target}'
              '[[scene.people]]\nazimuth_deg = 170\ndistance_m = 3.5\nspeed_mps = 0.8\nwaypoints = [[0, 1.0]]\n')
    scenes = tmp_path / "walker.toml"
    scenes.write_text(walker.format(target=""))
    with pytest.raises(ValueError, match="concerns a person, but the who-to-greet rule finds nobody .*: name them "
                                         "with target"):
        load_scene_file(scenes)
    scenes.write_text(walker.format(target="target = 0\n"))
    (family,) = load_scene_file(scenes)
    assert family.sample(np.random.default_rng(0)).target == 0


def test_a_scene_file_that_is_not_utf8_is_named(tmp_path: Path) -> None:
    scenes = tmp_path / "latin1.toml"
    scenes.write_bytes('[[scene]]\nname = "café"\nexpected = "idle"\n'.encode("latin-1"))
    done = subprocess.run([*PEPPER_MJ, "evaluate", "--policy", "builtin:scripted", "--scenes", str(scenes)],
                          capture_output=True, text=True, timeout=120)
    _one_line(done, f"{scenes}: not UTF-8 text")


def test_control_characters_in_a_scene_name_are_refused(tmp_path: Path) -> None:
    scenes = tmp_path / "control.toml"
    scenes.write_text('[[scene]]\nname = "evil\\u001b[2Jname"\nexpected = "idle"\n')
    with pytest.raises(ValueError, match=r"control.toml:2: scene\[0\].name: must be a non-empty string of printable"):
        load_scene_file(scenes)


def test_reset_takes_a_scenario_or_a_scene_not_both() -> None:
    with pytest.raises(ValueError, match="are one or the other"):
        PanoramaEnv().reset(seed=0, options={"scenario": 1, "scene": {"expected": "idle"}})


def test_an_ensemble_of_too_many_members_is_refused(tmp_path: Path) -> None:
    from pepper_mj.policy import load
    from pepper_mj.qnetwork import MAX_MEMBERS, QNetwork, save_checkpoint

    net = QNetwork((2, 2))
    path = tmp_path / "crowd.pt"
    save_checkpoint(path, {"ensemble": [net.state_dict()] * (MAX_MEMBERS + 1)},
                    {"kind": "policy", "architecture": net.architecture()})
    with pytest.raises(ValueError, match=f"ensemble of {MAX_MEMBERS + 1} networks; at most {MAX_MEMBERS}"):
        load(str(path))


def test_evaluate_with_standard_error_closed_runs_and_writes_its_result(tmp_path: Path) -> None:
    out = tmp_path / "eval.json"
    done = subprocess.run(" ".join([*PEPPER_MJ, "evaluate", "--policy", "builtin:scripted", "--episodes-per-scenario",
                                    "2", "--json", str(out)]) + " 2>&-", shell=True, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0 and out.is_file(), done.stdout


@pytest.mark.parametrize("command", [["robot", "run", "--url"], ["robot", "serve", "--listen"]])
def test_an_ipv6_url_says_ipv6_is_not_supported(command: list[str]) -> None:
    done = subprocess.run([*PEPPER_MJ, *command, "tcp://[::1]:9559"], capture_output=True, text=True, timeout=120)
    assert done.returncode in (1, 2) and "IPv6 addresses are not supported" in done.stderr, done.stderr
    assert "Host not found" not in done.stderr and "Traceback" not in done.stderr
