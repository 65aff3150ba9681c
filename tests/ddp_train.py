"""Launched by the DDP tests under torchrun (and called by them in one process).

torchrun --standalone --nproc-per-node 2 tests/ddp_train.py generator|policy|policy-gradients DATA OUT

``generator`` and ``policy`` train the tiny test configs; ``policy-gradients`` writes the
gradients of one policy-stage loss on a fixed batch, each process on its share of it.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

GRADIENT_BATCH = 4


def torchrun(*args: str) -> None:
    """Runs this script with ``args`` in two gloo processes under torch's launcher; fails on an error."""
    import subprocess

    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "torch.distributed.run",
            "--standalone",
            "--nproc-per-node",
            "2",
            __file__,
            *args,
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-3000:]


def policy_gradients(data: Path, out: Path) -> None:
    """One backward pass of the policy stage on a fixed batch; rank 0 saves every gradient."""
    import numpy as np
    import torch
    from test_policy import TINY

    from d2a_bench import distributed
    from d2a_bench.config import DepthConfig
    from d2a_bench.policy.data import load_episodes, sample_clips
    from d2a_bench.policy.modeling_policy import MultimodalPolicy
    from d2a_bench.policy.training import policy_loss

    workers = distributed.start("cpu")
    try:
        torch.manual_seed(0)
        model = MultimodalPolicy(TINY)
        model.init_encoder()
        episodes = load_episodes(data, DepthConfig(TINY.depth_near_m, TINY.depth_far_m))
        batch = sample_clips(episodes, GRADIENT_BATCH, 4, np.random.default_rng(0))
        mine = workers.share(GRADIENT_BATCH)
        net = workers.wrap(model)  # kept alive: DDP averages in backward hooks it owns
        loss = policy_loss(net, model, tuple(x[mine] for x in batch), 1.0)
        loss.backward()
        if workers.is_main:
            torch.save({n: p.grad for n, p in model.named_parameters() if p.grad is not None}, out)
        # As the trainers do: nobody leaves the group while another rank still works in it
        # (a rank destroying it early aborted the other ~1 run in 15 before).
        workers.barrier()
    finally:
        distributed.stop(workers)


if __name__ == "__main__":
    what, data, out = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3])
    if what == "generator":
        from test_generator import DDP_TRAIN, small_config

        from d2a_bench.generator.factory import train_generator

        train_generator(data, out, small_config(), DDP_TRAIN, progress=False, device="cpu")
    elif what == "policy":
        from test_policy import QUICK, TINY

        from d2a_bench.policy.training import train_policy

        train_policy(data, out, "rgbd", None, QUICK, TINY, progress=False, device="cpu")
    else:
        policy_gradients(data, out)
