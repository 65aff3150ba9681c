"""Object shapes built from MuJoCo primitives, resized at every reset.

The scene holds a fixed pool of object bodies (a few per shape). A reset picks
some of them, writes their size, colour and mass into the compiled model and
parks the rest out of sight, so one compiled model (and one renderer) serves
every episode. Each shape is a function from its size parameters to a list of
primitive geoms in the body frame; the body origin is the object's centre.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np

MAX_GEOMS = 9
"""The most geoms any shape uses (the cup: a base and 8 wall segments)."""

_CUP_WALLS = 8


class Primitive(NamedTuple):
    """One geom of a shape, in the object's body frame."""

    type: int  # mujoco.mjtGeom
    size: tuple[float, float, float]  # MuJoCo size triple [m]
    pos: tuple[float, float, float]  # [m]
    quat: tuple[float, float, float, float]  # (w, x, y, z)


@dataclass(frozen=True)
class ShapeGeometry:
    """Geometry of one sized object."""

    primitives: tuple[Primitive, ...]
    half_height_m: float
    """Distance from the centre to the bottom face [m]."""
    footprint_radius_m: float
    """Radius of a circle enclosing the object seen from above [m]."""
    grasp_width_m: float
    """Width across the faces the gripper closes on [m]."""
    volume_m3: float
    inertia_per_kg: tuple[float, float, float]
    """Diagonal of the inertia tensor divided by mass [m^2]."""
    symmetry_deg: float
    """Yaw rotation that maps the grasp onto itself (360 = none, 0 = any)."""


_IDENTITY = (1.0, 0.0, 0.0, 0.0)


def _box_inertia(a: float, b: float, c: float) -> tuple[float, float, float]:
    return ((b * b + c * c) / 3, (a * a + c * c) / 3, (a * a + b * b) / 3)


def _cylinder_inertia(r: float, h: float) -> tuple[float, float, float]:
    side = r * r / 4 + h * h / 3
    return (side, side, r * r / 2)


def cube(half_size_m: float) -> ShapeGeometry:
    s = half_size_m
    return ShapeGeometry(
        primitives=(Primitive(mujoco.mjtGeom.mjGEOM_BOX, (s, s, s), (0, 0, 0), _IDENTITY),),
        half_height_m=s,
        footprint_radius_m=s * math.sqrt(2),
        grasp_width_m=2 * s,
        volume_m3=8 * s**3,
        inertia_per_kg=_box_inertia(s, s, s),
        symmetry_deg=90.0,
    )


def can(radius_m: float, half_height_m: float) -> ShapeGeometry:
    r, h = radius_m, half_height_m
    return ShapeGeometry(
        primitives=(Primitive(mujoco.mjtGeom.mjGEOM_CYLINDER, (r, h, 0), (0, 0, 0), _IDENTITY),),
        half_height_m=h,
        footprint_radius_m=r,
        grasp_width_m=2 * r,
        volume_m3=math.pi * r * r * 2 * h,
        inertia_per_kg=_cylinder_inertia(r, h),
        symmetry_deg=0.0,
    )


def cup(radius_m: float, half_height_m: float, wall_m: float) -> ShapeGeometry:
    """An open cup: a base disc and a ring of wall segments standing on it.

    The walls start on top of the base, so only the base touches the table:
    eight wall boxes on the table would add 32 contacts and double the cost of
    the physics.
    """
    r, h, w = radius_m, half_height_m, min(wall_m, radius_m / 2)
    ring = r - w / 2
    half_chord = ring * math.tan(math.pi / _CUP_WALLS) + w / 2
    wall_half = h - w / 2
    prims = [Primitive(mujoco.mjtGeom.mjGEOM_CYLINDER, (r, w / 2, 0), (0, 0, -h + w / 2), _IDENTITY)]
    for k in range(_CUP_WALLS):
        angle = 2 * math.pi * k / _CUP_WALLS
        quat = (math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2))
        pos = (ring * math.cos(angle), ring * math.sin(angle), w / 2)
        prims.append(Primitive(mujoco.mjtGeom.mjGEOM_BOX, (w / 2, half_chord, wall_half), pos, quat))
    volume = math.pi * r * r * w + _CUP_WALLS * w * 2 * half_chord * 2 * wall_half
    return ShapeGeometry(
        primitives=tuple(prims),
        half_height_m=h,
        footprint_radius_m=r,
        # The wall segments' outer faces lie on the ring's tangent polygon.
        grasp_width_m=2 * r,
        volume_m3=volume,
        inertia_per_kg=_cylinder_inertia(r, h),
        symmetry_deg=0.0,
    )


