"""The project's promises about itself: README commands, CI script, pins."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _readme_commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```bash\n(.*?)```", text, re.S)
    assert block is not None and text.index("```bash") < 40, "the README opens with its commands"
    return [line for line in block.group(1).splitlines() if line.strip()]


def test_readme_opens_with_install_demo_and_test_commands() -> None:
    install, test = _readme_commands()[:2]
    assert "pip install -c constraints.txt" in install and install.endswith("pepper-mj demo")
    assert "pytest" in test


def test_ci_runs_exactly_the_readme_commands() -> None:
    lines = [line for line in (ROOT / ".ci/run").read_text().splitlines() if line.strip()]
    assert lines[-2:] == _readme_commands()[:2]


def test_torch_is_pinned_to_the_cpu_build() -> None:
    pins = (ROOT / "constraints.txt").read_text().splitlines()
    assert "torch==2.13.0" in pins


def test_the_wheel_installed_in_a_fresh_venv_loads_the_scene_and_runs_the_readme_example(tmp_path: Path) -> None:
    """``pip wheel .``, installed into a new venv (its dependencies borrowed from this one through a
    path entry, so nothing is downloaded), loads the MJCF scene and the bundled scene files from
    site-packages, not from here, and runs the README's Python example as a user would copy it."""
    import sys
    import sysconfig
    import zipfile

    proc = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(tmp_path),
         str(ROOT)],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    (wheel,) = tmp_path.glob("pepper_mj-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for name in ("pepper_mj/assets/pepper_mjcf/scene.xml", "pepper_mj/assets/pepper_mjcf/pepper.xml",
                 "pepper_mj/assets/pepper_mjcf/README.md", "pepper_mj/assets/pepper_mjcf/LICENSE",
                 "pepper_mj/policies/default.pt", "pepper_mj_training/configs/paper_best.toml",
                 "pepper_mj/scenes/bundled/lobby.toml", "pepper_mj/hall/bundled/shop.toml"):
        assert name in names, name
    top_level = {name.split("/")[0] for name in names if not name.split("/")[0].endswith((".dist-info", ".data"))}
    assert top_level == {"pepper_mj", "pepper_mj_training"}, top_level

    venv = tmp_path / "fresh"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    python = venv / "bin" / "python"
    site = subprocess.run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          capture_output=True, text=True, check=True).stdout.strip()
    # this venv's packages (numpy, mujoco, ...) as a plain path entry: its .pth files, the editable
    # install of this checkout among them, are not processed from there
    (Path(site) / "borrowed.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    subprocess.run([python, "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheel)],
                   check=True, timeout=300)
    check = (
        "import pepper_mj, importlib.util as u\n"
        "from pepper_mj.worlds.mjcf import asset_dir, build_model\n"
        "from pepper_mj.scenes.scene_files import scene_file_path\n"
        "from pepper_mj.hall.hall_files import bundled_halls\n"
        "assert build_model().nbody > 10\n"
        "print(pepper_mj.__file__, asset_dir(), scene_file_path('lobby'), bundled_halls()['shop'],\n"
        "      u.find_spec('training'), u.find_spec('pepper_mj_training').origin)\n"
    )
    done = subprocess.run([python, "-c", check], capture_output=True, text=True, cwd=tmp_path, timeout=300,
                          env={"PATH": "/usr/bin:/bin", "MUJOCO_GL": "egl"})
    assert done.returncode == 0, done.stderr
    package, folder, lobby, shop, training, trainer = done.stdout.split()
    assert all(path.startswith(site) for path in (package, folder, lobby, shop, trainer)), done.stdout
    assert training == "None", "no top-level 'training' module is installed"
    example = re.search(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S).group(1)
    (tmp_path / "example.py").write_text(example)
    ran = subprocess.run([python, "-W", "error", "example.py"], capture_output=True, text=True, cwd=tmp_path,
                         timeout=300, env={"PATH": "/usr/bin:/bin", "MUJOCO_GL": "egl"})
    assert ran.returncode == 0, ran.stderr[-3000:]
    outcome, success, seconds = ran.stdout.split()
    assert outcome in ("interacted", "watching") and success in ("True", "False") and float(seconds) > 0


def test_no_shipped_file_holds_a_path_of_the_machine_that_built_it() -> None:
    """Everything under pepper_mj/ (the policies' JSON and checkpoints too) is free of this checkout's
    absolute path and of home, temporary or root folders."""
    marks = [str(ROOT).encode(), b"/home/", b"/tmp/", b"/root/"]
    found = [(str(path.relative_to(ROOT)), mark.decode()) for path in sorted((ROOT / "pepper_mj").rglob("*"))
             if path.is_file() and "__pycache__" not in path.parts
             for mark in marks if mark in path.read_bytes()]
    assert not found, found


def test_each_earlier_default_of_the_changelog_is_a_commit_of_this_history_that_holds_it() -> None:
    """Tags do not travel with a clone: the changelog names each shipped default by its commit."""
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    table = (ROOT / "CHANGELOG.md").read_text().split("## Changes users see")[0]
    commits = re.findall(r"^\| `default-[\d.]+` \| ([0-9a-f]{7,40}) \|", table, re.M)
    assert len(commits) >= 9, commits
    for commit in commits:
        done = subprocess.run(["git", "-C", str(ROOT), "cat-file", "-e", f"{commit}:pepper_mj/policies/default.pt"],
                              capture_output=True, timeout=30)
        assert done.returncode == 0, f"{commit} is not a commit of this history holding pepper_mj/policies/default.pt"
