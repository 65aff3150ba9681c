"""``python -m d2a_bench ...`` is ``d2a-bench ...`` (what ``torchrun -m d2a_bench`` launches)."""

import sys

from d2a_bench.cli import main

sys.exit(main())
