"""The scene factors beyond ``D2A-PickPlace-v0``, each one YAML key (see docs/suites.md).

A factor is a key of an env YAML and a scene element the code builds for it, not
a new env class: ``scene.supports`` (boxes of several heights the object starts on
or is placed on, with a decoy on the target's camera ray), ``scene.distractors``'
``lookalike`` (distractors identical to the object), ``scene.obstacle`` (a wall
between start and target), ``camera.perturbation`` (a per-episode camera pose)
and ``held_out`` (shapes and colours no training env contains). Every key is
optional: a YAML without them is ``-v0``'s scene, drawn the same way.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from d2a_bench.yaml_section import Section

if TYPE_CHECKING:
    from d2a_bench.config import EnvConfig

LEVEL_NAMES = ("table", "low", "high")
"""What a support height class may be called; ``table`` is the table top itself (no box)."""

MAX_SUPPORTS = 4
"""Support boxes a scene holds (the target's, the decoy's, the start's and one more)."""

MAX_OBSTACLE_TOP_M = 0.30
"""The tallest wall the expert's carry clears with the tallest object in the gripper [m]:
above it the Panda's hand cannot hold the object over the wall at the workspace's far edge."""


@dataclass(frozen=True)
class Level:
    """One height class of supports: a top height drawn uniformly in ``[low_m, high_m]``."""

    name: str
    low_m: float
    high_m: float
    weight_as_target: float
    weight_as_start: float


@dataclass(frozen=True)
class SupportsConfig:
    """``scene.supports``: what the object starts on and where it goes.

    The target is the top of a support of one of ``levels``; with probability
    ``decoy_probability`` a decoy support of another level of a ``decoy_pairs``
    pair stands on the camera ray of the target, so that the object's resting
    centre on either projects to the same pixel; a fair coin picks which of the
    pair is the target. With probability ``toward_away_probability`` the start
    and the target are such a pair instead, offset sideways by
    ``toward_away_offset_px`` so both stay in view: the object travels along the
    camera ray, toward the camera or away from it.
    """

    levels: tuple[Level, ...]
    half_size_m: tuple[float, float]
    """Half side of a support box's square top, drawn uniformly [m]."""
    colour: tuple[float, float, float]
    decoy_probability: float
    decoy_pairs: tuple[tuple[str, str], ...]
    decoy_jitter_px: float
    """The decoy's resting centre is moved off the ray by up to this many pixels."""
    decoy_max_offset_px: float
    """What the issue of the heights suite asks of a decoy: its projection within this of the target's."""
    min_height_difference_m: float
    toward_away_probability: float
    toward_away_offset_px: tuple[float, float]
    extra_min: int
    extra_max: int
    """Supports standing elsewhere, so that a support's presence says nothing."""
    clearance_m: float
    """Gap between a support and anything else on the table [m]."""
    hand_clearance_m: float = 0.08
    """Gap between a box and the object where the hand grasps or places it, unless the box is
    that surface or the pair's other one [m]: the wrist passes there."""

    def level(self, name: str) -> Level:
        return next(lv for lv in self.levels if lv.name == name)


@dataclass(frozen=True)
class ObstacleConfig:
    """``scene.obstacle``: a wall across the path from start to target, on the camera's side of the target.

    The start lies on the camera's side, the target behind the wall, so the wall hides the
    object from the camera while it is lowered and placed; the transport must clear its top.
    """

    height_m: tuple[float, float]
    thickness_m: tuple[float, float]
    length_m: tuple[float, float]
    clearance_m: float
    """The target's centre to the wall's back face, at least [m] (the open hand's half width)."""
    start_clearance_m: float
    """The start's centre to the wall's front face, at least [m]: more, since the forearm reaches
    over the wall to grasp there."""
    colour: tuple[float, float, float]


@dataclass(frozen=True)
class CameraPerturbation:
    """``camera.perturbation``: per-episode offsets, uniform in [-x, x] on each axis [m]."""

    position_m: float
    lookat_m: float


@dataclass(frozen=True)
class HeldOut:
    """``held_out``: shapes and colours of this env that no training env contains."""

    shapes: tuple[str, ...]
    colours: tuple[str, ...]
    training_env: str
    """The env id (a mix or a single env) whose episodes must not contain them."""


def read_colour(sec: Section, key: str) -> tuple[float, float, float]:
    rgb = sec.vector(key, 3)
    if not all(0.0 <= c <= 1.0 for c in rgb):
        raise sec.fail(key, f"must hold RGB values in [0, 1], got {list(rgb)}")
    return (rgb[0], rgb[1], rgb[2])


def _probability(sec: Section, key: str, default: float) -> float:
    p = sec.number(key, default)
    if not 0.0 <= p <= 1.0:
        raise sec.fail(key, f"must be a probability in [0, 1], got {p}")
    return p


def _read_levels(sec: Section) -> tuple[Level, ...]:
    heights = sec.section("levels_m")
    targets = sec.section("target_levels")
    starts = sec.section("start_levels")
    levels = []
    for name in heights.names():
        if name not in LEVEL_NAMES:
            raise heights.fail(name, f"is not a level name; use {', '.join(LEVEL_NAMES)}")
        low, high = heights.interval(name)
        if name == "table" and (low, high) != (0.0, 0.0):
            raise heights.fail(name, "is the table top: [0, 0]")
        if name != "table" and low <= 0:
            raise heights.fail(name, f"must be above the table, got [{low}, {high}]")
        levels.append(
            Level(
                name,
                low,
                high,
                targets.number(name, 0.0),
                starts.number(name, 0.0),
            )
        )
    heights.close()
    names = {lv.name for lv in levels}
    for section, label in ((targets, "target_levels"), (starts, "start_levels")):
        for name in section.names():
            if name not in names:
                raise section.fail(name, "is not one of levels_m's names")
            if section.number(name) < 0:
                raise section.fail(name, "must be a non-negative weight")
        if not any(section.number(n) > 0 for n in section.names()):
            raise sec.fail(label, "must give some level a positive weight")
        section.close()
    return tuple(levels)


def read_supports(sec: Section) -> SupportsConfig:
    """``scene.supports``, checked; an impossible request names its key."""
    levels = _read_levels(sec)
    names = {lv.name: lv for lv in levels}
    pairs = []
    for pair in sec.raw("decoy_pairs", []) or []:
        if not (
            isinstance(pair, list) and len(pair) == 2 and all(p in names for p in pair) and pair[0] != pair[1]
        ):
            raise sec.fail("decoy_pairs", f"must list pairs of two different levels_m names, got {pair!r}")
        pairs.append((str(pair[0]), str(pair[1])))
    min_dh = sec.number("min_height_difference_m", 0.05, positive=True)
    for a, b in pairs:
        la, lb = names[a], names[b]
        widest = max(abs(la.high_m - lb.low_m), abs(lb.high_m - la.low_m))
        if widest < min_dh:
            raise sec.fail(
                "decoy_pairs",
                f"pair [{a}, {b}]: their heights differ by at most {widest:.3f} m, "
                f"below min_height_difference_m {min_dh}",
            )
    half = sec.interval("half_size_m", positive=True)
    offset = sec.interval("toward_away_offset_px") if "toward_away_offset_px" in sec else (6.0, 14.0)
    extra = sec.section("extra") if "extra" in sec else Section({}, "scene.supports.extra", "")
    cfg = SupportsConfig(
        levels=levels,
        half_size_m=half,
        colour=read_colour(sec, "colour"),
        decoy_probability=_probability(sec, "decoy_probability", 0.0),
        decoy_pairs=tuple(pairs),
        decoy_jitter_px=sec.number("decoy_jitter_px", 0.0),
        decoy_max_offset_px=sec.number("decoy_max_offset_px", 10.0, positive=True),
        min_height_difference_m=min_dh,
        toward_away_probability=_probability(sec, "toward_away_probability", 0.0),
        toward_away_offset_px=offset,
        extra_min=extra.integer("min", 0),
        extra_max=extra.integer("max", 0),
        clearance_m=sec.number("clearance_m", 0.02, positive=True),
        hand_clearance_m=sec.number("hand_clearance_m", 0.08, positive=True),
    )
    extra.close()
    if cfg.decoy_probability > 0 and not pairs:
        raise sec.fail("decoy_pairs", "must list at least one pair when decoy_probability > 0")
    if cfg.toward_away_probability > 0 and not pairs:
        raise sec.fail("decoy_pairs", "must list at least one pair when toward_away_probability > 0")
    if cfg.decoy_probability + cfg.toward_away_probability > 1.0:
        raise sec.fail("toward_away_probability", "plus decoy_probability must not exceed 1")
    if cfg.decoy_jitter_px > cfg.decoy_max_offset_px:
        raise sec.fail("decoy_jitter_px", f"must not exceed decoy_max_offset_px ({cfg.decoy_max_offset_px})")
    if cfg.extra_max < cfg.extra_min:
        raise sec.fail("extra", "max must be >= min")
    boxes = 3 + cfg.extra_max  # target, decoy (or start pair) and start
    if boxes > MAX_SUPPORTS:
        raise sec.fail("extra", f"max lets a scene need {boxes} support boxes; it holds {MAX_SUPPORTS}")
    sec.close()
    return cfg


def read_obstacle(sec: Section) -> ObstacleConfig:
    """``scene.obstacle``, checked: a wall the arm cannot clear is refused."""
    cfg = ObstacleConfig(
        height_m=sec.interval("height_m", positive=True),
        thickness_m=sec.interval("thickness_m", positive=True),
        length_m=sec.interval("length_m", positive=True),
        clearance_m=sec.number("clearance_m", positive=True),
        start_clearance_m=sec.number("start_clearance_m", positive=True),
        colour=read_colour(sec, "colour"),
    )
    if cfg.height_m[1] > MAX_OBSTACLE_TOP_M:
        raise sec.fail(
            "height_m",
            f"reaches {cfg.height_m[1]} m; the arm clears walls up to {MAX_OBSTACLE_TOP_M} m "
            "with an object in hand (d2a_bench.factors.MAX_OBSTACLE_TOP_M)",
        )
    sec.close()
    return cfg


def read_perturbation(sec: Section) -> CameraPerturbation:
    cfg = CameraPerturbation(sec.number("position_m", 0.0), sec.number("lookat_m", 0.0))
    for key, value in (("position_m", cfg.position_m), ("lookat_m", cfg.lookat_m)):
        if not 0.0 <= value <= 0.2:
            raise sec.fail(key, f"must be in [0, 0.2] m, got {value}")
    sec.close()
    return cfg


def read_held_out(sec: Section, shapes: tuple[str, ...], colours: tuple[str, ...]) -> HeldOut:
    """``held_out``: each name must be one of this env's shapes or colours."""
    held = HeldOut(
        shapes=tuple(str(s) for s in sec.raw("shapes", []) or []),
        colours=tuple(str(c) for c in sec.raw("colours", []) or []),
        training_env=sec.text("training_env"),
    )
    for key, names, known in (("shapes", held.shapes, shapes), ("colours", held.colours, colours)):
        for name in names:
            if name not in known:
                raise sec.fail(key, f"names {name!r}, which is not among this env's scene.{key}")
    if not held.shapes and not held.colours:
        raise sec.fail("shapes", "and colours are both empty: nothing is held out")
    sec.close()
    return held


def scene_notes(config: EnvConfig) -> list[str]:
    """What an env's scenes hold and what a model is given about them, one sentence each.

    FORMAT.md of exported cases lists them, so that whoever runs a model knows what a suite
    asks of it; nothing here tells which support a case's target is.
    """
    sc = config.scene
    notes = []
    if sc.supports is not None:
        sup = sc.supports
        levels = ", ".join(
            "the table"
            if lv.name == "table"
            else f"{lv.name} boxes ({100 * lv.low_m:.0f}-{100 * lv.high_m:.0f} cm)"
            for lv in sup.levels
        )
        notes.append(f"The object starts on, and is placed on, one of several surfaces: {levels}.")
        if sup.decoy_probability > 0:
            notes.append(
                f"In about {100 * sup.decoy_probability:.0f} % of the cases a decoy surface of another "
                "height stands on the target's camera ray: the object resting on either projects to the "
                f"same pixel (within {sup.decoy_max_offset_px:g} px), so the prompt's destination pixel "
                "and a 2-D path fit both; only the trajectory's depth d tells them apart. Which one is "
                "the target is a fair coin."
            )
        if sup.toward_away_probability > 0:
            notes.append(
                "Some cases carry the object along the camera ray, toward the camera or away from it: "
                "a large change of d with a small change of (x, y)."
            )
        notes.append(
            "Success needs the object resting on the target's top; on another surface it is "
            "'placed on the wrong support'."
        )
    if sc.lookalike:
        notes.append(
            f"{sc.distractors_min} to {sc.distractors_max} copies of the object (its shape, size and colour) "
            "stand nearby, one within a gripper width: the mask in the first frame says which one is meant. "
            "Success also needs every other object to stay where it was."
        )
    if sc.obstacle is not None:
        notes.append(
            f"A wall ({100 * sc.obstacle.height_m[0]:.0f}-{100 * sc.obstacle.height_m[1]:.0f} cm) stands "
            "between the start and the target, facing the camera: the transport must clear it "
            "(touching it is 'collided') and the wall hides the object while it is placed."
        )
    if config.camera.perturbation is not None:
        p = config.camera.perturbation
        notes.append(
            f"The camera moves each case (up to {100 * p.position_m:.0f} cm, its aim up to "
            f"{100 * p.lookat_m:.0f} cm): the first frame shows where it is."
        )
    if config.held_out is not None:
        notes.append(
            "Its shapes and colours ("
            + ", ".join((*config.held_out.shapes, *config.held_out.colours))
            + f") are held out: {config.held_out.training_env} never shows them."
        )
    return notes
