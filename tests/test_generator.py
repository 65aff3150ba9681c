"""The Draw2Act generator: conditioning, both denoisers (U-Net, DiT), sampling, training, ``ours``."""

from __future__ import annotations

from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import pytest
import torch

from d2a_bench.autoencoder.configuration_autoencoder import AutoencoderConfig
from d2a_bench.autoencoder.modeling_autoencoder import FrameAutoencoder
from d2a_bench.conditioning.case import case_from_episode
from d2a_bench.dataset.reader import iter_episodes
from d2a_bench.errors import D2AError, InvalidArgumentError
from d2a_bench.generator.checkpoint import GeneratorCheckpointError, export_release
from d2a_bench.generator.conditioning import case_conditions
from d2a_bench.generator.configuration_generator import (
    GeneratorConfig,
    GeneratorTrainConfig,
    UNetConfig,
    paper_train_config,
    preset,
    training_preset,
)
from d2a_bench.generator.data import load_videos
from d2a_bench.generator.factory import load_generator, train_generator
from d2a_bench.generator.interface import GeneratorPipeline
from d2a_bench.generator.layers import FusionBlock
from d2a_bench.generator.text_encoder import OfflineTextEncoder, get_text_encoder
from d2a_bench.generator.unet.modeling_unet import Draw2ActUNet, ObjectFusion
from d2a_bench.generator.unet.pipeline_unet import Draw2ActPipeline, build_denoiser
from d2a_bench.generator.validation import validate
from d2a_bench.generator.variants import VARIANTS, strip_coordinates
from d2a_bench.generator.variants.base import CONTROLS
from d2a_bench.methods.registry import make_method

SMALL_AE = AutoencoderConfig(latent_channels=4, widths=(8, 8, 8))
DDP_TRAIN = GeneratorTrainConfig(
    ae_steps=2, ae_batch=4, steps=3, batch=4, warmup_steps=0, checkpoint_every=1, threads=1, dtype="float32"
)


SMALL_UNET = UNetConfig(
    widths=(8, 16),
    blocks=1,
    temporal_levels=(0, 1),
    attention_levels=(1,),
    heads=2,
    groups=4,
    temporal_reach=2,
    train_window=4,
)


def small_config(variant: str = "full") -> GeneratorConfig:
    """A generator small enough to train in seconds (the tests that compare runs exactly train it
    with ``GeneratorTrainConfig(dtype="float32")``)."""
    return GeneratorConfig(
        variant=variant,
        unet=SMALL_UNET,
        autoencoder=SMALL_AE,
        text_dim=16,
        object_dim=8,
        sample_steps=2,
    )


def _inputs(
    cfg: GeneratorConfig, batch: int = 2, frames: int | None = None
) -> dict[str, torch.Tensor | None]:
    """Random denoiser inputs for ``frames`` generated frames (default: the whole video)."""
    n = frames or cfg.frames - 1
    m = 2 if cfg.spec.depth else 1
    size = cfg.autoencoder.latent_size
    return {
        "noisy": torch.randn(batch, m, 4, n, size, size),
        "t": torch.tensor([10, 900][:batch]),
        "reference": torch.randn(batch, 4, size, size),
        "text": torch.randn(batch, 64, 16),
        "text_valid": torch.ones(batch, 64, dtype=torch.bool),
        "objects": torch.randn(batch, 8, n, size, size) if cfg.spec.object_features else None,
        "base": torch.randn(batch, m, 4, size, size),
        "control": torch.randn(batch, _control_channels(cfg), n, size, size) if cfg.spec.control else None,
    }


def _control_channels(cfg: GeneratorConfig) -> int:
    kind = cfg.spec.control
    return CONTROLS[kind] + (4 if kind == "entity" else 0) if kind else 0


