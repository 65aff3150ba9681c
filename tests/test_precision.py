"""The dtype policy: bfloat16 autocast only where the hardware computes it, recorded where it ran."""

from __future__ import annotations

import json
import logging
from dataclasses import replace

import pytest
import torch
from test_generator import small_config

from d2a_bench import precision
from d2a_bench.conditioning.case import case_from_episode
from d2a_bench.dataset.reader import iter_episodes
from d2a_bench.errors import InvalidArgumentError
from d2a_bench.generator.configuration_generator import GeneratorTrainConfig
from d2a_bench.generator.factory import load_generator, train_generator
from d2a_bench.precision import DTYPES, cpu_capability, resolve_precision

TRAIN = GeneratorTrainConfig(ae_steps=2, ae_batch=4, steps=1, batch=2, checkpoint_every=1, threads=1)


@pytest.fixture
def cpu_has_bf16(monkeypatch):
    """Sets what the CPU probe reports: ``cpu_has_bf16(True)`` for AMX / AVX-512 BF16, False for none."""

    def report(native: bool) -> None:
        monkeypatch.setattr(precision, "_cpu_native_bfloat16", lambda: native)

    # The emulation warning is printed once a process (and its workers); each test starts unwarned.
    monkeypatch.setenv(precision._WARNED_ENV, "")
    return report


@pytest.mark.parametrize("native", [False, True])
def test_auto_takes_bfloat16_only_where_the_cpu_has_it(cpu_has_bf16, native):
    """``auto`` is bfloat16 autocast on a CPU with native bfloat16 and float32 on one without."""
    cpu_has_bf16(native)
    chosen = resolve_precision("auto", "cpu")
    assert chosen.dtype == ("bfloat16" if native else "float32")
    assert chosen.native_bfloat16 is native and chosen.requested == "auto"
    assert chosen.record()["hardware"].startswith(f"CPU {cpu_capability()}, bfloat16 unit: ")


@pytest.mark.parametrize("native", [False, True])
@pytest.mark.parametrize("forced", ["float32", "bfloat16"])
def test_explicit_dtypes_are_honoured_on_any_cpu(cpu_has_bf16, native, forced):
    """``float32`` and ``bfloat16`` run as asked, whatever the CPU has."""
    cpu_has_bf16(native)
    chosen = resolve_precision(forced, "cpu")
    assert chosen.dtype == forced
    with chosen.autocast():
        out = torch.nn.functional.linear(torch.randn(2, 4), torch.randn(3, 4))
    assert out.dtype == getattr(torch, forced)


def test_forced_bfloat16_without_native_support_says_once_that_it_is_emulated(cpu_has_bf16, caplog):
    """One line, once, for however many pipelines the process resolves; none where bfloat16 is native."""
    cpu_has_bf16(True)
    with caplog.at_level(logging.WARNING, logger="d2a_bench.precision"):
        resolve_precision("bfloat16", "cpu")
    assert not caplog.records
    cpu_has_bf16(False)
    with caplog.at_level(logging.WARNING, logger="d2a_bench.precision"):
        resolve_precision("bfloat16", "cpu")
        resolve_precision("bfloat16", "cpu")
        resolve_precision("auto", "cpu")
    assert len(caplog.records) == 1
    message = caplog.records[0].getMessage()
    assert "emulated" in message and "\n" not in message


def test_unknown_dtypes_are_refused_at_the_boundary():
    """A misspelt dtype fails before any weights load, naming the choices."""
    with pytest.raises(InvalidArgumentError, match="auto, float32, bfloat16"):
        resolve_precision("fp16", "cpu")
    with pytest.raises(InvalidArgumentError, match="unknown dtype"):
        GeneratorTrainConfig(dtype="half")
    with pytest.raises(InvalidArgumentError, match="unknown dtype"):
        load_generator("full", dtype="half")
    assert DTYPES == ("auto", "float32", "bfloat16")


@pytest.fixture(scope="module")
def checkpoint(small_dataset, tmp_path_factory):
    """A generator trained one step in float32, whatever the CPU."""
    out = tmp_path_factory.mktemp("precision") / "gen.pt"
    train_generator(small_dataset, out, small_config(), replace(TRAIN, dtype="float32"), progress=False)
    return out


