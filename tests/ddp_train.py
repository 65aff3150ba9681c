"""Launched by ``test_generator.py`` under torchrun: trains the small generator config data-parallel.

torchrun --standalone --nproc-per-node 2 tests/ddp_train.py DATA OUT
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from test_generator import DDP_TRAIN, small_config

from d2a_bench.generator.training import train_generator

if __name__ == "__main__":
    train_generator(
        Path(sys.argv[1]), Path(sys.argv[2]), small_config(), DDP_TRAIN, progress=False, device="cpu"
    )
