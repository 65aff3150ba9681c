"""The multimodal policy: network, training resumption, loading and input checks (tiny configs)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from d2a_bench.autoencoder.configuration_autoencoder import AutoencoderConfig
from d2a_bench.config import DepthConfig
from d2a_bench.errors import InvalidArgumentError
from d2a_bench.policy.configuration_policy import PolicyConfig, TrainConfig
from d2a_bench.policy.data import augment_clip, load_episodes, sample_clips
from d2a_bench.policy.inference import CheckpointError, load_policy, predict
from d2a_bench.policy.modeling_policy import GRIPPER, OUTPUTS, MultimodalPolicy
from d2a_bench.policy.training import train_policy

TINY = PolicyConfig(
    autoencoder=AutoencoderConfig(widths=(8, 8, 8), latent_channels=4),
    dim=16,
    heads=2,
    spatial_layers=1,
    temporal_layers=1,
)
QUICK = TrainConfig(
    ae_steps=2,
    ae_batch=2,
    steps=3,
    batch=2,
    clip_frames=4,
    warmup_steps=1,
    checkpoint_every=2,
    val_every=3,
    val_episodes=1,
)


@pytest.mark.parametrize("variant", ["rgbd", "rgb"])
def test_network_maps_clips_to_per_frame_outputs(variant):
    """Both variants turn (B, T) clips into 7 joints + 1 gripper logit per frame."""
    model = MultimodalPolicy(dataclasses.replace(TINY, variant=variant))
    rgb, depth = torch.rand(2, 5, 3, 128, 128), torch.rand(2, 5, 1, 128, 128)
    out = model(rgb, depth if variant == "rgbd" else None)
    assert out.shape == (2, 5, OUTPUTS)
    assert (model.depth is None) == (variant == "rgb")


def test_wrist_angle_is_unwrapped_along_the_video():
    """Targets -> joints recovers a wrist that turns past 90 degrees, which one frame cannot tell."""
    model = MultimodalPolicy(TINY)
    t = torch.linspace(0, 1, 49)
    joints = torch.zeros(1, 49, 7)
    joints[..., 0] = 0.3 * t
    joints[..., 6] = -1.9 * torch.sin(t * 2.5)  # 0 -> -1.9 rad and back to about -1.1
    out = torch.zeros(1, 49, OUTPUTS)
    out[..., :GRIPPER] = model.targets(joints)
    assert torch.allclose(model.joints(out), joints, atol=1e-5)
    # The same frames turned by pi look alike and give the same targets.
    turned = joints.clone()
    turned[..., 6] += torch.pi
    assert torch.allclose(model.targets(turned), model.targets(joints), atol=1e-5)


def test_augmentations_keep_shapes_and_ranges(small_dataset):
    """Augmented clips keep their shapes and value ranges, and do change the pixels."""
    data = load_episodes(small_dataset, _depth())
    rng = np.random.default_rng(0)
    *batch, t0 = sample_clips(data, 4, 8, rng)
    assert t0.shape == (4,) and int(t0.max()) <= data.rgb.shape[1] - 8
    out = augment_clip(*batch, np.random.default_rng(3))
    for a, b in zip(batch, out, strict=True):
        assert a.shape == b.shape
    assert out[0].min() >= 0 and out[0].max() <= 1
    assert not torch.equal(out[0], batch[0])


def test_several_datasets_load_in_order_with_a_limit_each(small_dataset):
    """Datasets given together are read in order, ``limit`` episodes of each."""
    one = load_episodes(small_dataset, _depth())
    both = load_episodes([small_dataset, small_dataset], _depth(), limit=2)
    assert both.seeds == (*one.seeds[:2], *one.seeds[:2])
    assert np.array_equal(both.rgb[2], one.rgb[0]) and np.array_equal(both.joints[3], one.joints[1])


def _depth():
    from d2a_bench.config import DepthConfig

    return DepthConfig(TINY.depth_near_m, TINY.depth_far_m)


@pytest.fixture(scope="module")
def tiny_checkpoint(small_dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("ckpt") / "tiny.pt"
    train_policy(small_dataset, out, "rgbd", None, QUICK, TINY, progress=False)
    return out


def test_training_resumes_from_its_checkpoint(small_dataset, tiny_checkpoint, tmp_path):
    """A finished run is left alone; an interrupted one resumes at its step; more steps extend it."""
    ckpt = torch.load(tiny_checkpoint, weights_only=True)
    assert ckpt["state"]["complete"] and ckpt["state"]["step"] == 3
    out = tmp_path / "resume.pt"
    out.write_bytes(tiny_checkpoint.read_bytes())
    assert train_policy(small_dataset, out, "rgbd", None, QUICK, TINY, progress=False)["step"] == 3
    torch.save({**ckpt, "state": {**ckpt["state"], "step": 2, "complete": False}}, out)  # killed at step 2
    assert train_policy(small_dataset, out, "rgbd", None, QUICK, TINY, progress=False)["step"] == 3
    between = {**ckpt["state"], "stage": "autoencoder", "step": QUICK.ae_steps, "complete": False}
    torch.save({**ckpt, "state": between}, out)  # killed after stage 1, before the policy's first checkpoint
    state = train_policy(small_dataset, out, "rgbd", None, QUICK, TINY, progress=False)
    ae_l1 = [e["l1"] for e in ckpt["state"]["log"] if e.get("stage") == "autoencoder"]
    assert state["step"] == 3 and state["autoencoder_l1"] == ae_l1[-1]
    longer = dataclasses.replace(QUICK, steps=5)
    state = train_policy(small_dataset, out, "rgbd", None, longer, TINY, progress=False)
    assert state["step"] == 5
    assert torch.load(out, weights_only=True)["state"]["complete"]


def test_predict_checks_its_inputs(tiny_checkpoint):
    """Wrong channels, dtype or depth shape, or no depth for rgbd, get errors; other sizes are resized."""
    model = load_policy(tiny_checkpoint)
    rgb = np.zeros((6, 128, 128, 3), np.uint8)
    depth = np.full((6, 128, 128), 1.5, np.float32)
    pred = predict(model, rgb, depth)
    assert pred.joints.shape == (6, 7) and pred.gripper.shape == (6,)
    with pytest.raises(InvalidArgumentError, match="needs a depth video"):
        predict(model, rgb)
    with pytest.raises(InvalidArgumentError, match=r"\(N, H, W, 3\)"):
        predict(model, rgb[..., :1], depth)
    with pytest.raises(InvalidArgumentError, match="uint8"):
        predict(model, rgb.astype(np.float32), depth)
    with pytest.raises(InvalidArgumentError, match="depth video is"):
        predict(model, rgb, depth[:3])
    with pytest.warns(UserWarning, match="resizing"):
        small = predict(model, np.zeros((6, 64, 64, 3), np.uint8), np.ones((6, 64, 64), np.float32))
    assert small.joints.shape == (6, 7)


def test_bad_checkpoints_are_named(tmp_path, tiny_checkpoint):
    """A missing, corrupt, foreign or mismatched checkpoint gets an error naming the file."""
    with pytest.raises(CheckpointError, match="no policy checkpoint"):
        load_policy(tmp_path / "none.pt")
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"\x00not a checkpoint")
    with pytest.raises(CheckpointError, match=r"junk\.pt"):
        load_policy(junk)
    other = tmp_path / "other.pt"
    torch.save({"schema": "something/else"}, other)
    with pytest.raises(CheckpointError, match="not a d2a-bench policy"):
        load_policy(other)
    ckpt = torch.load(tiny_checkpoint, weights_only=True)
    ckpt["policy_config"] = {**ckpt["policy_config"], "dim": 32}
    torch.save(ckpt, other)
    with pytest.raises(CheckpointError, match="does not match"):
        load_policy(other)


@pytest.mark.slow
def test_torchrun_gradients_are_the_single_process_gradients(small_dataset, tmp_path):
    """Two gloo processes, each with half of a batch, get the gradients of one process on all of it."""
    from ddp_train import policy_gradients, torchrun

    single, parallel = tmp_path / "single.pt", tmp_path / "ddp.pt"
    policy_gradients(small_dataset, single)
    torchrun("policy-gradients", str(small_dataset), str(parallel))
    a, b = torch.load(single), torch.load(parallel)
    assert a.keys() == b.keys() and len(a) > 20
    for name, grad in a.items():
        assert torch.allclose(grad, b[name], rtol=1e-4, atol=1e-7), name
    assert max(float(g.abs().max()) for g in a.values()) > 1e-3  # not a vacuous comparison


@pytest.mark.slow
def test_torchrun_training_ends_where_one_process_ends(small_dataset, tmp_path):
    """`train_policy` under torchrun (both stages data-parallel) ends on the single-process weights.

    Weight matrices agree to 1e-6 (without DDP's averaging they differ by ~2e-3 after these
    steps). Bias vectors are left out: key biases and biases before a per-channel GroupNorm
    have a zero gradient in exact arithmetic, and Adam turns its float noise into +-lr steps.
    """
    from ddp_train import torchrun

    single, parallel = tmp_path / "single.pt", tmp_path / "ddp.pt"
    train_policy(small_dataset, single, "rgbd", None, QUICK, TINY, progress=False, device="cpu")
    torchrun("policy", str(small_dataset), str(parallel))
    a = torch.load(single, weights_only=True)
    b = torch.load(parallel, weights_only=True)
    assert a["state"]["step"] == b["state"]["step"] == QUICK.steps
    assert a["state"]["stage"] == b["state"]["stage"] == "policy"
    matrices = [n for n, w in a["model"].items() if w.dim() >= 2 and w.is_floating_point()]
    assert len(matrices) > 20
    for name in matrices:
        assert torch.allclose(a["model"][name], b["model"][name], atol=1e-6), name


@pytest.mark.slow
def test_a_policy_trains_on_the_paper_env_and_scores_its_videos(tmp_path):
    """D2A-PickPlace-Paper-v0 (69 frames at 320x320): train-policy resizes its episodes to the
    policy's 128x128 and widens the temporal positions to 69 frames; evaluate reads and replays
    its 69-frame videos through that policy."""
    from d2a_bench.cli import main

    data = tmp_path / "paper"
    assert (
        main(
            [
                "generate",
                "--env",
                "D2A-PickPlace-Paper-v0",
                "--episodes",
                "1",
                "--seed",
                "3",
                "--out",
                str(data),
            ]
        )
        == 0
    )
    arrays = load_episodes(data, DepthConfig(0.85, 2.0), size=128)
    assert arrays.rgb.shape[1:] == (69, 128, 128, 3) and arrays.depth.shape[1:] == (69, 128, 128)
    policy = tmp_path / "policy.pt"
    argv = ["--data", str(data), "--steps", "1", "--ae-steps", "1", "--out", str(policy)]
    assert main(["train-policy", *argv]) == 0
    assert load_policy(policy).config.max_frames == 69
    out = tmp_path / "eval"
    argv = ["--env", "D2A-PickPlace-Paper-v0", "--episodes", "1", "--seed", "3", "--policy", str(policy)]
    assert main(["evaluate", "--method", "first-frame", *argv, "--out", str(out)]) == 0
    assert (out / "results.json").is_file()


def test_the_rgbd_wrist_can_be_read_from_rgb_alone():
    """``wrist_from="rgb"``: the wrist outputs do not depend on the depth video, the rest does."""
    torch.manual_seed(0)
    model = MultimodalPolicy(dataclasses.replace(TINY, wrist_from="rgb")).eval()
    rgb = torch.rand(1, 3, 3, 128, 128)
    with torch.no_grad():
        one = model(rgb, torch.rand(1, 3, 1, 128, 128))
        two = model(rgb, torch.rand(1, 3, 1, 128, 128))
    assert one.shape == (1, 3, 9)
    assert torch.allclose(one[..., 6:8], two[..., 6:8]) and not torch.allclose(one[..., :6], two[..., :6])
    with pytest.raises(InvalidArgumentError, match="wrist_from"):
        dataclasses.replace(TINY, wrist_from="depth")


def test_validation_can_replay_held_out_episodes(small_dataset, tiny_checkpoint, make):
    """``val_replays``: validation also replays episodes and reports how many succeed."""
    from d2a_bench.policy.training import evaluate

    model = load_policy(tiny_checkpoint)
    data = load_episodes(small_dataset, _depth())
    figures = evaluate(model, data, 1, replays=2, env=make())
    assert 0.0 <= figures["val_success"] <= 1.0 and "joint7_mae_rad" in figures
    assert "val_success" not in evaluate(model, data, 1)


def test_hand_crops_are_centred_where_asked():
    from d2a_bench.policy.modeling_policy import hand_crops

    frames = torch.zeros(1, 3, 128, 128)
    frames[0, :, 40, 90] = 1.0  # the pixel whose centre is (90.5, 40.5)
    crop = hand_crops(frames, torch.tensor([[90.5 / 128, 40.5 / 128]]), 16)
    assert crop.shape == (1, 3, 16, 16)
    peak = divmod(int(crop[0, 0].argmax()), 16)
    assert peak in {(7, 7), (7, 8), (8, 7), (8, 8)}


def test_a_crop_wrist_policy_trains_loads_and_predicts(small_dataset, tmp_path):
    """``wrist_from="crop"``: the hand's position is an output, learned; the crop follows it."""
    from d2a_bench.policy.modeling_policy import HAND

    cfg = dataclasses.replace(TINY, wrist_from="crop", crop_px=16)
    out = tmp_path / "crop.pt"
    state = train_policy(small_dataset, out, "rgb", None, QUICK, cfg, progress=False)
    assert state["complete"]
    model = load_policy(out)
    assert model.config.wrist_from == "crop" and model.wrist_crop is not None
    assert model.config.window == QUICK.clip_frames  # whole videos are read in clips' windows
    data = load_episodes(small_dataset, _depth())
    assert data.hand is not None and data.hand.shape == (*data.joints.shape[:2], 2)
    assert data.hand.min() > 0.0 and data.hand.max() < 1.0
    pred = predict(model, data.rgb[0])
    assert pred.joints.shape == (data.rgb.shape[1], 7)
    with torch.no_grad():
        rgb = torch.from_numpy(data.rgb[:1]).permute(0, 1, 4, 2, 3).float() / 255.0
        assert model(rgb)[..., HAND].shape == (1, data.rgb.shape[1], 2)


