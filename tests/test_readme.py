"""What the README tells a new user to run works as written, and prints nothing unexpected."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
README = (REPO / "README.md").read_text()


def _clean_env() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k != "D2A_ENVS_PATH"}


def test_readme_starts_with_the_two_setup_commands():
    """The first block of the README is `make demo` and `make test`, nothing else."""
    first = re.search(r"```\n(.*?)```", README, re.S)
    assert first is not None and first.group(1).split("\n")[:2] == ["make demo", "make test"]


def test_python_snippet_runs_with_empty_stderr(tmp_path: Path):
    """The README's Python example succeeds and leaves nothing on stderr, at exit included."""
    snippet = re.search(r"In Python:\n\n```python\n(.*?)```", README, re.S)
    assert snippet is not None
    run = subprocess.run(
        [sys.executable, "-c", snippet.group(1)],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
        env=_clean_env(),
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip().endswith("True")
    assert run.stderr == ""


def test_evaluate_workers_exit_without_tracebacks(tmp_path: Path):
    """A two-worker evaluation prints its table and no traceback or ignored exception at exit."""
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "d2a_bench",
            "evaluate",
            "--method",
            "first-frame",
            "--episodes",
            "2",
            "--seed",
            "0",
            "--workers",
            "2",
            "--out",
            str(tmp_path / "r"),
        ],
        capture_output=True,
        text=True,
        timeout=600,
        env=_clean_env(),
    )
    assert run.returncode == 0, run.stderr
    assert "| first-frame" in run.stdout
    for noise in ("Traceback", "Exception ignored", "Warning"):
        assert noise not in run.stderr, run.stderr


def test_ci_runs_every_test_and_the_smoke_check():
    """.ci/run runs the default tests, then those marked slow, then the smoke check: the default
    run's speed costs no coverage."""
    ci = (REPO / ".ci" / "run").read_text()
    lines = [line.strip() for line in ci.splitlines() if line.strip() and not line.startswith("#")]
    order = [lines.index(step) for step in ("make test", "make test-slow")]
    assert order[0] < order[1] and any("check --suite smoke " in line for line in lines[order[1] :])
    assert any("check --suite smoke-hard " in line for line in lines[order[1] :])
    assert "-m slow" in (REPO / "Makefile").read_text()
