"""The Draw2Act generator: conditioning, the DiT, sampling, training and the ``ours`` method."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from d2a_bench.conditioning.case import case_from_episode
from d2a_bench.dataset.reader import iter_episodes
from d2a_bench.errors import D2AError, InvalidArgumentError
from d2a_bench.generator.checkpoint import GeneratorCheckpointError, export_release, load_generator
from d2a_bench.generator.conditioning import case_conditions, strip_coordinates
from d2a_bench.generator.configuration_generator import (
    VARIANTS,
    GeneratorConfig,
    GeneratorTrainConfig,
    preset,
)
from d2a_bench.generator.data import load_videos
from d2a_bench.generator.modeling_generator import Draw2ActDiT, FusionBlock
from d2a_bench.generator.pipeline import Draw2ActPipeline
from d2a_bench.generator.text_encoder import OfflineTextEncoder, get_text_encoder
from d2a_bench.generator.training import train_generator
from d2a_bench.generator.validation import validate
from d2a_bench.methods.registry import make_method
from d2a_bench.policy.configuration_policy import AutoencoderConfig
from d2a_bench.policy.modeling_autoencoder import FrameAutoencoder

SMALL_AE = AutoencoderConfig(latent_channels=4, widths=(8, 8, 8))
DDP_TRAIN = GeneratorTrainConfig(
    ae_steps=2, ae_batch=4, steps=3, batch=4, warmup_steps=0, checkpoint_every=1, threads=1
)


def small_config(variant: str = "full") -> GeneratorConfig:
    return GeneratorConfig(
        variant=variant,
        autoencoder=SMALL_AE,
        dim=32,
        depth_layers=1,
        heads=2,
        text_dim=16,
        object_dim=8,
        sample_steps=2,
    )


@pytest.fixture(scope="module")
def case(small_dataset):
    return case_from_episode(next(iter_episodes(small_dataset)), "case_0003")[0]


def test_fusion_block_is_the_papers_formula():
    """h' = h + LayerNorm(y * G) * (y * G) with G = sigmoid(W_g y + b_g)."""
    torch.manual_seed(0)
    block = FusionBlock(8)
    h, y = torch.randn(2, 5, 8), torch.randn(2, 5, 8)
    g = torch.sigmoid(y @ block.gate.weight.T + block.gate.bias)
    m = y * g
    expected = h + torch.nn.functional.layer_norm(m, (8,)) * m
    assert torch.allclose(block(h, y), expected, atol=1e-6)


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_denoiser_predicts_latents_of_every_generated_frame(variant):
    """The DiT maps noisy (B, M, C, T, h, w) latents to the same shape, M = 2 with depth, else 1."""
    cfg = small_config(variant)
    model = Draw2ActDiT(cfg, text_dim=16)
    # adaLN-Zero starts every residual branch and the head at zero, which would hide the wiring.
    for layer in [model.out, model.ada_out[1], *(block.ada[1] for block in model.blocks)]:
        torch.nn.init.normal_(layer.weight, std=0.1)
    m = 2 if cfg.spec.depth else 1
    size = cfg.autoencoder.latent_size
    noisy = torch.randn(2, m, 4, cfg.frames - 1, size, size)
    objects = torch.randn(2, 8, cfg.latent_frames, size, size) if cfg.spec.object_features else None
    text, valid = torch.randn(2, 64, 16), torch.ones(2, 64, dtype=torch.bool)
    out = model(noisy, torch.tensor([10, 900]), torch.randn(2, 4, size, size), text, valid, objects)
    assert out.shape == noisy.shape
    assert torch.isfinite(out).all()
    other = model(noisy, torch.tensor([10, 900]), torch.randn(2, 4, size, size), text, valid, objects)
    assert not torch.allclose(out, other), "the reference latent must reach the prediction"


