"""The shape of the code: declared layers without cycles, small modules, imports at the top."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SOURCES = ("pepper_mj", "training", "benchmarks", "scripts", "tests")
MAX_LINES = 400
LAZY = ("ray", "grpc", "qi", "mujoco", "stable_baselines3", "torch", "matplotlib", "imageio", "pyroomacoustics",
        "pedpy", "pandas", "scipy",
        "pepper_mj_training", "pepper_mj.worlds.mujoco", "pepper_mj.naoqi.virtual", "pepper_mj.qnetwork",
        "pepper_mj.mlp", "pepper_mj.cli", "jupedsim", "pepper_mj.hall.run",
        "pepper_mj.hall.moments", "pepper_mj.hall.world", "pepper_mj.hall.walkable", "pepper_mj.hall.traffic")
"""What may be imported inside a function: a heavy or optional dependency (the extras), or the project
module that imports one as it loads, so that what does not need it does not pay for it; and the
program itself, which the command's entry loads once it holds the ending signals."""


def _python_files() -> list[Path]:
    return sorted(p for folder in SOURCES for p in (ROOT / folder).rglob("*.py"))


def test_the_import_layers_hold() -> None:
    """``lint-imports`` with the contracts of pyproject.toml: nothing imports upward, no cycles."""
    lint = Path(sys.executable).with_name("lint-imports")
    done = subprocess.run([str(lint), "--no-cache"], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-2000:]
    assert "0 broken" in done.stdout


def test_no_module_is_over_400_lines() -> None:
    long = {str(p.relative_to(ROOT)): n for p in _python_files() if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not long, long


def test_imports_inside_functions_are_only_for_heavy_or_optional_dependencies() -> None:
    """In the product, the benchmarks and the scripts (a test may import what it alone needs)."""
    found = []
    for path in _python_files():
        if path.is_relative_to(ROOT / "tests"):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for inner in ast.walk(node):
                names = [a.name for a in inner.names] if isinstance(inner, ast.Import) else (
                    [inner.module or ""] if isinstance(inner, ast.ImportFrom) else [])
                found += [f"{path.relative_to(ROOT)}:{inner.lineno} {name}" for name in names
                          if not any(name == lazy or name.startswith(lazy + ".") for lazy in LAZY)]
    assert not found, found


def test_ruff_finds_nothing() -> None:
    ruff = Path(sys.executable).with_name("ruff")
    done = subprocess.run([str(ruff), "check", "--no-cache", *SOURCES], capture_output=True, text=True, cwd=ROOT,
                          timeout=300)
    assert done.returncode == 0, done.stdout[-3000:]
