"""The success rule of pick-and-place, on hand-made states."""

from __future__ import annotations

import numpy as np
import pytest

from d2a_bench import get_env_config
from d2a_bench.envs.success import PlaceState, judge

CFG = get_env_config("D2A-PickPlace-v0").success
PLACED = PlaceState(
    object_pos_m=np.array([0.50, 0.10, 0.025]),
    object_speed_m_s=0.0,
    object_half_height_m=0.025,
    target_xy_m=np.array([0.51, 0.11]),
    ee_pos_m=np.array([0.5, 0.1, 0.3]),
    left_touch=False,
    right_touch=False,
    max_lift_m=0.15,
)


def test_a_placed_released_object_succeeds():
    """On target, resting, released and once lifted: success, reward terms all present."""
    verdict = judge(PLACED, CFG)
    assert verdict.success
    assert set(verdict.reward_terms) == {"reach", "grasp", "lift", "place"}


@pytest.mark.parametrize(
    ("change", "why"),
    [
        ({"target_xy_m": np.array([0.60, 0.10])}, "placed"),
        ({"object_pos_m": np.array([0.50, 0.10, 0.08])}, "resting"),
        ({"object_speed_m_s": 0.3}, "resting"),
        ({"left_touch": True}, "released"),
        ({"max_lift_m": 0.01}, "lifted"),
    ],
)
def test_each_condition_is_needed(change, why):
    """Off target, in the air, moving, still held, or pushed rather than lifted: no success."""
    verdict = judge(PLACED._replace(**change), CFG)
    assert not verdict.success
    assert not getattr(verdict, why)
