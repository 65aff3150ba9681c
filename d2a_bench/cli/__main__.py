"""``python -m d2a_bench.cli ...`` is ``d2a-bench ...``."""

import sys

from d2a_bench.cli import main

sys.exit(main())