def block(half_width_m: float, half_length_m: float, half_height_m: float) -> ShapeGeometry:
    """A rectangular box; the gripper closes across its width (body x)."""
    a, b, c = half_width_m, half_length_m, half_height_m
    return ShapeGeometry(
        primitives=(Primitive(mujoco.mjtGeom.mjGEOM_BOX, (a, b, c), (0, 0, 0), _IDENTITY),),
        half_height_m=c,
        footprint_radius_m=math.hypot(a, b),
        grasp_width_m=2 * a,
        volume_m3=8 * a * b * c,
        inertia_per_kg=_box_inertia(a, b, c),
        symmetry_deg=180.0,
    )


def hexprism(apothem_m: float, half_height_m: float) -> ShapeGeometry:
    """A regular hexagonal prism: three boxes turned by 60 degrees, whose union is the hexagon.

    Each box spans two opposite flats (half width ``apothem_m``) and one side's length;
    its corners are four of the hexagon's vertices. The gripper closes across two flats.
    """
    a, h = apothem_m, half_height_m
    radius = a / math.cos(math.pi / 6)
    prims = []
    for k in range(3):
        angle = k * math.pi / 3
        quat = (math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2))
        prims.append(Primitive(mujoco.mjtGeom.mjGEOM_BOX, (a, radius / 2, h), (0, 0, 0), quat))
    area = 3 * math.sqrt(3) / 2 * radius * radius
    return ShapeGeometry(
        primitives=tuple(prims),
        half_height_m=h,
        footprint_radius_m=radius,
        grasp_width_m=2 * a,
        volume_m3=area * 2 * h,
        inertia_per_kg=_cylinder_inertia(radius, h),
        symmetry_deg=60.0,
    )


def bottle(radius_m: float, half_height_m: float) -> ShapeGeometry:
    """A bottle: a body three quarters of its height and a neck of 0.45 its radius.

    The hand closes on the body at the bottle's mid-height, below the shoulder.
    """
    r, h = radius_m, half_height_m
    neck = 0.45 * r
    prims = (
        Primitive(mujoco.mjtGeom.mjGEOM_CYLINDER, (r, 0.75 * h, 0), (0, 0, -0.25 * h), _IDENTITY),
        Primitive(mujoco.mjtGeom.mjGEOM_CYLINDER, (neck, 0.25 * h, 0), (0, 0, 0.75 * h), _IDENTITY),
    )
    return ShapeGeometry(
        primitives=prims,
        half_height_m=h,
        footprint_radius_m=r,
        grasp_width_m=2 * r,
        volume_m3=math.pi * (r * r * 1.5 * h + neck * neck * 0.5 * h),
        inertia_per_kg=_cylinder_inertia(r, h),
        symmetry_deg=0.0,
    )


def carton(half_width_m: float, half_height_m: float) -> ShapeGeometry:
    """A carton: a square box three quarters of its height and a cap of 0.45 its width on top.

    Flat sides, unlike the bottle: the hand closes across two of them at the carton's
    mid-height, below the shoulder. (A round body slips out of the fingers under the judge's
    joint errors, docs/suites.md.)
    """
    w, h = half_width_m, half_height_m
    cap = 0.45 * w
    prims = (
        Primitive(mujoco.mjtGeom.mjGEOM_BOX, (w, w, 0.75 * h), (0, 0, -0.25 * h), _IDENTITY),
        Primitive(mujoco.mjtGeom.mjGEOM_BOX, (cap, cap, 0.25 * h), (0, 0, 0.75 * h), _IDENTITY),
    )
    return ShapeGeometry(
        primitives=prims,
        half_height_m=h,
        footprint_radius_m=math.sqrt(2) * w,
        grasp_width_m=2 * w,
        volume_m3=8 * w * w * 0.75 * h + 8 * cap * cap * 0.25 * h,
        inertia_per_kg=_box_inertia(w, w, h),
        symmetry_deg=90.0,
    )


SHAPE_BUILDERS: dict[str, Callable[..., ShapeGeometry]] = {
    "cube": cube,
    "can": can,
    "cup": cup,
    "block": block,
    "hexprism": hexprism,
    "bottle": bottle,
    "carton": carton,
}
"""Shape name to builder; the builders' parameters follow the YAML's size keys."""

SHAPE_NOUNS = {
    "cube": "cube",
    "can": "can",
    "cup": "cup",
    "block": "block",
    "hexprism": "hexagonal prism",
    "bottle": "bottle",
    "carton": "carton",
}
"""How the prompt names each shape."""


def _rbound(prim: Primitive) -> float:
    sx, sy, sz = prim.size
    if prim.type == mujoco.mjtGeom.mjGEOM_BOX:
        return math.sqrt(sx * sx + sy * sy + sz * sz)
    if prim.type == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return math.sqrt(sx * sx + sy * sy)
    return sx


