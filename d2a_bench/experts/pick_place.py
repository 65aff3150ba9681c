"""A scripted pick-and-place expert on mink differential IK.

The expert reads the object's pose and the target from the simulator at reset
(methods under evaluation never can), plans an end-effector path through the
phases reach, descend, grasp, lift, transfer, lower, release and retreat,
time-scaled so that the whole task fills the episode's N-1 frame transitions,
and tracks it with mink: a ``FrameTask`` on the end-effector site, a
``PostureTask`` towards the home pose, configuration and velocity limits, and
the daqp QP solver. Each frame's joint targets are the IK configuration after
``ik_iterations`` solver steps towards that frame's waypoint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mink
import numpy as np
from numpy.typing import NDArray

from d2a_bench.errors import InvalidArgumentError, SimulationError
from d2a_bench.sim.footprints import Disc, Footprint, Rect, gap_m
from d2a_bench.sim.layout import Layout, PlacedObject
from d2a_bench.sim.scene import ARM_JOINTS, EE_SITE, HOME_ARM_QPOS

PHASES = ("reach", "descend", "grasp", "lift", "transfer", "lower", "release", "retreat")
"""Expert phases, in order."""

_PHASE_WEIGHTS = (9, 5, 3, 5, 10, 5, 3, 8)
"""Relative durations; at 49 frames these are the frame transitions per phase."""

_GRIPPER_CLOSED_IN = frozenset({"grasp", "lift", "transfer", "lower"})

# Finger geometry of the gymnasium-robotics Panda, relative to its
# ``end_effector`` site: the fingertips reach 5.0 cm below the site and the
# finger pads span 1 to 4.3 cm below it.
_TIP_BELOW_SITE_M = 0.050
_PAD_CENTRE_BELOW_SITE_M = 0.017
_TIP_CLEARANCE_M = 0.008


@dataclass(frozen=True)
class ExpertConfig:
    """Tunable parts of the expert's plan."""

    ik_iterations: int = 3
    """mink solver steps per frame."""
    approach_height_m: float = 0.10
    """Pre-grasp height of the end-effector above its grasp height [m]."""
    lift_height_m: float = 0.15
    """Carry height above the grasp height [m]."""
    place_drop_m: float = 0.004
    """The object is released this far above its resting height [m]."""
    retreat_height_m: float = 0.15
    """How far the hand rises after releasing [m]."""
    obstacle_margin_m: float = 0.03
    """How far the lowest point of the hand and its load stays above every box and wall it passes [m]."""
    max_joint_speed_rad_s: float = 2.0
    """Velocity limit of arm joints 1-6 in the IK [rad/s]."""
    max_wrist_speed_rad_s: float = 2.6
    """Velocity limit of joint 7, the wrist rotation (the Panda's datasheet value) [rad/s].

    Turning the hand up to 90 degrees during the reach needs more than joints 1-6
    may do; a slower wrist made the IK turn the hand with the shoulder and upper
    arm instead (joint 1 and 3 swinging 0.8-1.1 rad in opposite directions), an
    arm pose the policy could not read off the video."""
    posture_cost: float = 1e-2
    """Pull of every joint towards the home pose, relative to the end-effector task."""
    roll_posture_cost: float = 0.3
    """... and of joints 3 and 5, the arm's redundant roll joints.

    The Panda has one joint more than a top-down grasp needs. With the weak
    pull alone, the IK spent that freedom turning the hand with joints 1, 3 and 5
    as well as the wrist (joint 3 swinging up to 1.1 rad for a block grasped near
    90 degrees from home): arm poses that look alike but differ in every joint,
    which a policy reading the video could not tell apart. Holding joints 3 and
    5 near home leaves each hand pose one arm pose."""
    solver: str = "daqp"

    def __post_init__(self) -> None:
        if self.ik_iterations < 1:
            raise InvalidArgumentError(f"ik_iterations must be at least 1, got {self.ik_iterations}")
        if self.posture_cost < 0 or self.roll_posture_cost < 0:
            raise InvalidArgumentError("posture costs cannot be negative")
        if self.max_joint_speed_rad_s <= 0 or self.max_wrist_speed_rad_s <= 0:
            raise InvalidArgumentError("max_joint_speed_rad_s and max_wrist_speed_rad_s must be positive")


def phase_schedule(transitions: int) -> tuple[str, ...]:
    """The phase of each of ``transitions`` frame transitions.

    Durations follow ``_PHASE_WEIGHTS``, rounded by largest remainder so they add
    up exactly; every phase gets at least one transition.
    """
    if transitions < len(PHASES):
        raise InvalidArgumentError(f"an episode needs at least {len(PHASES) + 1} frames")
    total = sum(_PHASE_WEIGHTS)
    spare = transitions - len(PHASES)
    raw = [w / total * spare for w in _PHASE_WEIGHTS]
    counts = [1 + math.floor(r) for r in raw]
    order = sorted(range(len(raw)), key=lambda i: raw[i] - math.floor(raw[i]), reverse=True)
    for i in order[: transitions - sum(counts)]:
        counts[i] += 1
    return tuple(p for p, c in zip(PHASES, counts, strict=False) for _ in range(c))


