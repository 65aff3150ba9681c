"""The input formats of the paper's baselines, as their public inference code reads them.

Each format writes ``<case>/<name>/`` from a :class:`~d2a_bench.conditioning.case.Case`,
one module per baseline (its docstring cites what of the baseline's code it follows),
with a README.txt beside the files, since the baselines' own files cannot carry
comments:

- ``tora``: ``trajectory.txt`` on the 256x256 canvas, 49 points.
- ``motionctrl``: ``trajectories/<case>.npy``, the (16, 256, 256, 2) flow its command
  line reads, and the canvas ``trajectory.txt`` its app reads; 16 points.
- ``draganything``: ``demo.jpg``, ``mask_1.png`` and ``demo.json`` in pixels of
  ``demo.jpg``; 20 points.
- ``levitor``: the first frame and mask at its 288x512, ``control_points.json`` with
  16 points ``[x, y, d]`` on its depth scale, and ``run_levitor.py``, a driver for its
  own inference.

Tests read every format back through re-implementations of the baselines' parsing
(``tests/baseline_parsers.py``), not through code of this package.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from d2a_bench.cases.formats import draganything, levitor, motionctrl, tora
from d2a_bench.conditioning.case import Case
from d2a_bench.errors import InvalidArgumentError


@dataclass(frozen=True)
class BaselineFormat:
    """How one baseline wants its inputs."""

    name: str
    frames: int
    """Points per trajectory (the baseline's frame count)."""
    write: Callable[[Case, Path, int], None]
    summary: str


FORMATS: dict[str, BaselineFormat] = {
    "tora": BaselineFormat("tora", tora.FRAMES, tora.write, "x,y text on a 256x256 canvas"),
    "draganything": BaselineFormat(
        "draganything", draganything.FRAMES, draganything.write, "demo.jpg, mask and demo.json"
    ),
    "motionctrl": BaselineFormat(
        "motionctrl", motionctrl.FRAMES, motionctrl.write, "flow .npy for its CLI, x,y text for its app"
    ),
    "levitor": BaselineFormat(
        "levitor", levitor.FRAMES, levitor.write, "288x512 frame, mask, [x, y, d] points, driver"
    ),
}
"""Baseline name to its format; ``--format`` takes these names or ``all``."""


def parse_formats(names: list[str] | None) -> list[str]:
    """Validates ``--format`` values (repeatable or comma-separated; ``all`` = every baseline)."""
    wanted: list[str] = []
    for item in names or []:
        for name in (n.strip() for n in item.split(",")):
            if name == "all":
                wanted.extend(FORMATS)
            elif name in FORMATS:
                wanted.append(name)
            elif name:
                raise InvalidArgumentError(
                    f"unknown --format {name!r}; known formats: {', '.join(FORMATS)} (or all)"
                )
    return list(dict.fromkeys(wanted))


def write_formats(case: Case, case_folder: Path, names: list[str]) -> None:
    for name in names:
        fmt = FORMATS[name]
        folder = case_folder / name
        folder.mkdir(exist_ok=True)
        fmt.write(case, folder, fmt.frames)
