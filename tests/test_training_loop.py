"""The skeleton every training loop runs on (``training_loop.run_steps``) and the autoencoder loop."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
import torch

from d2a_bench.autoencoder.configuration_autoencoder import AutoencoderConfig
from d2a_bench.autoencoder.training_autoencoder import (
    AutoencoderSchedule,
    reconstruction_loss,
    train_autoencoder,
)
from d2a_bench.training_loop import run_steps


def _run(state, steps, **kwargs):
    written: list[tuple[int, bool]] = []
    values = iter(range(100, 200))
    run_steps(
        state,
        steps,
        lambda: float(next(values)),
        lambda: written.append((state["step"], bool(state.get("complete")))),
        desc="test",
        progress=False,
        **kwargs,
    )
    return written


def test_checkpoints_logs_and_validates_on_cadence_and_at_the_end():
    state = {"step": 0, "log": []}
    written = _run(state, 5, checkpoint_every=2, validate=lambda n: {"val": n / 10}, val_every=3, keep=0.0)
    assert written == [(2, False), (4, False), (5, True)]
    assert [(e["step"], "val" in e) for e in state["log"]] == [(2, False), (3, True), (4, False), (5, True)]
    assert state["log"][-1]["loss"] == 104.0 and state["complete"] and state["cpu_s"] >= 0


def test_validation_cpu_time_is_kept_apart_from_the_runs_total():
    def busy(n: int) -> dict[str, float]:
        start = time.process_time()
        while time.process_time() - start < 0.05:
            pass
        return {"val": float(n)}

    state = {"step": 0, "log": []}
    _run(state, 4, checkpoint_every=2, validate=busy, val_every=2)
    assert 0.1 <= state["val_cpu_s"] <= state["cpu_s"]
    first, last = (e["val_cpu_s"] for e in state["log"])
    assert 0.05 <= first < last == state["val_cpu_s"]


def test_a_finished_run_extends_when_asked_for_more_steps_and_is_left_alone_otherwise():
    state = {"step": 0, "log": []}
    _run(state, 2, checkpoint_every=10)
    assert state["complete"] and state["step"] == 2
    assert _run(state, 2, checkpoint_every=10) == []  # nothing to do, nothing rewritten
    assert _run(state, 3, checkpoint_every=10) == [(3, True)]


def test_a_first_stage_never_marks_the_run_complete():
    state = {"step": 0, "log": []}
    written = _run(state, 2, checkpoint_every=1, completes_run=False, extra=lambda: {"stage": "a"})
    assert written == [(1, False), (2, False)] and "complete" not in state
    assert {e["stage"] for e in state["log"]} == {"a"}


def test_the_unweighted_reconstruction_loss_is_the_plain_l1():
    """The policy's stage (no object weight) keeps the loss it was trained with, bit for bit."""
    x = torch.rand(4, 3, 8, 8)
    net = torch.nn.Conv2d(3, 3, 3, padding=1)
    plain, _ = reconstruction_loss(net, x, None, 0.0)
    assert torch.equal(plain, torch.nn.functional.l1_loss(net(x), x))
    mask = torch.zeros(4, 1, 8, 8)
    mask[:, :, :2] = 1
    weighted, err = reconstruction_loss(net, x, mask, 20.0)
    assert weighted > 0 and not torch.equal(weighted, err.mean())


def test_the_autoencoder_run_resumes_where_it_stopped(tmp_path: Path):
    config = AutoencoderConfig(image_size=16, latent_channels=2, widths=(8, 16))
    asked: list[int] = []

    def frames(step: int):
        asked.append(step)
        gen = torch.Generator().manual_seed(step)
        return lambda: (torch.rand(2, 3, 16, 16, generator=gen), None)

    out = tmp_path / "ae.pt"
    _, state = train_autoencoder(frames, config, AutoencoderSchedule(3, 1e-3, 1, 2), out, progress=False)
    assert state["step"] == 3 and state["complete"]
    _, state = train_autoencoder(frames, config, AutoencoderSchedule(5, 1e-3, 1, 2), out, progress=False)
    assert asked == [0, 3] and state["step"] == 5 and [e["step"] for e in state["log"]] == [2, 3, 4, 5]


def test_a_weight_average_follows_the_parameters_with_its_warmed_up_decay():
    from d2a_bench.training_loop import WeightAverage

    net = torch.nn.Linear(2, 1)
    average = WeightAverage(net, 0.9)
    start = net.weight.detach().clone()
    with torch.no_grad():
        net.weight.add_(1.0)
    average.update(net, 0)  # keep min(0.9, 1/10) = 0.1 of the old average
    assert torch.allclose(average.shadow["weight"], 0.1 * start + 0.9 * (start + 1.0))
    for step in range(1, 200):
        average.update(net, step)
    assert torch.allclose(average.shadow["weight"], start + 1.0, atol=1e-4)  # it converges to a still model
    with torch.no_grad():
        net.weight.add_(5.0)
    own = net.weight.detach().clone()
    with average.applied(net):
        assert torch.allclose(net.weight, start + 1.0, atol=1e-4)
    assert torch.equal(net.weight, own)  # the model's own weights come back
    with pytest.raises(ValueError, match="another network"):
        average.load_state_dict({"other": torch.zeros(1)})
    with pytest.raises(ValueError, match="decay"):
        WeightAverage(net, 1.0)