def _aabb(prim: Primitive) -> tuple[float, ...]:
    sx, sy, sz = prim.size
    if prim.type == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return (0.0, 0.0, 0.0, sx, sx, sy)
    return (0.0, 0.0, 0.0, sx, sy, sz)


PARKED_BOX_POS = (3.0, -3.0, -1.5)
"""Where an unused static box waits: under the floor, behind the camera [m]."""

PARKED_GROUP = 4
"""Geom group of parked pool objects; the renderers never draw it."""

VISIBLE_GROUP = 1

OBJECT_CONTYPE, OBJECT_CONAFFINITY = 1, 3
"""Objects and the table collide with each other and with the robot (contype 2)."""


def apply_geometry(
    model: mujoco.MjModel,
    body_id: int,
    geom_ids: list[int],
    shape: ShapeGeometry | None,
    rgba: tuple[float, float, float, float],
    density_kg_m3: float,
) -> None:
    """Writes a shape into a pool body of a compiled model, or parks the body.

    Args:
        model: The compiled model; changed in place. Call ``mj_setConst`` after
            the last change so derived constants follow the new masses.
        body_id: The pool body.
        geom_ids: Its ``MAX_GEOMS`` geoms, in order.
        shape: The geometry to give it; ``None`` parks the body (hidden,
            collision-free, floating under gravity compensation).
        rgba: Colour of the visible geoms.
        density_kg_m3: Material density [kg/m^3].
    """
    prims = shape.primitives if shape is not None else ()
    for slot, gid in enumerate(geom_ids):
        if slot < len(prims):
            prim = prims[slot]
            model.geom_type[gid] = prim.type
            model.geom_size[gid] = prim.size
            model.geom_pos[gid] = prim.pos
            model.geom_quat[gid] = prim.quat
            model.geom_rbound[gid] = _rbound(prim)
            model.geom_aabb[gid] = _aabb(prim)
            model.geom_rgba[gid] = rgba
            model.geom_contype[gid] = OBJECT_CONTYPE
            model.geom_conaffinity[gid] = OBJECT_CONAFFINITY
            model.geom_group[gid] = VISIBLE_GROUP
        else:
            model.geom_contype[gid] = 0
            model.geom_conaffinity[gid] = 0
            model.geom_group[gid] = PARKED_GROUP
            model.geom_size[gid] = (0.001, 0.001, 0.001)
            model.geom_rbound[gid] = 0.002
    if shape is None:
        model.body_mass[body_id] = 0.01
        model.body_inertia[body_id] = (1e-6, 1e-6, 1e-6)
        model.body_gravcomp[body_id] = 1.0
    else:
        mass = max(density_kg_m3 * shape.volume_m3, 0.005)
        model.body_mass[body_id] = mass
        model.body_inertia[body_id] = np.asarray(shape.inertia_per_kg) * mass
        model.body_gravcomp[body_id] = 0.0
    model.body_ipos[body_id] = 0.0
    model.body_iquat[body_id] = _IDENTITY


def apply_box(
    model: mujoco.MjModel,
    geom_id: int,
    box: tuple[float, float, float, float, float, float] | None,
    rgba: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0),
) -> None:
    """Stands a static box of the world body on the table, or parks it.

    Args:
        model: The compiled model; changed in place.
        geom_id: A pooled world geom (``support_k``, ``wall_k``).
        box: (x, y, yaw [rad], half side along yaw, half side across, height) [m];
            None parks it (hidden, collision-free, out of the scene).
        rgba: Its colour.
    """
    if box is None:
        model.geom_group[geom_id] = PARKED_GROUP
        model.geom_size[geom_id] = (0.01, 0.01, 0.01)
        model.geom_pos[geom_id] = PARKED_BOX_POS
        model.geom_rbound[geom_id] = _rbound(
            Primitive(mujoco.mjtGeom.mjGEOM_BOX, (0.01, 0.01, 0.01), PARKED_BOX_POS, _IDENTITY)
        )
        model.geom_aabb[geom_id] = (0.0, 0.0, 0.0, 0.01, 0.01, 0.01)
        return
    x, y, yaw, half_u, half_v, height = box
    prim = Primitive(mujoco.mjtGeom.mjGEOM_BOX, (half_u, half_v, height / 2), (x, y, height / 2), _IDENTITY)
    model.geom_size[geom_id] = prim.size
    model.geom_pos[geom_id] = prim.pos
    model.geom_quat[geom_id] = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
    model.geom_rbound[geom_id] = _rbound(prim)
    model.geom_aabb[geom_id] = _aabb(prim)
    model.geom_rgba[geom_id] = rgba
    model.geom_group[geom_id] = VISIBLE_GROUP
