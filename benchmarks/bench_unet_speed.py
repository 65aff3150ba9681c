"""What bfloat16 autocast and channels_last buy the tiny generator's U-Net on this CPU.

For each combination: process CPU time and wall time of one training step (a batch of
the default windows, forward + backward + AdamW) and of one sampling pass over a whole
video (forward only), with the default config and random inputs. Compare runs by CPU
time; other work on the machine distorts wall time more. The table's heading names the
CPU's capability and whether it computes bfloat16 natively (AMX or AVX-512 BF16), and
what ``dtype=auto`` picks on it (``d2a_bench.precision``): without native bfloat16 the
bfloat16 rows are PyTorch's emulation, several times slower than float32.

    python benchmarks/bench_unet_speed.py [--threads 2] [--repeats 5] [--dtypes float32,bfloat16]
"""

from __future__ import annotations

import argparse
import time
from typing import Any


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--dtypes", default="float32,bfloat16", help="comma-separated dtypes to time")
    args = parser.parse_args()

    import torch

    from d2a_bench.generator.configuration_generator import GeneratorConfig, GeneratorTrainConfig
    from d2a_bench.generator.unet.modeling_unet import Draw2ActUNet
    from d2a_bench.precision import native_bfloat16, resolve_precision

    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    cfg, train = GeneratorConfig(), GeneratorTrainConfig()
    c, size, obj = cfg.autoencoder.latent_channels, cfg.autoencoder.latent_size, cfg.object_dim

    def inputs(batch: int, frames: int) -> dict[str, torch.Tensor]:
        return {
            "noisy": torch.randn(batch, 2, c, frames, size, size),
            "t": torch.randint(0, cfg.train_timesteps, (batch,)),
            "reference": torch.randn(batch, c, size, size),
            "text": torch.randn(batch, 64, cfg.text_dim),
            "text_valid": torch.ones(batch, 64, dtype=torch.bool),
            "objects": torch.randn(batch, obj, frames, size, size),
            "base": torch.randn(batch, 2, c, size, size),
        }

    model = Draw2ActUNet(cfg, cfg.text_dim)
    params = sum(p.numel() for p in model.parameters())
    opt = torch.optim.AdamW(model.parameters(), lr=1e-4)
    step_in = inputs(train.batch, cfg.train_window)
    sample_in = inputs(1, cfg.frames - 1)

    def timed(fn: object) -> tuple[float, float]:
        cpu, wall = [], []
        for k in range(args.repeats + 1):
            c0, w0 = time.process_time(), time.perf_counter()
            fn()  # type: ignore[operator]
            if k:  # the first call warms up
                cpu.append(time.process_time() - c0)
                wall.append(time.perf_counter() - w0)
        return sum(cpu) / len(cpu), sum(wall) / len(wall)

    rows = []
    for dtype in args.dtypes.split(","):
        precision = resolve_precision(dtype, "cpu")
        for channels_last in (False, True):
            fmt = torch.channels_last if channels_last else torch.contiguous_format
            model.to(memory_format=fmt)  # type: ignore[call-overload]

            def step(precision: Any = precision) -> None:
                with precision.autocast():
                    out = model(**step_in)
                loss = out.float().pow(2).mean()
                opt.zero_grad()
                loss.backward()
                opt.step()

            def sample(precision: Any = precision) -> None:
                with torch.no_grad(), precision.autocast():
                    model(**sample_in)

            rows.append((dtype, channels_last, *timed(step), *timed(sample)))
    auto = resolve_precision("auto", "cpu")
    print(
        f"\nU-Net {params / 1e6:.2f} M parameters, {args.threads} threads, torch {torch.__version__}, "
        f"CPU capability {torch.backends.cpu.get_cpu_capability()}, native bfloat16: "
        f"{native_bfloat16('cpu')} (dtype=auto picks {auto.dtype}); training step: {train.batch} "
        f"windows of {cfg.train_window} frames; sampling pass: {cfg.frames - 1} frames\n"
    )
    print("| dtype | channels_last | step CPU [s] | step wall [s] | pass CPU [s] | pass wall [s] |")
    print("|---|---|---|---|---|---|")
    for dtype, cl, s_cpu, s_wall, p_cpu, p_wall in rows:
        print(f"| {dtype} | {cl} | {s_cpu:.2f} | {s_wall:.2f} | {p_cpu:.2f} | {p_wall:.2f} |")


if __name__ == "__main__":
    main()
