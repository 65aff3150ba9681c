"""Imperfect ground truth (``methods.degrade``) and the controls: what a judge is tested against."""

from __future__ import annotations

import numpy as np
import pytest

from d2a_bench.conditioning.case import case_from_episode
from d2a_bench.dataset.reader import iter_episodes
from d2a_bench.errors import InvalidArgumentError
from d2a_bench.methods.degrade import DEGRADATIONS, HOLD_EVERY, degrader
from d2a_bench.methods.registry import make_method
from d2a_bench.metrics.scores import psnr
from d2a_bench.video import Video


@pytest.fixture(scope="module")
def truth(small_dataset):
    episode = next(iter_episodes(small_dataset))
    return episode, Video(rgb=episode.rgb, depth_m=episode.depth_m)


@pytest.mark.parametrize("kind", [k for k in DEGRADATIONS if k != "none"])
def test_every_degradation_changes_the_video_but_not_frame_0(truth, kind):
    _, video = truth
    out = degrader(kind)(video)
    assert out.rgb.shape == video.rgb.shape and out.rgb.dtype == np.uint8
    assert out.depth_m is not None and out.depth_m.shape == video.depth_m.shape
    assert np.array_equal(out.rgb[0], video.rgb[0]) and np.array_equal(out.depth_m[0], video.depth_m[0])
    assert 15.0 < psnr(video.rgb, out.rgb, 255.0) < float("inf")


def test_degradations_are_deterministic_and_hold_repeats_frames(truth):
    _, video = truth
    assert np.array_equal(degrader("noise")(video).rgb, degrader("noise")(video).rgb)
    held = degrader("hold")(video)
    assert np.array_equal(held.rgb[HOLD_EVERY], video.rgb[HOLD_EVERY - 1])
    assert np.array_equal(held.rgb[HOLD_EVERY + 1], video.rgb[HOLD_EVERY + 1])
    assert degrader("none")(video) is video
    with pytest.raises(InvalidArgumentError, match="unknown degradation"):
        degrader("jpeg")


def test_the_oracle_degrades_on_request_and_keeps_its_cache_key_otherwise(truth):
    episode, video = truth
    case = case_from_episode(episode, "case_0000")[0]
    assert make_method("oracle").config() == {}
    blurred = make_method("oracle", degrade="blur")
    assert blurred.config() == {"degrade": "blur"} and "blurred" in blurred.label
    out = blurred.generate(case, video)
    out.check(case)
    assert not np.array_equal(out.rgb, video.rgb)


def test_the_autoencoder_round_trip_takes_another_generators_autoencoder(truth, tmp_path):
    """``generator=PATH`` round-trips through that checkpoint's autoencoder, recorded by digest;
    the option is refused without ``degrade=autoencoder``."""
    import torch

    from d2a_bench.checkpoint_io import load_checkpoint, save_checkpoint
    from d2a_bench.generator.checkpoint import SHIPPED_DIR, file_digest
    from d2a_bench.methods.base import MethodError

    ckpt = load_checkpoint(SHIPPED_DIR / "full.pt")
    ckpt["autoencoder"] = {k: torch.zeros_like(v) for k, v in ckpt["autoencoder"].items()}
    other = tmp_path / "other.pt"
    save_checkpoint(other, ckpt)
    _, video = truth
    method = make_method("oracle", degrade="autoencoder", generator=str(other))
    assert method.config() == {"degrade": "autoencoder", "generator": file_digest(other)}
    flat = method._degrade(video)  # an all-zero decoder decodes every frame to mid-grey
    assert np.all(flat.rgb[1:] == flat.rgb[1, 0, 0]) and not np.array_equal(
        flat.rgb, degrader("autoencoder")(video).rgb
    )
    with pytest.raises(MethodError, match="degrade=autoencoder"):
        make_method("oracle", degrade="blur", generator=str(other))


def test_the_mismatched_control_shows_another_scene(truth):
    episode, _ = truth
    case = case_from_episode(episode, "case_0000")[0]
    method = make_method("mismatched")
    out = method.generate(case)
    out.check(case)
    assert not np.array_equal(out.rgb[0], case.first_rgb)
    assert np.array_equal(method.generate(case).rgb, out.rgb)  # the same case, the same other scene