def _wake(model: torch.nn.Module) -> None:
    """Random weights where the models start at zero (heads, adaLN, residual branches), to see the wiring."""
    torch.manual_seed(0)
    for param in model.parameters():
        if param.dim() > 1 and not param.abs().sum():
            torch.nn.init.normal_(param, std=0.1)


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
    """The U-Net maps noisy (B, M, C, T, h, w) latents to that shape (M = 2 with depth, else 1);
    the reference latent, the prompt and the object features all reach the prediction."""
    cfg = small_config(variant)
    model = build_denoiser(cfg, text_dim=16)
    _wake(model)
    x = _inputs(cfg)
    out = model(**x)
    assert out.shape == x["noisy"].shape and torch.isfinite(out).all()
    spec = cfg.spec
    used = {"reference": True, "text": spec.text, "objects": spec.object_features, "control": spec.control}
    for key in [k for k, v in used.items() if v]:
        other = model(**{**x, key: torch.randn_like(x[key])})  # type: ignore[arg-type]
        assert not torch.allclose(out, other), f"the {key} must reach the prediction"
    if not spec.text:  # no prompt attention: any text, even none valid, changes nothing
        text, valid = torch.randn_like(x["text"]), torch.zeros_like(x["text_valid"])  # type: ignore[arg-type]
        assert torch.equal(out, model(**{**x, "text": text, "text_valid": valid}))


def test_unet_with_modalities_along_time_predicts_the_same_layout():
    """The paper's layout (RGB and depth frames along time) maps the same inputs to the same shape,
    and each modality's prediction depends on the other's noisy latents through temporal attention."""
    cfg = replace(small_config(), unet=replace(SMALL_UNET, modalities_along_time=True))
    model = Draw2ActUNet(cfg, text_dim=16)
    _wake(model)
    x = _inputs(cfg, frames=6)
    out = model(**x)
    assert out.shape == x["noisy"].shape
    noisy = x["noisy"].clone()
    noisy[:, 1] = torch.randn_like(noisy[:, 1])  # other depth, same RGB
    assert not torch.allclose(model(**{**x, "noisy": noisy})[:, 0], out[:, 0])


def test_untrained_unet_copies_the_first_frame():
    """The U-Net's change head starts at zero: its first prediction is the first frame, held."""
    cfg = small_config()
    x = _inputs(cfg, frames=5)
    out = Draw2ActUNet(cfg, text_dim=16)(**x)
    assert torch.equal(out, x["base"][:, :, :, None].expand_as(out))


def test_unet_temporal_attention_is_local_around_the_reference():
    """The reference frame sees itself; a frame sees the reference and frames within the reach."""
    cfg = small_config()  # temporal_reach 2
    mask = Draw2ActUNet(cfg, 16).temporal_mask(torch.tensor([[3, 4, 5, 6, 7, 8]]))[0]
    assert mask[0].tolist() == [True] + [False] * 6
    assert mask[1:, 0].all()  # every frame sees the reference
    assert mask[1].tolist() == [True, True, True, True, False, False, False]  # frame 3 sees 3..5
    assert mask[4].tolist() == [True, False, True, True, True, True, True]  # frame 6 sees 4..8


def test_a_window_of_frames_matches_the_whole_video_where_the_reach_allows():
    """A frame's prediction depends on its neighbours within reach only, so a training window and the
    whole video agree on the frames whose neighbourhood the window holds (temporal attention at level 0,
    down and up: a receptive field of twice the reach)."""
    cfg = replace(small_config(), unet=replace(SMALL_UNET, temporal_levels=(0,)))
    model = Draw2ActUNet(cfg, text_dim=16).eval()
    _wake(model)
    x = _inputs(cfg, batch=1)
    assert x["objects"] is not None
    whole = model(**x)[:, :, :, 10:24]  # frames 11 .. 24
    part = model(
        **{**x, "noisy": x["noisy"][:, :, :, 10:24], "objects": x["objects"][:, :, 10:24]},
        frames=torch.arange(11, 25)[None],
    )
    field = 2 * cfg.unet.temporal_reach
    inner = slice(field, 14 - field)
    assert torch.allclose(part[:, :, :, inner], whole[:, :, :, inner], atol=1e-5)
    assert not torch.allclose(part[:, :, :, :1], whole[:, :, :, :1], atol=1e-5)  # the edge does differ


