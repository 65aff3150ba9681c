"""``D2A-PickPlace-*``: Franka Panda pick-and-place with an RGB-D camera (see :class:`PickPlaceEnv`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv
from numpy.typing import NDArray

from d2a_bench.camera import (
    NO_RETURN_DEPTH_M,
    T_world_cam,
    intrinsics,
    project,
    relative_depth,
)
from d2a_bench.config import EnvConfig
from d2a_bench.envs.success import PlaceState, judge
from d2a_bench.envs.window import FrameWindow, human_available
from d2a_bench.errors import InvalidArgumentError, SimulationError
from d2a_bench.paths import assets_dir
from d2a_bench.sim import objects
from d2a_bench.sim.factor_layout import sample_scene
from d2a_bench.sim.layout import Layout, PlacedObject
from d2a_bench.sim.render import CameraRenderer
from d2a_bench.sim.scene import (
    FINGER_OPEN_M,
    HOME_ARM_QPOS,
    SceneIds,
    build_model,
    parked_position,
    substeps_per_frame,
)
from d2a_bench.sim.surfaces import apply_surfaces, camera_pose, resting_on, touches

_DIVERGENCE_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
)
_RAMP_CHUNKS = 8
"""Pieces of a frame over which the targets are ramped (~16 ms each at 8 fps)."""


class PickPlaceEnv(MujocoEnv):
    """Pick one object and place it on a target region with a Franka Panda, seen by an RGB-D camera.

    ## Description

    A table with one object to move (a cube, can, cup or block, of random size, colour and
    yaw) among up to two distractors, and an unmarked target region. A fixed third-person
    camera records every frame in RGB and planar depth; the prompt a case gives a video model
    names the object by colour and shape (``d2a_bench.prompt``). The arm is the Panda of the
    ``gymnasium-robotics`` package (its kitchen assets), loaded from there; the scene's MJCF is
    ``assets/scenes/pick_place_scene.xml``. Every number of the scene, camera, episode and
    success test is in the env id's YAML (``envs/<ID>.yaml``).

    Scene factors, each a YAML key (``docs/suites.md``): support boxes of several heights that
    the object starts on or is placed on, with a decoy of another height on the target's camera
    ray (``scene.supports``); distractors identical to the object (``scene.distractors.lookalike``);
    a wall across the path that hides the object while it is placed (``scene.obstacle``); a
    per-episode camera pose (``camera.perturbation``); and a training mix drawing one env per
    episode (``mix``).

    ## Action Space

    ``Box(8)``: 7 absolute arm joint targets [rad] and a gripper command in [0, 1] (0 open,
    1 closed); one action per video frame, the targets ramped linearly from the previous
    action's over the frame. Targets outside the joint limits (or a command outside [0, 1])
    are clipped to them and ``info["action_clipped"]`` is True; a non-finite action or one of
    another shape is refused with :class:`~d2a_bench.errors.InvalidArgumentError`.

    ## Observation Space

    A ``Dict``: ``rgb`` (H, W, 3) uint8; ``depth`` (H, W) float32 planar depth [m] (pixels
    that see no geometry get 65.535 m); ``joints`` (8,) float64, the arm joint angles [rad]
    and the gripper opening [m]. H, W from the YAML (128x128 for ``-v0``).

    ## Rewards

    1.0 while the success condition holds, else 0.0. Dense shaping terms are returned in
    ``info["reward_terms"]``, never summed into the reward: ``reach`` (minus the end
    effector's distance to the object [m]), ``grasp`` (1 while both fingers touch it),
    ``lift`` (its highest lift so far over ``min_lift_m``, at most 1) and ``place`` (minus
    its distance to the target in the table plane [m]).

    Success (thresholds under ``success:`` in the YAML): the object's centre lies within
    ``position_tolerance_m`` of the target's in the table plane, it rests on the table
    (bottom within ``rest_height_tolerance_m`` of the table top, speed below
    ``rest_speed_m_s``), no finger touches it, and at some point it was lifted at least
    ``min_lift_m`` above its start (a pick, not a push). Where the target is a support's top, the
    object rests on that top; with ``max_other_displacement_m`` every other object ends within it
    of its start; with a wall, neither the arm nor the object touched it (``info["collided"]``).
    ``info["success"]`` reports it at every step; benchmarks read it at the last frame.

    ## Starting State

    ``reset(seed=s)`` alone determines the scene: the object's shape, size, colour, position
    and yaw, the distractors and the target are drawn from ``self.np_random`` within the
    YAML's regions (no overlaps; the object fits on the target); the arm starts at its home
    pose with the gripper open.

    ## Episode End

    Terminated when the simulation diverges (MuJoCo's bad-acceleration/position/velocity
    warnings or non-finite state; the last good state is shown and ``info["sim_diverged"]``
    is True). Truncated by the registration's time limit: N-1 steps for the N frames of the
    YAML's ``episode.frames`` (48 steps for ``-v0``), so that an episode is N frames.
    Success does not end an episode.

    ## Arguments

    ``gymnasium.make(ID, render_mode=...)`` with ``ID`` one of ``d2a-bench envs``:

    Args:
        config: The env config, a registered id, or the path of a YAML file.
        render_mode: ``rgb_array``, ``depth_array``, ``rgbd_tuple``, ``human`` (a pygame
            window, ``d2a-bench[human]``; refused here when pygame or a display is missing)
            or None.

    Every step's ``info`` also holds ``object_pos_m``, ``object_quat_wxyz``, ``object_px``
    (its centre in pixels), ``object_rel_depth``, ``target_pos_m``, ``ee_pos_m``,
    ``is_grasped``, ``max_lift_m``, ``collided``, ``others_moved_m`` (the farthest any other
    object has moved from its start [m]), ``resting_on`` (the role of the layout surface the
    object rests on: ``target``, ``decoy``, ``start``, ``extra`` or None) and
    ``surface_below_m`` (the top of the box under it, 0 over the table).

    ## Version History

    - ``D2A-PickPlace-v0`` (128x128, 49 frames at 8 fps, the Panda's collision meshes),
      ``D2A-PickPlace-320-v0`` (the same scenes at 320x320 with the visual meshes) and
      ``D2A-PickPlace-Paper-v0`` (the paper's 69 frames at 320x320): d2a-bench 0.1, the
      first release. A change to what a seed's episode looks like or how it is scored
      makes a new ``-v1`` YAML; the ``-v0`` files stay as they are.
    - ``D2A-PickPlace-Heights-v0`` (supports and decoys), ``D2A-PickPlace-Lookalikes-v0``
      (copies of the object; success keeps the others in place), ``D2A-PickPlace-Obstacle-v0``
      (a wall to clear), ``D2A-PickPlace-Hard-v0`` (all of them, a moved camera, held-out shapes
      and colours) and ``D2A-PickPlace-Mix-v0`` (the training mix of the first three and
      ``D2A-PickPlace-v0``): d2a-bench 0.2. Adding them left every ``-v0`` episode as it was
      (the same draws, the same physics and frames). Before that release the hard level's camera
      move was narrowed, its bottle became a carton and its object's start region lost the strip
      beside the base (docs/suites.md), each measured.
    """

    # gymnasium reads render modes from the class before constructing it.
    metadata: dict[str, Any] = {  # noqa: RUF012
        "render_modes": ["rgb_array", "depth_array", "rgbd_tuple", "human"],
        "render_fps": 8,  # per instance: from the env YAML's fps
    }

    def __init__(self, config: EnvConfig | str | Path, render_mode: str | None = None) -> None:
        if isinstance(config, str) and not config.endswith((".yaml", ".yml")):
            from d2a_bench.registration import get_env_config

            config = get_env_config(config)  # a registered id: portable, unlike the YAML's path
        elif not isinstance(config, EnvConfig):
            from d2a_bench.mix import load_config_file
            from d2a_bench.registration import get_env_config

            config = load_config_file(config, get_env_config)  # a mix names registered ids
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InvalidArgumentError(
                f"render_mode {render_mode!r} is not supported; use one of "
                f"{', '.join(self.metadata['render_modes'])} or None"
            )
        self.config = config
        # The class lists every mode (gymnasium.make reads it before construction); an instance lists
        # "human" only where a window can open, so env_checker.check_env does not try it headless.
        show_human = render_mode == "human" or human_available()
        modes = [m for m in type(self).metadata["render_modes"] if m != "human" or show_human]
        self.metadata = {
            **type(self).metadata,
            "render_modes": modes,
            "render_fps": round(config.episode.fps),
        }
        cam = config.camera
        h, w = cam.height, cam.width
        observation_space = spaces.Dict(
            {
                "rgb": spaces.Box(0, 255, (h, w, 3), np.uint8),
                "depth": spaces.Box(0.0, np.inf, (h, w), np.float32),
                "joints": spaces.Box(-np.inf, np.inf, (8,), np.float64),
            }
        )
        self._ids: SceneIds
        super().__init__(
            str(assets_dir() / "scenes" / "pick_place_scene.xml"),
            substeps_per_frame(config),
            observation_space,
            render_mode=render_mode,
            width=w,
            height=h,
        )
        self.observation_space = spaces.Dict(
            {
                "rgb": observation_space["rgb"],
                # Pixels that see no geometry get NO_RETURN_DEPTH_M (65.535 m).
                "depth": spaces.Box(0.0, NO_RETURN_DEPTH_M, (h, w), np.float32),
                "joints": spaces.Box(
                    np.r_[self._arm_low, 0.0],
                    np.r_[self._arm_high, 2 * FINGER_OPEN_M],
                    (8,),
                    np.float64,
                ),
            }
        )
        bounds = np.linspace(0, self.frame_skip, min(_RAMP_CHUNKS, self.frame_skip) + 1).round()
        self._ramp_steps = tuple(int(n) for n in np.diff(bounds))
        # Lookup tables over geom ids for contact checks on every step.
        self._is_object_geom = np.zeros(self.model.ngeom, bool)
        self._is_object_geom[list(self._ids.slot_geoms[0])] = True
        self._finger_side = np.zeros(self.model.ngeom, np.int8)  # 1 left, 2 right
        self._finger_side[list(self._ids.finger_geoms_left)] = 1
        self._finger_side[list(self._ids.finger_geoms_right)] = 2
        self._object_half_height_m = 0.0
        self.intrinsics = intrinsics(cam)
        self.T_world_cam = T_world_cam(cam)
        self._renderer: CameraRenderer | None = None
        self._window: FrameWindow | None = None
        if render_mode == "human":
            self._window = FrameWindow(w, h, config.episode.fps, config.env_id)
        self._is_wall_geom = np.zeros(self.model.ngeom, bool)
        self._is_wall_geom[list(self._ids.wall_geoms)] = True
        self._is_robot_or_object_geom = self._finger_side > 0
        self._is_robot_or_object_geom[list(self._ids.slot_geoms[0])] = True
        self._is_robot_or_object_geom[self.model.geom_contype == 2] = True  # the arm (scene._ROBOT_CONTYPE)
        cid = self._ids.camera
        self._compiled_camera = (self.model.cam_pos[cid].copy(), self.model.cam_quat[cid].copy())
        self._layout: Layout | None = None
        self._episode_config = config
        self._seed: int | None = None
        self._target_cmd = np.zeros(8)
        self._start_z = 0.0
        self._max_lift_m = 0.0
        self._others_start_m = np.zeros((0, 3))
        self._collided = False

    # -- MujocoEnv hooks ------------------------------------------------------

    def _initialize_simulation(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        # The scene is assembled from the env config, not read from one file.
        model, self._ids = build_model(self.config)
        return model, mujoco.MjData(model)

    def _set_action_space(self) -> spaces.Box:
        # 7 joint targets + 1 gripper command, not the model's 9 actuators.
        self._arm_low, self._arm_high = self._ids.arm_range[:, 0], self._ids.arm_range[:, 1]
        self._action_low = np.r_[self._arm_low, 0.0]
        self._action_high = np.r_[self._arm_high, 1.0]
        box = spaces.Box(self._action_low.astype(np.float32), self._action_high.astype(np.float32))
        self.action_space = box
        return box

    # MujocoEnv annotates observations as arrays; this env's are a Dict, which
    # gymnasium.Env allows.
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:  # type: ignore[override]
        self._seed = seed  # for the error naming an unsampleable scene
        return super().reset(seed=seed, options=options)

    def reset_model(self) -> dict[str, NDArray[Any]]:  # type: ignore[override]
        try:
            layout = sample_scene(self.config, self.np_random)
        except SimulationError as exc:
            raise SimulationError(f"{exc} (seed {self._seed})") from None
        self._apply_layout(layout)
        self._target_cmd = np.r_[HOME_ARM_QPOS, 0.0]
        self.data.ctrl[self._ids.arm_actuators] = HOME_ARM_QPOS
        self.data.ctrl[self._ids.finger_actuators] = FINGER_OPEN_M
        mujoco.mj_forward(self.model, self.data)
        self._start_z = float(self.data.xpos[self._ids.slot_bodies[0], 2])
        self._max_lift_m = 0.0
        n_others = len(layout.distractors)
        self._others_start_m = self.data.xpos[list(self._ids.slot_bodies[1 : 1 + n_others])].copy()
        self._collided = False
        return self._get_obs()

    def step(  # type: ignore[override]
        self, action: NDArray[Any]
    ) -> tuple[dict[str, NDArray[Any]], float, bool, bool, dict[str, Any]]:
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (8,):
            raise InvalidArgumentError(
                "an action is 8 finite numbers (7 joint targets [rad], gripper in [0, 1]); "
                f"got shape {action.shape}"
            )
        if not np.all(np.isfinite(action)):
            bad = [i for i in range(8) if not np.isfinite(action[i])]
            raise InvalidArgumentError(
                f"an action is 8 finite numbers; entries {bad} are not finite ({action.tolist()})"
            )
        # Targets beyond the joint limits (or a gripper command outside [0, 1]) are
        # clipped to them, as a position-controlled arm would; info says when.
        target = np.clip(action, self._action_low, self._action_high)
        clipped = bool(np.any(target != action))
        before = mujoco.mj_stateSize(self.model, mujoco.mjtState.mjSTATE_INTEGRATION)
        saved = np.empty(before)
        mujoco.mj_getState(self.model, self.data, saved, mujoco.mjtState.mjSTATE_INTEGRATION)
        warnings_before = [self.data.warning[w].number for w in _DIVERGENCE_WARNINGS]

        start = self._target_cmd
        for k, nstep in enumerate(self._ramp_steps):
            self._set_ctrl(start + (target - start) * ((k + 1) / len(self._ramp_steps)))
            mujoco.mj_step(self.model, self.data, nstep=nstep)
            if self._layout is not None and self._layout.walls:
                self._collided |= touches(
                    self.data, self._is_wall_geom, self._is_robot_or_object_geom
                )  # every chunk: a graze lasts a few steps
        self._target_cmd = target

        diverged = any(
            self.data.warning[w].number > n
            for w, n in zip(_DIVERGENCE_WARNINGS, warnings_before, strict=False)
        ) or not np.all(np.isfinite(self.data.qpos))
        if diverged:
            # MuJoCo resets a diverged simulation; show the last good state instead.
            mujoco.mj_setState(self.model, self.data, saved, mujoco.mjtState.mjSTATE_INTEGRATION)
            mujoco.mj_forward(self.model, self.data)
        lift = float(self.data.xpos[self._ids.slot_bodies[0], 2]) - self._start_z
        self._max_lift_m = max(self._max_lift_m, lift)

        obs = self._get_obs()
        info = self._info(sim_diverged=diverged, action_clipped=clipped)
        reward = 1.0 if info["success"] else 0.0
        if self.render_mode == "human":
            self.render()  # MujocoEnv.reset does the same after a reset
        return obs, reward, diverged, False, info

    def _get_obs(self) -> dict[str, NDArray[Any]]:
        rgb, depth = self._camera().rgbd(self.data)
        joints = np.r_[self.data.qpos[self._ids.arm_qpos], self.data.qpos[self._ids.finger_qpos].sum()]
        return {"rgb": rgb, "depth": depth, "joints": joints.astype(np.float64)}

    def _get_reset_info(self) -> dict[str, Any]:
        return self._info(sim_diverged=False)

    # -- rendering ------------------------------------------------------------

    def render(self) -> Any:  # type: ignore[override]
        """The current camera image(s), as the render mode asks.

        Overrides MujocoEnv.render so that render() and observations come from
        the same camera and renderer (MujocoEnv's returns raw z-buffer depth).
        """
        if self.render_mode is None:
            return None
        rgb, depth = self._camera().rgbd(self.data)
        if self.render_mode == "human":
            if self._window is not None:  # a pickled copy shows no window
                self._window.show(rgb)
            return None
        return {"rgb_array": rgb, "depth_array": depth, "rgbd_tuple": (rgb, depth)}[self.render_mode]

    def object_geom_ids(self) -> NDArray[np.int32]:
        """(H, W) geom id seen at each pixel, -1 for none (for masks)."""
        return self._camera().geom_ids(self.data)

    def _camera(self) -> CameraRenderer:
        if self._renderer is None:
            cam = self.config.camera
            self._renderer = CameraRenderer(self.model, self._ids.camera, cam.width, cam.height)
        return self._renderer

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._window is not None:
            self._window.close()
            self._window = None
        super().close()

    def __getstate__(self) -> dict[str, Any]:
        # GL contexts and windows do not pickle; the copy makes its own renderer on
        # first render, and shows no window.
        state = self.__dict__.copy()
        state["_renderer"] = None
        state["_window"] = None
        return state

    # -- scene ------------------------------------------------------------------

    @property
    def layout(self) -> Layout:
        """The layout sampled at the last reset."""
        if self._layout is None:
            raise InvalidArgumentError("call reset() before asking for the layout")
        return self._layout

    @property
    def ids(self) -> SceneIds:
        """Model indices of the robot, camera and object slots."""
        return self._ids

    @property
    def episode_config(self) -> EnvConfig:
        """The config this episode was drawn and is scored with: a mix's drawn env, else the env's."""
        return self._episode_config

    def _apply_layout(self, layout: Layout) -> None:
        self._layout = layout
        self._episode_config = next(
            (c for c in self.config.components if c.env_id == layout.variant), self.config
        )
        self._object_half_height_m = layout.object.geometry.half_height_m
        ids, model = self._ids, self.model
        apply_surfaces(self.model, self._ids, layout, self._episode_config.scene)
        self._apply_camera(layout)
        placed: list[PlacedObject | None] = [layout.object, *layout.distractors]
        placed += [None] * (len(ids.slot_bodies) - len(placed))
        for body, geoms, obj in zip(ids.slot_bodies, ids.slot_geoms, placed, strict=False):
            geometry = obj.geometry if obj is not None else None
            rgba = obj.rgba if obj is not None else (0.0, 0.0, 0.0, 0.0)
            objects.apply_geometry(model, body, list(geoms), geometry, rgba, self.config.scene.density_kg_m3)
        model.geom_pos[ids.target_geom, :2] = layout.target_xy_m
        # Masses changed: recompute derived constants. This resets qpos to
        # qpos0, so the state is written afterwards.
        mujoco.mj_setConst(model, self.data)
        mujoco.mj_resetData(model, self.data)
        self.data.qpos[ids.arm_qpos] = HOME_ARM_QPOS
        self.data.qpos[ids.finger_qpos] = FINGER_OPEN_M
        for k, (adr, obj) in enumerate(zip(ids.slot_qpos, placed, strict=False)):
            if obj is None:
                self.data.qpos[adr : adr + 3] = parked_position(k)
                self.data.qpos[adr + 3 : adr + 7] = (1.0, 0.0, 0.0, 0.0)
            else:
                h = obj.geometry.half_height_m + (layout.start_top_m if k == 0 else 0.0)
                self.data.qpos[adr : adr + 3] = (*obj.xy_m, h)
                self.data.qpos[adr + 3 : adr + 7] = (
                    np.cos(obj.yaw_rad / 2),
                    0.0,
                    0.0,
                    np.sin(obj.yaw_rad / 2),
                )

    def _apply_camera(self, layout: Layout) -> None:
        """Puts the camera where the layout says (a perturbed pose) or where the YAML does."""
        cid = self._ids.camera
        if layout.camera_pos_m is None or layout.camera_lookat_m is None:
            # The compiled pose, exactly (a -v0 scene never moves its camera).
            self.model.cam_pos[cid], self.model.cam_quat[cid] = self._compiled_camera
            self.T_world_cam = T_world_cam(self.config.camera)
            return
        pos, quat, self.T_world_cam = camera_pose(layout.camera_pos_m, layout.camera_lookat_m)
        self.model.cam_pos[cid], self.model.cam_quat[cid] = pos, quat

    def _set_ctrl(self, cmd: NDArray[np.float64]) -> None:
        self.data.ctrl[self._ids.arm_actuators] = cmd[:7]
        self.data.ctrl[self._ids.finger_actuators] = FINGER_OPEN_M * (1.0 - cmd[7])

    def _finger_contacts(self) -> tuple[bool, bool]:
        """Whether the left and the right finger touch the manipulated object."""
        n = self.data.ncon
        if n == 0:
            return False, False
        pairs = self.data.contact.geom[:n]
        first_is_obj = self._is_object_geom[pairs[:, 0]]
        second_is_obj = self._is_object_geom[pairs[:, 1]]
        other = np.where(first_is_obj, pairs[:, 1], pairs[:, 0])[first_is_obj | second_is_obj]
        sides = self._finger_side[other]
        return bool((sides == 1).any()), bool((sides == 2).any())

    def _info(self, *, sim_diverged: bool, action_clipped: bool = False) -> dict[str, Any]:
        ids, d = self._ids, self.data
        cfg = self._episode_config
        layout = self.layout
        body = ids.slot_bodies[0]
        pos = d.xpos[body].copy()
        ee = d.site_xpos[ids.ee_site].copy()
        target = np.array([*layout.target_xy_m, layout.target_top_m])
        left, right = self._finger_contacts()
        verdict = judge(
            PlaceState(
                object_pos_m=pos,
                object_speed_m_s=float(np.linalg.norm(d.qvel[ids.slot_dof[0] : ids.slot_dof[0] + 3])),
                object_half_height_m=self._object_half_height_m,
                target_xy_m=target[:2],
                ee_pos_m=ee,
                left_touch=left,
                right_touch=right,
                max_lift_m=self._max_lift_m,
                target_top_m=layout.target_top_m,
            ),
            cfg.success,
        )
        others = d.xpos[list(ids.slot_bodies[1 : 1 + len(layout.distractors)])]
        moved = float(np.linalg.norm(others - self._others_start_m, axis=1).max()) if len(others) else 0.0
        limit = cfg.success.max_other_displacement_m
        success = verdict.success and not sim_diverged and not self._collided
        success = success and (limit is None or moved <= limit)
        resting, surface_below = (
            resting_on(layout, pos, self._object_half_height_m, cfg.success)
            if layout.supports
            else (None, 0.0)
        )
        xy_px, z_m = project(pos[None], self.intrinsics, self.T_world_cam)
        return {
            "object_pos_m": pos,
            "object_quat_wxyz": d.xquat[body].copy(),
            "object_px": xy_px[0],
            "object_rel_depth": float(relative_depth(z_m[0], cfg.depth)),
            "target_pos_m": target,
            "ee_pos_m": ee,
            "is_grasped": left and right,
            "max_lift_m": self._max_lift_m,
            "success": success,
            "sim_diverged": sim_diverged,
            "action_clipped": action_clipped,
            "reward_terms": verdict.reward_terms,
            "collided": self._collided,
            "others_moved_m": moved,
            "resting_on": resting,
            "surface_below_m": surface_below,
        }


def unwrap(env: Any) -> PickPlaceEnv:
    """The ``PickPlaceEnv`` inside gymnasium wrappers.

    Raises:
        InvalidArgumentError: if ``env`` is not a d2a-bench pick-and-place env.
    """
    base = getattr(env, "unwrapped", env)
    if not isinstance(base, PickPlaceEnv):
        raise InvalidArgumentError(f"expected a d2a-bench pick-and-place env, got {type(base).__name__}")
    return base
