"""The pick-and-place env, checked for every registered id."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from conftest import DEFAULT_ENV, ENV_IDS
from gymnasium.utils.env_checker import check_env

from d2a_bench import get_env_config
from d2a_bench.envs.pick_place import PickPlaceEnv
from d2a_bench.errors import InvalidArgumentError


def _rollout(env, seed: int, actions: np.ndarray) -> list[dict]:
    obs, _ = env.reset(seed=seed)
    frames = [obs]
    for a in actions:
        obs, *_ = env.step(a)
        frames.append(obs)
    return frames


def _some_actions(env, n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    base = env.unwrapped
    home = base._target_cmd
    steps = rng.normal(0, 0.05, (n, 8)).cumsum(axis=0)
    actions = home + steps
    actions[:, 7] = rng.uniform(0, 1, n)
    return np.clip(actions, base.action_space.low, base.action_space.high).astype(np.float32)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_passes_gymnasium_env_checker(make, env_id, monkeypatch):
    """gymnasium's check_env finds nothing wrong with the env, in every render mode."""
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")  # render_mode human: a window on no screen
    env = make(env_id, render_mode="rgb_array")
    check_env(env.unwrapped, skip_render_check=False)


def test_passes_gymnasium_env_checker_without_a_display(make, monkeypatch):
    """Headless, the instance does not advertise the human mode, so check_env passes as it is."""
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER"):
        monkeypatch.delenv(name, raising=False)
    env = make(DEFAULT_ENV, render_mode="rgb_array")
    assert "human" not in env.unwrapped.metadata["render_modes"]
    check_env(env.unwrapped, skip_render_check=False)


def test_record_video_writes_an_episode(tmp_path):
    """Gymnasium's RecordVideo (with the video extra, MoviePy) writes the episode's MP4."""
    import gymnasium
    from gymnasium.wrappers import RecordVideo

    pytest.importorskip("moviepy", reason="pip install 'd2a-bench[video]'")
    env = RecordVideo(gymnasium.make(DEFAULT_ENV, render_mode="rgb_array"), str(tmp_path), lambda i: True)
    env.reset(seed=0)
    for _ in range(48):
        env.step(env.action_space.sample())
    env.close()
    assert [f.stat().st_size > 1000 for f in tmp_path.glob("*.mp4")] == [True]


