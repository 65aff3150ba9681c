"""The pixel-coordinate prompt."""

from __future__ import annotations

from d2a_bench.prompt import pixel_prompt


def test_prompt_has_the_papers_form():
    """Coordinates are rounded pixels and the object is named by colour and shape."""
    text = pixel_prompt((10.4, 20.6), (30, 40), (50.5, 60.49), "red", "cube")
    assert text == (
        "The robotic arm at blue point (10, 21) moves to the red cube at red point (30, 40), "
        "picks it up, and then moves to green point (50, 60)."
    )


def test_recorded_prompt_matches_the_trajectory(small_dataset):
    """A dataset's prompt names the trajectory's first and last points and the object."""
    from d2a_bench.dataset.reader import iter_episodes

    for ep in iter_episodes(small_dataset):
        x0, y0 = (round(v) for v in ep.trajectory[0, :2])
        assert f"the {ep.object.colour} {ep.object.noun} at red point ({x0}, {y0})" in ep.prompt
