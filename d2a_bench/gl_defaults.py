"""Process-wide rendering defaults, set on import before MuJoCo or Mesa is loaded (each only when
the user has not set it).

- ``MUJOCO_GL=egl``: MuJoCo picks its GL backend when first imported; headless EGL.
- ``LP_NUM_THREADS=0``: Mesa's software rasteriser (llvmpipe) without its worker threads. Those
  threads do not survive a fork: a process forked after it rendered (``gymnasium.make_vec(...,
  vectorization_mode="async")``, whose default start method on Linux is fork) hung forever in its
  first render. Single-threaded costs nothing at 128x128 (an env step 10.6 against 10.6 ms on a
  2-core AMD EPYC) and at 320x320 with the detailed meshes costs wall time in a single process
  (62 against 40 ms a step, the same CPU time); ``LP_NUM_THREADS=N`` trades fork safety for it.
"""

from __future__ import annotations

import os

DEFAULTS = {"MUJOCO_GL": "egl", "LP_NUM_THREADS": "0"}

for _name, _value in DEFAULTS.items():
    os.environ.setdefault(_name, _value)