def _min_jerk(s: float) -> float:
    return s * s * s * (10 - 15 * s + 6 * s * s)


def grasp_yaw(object_yaw_rad: float, symmetry_deg: float) -> float:
    """Gripper yaw [rad] that closes across the object's grasp faces.

    The gripper's closing axis is its site's y axis, which points along world
    -y at yaw 0; a shape's grasp faces are normal to its body x axis. Among the
    symmetric choices the one nearest yaw 0 keeps the wrist mid-range.
    """
    if symmetry_deg <= 0:
        return 0.0
    period = math.radians(symmetry_deg)
    yaw = object_yaw_rad + math.pi / 2
    return (yaw + period / 2) % period - period / 2


_FINGER_REACH_M = 0.065
"""How far the open fingers reach from the grasp centre along the closing axis [m]."""
_FINGER_HALF_WIDTH_M = 0.012
_CLEAR_ENOUGH_M = 0.02
"""A grasp whose open fingers keep this far from every neighbour keeps its yaw [m]."""


def _finger_zone(xy: tuple[float, float], yaw: float) -> Rect:
    """Where the open fingers sweep, seen from above: along the closing axis (world -y at yaw 0)."""
    axis = math.atan2(-math.cos(yaw), math.sin(yaw))
    return Rect(xy[0], xy[1], _FINGER_REACH_M, _FINGER_HALF_WIDTH_M, axis)


def clear_grasp_yaw(yaw: float, symmetry_deg: float, item: PlacedObject, layout: Layout, pick: int) -> float:
    """The grasp yaw whose open fingers keep farthest from the neighbours, where the shape allows a choice.

    A shape symmetric under ``symmetry_deg`` grasps alike at yaws that many degrees apart (a can at
    any); among them, one whose fingers keep :data:`_CLEAR_ENOUGH_M` from every other object, box
    and wall is kept as it is (the one nearest yaw 0), else the clearest one. Crowded scenes only
    (look-alikes a gripper width away, boxes, walls): ``-v0``'s grasps are left as they were.
    """
    if symmetry_deg >= 360:  # one grasp only: nothing to choose
        return yaw
    others: list[Footprint] = [
        Disc(*o.xy_m, o.geometry.footprint_radius_m)
        for k, o in enumerate((layout.object, *layout.distractors))
        if k != pick
    ]
    others += [
        Rect(*b.xy_m, b.half_size_m, b.half_size_m, b.yaw_rad) for b in layout.boxes if b.xy_m != item.xy_m
    ]
    others += [Rect(*w.xy_m, w.half_length_m, w.half_thickness_m, w.yaw_rad) for w in layout.walls]
    if not others:
        return yaw
    period = math.radians(symmetry_deg) if symmetry_deg > 0 else math.pi / 12
    candidates = sorted(
        {round(yaw + k * period, 9) for k in range(-12, 13) if abs(yaw + k * period) <= math.pi / 2 + 1e-9},
        key=abs,
    )

    def clearance(candidate: float) -> float:
        zone = _finger_zone(item.xy_m, candidate)
        return min(gap_m(zone, o) for o in others)

    if clearance(yaw) >= _CLEAR_ENOUGH_M:
        return yaw
    return max(candidates, key=clearance)


def _down_rotation(yaw: float) -> NDArray[np.float64]:
    c, s = math.cos(yaw), math.sin(yaw)
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return Rz @ np.diag([1.0, -1.0, -1.0])