def test_paper_config_runs_at_reduced_width():
    """The paper-scale config (320x320, 49 frames, 2x2 patches) builds and denoises at a CPU-sized width."""
    cfg = replace(
        preset("paper"),
        dim=32,
        depth_layers=1,
        heads=1,
        text_encoder="offline",
        text_dim=16,
        object_encoder="patch-projection",
    )
    assert preset("paper").dim == 3072 and preset("paper").depth_layers == 42
    model = Draw2ActDiT(cfg, text_dim=16)
    size = cfg.autoencoder.latent_size
    assert size == 40 and cfg.tokens_per_frame == 400
    noisy = torch.randn(1, 2, 16, 48, size, size)
    objects = torch.randn(1, 1024, cfg.latent_frames, size, size)
    with torch.no_grad():
        out = model(
            noisy,
            torch.tensor([500]),
            torch.randn(1, 16, size, size),
            torch.randn(1, 64, 16),
            torch.ones(1, 64, dtype=torch.bool),
            objects,
        )
    assert out.shape == noisy.shape


def test_offline_text_encoder_keeps_numbers_near_their_neighbours():
    """Features are deterministic; 40 is nearer 41 than 90; words differ from each other."""
    enc = OfflineTextEncoder(64)
    a, b = enc.encode("point (40, 12)"), enc.encode("point (40, 12)")
    assert np.array_equal(a.features, b.features)
    assert a.valid.sum() == 6
    f40, f41, f90 = (enc.encode(str(n)).features[0] for n in (40, 41, 90))
    assert np.linalg.norm(f40 - f41) < np.linalg.norm(f40 - f90)
    red, green = enc.encode("red").features[0], enc.encode("green").features[0]
    assert np.linalg.norm(red - green) > 0.5
    with pytest.raises(InvalidArgumentError):
        get_text_encoder("bert", 64)


def test_t5_needs_local_weights(monkeypatch):
    """Without D2A_T5_WEIGHTS the t5 encoder says how to provide them instead of downloading."""
    monkeypatch.delenv("D2A_T5_WEIGHTS", raising=False)
    with pytest.raises(D2AError, match="D2A_T5_WEIGHTS"):
        get_text_encoder("t5", 64)


def test_first_frame_variants_see_no_coordinates(case):
    """The prompt loses its pixel coordinates, and only the full variant gets object features."""
    assert (
        strip_coordinates(
            "The robotic arm at blue point (64, 20) moves to the red cube at red point (40, 90), "
            "picks it up, and then moves to green point (80, 100)."
        )
        == "The robotic arm moves to the red cube, picks it up, and then moves to its destination."
    )
    for name, spec in VARIANTS.items():
        cond = case_conditions(case, small_config(name))
        assert ("(" in cond.prompt) == spec.coordinates_in_prompt
        assert np.array_equal(cond.reference, case.references[spec.reference])
        if spec.object_features:
            assert cond.object_features is not None
            assert cond.object_features.shape == (8, 12, 16, 16)
            assert cond.object_features.any()
        else:
            assert cond.object_features is None


def test_pipeline_makes_a_video_of_the_case(case):
    """Untrained weights still give a video of the right shape, frame 0 the case's, depth in range."""
    cfg = small_config()
    text = Draw2ActPipeline.text_encoder(cfg)
    pipe = Draw2ActPipeline(cfg, FrameAutoencoder(cfg.autoencoder), Draw2ActDiT(cfg, text.dim), text)
    video = pipe.generate(case, seed=1)
    video.check(case)
    assert np.array_equal(video.rgb[0], case.first_rgb)
    assert video.depth_m is not None
    assert cfg.depth_near_m <= video.depth_m[1:].min() and video.depth_m[1:].max() <= cfg.depth_far_m
    again = pipe.generate(case, seed=1)
    assert np.array_equal(again.rgb, video.rgb), "a seed fixes the sample"