def test_async_vector_env_after_a_reset_in_the_same_process(tmp_path):
    """make_vec's async mode (forked workers) after an env already rendered here: it resets and
    steps instead of hanging (a subprocess, so that a regression fails on its timeout)."""
    import subprocess
    import sys

    code = (
        "import gymnasium, d2a_bench\n"
        "e = gymnasium.make('D2A-PickPlace-v0'); e.reset(seed=0)\n"
        "v = gymnasium.make_vec('D2A-PickPlace-v0', num_envs=2, vectorization_mode='async')\n"
        "obs, _ = v.reset(seed=0); v.step(v.action_space.sample()); v.close()\n"
        "print(obs['rgb'].shape)\n"
    )
    import os
    import signal

    proc = subprocess.Popen(
        [sys.executable, "-c", code],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
        start_new_session=True,  # its forked workers too are killed on a timeout
    )
    try:
        out, err = proc.communicate(timeout=180)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        pytest.fail("make_vec's async mode hung after an env rendered in the same process")
    assert proc.returncode == 0 and "(2, 128, 128, 3)" in out, err[-2000:]


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_spaces_and_observation(make, env_id):
    """Observations hold RGB, metric depth and 8 joint values inside their spaces."""
    env = make(env_id)
    cfg = env.unwrapped.config
    obs, info = env.reset(seed=3)
    h, w = cfg.camera.height, cfg.camera.width
    assert obs["rgb"].shape == (h, w, 3) and obs["rgb"].dtype == np.uint8
    assert obs["depth"].shape == (h, w) and obs["depth"].dtype == np.float32
    assert obs["joints"].shape == (8,)
    assert env.observation_space.contains(obs)
    assert env.action_space.shape == (8,)
    # The table top is between the near and far planes of relative depth.
    centre = obs["depth"][h // 2, w // 2]
    assert cfg.depth.near_m < centre < cfg.depth.far_m
    for key in (
        "object_pos_m",
        "object_px",
        "object_rel_depth",
        "target_pos_m",
        "is_grasped",
        "success",
        "reward_terms",
        "sim_diverged",
        "action_clipped",
    ):
        assert key in info


def test_render_modes_match_the_observation(make):
    """render() returns the observation's images, for each render mode."""
    for mode in ("rgb_array", "depth_array", "rgbd_tuple"):
        env = make(DEFAULT_ENV, render_mode=mode)
        obs, _ = env.reset(seed=5)
        out = env.render()
        if mode == "rgb_array":
            np.testing.assert_array_equal(out, obs["rgb"])
        elif mode == "depth_array":
            np.testing.assert_array_equal(out, obs["depth"])
        else:
            np.testing.assert_array_equal(out[0], obs["rgb"])
            np.testing.assert_array_equal(out[1], obs["depth"])
        assert env.metadata["render_fps"] == 8


def test_same_seed_same_episode(make):
    """The same seed and actions give identical frames; the seed alone fixes the scene."""
    env_a, env_b = make(), make()
    env_b.reset(seed=999)  # a different history must not matter
    actions = _some_actions(env_a, 6)
    run_a = _rollout(env_a, 11, actions)
    run_b = _rollout(env_b, 11, actions)
    for fa, fb in zip(run_a, run_b, strict=False):
        for key in fa:
            np.testing.assert_array_equal(fa[key], fb[key])


def test_seeds_randomise_the_scene(make):
    """Different seeds give different objects, positions and first frames."""
    env = make()
    layouts, firsts = [], []
    for seed in range(8):
        obs, _ = env.reset(seed=seed)
        layouts.append(env.unwrapped.layout)
        firsts.append(obs["rgb"])
    assert len({lay.object.xy_m for lay in layouts}) == 8
    assert len({lay.object.shape for lay in layouts}) >= 3
    assert len({len(lay.distractors) for lay in layouts}) >= 2
    assert not np.array_equal(firsts[0], firsts[1])


def test_distractors_do_not_overlap(make):
    """No two objects' footprints overlap, and none sits on the target."""
    env = make()
    for seed in range(30):
        env.reset(seed=seed)
        lay = env.unwrapped.layout
        objs = [lay.object, *lay.distractors]
        for i, a in enumerate(objs):
            for b in objs[i + 1 :]:
                gap = np.hypot(*np.subtract(a.xy_m, b.xy_m))
                assert gap >= a.geometry.footprint_radius_m + b.geometry.footprint_radius_m
            if i:
                assert np.hypot(*np.subtract(a.xy_m, lay.target_xy_m)) > a.geometry.footprint_radius_m


def test_pickle_round_trip_continues_identically(make):
    """A pickled env, restored, continues exactly like the original."""
    env = make()
    actions = _some_actions(env, 4, seed=2)
    env.reset(seed=21)
    env.step(actions[0])
    clone = pickle.loads(pickle.dumps(env))
    try:
        for a in actions[1:]:
            obs_a, r_a, *_ = env.step(a)
            obs_b, r_b, *_ = clone.step(a)
            for key in obs_a:
                np.testing.assert_array_equal(obs_a[key], obs_b[key])
            assert r_a == r_b
    finally:
        clone.close()


def test_observations_do_not_share_memory(make):
    """Arrays from consecutive steps are independent copies."""
    env = make()
    obs0, _ = env.reset(seed=4)
    obs1, *_ = env.step(_some_actions(env, 1)[0])
    for key in obs0:
        assert not np.shares_memory(obs0[key], obs1[key])
    saved = obs1["rgb"].copy()
    env.step(_some_actions(env, 1, seed=9)[0])
    np.testing.assert_array_equal(obs1["rgb"], saved)


def test_time_limit_truncates_after_n_minus_1_steps(make):
    """The registration truncates the episode after N-1 actions."""
    env = make()
    env.reset(seed=0)
    hold = env.unwrapped._target_cmd.astype(np.float32)
    truncated = [env.step(hold)[3] for _ in range(48)]
    assert truncated[-1] and not any(truncated[:-1])


def test_bad_action_is_rejected(make):
    """An action of the wrong size, or with NaN or infinite entries, gets an error saying which."""
    env = make()
    env.reset(seed=0)
    with pytest.raises(InvalidArgumentError, match=r"8 finite numbers.*shape \(7,\)"):
        env.unwrapped.step(np.zeros(7))
    action = env.unwrapped._target_cmd.copy()
    action[[2, 7]] = np.nan, np.inf
    with pytest.raises(InvalidArgumentError, match=r"entries \[2, 7\] are not finite"):
        env.unwrapped.step(action)


def test_out_of_range_actions_are_clipped_and_said(make):
    """Targets beyond the joint limits are clipped to them, and info says the action was clipped."""
    env = make()
    env.reset(seed=0)
    hold = env.unwrapped._target_cmd.astype(np.float32)
    assert env.step(hold)[4]["action_clipped"] is False
    beyond = hold.copy()
    beyond[0], beyond[7] = env.action_space.high[0] + 1.0, 2.0
    assert env.step(beyond)[4]["action_clipped"] is True
    np.testing.assert_allclose(env.unwrapped._target_cmd[[0, 7]], env.action_space.high[[0, 7]], rtol=1e-6)


def test_pixels_that_see_nothing_have_the_no_return_depth(make):
    """Depth where no geometry is seen is NO_RETURN_DEPTH_M, the value the 16-bit files hold too."""
    from d2a_bench.camera import NO_RETURN_DEPTH_M
    from d2a_bench.video import depth_to_mm

    env = make()
    obs, _ = env.reset(seed=0)
    far = obs["depth"] >= 10.0
    assert far.any() and np.all(obs["depth"][far] == np.float32(NO_RETURN_DEPTH_M))
    assert env.observation_space["depth"].high.max() == np.float32(NO_RETURN_DEPTH_M)
    assert np.all(depth_to_mm(obs["depth"][far]) == 65535)
    assert np.abs(depth_to_mm(obs["depth"]) / 1000.0 - obs["depth"]).max() < 5.1e-4  # the same value, in mm


def test_diverged_simulation_ends_the_episode_without_nans(make):
    """A blown-up simulation sets sim_diverged, terminates, and keeps observations finite."""
    env = make()
    env.reset(seed=0)
    base = env.unwrapped
    base.data.qvel[:] = 1e12  # make the next step diverge
    obs, reward, terminated, _, info = base.step(base._target_cmd)
    assert info["sim_diverged"] and terminated and reward == 0.0 and not info["success"]
    assert np.isfinite(obs["depth"]).all() and np.isfinite(obs["joints"]).all()
    assert np.isfinite(base.data.qpos).all()


def test_invalid_render_mode_is_rejected():
    """An unsupported render mode gets an error listing the supported ones."""
    with pytest.raises(InvalidArgumentError, match="rgbd_tuple"):
        PickPlaceEnv(get_env_config(DEFAULT_ENV), render_mode="ansi")


def test_human_render_mode_is_refused_at_construction_without_pygame(monkeypatch):
    """render_mode human without pygame fails in gymnasium.make, naming the extra and the other modes."""
    import sys

    import gymnasium

    monkeypatch.setitem(sys.modules, "pygame", None)  # as if not installed
    with pytest.raises(
        InvalidArgumentError, match=r"d2a-bench\[human\].*rgb_array, depth_array or rgbd_tuple"
    ):
        gymnasium.make(DEFAULT_ENV, render_mode="human")


def test_human_render_mode_is_refused_at_construction_without_a_display(monkeypatch):
    """With pygame but no display, render_mode human fails in gymnasium.make, not at reset."""
    import gymnasium

    pytest.importorskip("pygame")
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER"):
        monkeypatch.delenv(name, raising=False)
    with pytest.raises(InvalidArgumentError, match="needs a display"):
        gymnasium.make(DEFAULT_ENV, render_mode="human")


def test_human_render_mode_shows_frames_in_a_window(monkeypatch):
    """render_mode human opens a window (SDL's dummy display here) and steps as usual."""
    import gymnasium

    pytest.importorskip("pygame")
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    env = gymnasium.make(DEFAULT_ENV, render_mode="human")
    try:
        obs, _ = env.reset(seed=0)
        assert env.render() is None
        obs, *_ = env.step(env.unwrapped._target_cmd.astype(np.float32))
        assert obs["rgb"].shape == (128, 128, 3)
    finally:
        env.close()


def test_camera_sees_objects_and_target(make):
    """The object, the distractors and the target project inside the image on every seed."""
    env = make()
    base = env.unwrapped
    from d2a_bench.camera import project

    w, h = base.config.camera.width, base.config.camera.height
    for seed in range(20):
        env.reset(seed=seed)
        lay = base.layout
        points = [(*o.xy_m, 0.0) for o in (lay.object, *lay.distractors)] + [(*lay.target_xy_m, 0.0)]
        xy, z = project(np.array(points), base.intrinsics, base.T_world_cam)
        assert np.all(z > 0)
        assert np.all((xy[:, 0] > 2) & (xy[:, 0] < w - 2) & (xy[:, 1] > 2) & (xy[:, 1] < h - 2))


def test_target_is_hidden_unless_the_yaml_shows_it():
    """The target region is drawn only with render.show_target: true."""
    import dataclasses

    cfg = get_env_config(DEFAULT_ENV)
    shown = dataclasses.replace(cfg, render=dataclasses.replace(cfg.render, show_target=True))
    images = []
    for config in (cfg, shown):
        env = PickPlaceEnv(config)
        obs, _ = env.reset(seed=0)
        x, y = (int(v) for v in project_target(env))
        images.append(obs["rgb"][y - 1 : y + 2, x - 1 : x + 2].astype(int))
        seen = set(np.unique(env.object_geom_ids()).tolist())
        assert (env.ids.target_geom in seen) == config.render.show_target
        env.close()
    assert np.abs(images[0] - images[1]).mean() > 10


def project_target(env: PickPlaceEnv) -> np.ndarray:
    from d2a_bench.camera import project

    xy, _ = project(np.array([[*env.layout.target_xy_m, 0.0]]), env.intrinsics, env.T_world_cam)
    return xy[0]


GYMNASIUM_SECTIONS = (
    "Description",
    "Action Space",
    "Observation Space",
    "Rewards",
    "Starting State",
    "Episode End",
    "Arguments",
    "Version History",
)


def test_env_documentation_has_gymnasiums_sections_and_every_ids_history():
    """The class docstring reads as Gymnasium's MuJoCo envs do, and its version history names
    every registered id, so that a change to one has a place to be recorded."""
    doc = PickPlaceEnv.__doc__ or ""
    headings = [line.strip()[3:] for line in doc.splitlines() if line.strip().startswith("## ")]
    assert headings == list(GYMNASIUM_SECTIONS)
    history = doc.split("## Version History", 1)[1]
    for env_id in ENV_IDS:
        assert f"``{env_id}``" in history, env_id
