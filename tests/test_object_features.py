"""Object features propagated along the trajectory (y_dino)."""

from __future__ import annotations

import numpy as np
import pytest

from d2a_bench.conditioning.object_features import (
    Dinov2Encoder,
    PatchProjectionEncoder,
    get_encoder,
    mask_bbox,
    object_track,
    propagate_features,
)
from d2a_bench.errors import D2AError, InvalidArgumentError

H = W = 128


def _scene():
    rng = np.random.default_rng(0)
    frame = rng.integers(0, 255, (H, W, 3), dtype=np.uint8)
    mask = np.zeros((H, W), bool)
    mask[40:56, 20:36] = True  # a 16x16 object centred at (28, 48)
    x = np.linspace(28, 100, 49)
    traj = np.stack([x, np.full(49, 48.0), np.full(49, 0.5)], axis=1)
    return frame, mask, traj


def test_shape_and_blank_background():
    """y_dino is (C, n, h, w), zero away from the object's path."""
    frame, mask, traj = _scene()
    y = propagate_features(frame, mask, traj, PatchProjectionEncoder(dim=32), (16, 16), 13)
    assert y.shape == (32, 13, 16, 16)
    energy = np.abs(y).sum(axis=0)  # (n, h, w)
    assert energy[:, :4].sum() == 0 and energy[:, 9:].sum() == 0  # rows far from y = 48 px (row 6)


def test_features_follow_the_trajectory():
    """The features' centre of mass tracks the trajectory scaled to the latent grid."""
    frame, mask, traj = _scene()
    y = propagate_features(frame, mask, traj, PatchProjectionEncoder(dim=16), (32, 32), 49)
    energy = np.abs(y).sum(axis=0)
    cols = np.arange(32) + 0.5
    centre_x = (energy.sum(axis=1) * cols).sum(axis=1) / energy.sum(axis=(1, 2))
    np.testing.assert_allclose(centre_x, traj[:, 0] / 4, atol=1.0)


def test_temporal_interpolation_blends_neighbouring_frames():
    """With fewer latent frames, each is a blend of the frames around its instant."""
    frame, mask, traj = _scene()
    enc = PatchProjectionEncoder(dim=8)
    full = propagate_features(frame, mask, traj, enc, (16, 16), 49)
    few = propagate_features(frame, mask, traj, enc, (16, 16), 25)  # instants 0, 2, 4, ... of 49
    np.testing.assert_allclose(few[:, 1], full[:, 2], atol=1e-6)
    np.testing.assert_allclose(few[:, -1], full[:, -1], atol=1e-6)


def test_a_sparse_track_renders_any_time_steps_as_the_dense_map():
    """``object_track`` keeps a patch and its places; rendering chosen steps gives the dense map's
    floats at those steps, in a few kilobytes instead of megabytes."""
    frame, mask, traj = _scene()
    enc = PatchProjectionEncoder(dim=16)
    dense = propagate_features(frame, mask, traj, enc, (32, 32), 48)
    track = object_track(frame, mask, traj, enc, (32, 32), 48)
    assert track.steps == 48 and track.patch.shape == (16, 4, 4)
    np.testing.assert_array_equal(track.dense(), dense)
    np.testing.assert_array_equal(track.dense([7, 3, 40]), dense[:, [7, 3, 40]])
    assert track.patch.nbytes + track.places.nbytes < dense.nbytes / 500


def test_offline_encoder_is_deterministic():
    """The default encoder needs no weights and gives the same features every time."""
    crop = np.random.default_rng(1).integers(0, 255, (20, 30, 3), dtype=np.uint8)
    a, b = get_encoder().encode(crop), get_encoder().encode(crop)
    assert a.shape == (1024, 16, 16)
    np.testing.assert_array_equal(a, b)


def test_empty_mask_is_a_clear_error():
    """An empty mask says the object is not visible."""
    frame, mask, traj = _scene()
    with pytest.raises(InvalidArgumentError, match="mask is empty"):
        propagate_features(frame, np.zeros_like(mask), traj, PatchProjectionEncoder(dim=4), (8, 8), 4)
    assert mask_bbox(mask) == (20, 40, 36, 56)


def test_dinov2_without_weights_says_how_to_get_them(monkeypatch, tmp_path):
    """The dinov2 backend never downloads; without local weights it explains what to provide."""
    monkeypatch.delenv("D2A_DINOV2_WEIGHTS", raising=False)
    with pytest.raises(D2AError, match="D2A_DINOV2_WEIGHTS"):
        Dinov2Encoder()
    with pytest.raises(D2AError, match="patch-projection"):
        Dinov2Encoder(tmp_path / "missing")


def test_unknown_encoder_lists_the_known_ones():
    """Asking for an encoder that does not exist names the ones that do."""
    with pytest.raises(InvalidArgumentError, match="patch-projection"):
        get_encoder("clip")
