"""Lint, format and type checks run with the tests (STYLE.md habit 9)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PATHS = ["d2a_bench", "tests", "benchmarks"]


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(args, cwd=REPO, capture_output=True, text=True, timeout=600)


@pytest.mark.skipif(
    shutil.which("ruff") is None and not (Path(sys.executable).parent / "ruff").exists(),
    reason="ruff is not installed (pip install -e '.[dev]')",
)
def test_ruff_lint_and_format():
    """ruff finds no lint errors and no unformatted files."""
    ruff = str(Path(sys.executable).parent / "ruff")
    lint = _run(ruff, "check", *PATHS)
    assert lint.returncode == 0, lint.stdout
    fmt = _run(ruff, "format", "--check", *PATHS)
    assert fmt.returncode == 0, fmt.stdout


@pytest.mark.slow
def test_mypy():
    """mypy type-checks the package."""
    pytest.importorskip("mypy")
    result = _run(sys.executable, "-m", "mypy")
    assert result.returncode == 0, result.stdout