def test_object_fusion_changes_nothing_where_there_are_no_features():
    """Zero object features (the reference frame, away from the object) leave the hidden state as is."""
    fusion = ObjectFusion(8, 16)
    h = torch.randn(3, 16, 4, 4)
    assert torch.equal(fusion(h, torch.zeros(3, 8, 4, 4)), h)
    assert not torch.allclose(fusion(h, torch.randn(3, 8, 4, 4)), h)


@pytest.mark.parametrize("channels_last", [False, True])
def test_object_fusion_on_the_active_positions_is_the_dense_formula(channels_last):
    """Fusing only where the features are not zero gives the paper's block applied everywhere, with
    its gradients; positions without features keep their values bit for bit."""
    fusion = ObjectFusion(8, 16)
    torch.nn.init.normal_(fusion.fusion.norm.bias)  # a LayerNorm bias would show on zero features
    h = torch.randn(3, 16, 5, 5, requires_grad=True)
    y = torch.zeros(3, 8, 5, 5)
    y[0, :, 1, 2], y[2, :, 4, 0], y[2, :, 4, 1] = torch.randn(3, 8).unbind(0)
    x = h.contiguous(memory_format=torch.channels_last) if channels_last else h
    sparse = fusion(x, y)
    dense = fusion.fusion(h.permute(0, 2, 3, 1), fusion.proj(y).permute(0, 2, 3, 1)).permute(0, 3, 1, 2)
    assert torch.allclose(sparse, dense, atol=1e-6)
    away = y.abs().amax(1, keepdim=True).expand_as(h) == 0
    assert torch.equal(sparse[away], h[away]) and not torch.equal(sparse[~away], h[~away])
    (grad_sparse,) = torch.autograd.grad(sparse.square().sum(), fusion.fusion.gate.weight)
    (grad_dense,) = torch.autograd.grad(dense.square().sum(), fusion.fusion.gate.weight)
    assert torch.allclose(grad_sparse, grad_dense, atol=1e-5)


def test_paper_preset_is_the_papers_shape_on_a_pretrained_cogvideox():
    """--config paper: 69 frames at 320x320 on the pretrained CogVideoX, DINOv2 and its own T5; the
    removed DiT's checkpoints are refused with what to do."""
    cfg = preset("paper", pretrained="/weights")
    assert cfg.backbone == "cogvideox" and cfg.cogvideox is not None
    assert (cfg.frames, cfg.image_size, cfg.object_grid, cfg.object_frames) == (69, 320, 40, 18)
    assert cfg.object_encoder == "dinov2" and cfg.cogvideox.pretrained == "/weights"
    assert GeneratorConfig.from_dict(cfg.to_dict()) == cfg
    old = {**small_config().to_dict(), "backbone": "dit", "dim": 192, "patch": 8}
    with pytest.raises(InvalidArgumentError, match="DiT"):
        GeneratorConfig.from_dict(old)
    with pytest.raises(InvalidArgumentError, match="4k"):
        replace(cfg, frames=50)


def test_training_presets_apply_a_commands_choices_and_refuse_the_other_configs():
    """``tiny`` takes training overrides and refuses paper-only options; ``paper`` starts from the
    paper's training settings, drops the autoencoder stage and applies its own options."""
    config, train = training_preset("tiny", "point", steps=7, dtype="float32")
    assert config == preset("tiny", "point") and (train.steps, train.dtype) == (7, "float32")
    with pytest.raises(InvalidArgumentError, match="for --config paper"):
        training_preset("tiny", lora_rank=8)
    config, train = training_preset(
        "paper", pretrained="/w", frames=49, image_size=128, object_encoder="patch-projection", ae_steps=3
    )
    assert config.cogvideox is not None and config.cogvideox.image_size == 128 and config.frames == 49
    assert (config.object_encoder, config.object_dim) == ("patch-projection", 64)
    assert train == paper_train_config()
    config, _ = training_preset("tiny", widths=(32, 64, 128), blocks=1, decoder="subpixel", sample_steps=2)
    assert (config.unet.widths, config.unet.blocks, config.sample_steps) == ((32, 64, 128), 1, 2)
    assert config.autoencoder == replace(preset("tiny").autoencoder, decoder="subpixel")
    with pytest.raises(InvalidArgumentError, match="for --config tiny"):
        training_preset("paper", pretrained="/w", blocks=1)