def test_a_release_copy_resumes_with_a_fresh_optimizer(small_dataset, tiny_checkpoint, tmp_path):
    """Training resumed from ``export_release``'s copy (no optimizer state) goes on, and says so."""
    from d2a_bench.policy.card import model_card
    from d2a_bench.policy.training import export_release

    out = export_release(tiny_checkpoint, tmp_path / "release.pt")
    # Shipped in float16, but for the joints' de-normalisation; predictions barely move.
    from d2a_bench.checkpoint_io import load_checkpoint

    weights = load_checkpoint(out)["model"]
    assert weights["joint_mean"].dtype == torch.float32 and weights["rgb.patch.weight"].dtype == torch.float16
    video = np.random.default_rng(0).integers(0, 255, (6, 128, 128, 3), dtype=np.uint8)
    depth = np.full((6, 128, 128), 1.2, np.float32)
    full, half = (predict(load_policy(p), video, depth) for p in (tiny_checkpoint, out))
    assert np.abs(full.joints - half.joints).max() < 1e-2 and not np.array_equal(full.joints, half.joints)
    state = train_policy(
        small_dataset, out, "rgbd", None, dataclasses.replace(QUICK, steps=4), TINY, progress=False
    )
    assert state["step"] == 4 and state["fresh_optimizer_at"] == [3]
    assert "fresh optimizer at step(s) [3]" in model_card(out, "cmd")


