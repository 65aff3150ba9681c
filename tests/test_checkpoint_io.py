"""Checkpoints are read with weights_only: a file that would run code is refused, never run."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import torch

from d2a_bench.checkpoint_io import load_checkpoint, save_checkpoint
from d2a_bench.cli import main
from d2a_bench.errors import CheckpointError, D2AError


class _Payload:
    """Unpickling this runs a shell command (writes a marker file)."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


@pytest.fixture
def hostile(tmp_path: Path) -> tuple[Path, Path]:
    """A checkpoint-looking file whose unpickling would create ``marker``."""
    marker = tmp_path / "code-ran"
    path = tmp_path / "hostile.pt"
    torch.save({"schema": "d2a-bench/policy/1", "model": {}, "x": _Payload(marker)}, path)
    return path, marker


def test_plain_checkpoints_round_trip(tmp_path: Path):
    """Tensors, numbers, strings, lists and dicts come back as written."""
    payload = {"schema": "s", "model": {"w": torch.ones(2)}, "state": {"step": 3, "log": [{"a": 0.5}]}}
    save_checkpoint(tmp_path / "c" / "ok.pt", payload)
    back = load_checkpoint(tmp_path / "c" / "ok.pt")
    assert back["state"] == payload["state"] and torch.equal(back["model"]["w"], payload["model"]["w"])


def test_a_code_payload_is_refused_by_every_loader(hostile):
    """load_checkpoint, the policy, the generator and the autoencoder loaders refuse it; no code runs."""
    from d2a_bench.generator.checkpoint import load_autoencoder
    from d2a_bench.generator.factory import load_generator
    from d2a_bench.policy.inference import load_policy

    path, marker = hostile
    for load in (load_checkpoint, load_policy, load_generator, load_autoencoder):
        with pytest.raises(CheckpointError, match=r"never runs code from a checkpoint.*posix\.system"):
            load(path)
    assert not marker.exists()


def test_the_command_line_refuses_it_with_one_line(hostile, tmp_path, capsys):
    """--policy PATH with such a file exits 2 with a one-line message, and no code runs."""
    path, marker = hostile
    argv = ["evaluate", "--method", "first-frame", "--episodes", "1", "--policy", str(path)]
    assert main([*argv, "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert "never runs code" in err and err.count("\n") == 1 and not marker.exists()


def test_a_missing_or_foreign_file_is_a_d2a_error(tmp_path: Path):
    """Missing files and files that are not checkpoints get D2AErrors naming the file."""
    with pytest.raises(D2AError, match="no checkpoint"):
        load_checkpoint(tmp_path / "none.pt")
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match=r"junk\.pt"):
        load_checkpoint(tmp_path / "junk.pt")
    torch.save([1, 2], tmp_path / "list.pt")
    with pytest.raises(CheckpointError, match="holds a list"):
        load_checkpoint(tmp_path / "list.pt")