@pytest.fixture(scope="module")
def case(small_dataset):
    return case_from_episode(next(iter_episodes(small_dataset)), "case_0000")[0]


def _denoiser_output_dtypes(pipe, case) -> set[torch.dtype]:
    """The dtypes the denoiser's last convolution produced while ``pipe`` generated ``case``."""
    seen: set[torch.dtype] = set()
    hook = pipe.model.out.register_forward_hook(lambda _m, _i, out: seen.add(out.dtype))
    try:
        pipe.generate(case, seed=0).check(case)
    finally:
        hook.remove()
    return seen


@pytest.mark.parametrize("native", [False, True])
def test_sampling_computes_in_the_dtype_auto_picks(cpu_has_bf16, checkpoint, case, native):
    """A checkpoint trained in float32 samples under bfloat16 autocast where the CPU has it, and
    in float32 where it does not: the checkpoint's record is no order."""
    cpu_has_bf16(native)
    pipe = load_generator(checkpoint)
    want = torch.bfloat16 if native else torch.float32
    assert pipe.precision.dtype == str(want).removeprefix("torch.")
    assert _denoiser_output_dtypes(pipe, case) == {want}
    forced = load_generator(checkpoint, dtype="float32")
    assert _denoiser_output_dtypes(forced, case) == {torch.float32}


def test_training_records_each_sittings_dtype_and_the_cpu(cpu_has_bf16, small_dataset, tmp_path):
    """A run started on a CPU without native bfloat16 trains in float32; resumed on one with it,
    in bfloat16; the checkpoint and its model card record both sittings, and ``bf16`` says so."""
    from d2a_bench.generator.card import model_card

    out = tmp_path / "gen.pt"
    cpu_has_bf16(False)
    train_generator(small_dataset, out, small_config(), TRAIN, progress=False)
    first = torch.load(out, weights_only=False)
    assert [s["dtype"] for s in first["state"]["precision"]] == ["float32"]
    assert first["generator_config"]["bf16"] is False
    cpu_has_bf16(True)
    more = replace(TRAIN, steps=2)
    train_generator(small_dataset, out, small_config(), more, progress=False)
    second = torch.load(out, weights_only=False)
    sittings = second["state"]["precision"]
    assert [(s["from_step"], s["dtype"]) for s in sittings] == [(0, "float32"), (1, "bfloat16")]
    # The record names the CPU's capability and what computes bfloat16 on it (AMX, AVX-512 BF16, none).
    assert all(s["hardware"].startswith(f"CPU {cpu_capability()}, bfloat16 unit: ") for s in sittings)
    assert sittings[1]["cpu_s_before"] == first["state"]["cpu_s"] > 0
    assert second["generator_config"]["bf16"] is True
    card = model_card(out, "d2a-bench train-generator ...")
    assert "float32 (auto)" in card and "bfloat16 (auto)" in card and cpu_capability() in card
    assert f"from step 1 (after {first['state']['cpu_s'] / 60:.1f} CPU-min)" in card


def test_ours_takes_a_dtype_and_results_json_records_it(cpu_has_bf16, checkpoint, tmp_path):
    """``--method-option dtype=`` reaches the generator; ``results.json`` records the dtype in the
    method's config (its videos depend on it) and what the run computed on."""
    from d2a_bench.cli import main
    from d2a_bench.methods.registry import make_method

    cpu_has_bf16(False)
    assert make_method("ours", checkpoint=str(checkpoint)).config()["dtype"] == "float32"
    cpu_has_bf16(True)
    assert make_method("ours", checkpoint=str(checkpoint)).config()["dtype"] == "bfloat16"
    out = tmp_path / "eval"
    argv = ["evaluate", "--method", "ours", "--method-option", f"checkpoint={checkpoint}"]
    argv += ["--method-option", "dtype=float32", "--method-option", "steps=1", "--no-videos"]
    assert main([*argv, "--episodes", "1", "--seed", "7", "--out", str(out)]) == 0
    results = json.loads((out / "results.json").read_text())
    assert results["method_config"]["dtype"] == "float32"
    assert results["compute"]["method"]["dtype"] == "float32"
    assert results["compute"]["method"]["dtype_requested"] == "float32"
    assert results["compute"]["cpu_capability"] == cpu_capability()
    assert "Computed in float32 (float32) on CPU " in (out / "results.md").read_text()