def test_a_checkpoint_from_before_the_windows_reads_in_them_and_its_card_says_how_it_validated(
    tiny_checkpoint, tmp_path
):
    """Checkpoints trained before ``PolicyConfig.window`` record none: they load with the default
    window, and their card says that their training validated each video in one pass."""
    from d2a_bench.checkpoint_io import load_checkpoint, save_checkpoint
    from d2a_bench.policy.card import model_card

    ckpt = load_checkpoint(tiny_checkpoint)
    ckpt["policy_config"].pop("window")
    old = tmp_path / "before-windows.pt"
    save_checkpoint(old, ckpt)
    assert load_policy(old).config.window == PolicyConfig().window
    card = model_card(old, "cmd")
    assert f"read in windows of {PolicyConfig().window} frames" in card and "read in one pass)" in card
    assert "read in one pass)" not in model_card(tiny_checkpoint, "cmd")


def test_tokens_can_be_read_from_the_features_before_the_bottleneck():
    """``tokens_from="features"``: the patch embedding reads the encoder's last features, not
    its latent, and the policy's encoder starts from the autoencoder's layers but for the 1x1 one."""
    cfg = dataclasses.replace(TINY, variant="rgb", tokens_from="features")
    model = MultimodalPolicy(cfg)
    assert model.rgb.patch.in_channels == cfg.autoencoder.widths[-1] != TINY.autoencoder.latent_channels
    model.init_encoder()
    assert model.encoder is not None and len(model.encoder) == len(model.autoencoder.encoder) - 1
    for mine, theirs in zip(model.encoder.parameters(), model.autoencoder.encoder.parameters(), strict=False):
        assert torch.equal(mine, theirs)
    with torch.no_grad():
        out = model(torch.rand(1, 3, 3, 128, 128))
    assert out.shape == (1, 3, OUTPUTS)
    with pytest.raises(InvalidArgumentError, match="tokens_from"):
        dataclasses.replace(TINY, tokens_from="pixels")
    with pytest.raises(InvalidArgumentError, match="own encoder"):
        dataclasses.replace(TINY, tokens_from="features", finetune_encoder=False)