def test_training_windows_know_where_the_gripper_closes(small_dataset):
    """``VideoSet.grasp`` is each episode's first closed gripper command, and a training batch
    marks the frames around it in its own window's frame numbers."""
    from d2a_bench.generator.unet.training_unet import TrainingBatch

    data = load_videos(small_dataset, small_config())
    by_seed = {e.seed: e for e in iter_episodes(small_dataset)}
    episodes = [by_seed[seed] for seed in data.seeds]
    assert data.grasp.tolist() == [int(np.argmax(e.gripper > 0.5)) for e in episodes]
    assert all(0 < g < e.n_frames and e.gripper[g] > 0.5 for g, e in zip(data.grasp, episodes, strict=True))
    frames = torch.tensor([[10, 11, 12, 13, 14, 15, 16, 17], [1, 2, 3, 4, 5, 6, 7, 8]])
    drawn = TrainingBatch(torch.zeros(2), frames, {}, torch.zeros(2), torch.tensor([14, 30]))
    assert drawn.near_grasp(4, 2).tolist() == [[1, 1, 1, 1, 1, 1, 1, 0], [0] * 8]
    assert drawn.near_grasp(0, 0).sum() == 1


def test_a_training_set_can_be_the_datasets_first_episodes(small_dataset):
    """``--max-episodes N`` (``GeneratorTrainConfig.max_episodes``): the first N, the same frames."""
    whole = load_videos(small_dataset, small_config())
    first = load_videos(small_dataset, small_config(), limit=2)
    assert first.seeds == whole.seeds[:2] and first.rgb.shape[0] == 2
    np.testing.assert_array_equal(first.rgb, whole.rgb[:2])
    np.testing.assert_array_equal(first.depth, whole.depth[:2])
    with pytest.raises(InvalidArgumentError, match="max_episodes"):
        GeneratorTrainConfig(max_episodes=-1)


def test_a_training_batch_renders_the_object_features_of_its_window(small_dataset):
    """The training set keeps ``full``'s object features sparse (a patch and its places), and a
    batch renders its window's frames: the dense features at those frames, through float16."""
    from d2a_bench.generator.unet.training_unet import latent_set, training_batch

    cfg = small_config()
    pipe = _pipe("full")
    data = load_videos(small_dataset, cfg)
    lat = latent_set(data, pipe, progress=False, set_stats=True)
    assert lat.cond["objects"] is None and lat.tracks is not None and len(lat.tracks) == len(data)
    drawn = training_batch(lat, cfg, 3, torch.Generator().manual_seed(4))
    objects = drawn.cond["objects"]
    assert objects is not None and objects.shape[:3] == (3, 8, cfg.unet.train_window)
    for k, frames in enumerate(drawn.frames):
        # The episode is the one whose latents the batch took.
        matches = [e for e in range(len(data)) if torch.equal(drawn.x0[k], lat.videos[e][:, :, frames - 1])]
        assert len(matches) == 1
        dense = case_conditions(data.cases[matches[0]], cfg, pipe.objects).object_features
        assert dense is not None
        want = torch.from_numpy(dense[:, frames.numpy() - 1]).half().float()
        assert torch.equal(objects[k], want)
        assert objects[k].abs().sum() > 0
    plain = latent_set(data, _pipe("trajectory-3d"), progress=False, set_stats=True)
    assert plain.tracks is None
    assert training_batch(plain, small_config("trajectory-3d"), 2, torch.Generator()).cond["objects"] is None


def _pipe(variant: str) -> Draw2ActPipeline:
    cfg = small_config(variant)
    text = Draw2ActPipeline.text_encoder(cfg)
    return Draw2ActPipeline(cfg, FrameAutoencoder(cfg.autoencoder), build_denoiser(cfg, text.dim), text)


