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
    ci = [line for line in (ROOT / ".ci/run").read_text().splitlines() if line and not line.startswith(("#", "set ", "cd "))]
    assert ci == _readme_commands()[:2]


def test_torch_is_pinned_to_the_cpu_build() -> None:
    pins = (ROOT / "constraints.txt").read_text().splitlines()
    assert "torch==2.13.0" in pins
