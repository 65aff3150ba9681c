"""Typed env configuration read from ``envs/<ID>.yaml``.

Every key is checked when the file is read: a missing, unknown, mistyped or
inconsistent key raises :class:`~d2a_bench.errors.ConfigError` naming the file
and the key, so a bad variant fails at registration time rather than in a
worker process halfway through a dataset.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from d2a_bench.errors import ConfigError
from d2a_bench.factors import (
    CameraPerturbation,
    HeldOut,
    ObstacleConfig,
    SupportsConfig,
    read_held_out,
    read_obstacle,
    read_perturbation,
    read_supports,
)
from d2a_bench.yaml_section import Section, read_yaml

SHAPES = ("cube", "can", "cup", "block", "hexprism", "bottle", "carton")
"""Object shapes the scene builder knows (see :mod:`d2a_bench.sim.objects`)."""

MAX_DISTRACTORS = 4
"""The most distractors a scene holds (the look-alikes suite's four copies)."""


@dataclass(frozen=True)
class Range:
    """A closed interval ``[low, high]`` sampled uniformly."""

    low: float
    high: float


@dataclass(frozen=True)
class EpisodeConfig:
    frames: int
    """Frames per episode N (the video length); an episode has N-1 actions."""
    fps: float
    """Frame rate [Hz]; one action spans ``1/fps`` seconds."""

    @property
    def frame_period_s(self) -> float:
        return 1.0 / self.fps


@dataclass(frozen=True)
class CameraConfig:
    pos_m: tuple[float, float, float]
    """Camera position in the world frame [m]."""
    lookat_m: tuple[float, float, float]
    """Point the optical axis passes through [m]."""
    fovy_deg: float
    """Vertical field of view [deg]."""
    width: int
    height: int
    perturbation: CameraPerturbation | None = None
    """Per-episode offsets of the pose (``camera.perturbation``; the hard level's), or None."""


@dataclass(frozen=True)
class RenderConfig:
    arm_geometry: str
    """``visual`` (detailed meshes) or ``collision`` (low-poly, ~5x faster)."""
    show_target: bool
    """Draw the target region in camera images (debugging only)."""


@dataclass(frozen=True)
class DepthConfig:
    near_m: float
    """Planar depth mapped to relative depth 0 [m]."""
    far_m: float
    """Planar depth mapped to relative depth 1 [m]."""


@dataclass(frozen=True)
class PhysicsConfig:
    max_timestep_s: float
    """Upper bound on the MuJoCo timestep; the actual one divides the frame period."""


@dataclass(frozen=True)
class ShapeConfig:
    name: str
    size_m: tuple[Range, ...]
    """Per-shape size parameters (see :mod:`d2a_bench.sim.objects`)."""
    weight: float
    """Relative probability of drawing this shape as the manipulated object."""


@dataclass(frozen=True)
class SceneConfig:
    table_half_size_m: tuple[float, float]
    table_centre_m: tuple[float, float]
    object_region_x_m: Range
    object_region_y_m: Range
    target_region_x_m: Range
    target_region_y_m: Range
    min_start_target_distance_m: float
    yaw_range_deg: Range
    shapes: tuple[ShapeConfig, ...]
    colours: tuple[tuple[str, tuple[float, float, float]], ...]
    colour_jitter: float
    distractors_min: int
    distractors_max: int
    clearance_m: float
    """Minimum gap between any two objects' footprints, and to the target [m]."""
    density_kg_m3: float
    lookalike: bool = False
    """Distractors are copies of the object: its shape, size and colour, without jitter."""
    near_gap_m: tuple[float, float] | None = None
    """The first distractor stands this far (footprint to footprint) from the object [m]."""
    supports: SupportsConfig | None = None
    obstacle: ObstacleConfig | None = None


@dataclass(frozen=True)
class SuccessConfig:
    position_tolerance_m: float
    """Object centre to target centre, in the table plane [m]."""
    min_lift_m: float
    """The object must have been lifted at least this high at some point [m]."""
    rest_height_tolerance_m: float
    """Object bottom within this height of the table top counts as resting [m]."""
    rest_speed_m_s: float
    """Object speed below this counts as resting [m/s]."""
    max_other_displacement_m: float | None = None
    """Every other object must end within this of where it started [m] (None: not checked)."""


@dataclass(frozen=True)
class EnvConfig:
    """Everything an env id stands for; one per ``envs/*.yaml`` file."""

    env_id: str
    task: str
    """Name of the env class in :data:`d2a_bench.registration.TASKS`."""
    description: str
    episode: EpisodeConfig
    camera: CameraConfig
    render: RenderConfig
    depth: DepthConfig
    physics: PhysicsConfig
    scene: SceneConfig
    success: SuccessConfig
    source: str
    """The YAML file this config was read from."""
    held_out: HeldOut | None = None
    mix: tuple[tuple[EnvConfig, float], ...] = ()
    """For a training mix: the env configs an episode is drawn from, with their weights."""

    @property
    def components(self) -> tuple[EnvConfig, ...]:
        """The configs episodes are drawn from: the mix's, or this one."""
        return tuple(c for c, _ in self.mix) or (self,)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready copy, recorded in every dataset and result."""
        from dataclasses import asdict

        return asdict(self)


def _range(sec: Section, key: str, *, positive: bool = False) -> Range:
    return Range(*sec.interval(key, positive=positive))


# Size parameters of each shape, in the order sim.objects expects them.
_SHAPE_SIZE_KEYS = {
    "cube": ("half_size_m",),
    "can": ("radius_m", "half_height_m"),
    "cup": ("radius_m", "half_height_m", "wall_m"),
    "block": ("half_width_m", "half_length_m", "half_height_m"),
    "hexprism": ("apothem_m", "half_height_m"),
    "bottle": ("radius_m", "half_height_m"),
    "carton": ("half_width_m", "half_height_m"),
}


def _read_shapes(sec: Section) -> tuple[ShapeConfig, ...]:
    shapes = []
    names = sec.names()
    if not names:
        raise sec.fail("", "must list at least one shape")
    for name in names:
        if name not in SHAPES:
            raise sec.fail(name, f"is not a known shape; known shapes: {', '.join(SHAPES)}")
        shape = sec.section(name)
        sizes = tuple(_range(shape, k, positive=True) for k in _SHAPE_SIZE_KEYS[name])
        weight = shape.number("weight", 1.0, positive=True)
        shape.close()
        shapes.append(ShapeConfig(name, sizes, weight))
    return tuple(shapes)


def _read_colours(sec: Section, minimum: int) -> tuple[tuple[str, tuple[float, float, float]], ...]:
    colours = []
    for name in sec.names():
        rgb = sec.vector(name, 3)
        if not all(0.0 <= c <= 1.0 for c in rgb):
            raise sec.fail(name, f"must hold RGB values in [0, 1], got {list(rgb)}")
        colours.append((name, (rgb[0], rgb[1], rgb[2])))
    if len(colours) < minimum:
        raise sec.fail("", f"must name at least {minimum} colours (the object and each distractor differ)")
    return tuple(colours)


def parse_env_config(data: Any, source: str = "<memory>") -> EnvConfig:
    """Validates a parsed YAML document and returns its :class:`EnvConfig`.

    A training mix (a document with ``mix``) names other envs; :mod:`d2a_bench.mix` reads it.

    Raises:
        ConfigError: naming the file and the offending key.
    """
    if isinstance(data, Mapping) and "mix" in data:
        raise ConfigError(
            f"{source}: key 'mix' names other envs; a mix is read through d2a_bench.registration "
            "(gymnasium.make, get_env_config), which knows them"
        )
    top = Section(data, "", source)
    env_id = top.text("id")
    task = top.text("task", "pick_place")
    description = top.text("description", "")

    ep = top.section("episode")
    episode = EpisodeConfig(frames=ep.integer("frames", minimum=10), fps=ep.number("fps", positive=True))
    ep.close()

    cam = top.section("camera")
    pos, lookat = cam.vector("pos_m", 3), cam.vector("lookat_m", 3)
    camera = CameraConfig(
        pos_m=(pos[0], pos[1], pos[2]),
        lookat_m=(lookat[0], lookat[1], lookat[2]),
        fovy_deg=cam.number("fovy_deg", positive=True),
        width=cam.integer("width", minimum=16),
        height=cam.integer("height", minimum=16),
        perturbation=read_perturbation(cam.section("perturbation")) if "perturbation" in cam else None,
    )
    if camera.fovy_deg >= 170:
        raise cam.fail("fovy_deg", f"must be below 170 degrees, got {camera.fovy_deg}")
    if math.dist(pos, lookat) < 1e-6:
        raise cam.fail("lookat_m", "must differ from pos_m")
    cam.close()

    ren = top.section("render")
    render = RenderConfig(
        arm_geometry=ren.text("arm_geometry", choices=("visual", "collision")),
        show_target=ren.flag("show_target", False),
    )
    ren.close()

    dep = top.section("depth")
    depth = DepthConfig(near_m=dep.number("near_m", positive=True), far_m=dep.number("far_m", positive=True))
    if depth.far_m <= depth.near_m:
        raise dep.fail("far_m", f"must exceed near_m ({depth.near_m}), got {depth.far_m}")
    dep.close()

    phy = top.section("physics") if "physics" in top else Section({}, "physics", source)
    physics = PhysicsConfig(max_timestep_s=phy.number("max_timestep_s", 0.002, positive=True))
    if physics.max_timestep_s > episode.frame_period_s:
        raise phy.fail("max_timestep_s", "must not exceed the frame period 1/fps")
    phy.close()

    sc = top.section("scene")
    table = sc.section("table")
    half = table.vector("half_size_m", 2)
    centre = table.vector("centre_m", 2)
    table.close()
    obj = sc.section("object_region")
    tgt = sc.section("target_region")
    dis = sc.section("distractors")
    lookalike = dis.flag("lookalike", False)
    distractors = (dis.integer("min"), dis.integer("max"))
    scene = SceneConfig(
        table_half_size_m=(half[0], half[1]),
        table_centre_m=(centre[0], centre[1]),
        object_region_x_m=_range(obj, "x_m"),
        object_region_y_m=_range(obj, "y_m"),
        target_region_x_m=_range(tgt, "x_m"),
        target_region_y_m=_range(tgt, "y_m"),
        min_start_target_distance_m=sc.number("min_start_target_distance_m", positive=True),
        yaw_range_deg=_range(sc, "yaw_range_deg"),
        shapes=_read_shapes(sc.section("shapes")),
        colours=_read_colours(sc.section("colours"), 1 if lookalike else 1 + max(2, distractors[1])),
        colour_jitter=sc.number("colour_jitter", 0.0),
        distractors_min=distractors[0],
        distractors_max=distractors[1],
        clearance_m=dis.number("clearance_m", positive=True),
        density_kg_m3=sc.number("density_kg_m3", positive=True),
        lookalike=lookalike,
        near_gap_m=dis.interval("near_gap_m") if "near_gap_m" in dis else None,
        supports=read_supports(sc.section("supports")) if "supports" in sc else None,
        obstacle=read_obstacle(sc.section("obstacle")) if "obstacle" in sc else None,
    )
    obj.close()
    tgt.close()
    if scene.distractors_max < scene.distractors_min:
        raise dis.fail("max", f"must be >= min ({scene.distractors_min}), got {scene.distractors_max}")
    if scene.distractors_max > MAX_DISTRACTORS:
        raise dis.fail(
            "max",
            f"must be at most {MAX_DISTRACTORS} (the scene's distractor slots), got {scene.distractors_max}",
        )
    if scene.near_gap_m is not None and scene.distractors_min < 1:
        raise dis.fail("near_gap_m", "needs min >= 1: the near distractor is the first")
    dis.close()
    regions = {
        "object_region": (scene.object_region_x_m, scene.object_region_y_m),
        "target_region": (scene.target_region_x_m, scene.target_region_y_m),
    }
    for name, (rx, ry) in regions.items():
        corners = (rx.low - centre[0], rx.high - centre[0], ry.low - centre[1], ry.high - centre[1])
        if max(abs(c) for c in corners[:2]) > half[0] or max(abs(c) for c in corners[2:]) > half[1]:
            raise sc.fail(name, "must lie on the table (scene.table)")
    sc.close()

    suc = top.section("success")
    success = SuccessConfig(
        position_tolerance_m=suc.number("position_tolerance_m", positive=True),
        min_lift_m=suc.number("min_lift_m", positive=True),
        rest_height_tolerance_m=suc.number("rest_height_tolerance_m", positive=True),
        rest_speed_m_s=suc.number("rest_speed_m_s", positive=True),
        max_other_displacement_m=(
            suc.number("max_other_displacement_m", positive=True)
            if "max_other_displacement_m" in suc
            else None
        ),
    )
    suc.close()
    held_out = None
    if "held_out" in top:
        held_out = read_held_out(
            top.section("held_out"), tuple(s.name for s in scene.shapes), tuple(c for c, _ in scene.colours)
        )
    top.close()
    return EnvConfig(
        env_id=env_id,
        task=task,
        description=description,
        episode=episode,
        camera=camera,
        render=render,
        depth=depth,
        physics=physics,
        scene=scene,
        success=success,
        source=source,
        held_out=held_out,
    )


def load_env_config(path: str | Path) -> EnvConfig:
    """Reads and validates one env YAML file (a mix: :func:`d2a_bench.mix.load_config_file`)."""
    path = Path(path)
    return parse_env_config(read_yaml(path), str(path))
