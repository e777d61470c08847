"""The project's promises about itself: README commands, CI script, pins."""

from __future__ import annotations

import re
from pathlib import Path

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


def test_the_wheel_carries_the_model_the_policies_and_the_configs(tmp_path: Path) -> None:
    import subprocess
    import sys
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
                 "pepper_mj/assets/pepper_mjcf/README.md", "pepper_mj/policies/default.pt",
                 "training/configs/paper_best.toml"):
        assert name in names, name
