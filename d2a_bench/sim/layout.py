"""Random scene layouts: which objects, where, and where the target is.

Pure functions of the scene config and a ``np.random.Generator``: the same
generator state always gives the same layout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from d2a_bench.config import Range, SceneConfig
from d2a_bench.errors import SimulationError
from d2a_bench.sim.objects import SHAPE_BUILDERS, ShapeGeometry

_MAX_TRIES = 200


@dataclass(frozen=True)
class PlacedObject:
    """One object of a layout."""

    shape: str
    size_m: tuple[float, ...]
    """Size parameters, as the shape's builder takes them [m]."""
    colour: str
    rgba: tuple[float, float, float, float]
    xy_m: tuple[float, float]
    """Centre on the table [m]."""
    yaw_rad: float

    @property
    def geometry(self) -> ShapeGeometry:
        return SHAPE_BUILDERS[self.shape](*self.size_m)


@dataclass(frozen=True)
class Layout:
    """A sampled scene: the manipulated object, distractors and the target."""

    object: PlacedObject
    distractors: tuple[PlacedObject, ...]
    target_xy_m: tuple[float, float]


def _uniform(rng: np.random.Generator, r: Range) -> float:
    return float(rng.uniform(r.low, r.high))


def _sample_object(
    rng: np.random.Generator, scene: SceneConfig, colour_index: int, xy: tuple[float, float]
) -> PlacedObject:
    weights = np.array([s.weight for s in scene.shapes])
    shape = scene.shapes[int(rng.choice(len(scene.shapes), p=weights / weights.sum()))]
    size = tuple(_uniform(rng, r) for r in shape.size_m)
    name, rgb = scene.colours[colour_index]
    jitter = rng.uniform(-scene.colour_jitter, scene.colour_jitter, 3)
    r, g, b = (float(c) for c in np.clip(np.asarray(rgb) + jitter, 0.0, 1.0))
    yaw = math.radians(_uniform(rng, scene.yaw_range_deg))
    return PlacedObject(shape.name, size, name, (r, g, b, 1.0), xy, yaw)


def _point(rng: np.random.Generator, rx: Range, ry: Range) -> tuple[float, float]:
    return (_uniform(rng, rx), _uniform(rng, ry))


def sample_layout(scene: SceneConfig, rng: np.random.Generator) -> Layout:
    """Draws a layout whose objects do not overlap and keep off the target.

    Raises:
        SimulationError: if no valid layout was found (the regions are too
            small for the requested clearance).
    """
    colours = rng.permutation(len(scene.colours))
    n_distractors = int(rng.integers(scene.distractors_min, scene.distractors_max + 1))
    for _ in range(_MAX_TRIES):
        start = _point(rng, scene.object_region_x_m, scene.object_region_y_m)
        target = _point(rng, scene.target_region_x_m, scene.target_region_y_m)
        if math.dist(start, target) < scene.min_start_target_distance_m:
            continue
        obj = _sample_object(rng, scene, int(colours[0]), start)
        placed = [obj]
        # The object must fit on the target without touching a distractor.
        keep_out = [(target, obj.geometry.footprint_radius_m)]
        for k in range(n_distractors):
            for _ in range(_MAX_TRIES):
                xy = _point(rng, scene.object_region_x_m, scene.object_region_y_m)
                cand = _sample_object(rng, scene, int(colours[1 + k]), xy)
                radius = cand.geometry.footprint_radius_m
                others = [(p.xy_m, p.geometry.footprint_radius_m) for p in placed] + keep_out
                if all(math.dist(xy, c) >= radius + r + scene.clearance_m for c, r in others):
                    placed.append(cand)
                    break
            else:
                break
        if len(placed) == 1 + n_distractors:
            return Layout(obj, tuple(placed[1:]), target)
    raise SimulationError(
        "could not place the objects without overlap; widen scene.object_region or lower "
        "scene.distractors.clearance_m in the env YAML"
    )
