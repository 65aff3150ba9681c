# d2a-bench benchmark suites and CI regression floors.
#
# A suite is a fixed list of cases: episode i of a suite uses seed `seed + i` of
# `env`. Suite seeds start at 1,000,000 so they never overlap the seeds of
# training datasets (`d2a-bench generate --seed S` with small S). Commands that
# take `--suite NAME` (export-cases, evaluate, check) read this file; `floors`
# give the least success rate per method that `d2a-bench check` accepts (filled
# in as methods arrive).
schema: d2a-bench/benchmarks/1
suites:
  smoke:
    env: D2A-PickPlace-v0
    seed: 1000000
    episodes: 10
    floors: {}
  standard:
    env: D2A-PickPlace-v0
    seed: 2000000
    episodes: 100
    floors: {}
  standard-320:
    env: D2A-PickPlace-320-v0
    seed: 2000000
    episodes: 100
    floors: {}