def test_subpixel_decoder_makes_frames_of_the_same_size_and_old_configs_read_as_upsample():
    """The pixel-shuffle decoder inverts the same encoder at the same size with fewer weights at
    full resolution; a config saved before the option reads back as the upsampling decoder."""
    cfg = preset("tiny").autoencoder
    sub = FrameAutoencoder(replace(cfg, decoder="subpixel"))
    x = torch.rand(2, 3, cfg.image_size, cfg.image_size)
    assert sub(x).shape == x.shape and sub.encode(x).shape == FrameAutoencoder(cfg).encode(x).shape
    old = {k: v for k, v in asdict(cfg).items() if k != "decoder"}
    assert AutoencoderConfig.from_dict(old).decoder == "upsample"
    with pytest.raises(InvalidArgumentError, match="decoder"):
        replace(cfg, decoder="bilinear")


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
            assert cond.object_features.shape == (8, 48, 16, 16)  # one time step a generated frame
            assert cond.object_features.any()
        else:
            assert cond.object_features is None
        assert (cond.prompt == "") == (not spec.text)
        if spec.control:  # one map a generated frame, on the latent grid
            assert cond.control is not None and cond.control.shape == (CONTROLS[spec.control], 48, 16, 16)
        else:
            assert cond.control is None


@pytest.mark.parametrize("variant", ["draganything-sim", "tora-sim-rgbd", "full-displacement"])
def test_a_control_maps_scheme_trains_and_samples(small_dataset, trained, case, tmp_path, variant):
    """A scheme with control maps (a re-implemented baseline's, or ``full``'s with displacement
    maps added) runs the whole path: its control maps (and object features) go through training
    windows and sampling, and its video has the modalities it generates."""
    out = tmp_path / "baseline.pt"
    train = GeneratorTrainConfig(steps=1, batch=2, checkpoint_every=1)
    ae = trained[0].with_name("gen.autoencoder.pt")
    train_generator(small_dataset, out, small_config(variant), train, autoencoder_from=ae, progress=False)
    pipe = load_generator(out)
    cond = pipe.condition_tensors([case_conditions(case, pipe.config)])
    channels = 1 + 4 if variant.startswith("draganything") else 2  # entity: heat map + 4 latent channels
    assert cond["control"] is not None and cond["control"].shape[1] == channels
    assert (cond["objects"] is not None) == variant.startswith("full")
    video = pipe.generate(case)
    assert video.rgb.shape[0] == case.n_frames
    assert (video.depth_m is not None) == (variant.endswith("-rgbd") or variant.startswith("full"))


def test_pipeline_makes_a_video_of_the_case(case):
    """Untrained weights still give a video of the right shape, frame 0 the case's, depth in range."""
    cfg = small_config()
    text = Draw2ActPipeline.text_encoder(cfg)
    pipe = Draw2ActPipeline(cfg, FrameAutoencoder(cfg.autoencoder), build_denoiser(cfg, text.dim), text)
    video = pipe.generate(case, seed=1)
    video.check(case)
    assert np.array_equal(video.rgb[0], case.first_rgb)
    assert video.depth_m is not None
    assert cfg.depth_near_m <= video.depth_m[1:].min() and video.depth_m[1:].max() <= cfg.depth_far_m
    again = pipe.generate(case, seed=1)
    assert np.array_equal(again.rgb, video.rgb), "a seed fixes the sample"
    assert isinstance(pipe, GeneratorPipeline), "the U-Net pipeline offers the shared interface"


