# d2a-bench benchmark suites and CI regression bounds.
#
# A suite is a fixed list of cases: episode i of a suite uses seed `seed + i` of
# `env`. Suite seeds start at 1,000,000 so they never overlap the seeds of
# training datasets (`d2a-bench generate --seed S` with small S). Commands that
# take `--suite NAME` (export-cases, evaluate, check) read this file.
#
# `methods` lists what `d2a-bench check --suite NAME` runs, each with bounds
# `min_<figure>` / `max_<figure>` on figures of its results.json: `success` (the
# success rate, in [0, 1]) or any per-case mean (`traj_l1_px`, `depth_psnr_db`,
# `depth_ssim`, `replay_traj_l1_px`, ...; an unknown name is refused), and
# optional `options` (the `--method-option` pairs). `check` exits non-zero
# naming the method and its figures when a bound is broken. Bounds are set from
# measured runs, with room for run-to-run noise (see the README's figures).
schema: d2a-bench/benchmarks/1
suites:
  smoke:
    env: D2A-PickPlace-v0
    seed: 1000000
    episodes: 10
    methods:
      # Measured: oracle 8/10, first-frame 0/10 (shipped rgbd/rgb policies).
      oracle: {min_success: 0.7}        # upper bound: ground-truth video
      first-frame: {max_success: 0.1}   # lower bound: nothing moves
      # The shipped generator (full.pt, the video U-Net). Measured: 7/10 (Wilson 39.7-89.2),
      # trajectory L1 7.90 px, depth PSNR 26.3 dB (bfloat16, AMX); float32 (AVX2): the same 7
      # cases, 8.18 px, 26.3 dB. Ten cases are noisy, so the success floor
      # sits well below (a generator that stops moving the arm scores 0/10); the depth floor
      # catches one that falls back to copying the first frame (15.59 dB on these cases), the
      # trajectory ceiling one that loses the objects (first-frame: 14.71 px).
      ours: {min_success: 0.4, min_depth_psnr_db: 22.0, max_traj_l1_px: 12.0}
  standard:
    env: D2A-PickPlace-v0
    seed: 2000000
    episodes: 100
    methods:
      # Measured: oracle 95/100 (Wilson 95 % CI 88.8-97.8), first-frame 0/100.
      oracle: {min_success: 0.9}
      first-frame: {max_success: 0.05}
      # The shipped generator: 88/100 (Wilson 80.2-93.0), trajectory L1 8.75 px, depth PSNR
      # 26.6 dB (bfloat16, AMX); 87/100 (79.0-92.2), 8.81 px, 26.6 dB in float32 (AVX2, where
      # dtype=auto picks it). The floor is below both intervals, so only a real regression fails.
      ours: {min_success: 0.75, min_depth_psnr_db: 22.0, max_traj_l1_px: 11.0}
  standard-320:
    env: D2A-PickPlace-320-v0
    seed: 2000000
    episodes: 100