@pytest.mark.parametrize("variant", ["rgbd", "rgb"])
def test_whole_videos_are_read_in_half_overlapping_windows_of_the_clip_length(variant):
    """``forward_windows``: each frame's output is the mean of the windows that hold it, each
    window read at its own temporal positions; a video no longer than a window is one pass."""
    model = MultimodalPolicy(dataclasses.replace(TINY, variant=variant, window=4, wrist_from="crop"))
    model.eval()
    rgb, depth = torch.rand(1, 10, 3, 128, 128), torch.rand(1, 10, 1, 128, 128)
    dep = depth if variant == "rgbd" else None
    with torch.no_grad():
        out = model.forward_windows(rgb, dep)

        def window(s: int) -> torch.Tensor:
            return model(rgb[:, s : s + 4], None if dep is None else dep[:, s : s + 4], torch.tensor([s]))

        w0, w2, w4, w6 = (window(s) for s in (0, 2, 4, 6))  # starts 0, 2, 4 and 6 (ends with the video)
        assert out.shape == (1, 10, w0.shape[-1])
        assert torch.allclose(out[:, :2], w0[:, :2], atol=1e-5)
        assert torch.allclose(out[:, 2:4], (w0[:, 2:] + w2[:, :2]) / 2, atol=1e-5)
        assert torch.allclose(out[:, 4:6], (w2[:, 2:] + w4[:, :2]) / 2, atol=1e-5)
        assert torch.allclose(out[:, 6:8], (w4[:, 2:] + w6[:, :2]) / 2, atol=1e-5)
        assert torch.allclose(out[:, 8:], w6[:, 2:], atol=1e-5)
        apart = model.forward_windows(rgb, dep, window=4, stride=4)  # starts 0, 4 and 6
        assert torch.allclose(apart[:, :4], w0, atol=1e-5)
        assert torch.allclose(apart[:, 4:6], w4[:, :2], atol=1e-5)
        assert torch.allclose(apart[:, 6:8], (w4[:, 2:] + w6[:, :2]) / 2, atol=1e-5)
        assert not torch.allclose(out, model(rgb, dep), atol=1e-3)  # one pass reads otherwise
        short = rgb[:, :4], None if dep is None else dep[:, :4]
        assert torch.equal(model.forward_windows(*short), model(*short))
    one_pass = MultimodalPolicy(dataclasses.replace(TINY, variant=variant, window=0))
    with torch.no_grad():
        assert torch.equal(one_pass.forward_windows(rgb, dep), one_pass(rgb, dep))
    with pytest.raises(InvalidArgumentError, match="window"):
        dataclasses.replace(TINY, window=-1)