@pytest.fixture(scope="module")
def trained(small_dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("gen") / "gen.pt"
    train = GeneratorTrainConfig(ae_steps=2, ae_batch=4, steps=2, batch=2, checkpoint_every=1)
    state = train_generator(small_dataset, out, small_config(), train, progress=False)
    return out, state


def test_a_video_decodes_in_channels_last_as_in_the_contiguous_layout(trained, case):
    """``decode_video`` decodes in channels_last for speed; the frames are those of the plain layout
    (in float32: under bfloat16 the decoder runs in it too, see the next test)."""
    pipe = load_generator(trained[0], dtype="float32")
    latents = torch.randn(pipe.model.modalities, 4, 3, *(2 * [pipe.config.autoencoder.latent_size]))
    video = pipe.decode_video(latents, case)
    mean, std = pipe._stats(0)
    with torch.no_grad():
        plain = pipe.autoencoder.decode((latents[0].transpose(0, 1) * std + mean).contiguous())
    expected = (plain.clamp(0, 1).permute(0, 2, 3, 1).numpy() * 255 + 0.5).astype(np.uint8)
    assert video.rgb.shape[0] == 4 and np.abs(video.rgb[1:].astype(int) - expected).max() <= 1


def test_a_video_decodes_in_bfloat16_within_a_few_levels_of_float32(trained, case):
    """Under ``dtype=bfloat16`` the decoder runs in bfloat16 too; the frames stay near float32's (the
    shipped decoder: within 2 levels of 255; this barely trained one on random latents: 8, mean 1/2)."""
    frames = []
    for dtype in ("float32", "bfloat16"):
        pipe = load_generator(trained[0], dtype=dtype)
        size = pipe.config.autoencoder.latent_size
        latents = torch.randn(
            pipe.model.modalities, 4, 3, size, size, generator=torch.Generator().manual_seed(0)
        )
        frames.append(pipe.decode_video(latents, case).rgb.astype(int))
    diff = np.abs(frames[0] - frames[1])
    assert pipe.precision.dtype == "bfloat16" and diff.max() <= 8 and diff.mean() <= 0.5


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


def test_a_weight_average_is_kept_resumed_and_released(small_dataset, trained, tmp_path):
    """``ema_decay``: the checkpoint keeps the average beside the weights, a resumed run goes on
    with it (and refuses to drop it), and the release ships the average, not the last weights;
    the run also trains at the sampler's timesteps with the object's cells weighted, and the
    model card says all three."""
    from d2a_bench.checkpoint_io import load_checkpoint
    from d2a_bench.generator.card import model_card

    out = tmp_path / "ema.pt"
    train = GeneratorTrainConfig(
        ae_steps=2,
        ae_batch=4,
        steps=2,
        batch=2,
        checkpoint_every=1,
        ema_decay=0.5,
        sampler_timesteps=True,
        object_loss_weight=2.0,
    )
    ae = trained[0].with_name("gen.autoencoder.pt")
    train_generator(small_dataset, out, small_config(), train, autoencoder_from=ae, progress=False)
    ckpt = load_checkpoint(out)
    assert set(ckpt["ema"]) < set(ckpt["model"]) and "latent_mean" not in ckpt["ema"]  # parameters only
    name = next(k for k in ckpt["ema"] if not torch.equal(ckpt["ema"][k], ckpt["model"][k]))
    state = train_generator(
        small_dataset, out, small_config(), replace(train, steps=3), autoencoder_from=ae, progress=False
    )
    assert state["step"] == 3 and not torch.equal(load_checkpoint(out)["ema"][name], ckpt["ema"][name])
    with pytest.raises(InvalidArgumentError, match="weight average"):
        plain = replace(train, steps=4, ema_decay=0.0)
        train_generator(small_dataset, out, small_config(), plain, autoencoder_from=ae, progress=False)
    shipped = load_checkpoint(export_release(out, tmp_path / "release.pt"))
    last = load_checkpoint(out)
    assert torch.allclose(shipped["model"][name].float(), last["ema"][name], atol=1e-2)
    assert shipped["state"]["released"] == "weight average"
    # Evaluating the training checkpoint means its average too (what validation measured), not
    # the last weights: it and its release load the same denoiser, to float16 rounding.
    resumable, release = (load_generator(p).model.state_dict() for p in (out, tmp_path / "release.pt"))
    assert torch.allclose(resumable[name], last["ema"][name]) and not torch.equal(
        resumable[name], last["model"][name]
    )
    assert torch.allclose(resumable[name], release[name], atol=1e-2)
    card = model_card(tmp_path / "release.pt", "d2a-bench train-generator ...")
    assert "weight average: decay 0.5" in card and "x3 on the object" in card
    assert "trained only at the timesteps of its" in card
    for option in ({"ema_decay": 0.9}, {"grasp_loss_weight": 2.0}):
        with pytest.raises(InvalidArgumentError, match="tiny"):
            training_preset("paper", **option)

    # The resumable checkpoint lost: the release goes on with a fresh optimizer, from its average.
    again = tmp_path / "again.pt"
    with pytest.raises(InvalidArgumentError, match="ema_decay"):
        train_generator(
            small_dataset, again, small_config(), plain, restart_from=tmp_path / "release.pt", progress=False
        )
    with pytest.raises(InvalidArgumentError, match="optimizer"):
        train_generator(small_dataset, again, small_config(), train, restart_from=out, progress=False)
    state = train_generator(
        small_dataset, again, small_config(), replace(train, steps=4), restart_from=tmp_path / "release.pt"
    )
    assert state["step"] == 4 and [e["step"] for e in state["log"]][:3] == [1, 2, 3]
    assert state["restarts"] == [
        {
            "step": 3,
            "from": "release.pt",
            "weights": "the weight average",
            "optimizer": "fresh",
            "changed": {"steps": [3, 4]},
        }
    ]
    assert state["precision"][-1]["from_step"] == 3 and state["precision"][-1]["cpu_s_before"] > 0
    lost = "restarted at step 3 from the release `release.pt` (the weight average, fresh optimizer): its "
    assert lost in model_card(again, "cmd")

    # A later stage from the release that trains on with another loss says what it changed.
    tuned = tmp_path / "tuned.pt"
    stage = replace(train, steps=4, grasp_loss_weight=3.0)
    train_generator(small_dataset, tuned, small_config(), stage, restart_from=tmp_path / "release.pt")
    card = model_card(tuned, "cmd")
    assert "trained on with grasp_loss_weight 0.0 -> 3.0, steps 3 -> 4" in card
    assert "x4 on the frames from 4 before the gripper closes to 2 after" in card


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
    assert set(figures) == {
        "val_pixel_l1",
        "val_traj_l1_px",
        "val_policy_joint_mae_rad",
        "val_success",
        "val_sample_s",
    }
    assert all(np.isfinite(v) and v >= 0 for v in figures.values()) and figures["val_success"] <= 1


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


@pytest.mark.slow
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
    from d2a_bench.generator.checkpoint import load_autoencoder

    out, _ = trained
    for path in (out, export_release(out, tmp_path / "release.pt")):
        ae, _ = load_autoencoder(path, SMALL_AE)
        assert ae.config == SMALL_AE
    with pytest.raises(InvalidArgumentError, match="another shape"):
        load_autoencoder(out, AutoencoderConfig(latent_channels=8, widths=(8, 8, 8)))


def test_object_cells_mark_the_latent_cells_the_dilated_mask_touches():
    """On an 8-cell grid of a 32-pixel frame (4 pixels a cell) a cell is set exactly where one of
    its pixels is in the object's mask dilated by 2 pixels, and nowhere in a frame without it."""
    from d2a_bench.generator.data import dilate
    from d2a_bench.generator.unet.training_unet import object_cells

    mask = np.zeros((1, 2, 32, 32), bool)
    mask[0, 1, 9:11, 20:22] = True
    cells = object_cells(mask, 8)
    assert cells.shape == (1, 2, 8, 8) and not cells[0, 0].any()
    ys, xs = np.nonzero(dilate(mask[0, 1], 2))
    assert set(zip(*np.nonzero(cells[0, 1].numpy()), strict=True)) == set(zip(ys // 4, xs // 4, strict=True))
    assert 4 <= int(cells.sum()) <= 9  # a 6x6-pixel patch spans 2 to 3 cells each way


def test_sampler_timesteps_train_only_where_the_sampler_steps():
    """``sampler_timesteps``: the training timesteps are the sampler's own for the config's passes."""
    from d2a_bench.generator.unet.training_unet import timestep_sampler

    draw = timestep_sampler(
        GeneratorTrainConfig(sampler_timesteps=True), replace(preset("tiny"), sample_steps=2)
    )
    drawn = draw(400, torch.Generator().manual_seed(0))
    assert set(drawn.tolist()) == {999, 500}
    spread = timestep_sampler(GeneratorTrainConfig(), preset("tiny"))(400, torch.Generator().manual_seed(0))
    assert len(set(spread.tolist())) > 100
