"""Every Python example of README.md and docs/ runs as written, so an example cannot rot."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)


def python_blocks(page: Path) -> list[str]:
    return BLOCK.findall(page.read_text())


def test_the_readme_and_the_docs_have_examples() -> None:
    assert python_blocks(ROOT / "README.md"), "the README shows the library in Python"
    assert sum(len(python_blocks(page)) for page in PAGES) >= 3


@pytest.mark.parametrize("page", [p for p in PAGES if python_blocks(p)], ids=lambda p: p.name)
def test_the_python_examples_of_a_page_run(page: Path, tmp_path: Path) -> None:
    """A page's blocks, in order, as one script in a fresh interpreter at the top of the checkout (as a
    reader would run them), with warnings as errors; the examples write nothing."""
    script = tmp_path / f"{page.stem}.py"
    script.write_text("\n\n".join(python_blocks(page)))
    before = _tree()
    done = subprocess.run([sys.executable, "-W", "error", str(script)], capture_output=True, text=True,
                          cwd=ROOT, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert _tree() == before, "an example wrote into the checkout"


def _tree() -> set[str]:
    return {str(p.relative_to(ROOT)) for p in ROOT.rglob("*") if not {".venv", ".git", "__pycache__"} & set(p.parts)}