class PickPlaceExpert:
    """Plans and tracks a pick-and-place for a ``PickPlaceEnv``.

    Call :meth:`reset` after every ``env.reset``, then :meth:`act` once per
    frame transition.

    Args:
        env: The (unwrapped) pick-and-place env whose state the expert reads.
        config: Plan parameters.
    """

    def __init__(self, env: object, config: ExpertConfig | None = None) -> None:
        from d2a_bench.envs.pick_place import unwrap

        self.env = env = unwrap(env)
        self.config = config or ExpertConfig()
        model = env.model
        self._configuration = mink.Configuration(model)
        self._frame_task = mink.FrameTask(EE_SITE, "site", position_cost=1.0, orientation_cost=0.5)
        cost = np.full(model.nv, self.config.posture_cost)
        for name in (ARM_JOINTS[2], ARM_JOINTS[4]):
            cost[model.joint(name).dofadr[0]] = self.config.roll_posture_cost
        self._posture = mink.PostureTask(model, cost=cost)
        speed = self.config.max_joint_speed_rad_s
        self._limits = [
            mink.ConfigurationLimit(model),
            mink.VelocityLimit(
                model,
                {**{name: speed for name in ARM_JOINTS}, ARM_JOINTS[-1]: self.config.max_wrist_speed_rad_s},
            ),
        ]
        self.schedule = phase_schedule(env.config.episode.frames - 1)
        self._frame = 0
        self._waypoints: list[tuple[NDArray[np.float64], float]] = []

    @property
    def phase(self) -> str:
        """The phase of the next transition."""
        return self.schedule[min(self._frame, len(self.schedule) - 1)]

    def reset(self, *, pick: int = 0, place: int | None = None) -> None:
        """Plans the episode from the simulator's current (just reset) state.

        Args:
            pick: Which object to move: 0 the case's object, k the layout's distractor k-1
                (the ``other-object`` control's plan).
            place: Where to put it: an index into the layout's supports (the ``decoy``
                control's plan), or None for the target.
        """
        env, cfg = self.env, self.config
        q = env.data.qpos.copy()
        self._configuration.update(q)
        home_q = q.copy()
        home_q[env.ids.arm_qpos] = HOME_ARM_QPOS
        self._posture.set_target(home_q)
        self._frame = 0

        layout = env.layout
        item = layout.object if pick == 0 else layout.distractors[pick - 1]
        start_top = layout.start_top_m if pick == 0 else 0.0
        if place is None:
            goal_xy, goal_top = layout.target_xy_m, layout.target_top_m
        else:
            goal_xy, goal_top = layout.supports[place].xy_m, layout.supports[place].top_m
        geometry = item.geometry
        start_site = env.data.site_xpos[env.ids.ee_site].copy()
        centre_z = start_top + geometry.half_height_m
        grasp_z = max(centre_z + _PAD_CENTRE_BELOW_SITE_M, start_top + _TIP_BELOW_SITE_M + _TIP_CLEARANCE_M)
        obj = np.array([*item.xy_m, grasp_z])
        tgt = np.array([*goal_xy, grasp_z + (goal_top - start_top) + cfg.place_drop_m])
        up = np.array([0.0, 0.0, 1.0])
        keyframes = {
            "start": start_site,
            "reach": obj + up * cfg.approach_height_m,
            "descend": obj,
            "grasp": obj,
            "lift": obj + up * cfg.lift_height_m,
            "transfer": tgt + up * cfg.lift_height_m,
            "lower": tgt,
            "release": tgt,
            "retreat": tgt + up * cfg.retreat_height_m,
        }
        tallest = max([b.top_m for b in layout.boxes] + [w.height_m for w in layout.walls], default=0.0)
        if tallest > 0:
            # Over every box and wall: the empty hand's fingertips, then the load's lowest point.
            load_below_site = max(grasp_z - (centre_z - geometry.half_height_m), _TIP_BELOW_SITE_M)
            empty = tallest + cfg.obstacle_margin_m + _TIP_BELOW_SITE_M
            loaded = tallest + cfg.obstacle_margin_m + load_below_site
            for phase, floor in (("reach", empty), ("lift", loaded), ("transfer", loaded)):
                keyframes[phase] = np.r_[keyframes[phase][:2], max(keyframes[phase][2], floor)]
        yaw = grasp_yaw(item.yaw_rad, geometry.symmetry_deg)
        if layout.boxes or layout.walls or env.episode_config.scene.lookalike:
            yaw = clear_grasp_yaw(yaw, geometry.symmetry_deg, item, layout, pick)

        # One waypoint (site position, gripper yaw) per frame transition.
        waypoints = []
        previous = "start"
        for phase in PHASES:
            n = self.schedule.count(phase)
            a, b = keyframes[previous], keyframes[phase]
            for k in range(1, n + 1):
                s = _min_jerk(k / n)
                # The hand turns on a smoothstep, not min-jerk: its peak speed is
                # 1.5x the mean instead of 1.9x, within the wrist's limit.
                t = k / n
                phase_yaw = yaw * t * t * (3 - 2 * t) if phase == "reach" else yaw
                waypoints.append((a + (b - a) * s, phase_yaw))
            previous = phase
        self._waypoints = waypoints

    def act(self) -> NDArray[np.float32]:
        """The action for the next frame transition: 7 joint targets + gripper."""
        if not self._waypoints:
            raise SimulationError("call PickPlaceExpert.reset() after env.reset() before act()")
        index = min(self._frame, len(self._waypoints) - 1)
        pos, yaw = self._waypoints[index]
        self._frame_task.set_target(
            mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(_down_rotation(yaw)), pos)
        )
        dt = self.env.config.episode.frame_period_s / self.config.ik_iterations
        conf = self._configuration
        for _ in range(self.config.ik_iterations):
            velocity = mink.solve_ik(
                conf,
                [self._frame_task, self._posture],
                dt,
                self.config.solver,
                damping=1e-3,
                limits=self._limits,
            )
            conf.integrate_inplace(velocity, dt)
        gripper = 1.0 if self.schedule[index] in _GRIPPER_CLOSED_IN else 0.0
        self._frame += 1
        joints = conf.q[self.env.ids.arm_qpos]
        return np.r_[joints, gripper].astype(np.float32)
