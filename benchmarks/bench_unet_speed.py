"""What bfloat16 autocast and channels_last buy the tiny generator's U-Net on this CPU.

For each combination: process CPU time and wall time of one training step (a batch of
the default windows, forward + backward + AdamW), of one sampling pass over a whole
video (forward only) and of the frame autoencoder's decode of a whole video (its RGB and
depth frames: after a 1- or 2-pass sampler, the other half of a case's generation), with the
default config and random inputs. ``--profile K`` adds, for the first dtype (contiguous
format), the K operators with the most CPU time of their own in each of the three
(``torch.profiler``), to say where the time goes. Compare runs by CPU
time; other work on the machine distorts wall time more. The table's heading names the
CPU's capability and whether it computes bfloat16 natively (AMX or AVX-512 BF16), and
what ``dtype=auto`` picks on it (``d2a_bench.precision``): without native bfloat16 the
bfloat16 rows are PyTorch's emulation, several times slower than float32.

    python benchmarks/bench_unet_speed.py [--threads 2] [--repeats 5] [--dtypes float32,bfloat16] \
        [--profile 12] [--widths 32,64,128 --blocks 1 --decoder subpixel]

The object features are zero but on 0.4 % of the positions, as a case's (the fusion computes
only where they are not). Freed memory is kept for reuse as in d2a-bench's own processes
(``d2a_bench.allocator``); ``D2A_MALLOC=default`` times glibc's default instead.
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
    parser.add_argument("--profile", type=int, default=0, help="show the top K operators of each (0: none)")
    parser.add_argument(
        "--widths", help="the U-Net's channels a level, comma-separated (default the config's)"
    )
    parser.add_argument("--blocks", type=int, help="residual blocks a level (default the config's)")
    parser.add_argument(
        "--decoder", help="the frame autoencoder's decoder: upsample or subpixel (default the config's)"
    )
    args = parser.parse_args()

    import torch

    from d2a_bench.allocator import keep_freed_memory
    from d2a_bench.autoencoder.modeling_autoencoder import FrameAutoencoder
    from d2a_bench.generator.configuration_generator import GeneratorTrainConfig, training_preset
    from d2a_bench.generator.unet.modeling_unet import Draw2ActUNet
    from d2a_bench.precision import native_bfloat16, resolve_precision

    kept = keep_freed_memory()  # as the command line and its workers run (D2A_MALLOC=default: not)
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    widths = tuple(int(w) for w in args.widths.split(",")) if args.widths else None
    cfg, train = (
        training_preset("tiny", widths=widths, blocks=args.blocks, decoder=args.decoder).config,
        GeneratorTrainConfig(),
    )
    c, size, obj = cfg.autoencoder.latent_channels, cfg.autoencoder.latent_size, cfg.object_dim

    def inputs(batch: int, frames: int) -> dict[str, torch.Tensor]:
        return {
            "noisy": torch.randn(batch, 2, c, frames, size, size),
            "t": torch.randint(0, cfg.train_timesteps, (batch,)),
            "reference": torch.randn(batch, c, size, size),
            "text": torch.randn(batch, 64, cfg.text_dim),
            "text_valid": torch.ones(batch, 64, dtype=torch.bool),
            # As a case's: zero but on the object's few cells (0.4 % of a frame; the fusion skips zeros).
            "objects": torch.randn(batch, obj, frames, size, size)
            * (torch.rand(batch, 1, frames, size, size) < 0.004),
            "base": torch.randn(batch, 2, c, size, size),
        }

    model = Draw2ActUNet(cfg, cfg.text_dim)
    params = sum(p.numel() for p in model.parameters())
    opt = torch.optim.AdamW(model.parameters(), lr=1e-4)
    step_in = inputs(train.batch, cfg.train_window)
    sample_in = inputs(1, cfg.frames - 1)
    autoencoder = FrameAutoencoder(cfg.autoencoder).eval()
    latents = torch.randn(2 * (cfg.frames - 1), c, size, size)  # a video's RGB and depth frames

    def timed(fn: object) -> tuple[float, float]:
        cpu, wall = [], []
        for k in range(args.repeats + 1):
            c0, w0 = time.process_time(), time.perf_counter()
            fn()  # type: ignore[operator]
            if k:  # the first call warms up
                cpu.append(time.process_time() - c0)
                wall.append(time.perf_counter() - w0)
        return sum(cpu) / len(cpu), sum(wall) / len(wall)

    def runs(precision: Any) -> dict[str, Any]:
        def step() -> None:
            with precision.autocast():
                out = model(**step_in)
            loss = out.float().pow(2).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()

        def sample() -> None:
            with torch.no_grad(), precision.autocast():
                model(**sample_in)

        def decode() -> None:
            with torch.no_grad(), precision.autocast():
                autoencoder.decode(latents)

        return {"training step": step, "sampling pass": sample, "decode": decode}

    rows = []
    for dtype in args.dtypes.split(","):
        precision = resolve_precision(dtype, "cpu")
        for channels_last in (False, True):
            fmt = torch.channels_last if channels_last else torch.contiguous_format
            model.to(memory_format=fmt)  # type: ignore[call-overload]
            autoencoder.to(memory_format=fmt)  # type: ignore[call-overload]
            rows.append((dtype, channels_last, *(t for fn in runs(precision).values() for t in timed(fn))))
    profiles = []
    if args.profile:
        from torch.profiler import ProfilerActivity, profile

        dtype = args.dtypes.split(",")[0]
        model.to(memory_format=torch.contiguous_format)  # type: ignore[call-overload]
        autoencoder.to(memory_format=torch.contiguous_format)  # type: ignore[call-overload]
        for name, fn in runs(resolve_precision(dtype, "cpu")).items():
            fn()  # warm-up
            with profile(activities=[ProfilerActivity.CPU]) as prof:
                fn()
            table = prof.key_averages().table(sort_by="self_cpu_time_total", row_limit=args.profile)
            profiles.append(f"### {name} ({dtype}, contiguous)\n\n```\n{table}\n```")
    auto = resolve_precision("auto", "cpu")
    print(
        f"\nU-Net {params / 1e6:.2f} M parameters (widths {cfg.unet.widths}, {cfg.unet.blocks} a level), "
        f"{cfg.autoencoder.decoder} decoder, {args.threads} threads, torch {torch.__version__}, "
        f"CPU capability {torch.backends.cpu.get_cpu_capability()}, native bfloat16: "
        f"{native_bfloat16('cpu')} (dtype=auto picks {auto.dtype}); training step: {train.batch} "
        f"windows of {cfg.train_window} frames; sampling pass: {cfg.frames - 1} frames; freed memory "
        f"{'kept for reuse' if kept else 'returned to the kernel (glibc default)'} (d2a_bench.allocator)\n"
    )
    print(
        "| dtype | channels_last | step CPU [s] | step wall [s] | pass CPU [s] | pass wall [s] "
        "| decode CPU [s] | decode wall [s] |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for dtype, cl, *times in rows:
        print(f"| {dtype} | {cl} | " + " | ".join(f"{t:.2f}" for t in times) + " |")
    for text in profiles:
        print("\n" + text)


if __name__ == "__main__":
    main()