@pytest.fixture(scope="module")
def trained(small_dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("gen") / "gen.pt"
    train = GeneratorTrainConfig(ae_steps=2, ae_batch=4, steps=2, batch=2, checkpoint_every=1)
    state = train_generator(small_dataset, out, small_config(), train, progress=False)
    return out, state


def test_training_writes_a_loadable_resumable_checkpoint(trained, small_dataset):
    """Two steps, then asking for three resumes from step 2; the checkpoint loads into a pipeline."""
    out, state = trained
    assert state["complete"] and state["step"] == 2
    assert out.with_name("gen.autoencoder.pt").is_file()
    more = GeneratorTrainConfig(ae_steps=2, ae_batch=4, steps=3, batch=2)
    state = train_generator(small_dataset, out, small_config(), more, progress=False)
    assert state["step"] == 3 and [e["step"] for e in state["log"]][:2] == [1, 2]
    pipe = load_generator(out)
    assert pipe.config == small_config()
    with pytest.raises(InvalidArgumentError, match="another config"):
        train_generator(small_dataset, out, small_config("point"), more, progress=False)


def test_release_checkpoint_samples_like_the_training_one(trained, case, tmp_path):
    """The float16 release loads, and is refused for resuming."""
    out, _ = trained
    release = export_release(out, tmp_path / "full.pt")
    video = load_generator(release).generate(case)
    video.check(case)
    with pytest.raises(InvalidArgumentError, match="release"):
        train_generator(Path("unused"), release, small_config(), progress=False)


def test_validation_writes_pictures_and_figures(trained, small_dataset, tmp_path):
    """Validation samples the held-out cases and reports pixel, trajectory and policy-joint errors."""
    out, _ = trained
    pipe = load_generator(out)
    figures = validate(pipe, load_videos(small_dataset, pipe.config, limit=1), tmp_path, step=7)
    assert (tmp_path / "step_000007.png").is_file()
    assert set(figures) == {"val_pixel_l1", "val_traj_l1_px", "val_policy_joint_mae_rad"}
    assert all(np.isfinite(v) and v >= 0 for v in figures.values())


def test_ours_is_a_method_with_checks(trained, case, tmp_path, monkeypatch):
    """``ours`` loads a checkpoint by path, names its variant, and refuses a mismatched one."""
    out, _ = trained
    method = make_method("ours", checkpoint=str(out), steps="1")
    assert method.outputs_depth and "full" in method.config()["variant"]
    method.generate(case).check(case)
    with pytest.raises(InvalidArgumentError, match="not 'point'"):
        make_method("ours", variant="point", checkpoint=str(out))
    with pytest.raises(GeneratorCheckpointError):
        make_method("ours", checkpoint=str(tmp_path / "missing.pt"))
    import d2a_bench.generator.checkpoint as checkpoint

    monkeypatch.setattr(checkpoint, "SHIPPED_DIR", tmp_path / "none")
    with pytest.raises(GeneratorCheckpointError, match="no shipped checkpoint for the 'point' variant"):
        make_method("ours", variant="point")
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(GeneratorCheckpointError, match="not a readable"):
        make_method("ours", checkpoint=str(tmp_path / "junk.pt"))


def test_torchrun_data_parallel_steps_are_the_single_process_steps(small_dataset, tmp_path):
    """Two gloo processes, each on half of every batch, end where one process on whole batches ends.

    Without DDP's gradient averaging each process would train on its half alone, and the weights
    would differ by ~1e-3 after three steps; the tolerance is far below that.
    """
    from ddp_train import torchrun

    single = tmp_path / "single.pt"
    train_generator(small_dataset, single, small_config(), DDP_TRAIN, progress=False, device="cpu")
    parallel = tmp_path / "ddp.pt"
    torchrun("generator", str(small_dataset), str(parallel))
    a = torch.load(single, weights_only=True)
    b = torch.load(parallel, weights_only=True)
    assert a["state"]["step"] == b["state"]["step"] == 3
    for name, weight in a["model"].items():
        assert torch.allclose(weight, b["model"][name], atol=1e-6), name
    # The zero-initialised head moves by about lr per step; unaveraged halves would move it differently.
    assert float(a["model"]["out.weight"].abs().max()) > 1e-4


def test_autoencoder_from_reads_generator_checkpoints_and_checks_the_shape(trained, tmp_path):
    """--autoencoder-from takes a generator checkpoint (training or release); another shape is refused."""
    from d2a_bench.generator.autoencoder_training import load_autoencoder

    out, _ = trained
    for path in (out, export_release(out, tmp_path / "release.pt")):
        ae, _ = load_autoencoder(path, SMALL_AE)
        assert ae.config == SMALL_AE
    with pytest.raises(InvalidArgumentError, match="another shape"):
        load_autoencoder(out, AutoencoderConfig(latent_channels=8, widths=(8, 8, 8)))
