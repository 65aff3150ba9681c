"""The pixel-coordinate text prompt, in the Draw2Act paper's form."""

from __future__ import annotations

PROMPT_TEMPLATE = (
    "The robotic arm at blue point ({xr}, {yr}) moves to the {colour} {noun} at red point "
    "({xo}, {yo}), picks it up, and then moves to green point ({xd}, {yd})."
)


def _px(v: float) -> int:
    return round(v)


def pixel_prompt(
    gripper_px: tuple[float, float],
    object_px: tuple[float, float],
    destination_px: tuple[float, float],
    colour: str,
    noun: str,
) -> str:
    """The prompt naming the gripper's, object's and destination's pixels.

    Coordinates are rounded to whole pixels of the recorded resolution
    (origin top-left, x right, y down).
    """
    return PROMPT_TEMPLATE.format(
        xr=_px(gripper_px[0]),
        yr=_px(gripper_px[1]),
        colour=colour,
        noun=noun,
        xo=_px(object_px[0]),
        yo=_px(object_px[1]),
        xd=_px(destination_px[0]),
        yd=_px(destination_px[1]),
    )
