"""``train-generator``: the autoencoder stage, then the denoiser, with resumable checkpoints.

Objective. The paper trains epsilon prediction with ``||eps - eps_hat||^2``.
Here the network predicts the clean latents x0 instead: with 4x4x4 latent
cells per token (1024 values from a 192-wide token) the last layer cannot
carry per-value noise, but it can carry a clean video. Written in x0,
``||eps - eps_hat||^2 = SNR(t) ||x0 - x0_hat||^2``; that weight gives the
high-noise steps, where a 10-step sampler decides the motion, almost none,
so the loss is ``min(SNR(t) + 1, gamma) ||x0 - x0_hat||^2`` (the v-objective's
weight, truncated as in Min-SNR weighting, Hang et al. 2023).

The latents of every training video are computed once per run with the
trained autoencoder and normalised per modality and channel.

Under ``torchrun`` the denoiser trains data-parallel (``d2a_bench.distributed``):
rank 0 trains the autoencoder stage while the others wait, then every process
takes its equal slice of each global batch and DDP averages the gradients.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm import tqdm

from d2a_bench import distributed
from d2a_bench.autoencoder.modeling_autoencoder import FrameAutoencoder
from d2a_bench.autoencoder.training_autoencoder import AutoencoderSchedule, train_autoencoder
from d2a_bench.checkpoint_io import save_checkpoint
from d2a_bench.conditioning.object_features import ObjectTrack
from d2a_bench.errors import InvalidArgumentError
from d2a_bench.generator.checkpoint import (
    GENERATOR_SCHEMA,
    load_autoencoder,
    read_resumable,
    restart_from_release,
)
from d2a_bench.generator.conditioning import case_conditions
from d2a_bench.generator.configuration_generator import GeneratorConfig, GeneratorTrainConfig
from d2a_bench.generator.data import VideoSet, dilate, frame_batch, load_videos
from d2a_bench.generator.unet.pipeline_unet import (
    Draw2ActPipeline,
    build_denoiser,
    initial_noise,
    noise_schedule,
    sampler,
)
from d2a_bench.generator.validation import validator
from d2a_bench.precision import record_sitting
from d2a_bench.training_loop import WeightAverage, cosine_lr, optimizer_step, run_steps


@dataclass(frozen=True, eq=False)
class LatentSet:
    """The training set in the denoiser's terms, in memory."""

    videos: torch.Tensor
    """(E, M, C, T, h, w) normalised latents of frames 1 .. N-1 (M = RGB[, depth])."""
    cond: dict[str, torch.Tensor | None]
    """Reference latents, prompt features and control maps (``Draw2ActPipeline.condition_tensors``);
    ``objects`` is None here: :func:`training_batch` renders it from :attr:`tracks`."""
    objects: torch.Tensor
    """(E, T, h, w) bool: latent cells the manipulated object covers in frames 1 .. N-1."""
    grasp: torch.Tensor
    """(E,) the frame the gripper closes at (``VideoSet.grasp``)."""
    tracks: list[ObjectTrack] | None = None
    """Per episode its object features along the trajectory, kept sparse (None for variants
    without them). Dense, ``full``'s are 64 channels x 48 frames x 32 x 32 cells an episode,
    12.6 GB in float16 for 2000 episodes; sparse, a few megabytes."""


def object_cells(mask: np.ndarray, latent_size: int) -> torch.Tensor:
    """(E, N, H, W) object masks -> (E, N, h, w) bool, a latent cell set where any of its pixels
    (dilated by 2, as the autoencoder's loss weighs them) belongs to the object."""
    out = []
    for start in range(0, len(mask), 32):  # in chunks: a float copy of every mask is gigabytes
        m = torch.from_numpy(dilate(mask[start : start + 32], 2)).float()
        e, n, h, w = m.shape
        cells = torch.nn.functional.adaptive_max_pool2d(m.reshape(e * n, 1, h, w), latent_size)
        out.append(cells.reshape(e, n, latent_size, latent_size) > 0)
    return torch.cat(out)


@torch.no_grad()
def encode_videos(data: VideoSet, ae: FrameAutoencoder, modalities: int, progress: bool) -> torch.Tensor:
    """Raw (unnormalised) latents (E, M, C, T, h, w) of frames 1 .. N-1, written into one tensor
    allocated once (a list stacked afterwards holds them twice: 4.7 GB more for 2000 episodes)."""
    out: torch.Tensor | None = None
    device = next(ae.parameters()).device
    for e in tqdm(range(len(data)), desc="encode videos", disable=not progress):
        rgb = torch.from_numpy(data.rgb[e, 1:]).permute(0, 3, 1, 2).float() / 255.0
        zs = [ae.encode(rgb.to(device)).cpu()]
        if modalities > 1:
            dep = torch.from_numpy(data.depth[e, 1:].astype(np.float32))[:, None].expand(-1, 3, -1, -1)
            zs.append(ae.encode(dep.to(device)).cpu())
        z = torch.stack([z.transpose(0, 1) for z in zs])
        if out is None:
            out = torch.empty((len(data), *z.shape), dtype=z.dtype)
        out[e] = z
    assert out is not None  # a VideoSet holds at least one episode
    return out


def latent_set(data: VideoSet, pipe: Draw2ActPipeline, progress: bool, set_stats: bool) -> LatentSet:
    model = pipe.model
    raw = encode_videos(data, pipe.autoencoder, model.modalities, progress)
    if set_stats:
        dims = (0, 2, 3, 4)  # over episodes, frames and pixels, per channel
        for k in range(model.modalities):
            model.latent_mean[k] = raw[:, k].mean(dims)
            model.latent_std[k] = raw[:, k].std(dims) + 1e-4
        if model.modalities == 1:
            model.latent_mean[1], model.latent_std[1] = model.latent_mean[0], model.latent_std[0]
    m = model.modalities
    mean = model.latent_mean[:m].cpu()[None, :, :, None, None, None]
    std = model.latent_std[:m].cpu()[None, :, :, None, None, None]
    # In chunks, the control maps in float16, each chunk written into tensors allocated once
    # (concatenating the chunks would hold them twice); the object features stay sparse.
    n = len(data.cases)
    cond: dict[str, torch.Tensor | None] = {}
    tracks: list[ObjectTrack] | None = [] if pipe.config.spec.object_features else None
    for start in range(0, n, 32):
        conditions = [case_conditions(c, pipe.config, pipe.objects) for c in data.cases[start : start + 32]]
        if tracks is not None:
            tracks.extend(c.object_track for c in conditions)  # type: ignore[misc]
        chunk = pipe.condition_tensors(conditions, dense_objects=False)
        for key, value in chunk.items():
            if value is not None and key in ("objects", "control"):
                value = value.half()
            if start == 0:
                cond[key] = None if value is None else torch.empty((n, *value.shape[1:]), dtype=value.dtype)
            if value is not None:
                cond[key][start : start + len(value)] = value  # type: ignore[index]
    objects = object_cells(data.mask[:, 1:], pipe.config.autoencoder.latent_size)
    return LatentSet(raw.sub_(mean).div_(std), cond, objects, torch.from_numpy(data.grasp), tracks)


@dataclass(frozen=True, eq=False)
class TrainingBatch:
    """One step's samples: clean latents of a window of frames, and their conditions."""

    x0: torch.Tensor
    """(B, M, C, T, h, w) normalised clean latents of frames ``frames``."""
    frames: torch.Tensor
    """(B, T) the frames' indices in 1 .. N-1."""
    cond: dict[str, torch.Tensor | None]
    objects: torch.Tensor
    """(B, T, h, w) bool: where the object is in each frame (``LatentSet.objects``)."""
    grasp: torch.Tensor
    """(B,) the frame each video's gripper closes at (``LatentSet.grasp``)."""

    def near_grasp(self, before: int, after: int) -> torch.Tensor:
        """(B, T) bool: the frames from ``before`` frames before the grasp to ``after`` after."""
        since = self.frames - self.grasp[:, None]
        return (since >= -before) & (since <= after)


def training_batch(lat: LatentSet, cfg: GeneratorConfig, batch: int, gen: torch.Generator) -> TrainingBatch:
    """``batch`` random videos, each cut to a random window of ``cfg.train_window`` consecutive
    frames, their object features (one time step a generated frame) with them."""
    idx = torch.randint(0, lat.videos.shape[0], (batch,), generator=gen)
    n, window = lat.videos.shape[3], cfg.train_window
    starts = torch.randint(0, n - window + 1, (batch,), generator=gen)
    offsets = starts[:, None] + torch.arange(window)[None]  # (B, T) positions in 0 .. n-1
    videos = lat.videos[idx]
    x0 = torch.stack([videos[k][:, :, offsets[k]] for k in range(batch)])
    cond = {k: None if v is None else v[idx] for k, v in lat.cond.items()}
    control = cond["control"]  # (B, channels, N - 1, h, w): one step a frame
    if control is not None:
        cond["control"] = torch.stack([control[k][:, offsets[k]] for k in range(batch)]).float()
    if lat.tracks is not None:
        # Through float16, as the dense features were stored before they were kept sparse: the
        # same floats, so a run resumed across that change trains on the same inputs.
        windows = [lat.tracks[i].dense(offsets[k].numpy()) for k, i in enumerate(idx.tolist())]
        cond["objects"] = torch.from_numpy(np.stack(windows)).half().float()
    where = torch.stack([lat.objects[i][offsets[k]] for k, i in enumerate(idx.tolist())])
    return TrainingBatch(x0, offsets + 1, cond, where, lat.grasp[idx])


def _train_autoencoder(
    data: VideoSet, cfg: GeneratorConfig, train: GeneratorTrainConfig, out: Path, progress: bool
) -> tuple[FrameAutoencoder, dict[str, Any]]:
    """Stage 1: the frame autoencoder on the training videos' frames, the object's pixels weighted."""

    def frames(step: int) -> Any:
        rng = np.random.default_rng(train.seed + 7919 * step)
        return lambda: frame_batch(data, train.ae_batch // 2, rng)

    schedule = AutoencoderSchedule(
        steps=train.ae_steps,
        lr=train.ae_lr,
        warmup_steps=50,
        checkpoint_every=train.checkpoint_every,
        object_weight=train.object_weight,
    )
    return train_autoencoder(
        frames,
        cfg.autoencoder,
        schedule,
        out,
        seed=train.seed,
        train_seeds=list(data.seeds),
        progress=progress,
    )


def timestep_sampler(train: GeneratorTrainConfig, config: GeneratorConfig) -> Any:
    """Draws timesteps in ``0 .. config.train_timesteps - 1`` with density proportional to
    ``t ** train.timestep_bias`` (0: uniform), or, with ``train.sampler_timesteps``, uniformly
    among the ones the generator's own sampler visits (``config.sample_steps`` passes of
    DPM-Solver++: 999 and 500 for 2)."""
    timesteps = config.train_timesteps
    if train.sampler_timesteps:
        scheduler = sampler(config)
        scheduler.set_timesteps(config.sample_steps)
        visited = scheduler.timesteps.long().clone()

        def draw_visited(n: int, gen: torch.Generator) -> torch.Tensor:
            return visited[torch.randint(0, len(visited), (n,), generator=gen)]

        return draw_visited

    def draw(n: int, gen: torch.Generator) -> torch.Tensor:
        u = torch.rand(n, generator=gen)
        t = (u ** (1.0 / (1.0 + train.timestep_bias)) * timesteps).long()
        return t.clamp(0, timesteps - 1)

    return draw


def train_unet(
    data_dir: Path,
    out: Path,
    config: GeneratorConfig | None = None,
    train: GeneratorTrainConfig | None = None,
    val_dir: Path | None = None,
    autoencoder_from: Path | None = None,
    progress: bool = True,
    device: str = "auto",
    restart_from: Path | None = None,
) -> dict[str, Any]:
    """The tiny config's ``train-generator`` (``generator.factory.train_generator`` documents the
    arguments): stage 1, the frame autoencoder, writes ``<out stem>.autoencoder.pt`` beside ``out``
    (skipped with ``autoencoder_from``); stage 2 trains the denoiser in its latents."""
    workers = distributed.start(device)
    try:
        return _train(
            data_dir, out, config, train, val_dir, autoencoder_from, progress, workers, restart_from
        )
    finally:
        distributed.stop(workers)


def _train(
    data_dir: Path,
    out: Path,
    config: GeneratorConfig | None,
    train: GeneratorTrainConfig | None,
    val_dir: Path | None,
    autoencoder_from: Path | None,
    progress: bool,
    workers: distributed.Workers,
    restart_from: Path | None = None,
) -> dict[str, Any]:
    from diffusers import DDPMScheduler

    cfg = config or GeneratorConfig()
    train = train or GeneratorTrainConfig()
    torch.set_num_threads(train.threads)
    torch.manual_seed(train.seed)
    mine = workers.share(train.batch)  # an uneven split fails before any work
    progress = progress and workers.is_main
    resumed = read_resumable(out, cfg)  # before the data: a wrong --out fails fast
    if resumed is None and restart_from is not None:  # an unfinished --out is resumed, never replaced
        resumed = restart_from_release(Path(restart_from), cfg)
        if bool(train.ema_decay) != bool(resumed["train_config"].get("ema_decay")):
            raise InvalidArgumentError(f"{restart_from} was trained with another ema_decay; keep it so")
        before = GeneratorTrainConfig().to_dict() | resumed["train_config"]  # fields added since: defaults
        changed = {k: [before[k], v] for k, v in train.to_dict().items() if before.get(k) != v}
        resumed["state"]["restarts"][-1]["changed"] = changed  # a fine-tuning stage says what it changed
    data = load_videos(Path(data_dir), cfg, limit=train.max_episodes or None)
    val = load_videos(Path(val_dir), cfg, limit=train.val_cases) if val_dir else None
    if val is not None and set(val.seeds) & set(data.seeds):
        raise InvalidArgumentError("the validation dataset shares seeds with the training dataset")

    if resumed is not None:
        ae = FrameAutoencoder(cfg.autoencoder)
        ae.load_state_dict(resumed["autoencoder"])
        ae_state = resumed["state"].get("autoencoder", {})
    elif autoencoder_from is not None:
        ae, ae_state = load_autoencoder(Path(autoencoder_from), cfg.autoencoder)
        ae_state = {**ae_state, "from": str(autoencoder_from)}
    else:
        ae_path = out.with_name(out.stem + ".autoencoder.pt")
        if workers.is_main:
            ae, ae_state = _train_autoencoder(data, cfg, train, ae_path, progress)
        workers.barrier()  # the other processes wait for rank 0's autoencoder
        if not workers.is_main:
            ae, ae_state = load_autoencoder(ae_path, cfg.autoencoder)
    ae.requires_grad_(False).to(workers.device)
    ae_state = {k: v for k, v in ae_state.items() if k != "log"} | {"log": ae_state.get("log", [])[-1:]}

    text = Draw2ActPipeline.text_encoder(cfg)
    model = build_denoiser(cfg, text.dim).to(workers.device)
    model = model.to(memory_format=torch.channels_last)  # type: ignore[call-overload]
    pipe = Draw2ActPipeline(cfg, ae, model, text, train.dtype)
    precision = pipe.precision  # what this sitting trains and validates in
    opt = torch.optim.AdamW(model.parameters(), lr=train.lr, weight_decay=train.weight_decay)
    state: dict[str, Any] = {
        "step": 0,
        "log": [],
        "wall_s": 0.0,
        "cpu_s": 0.0,
        "complete": False,
        "autoencoder": ae_state,
    }
    if resumed is not None:
        model.load_state_dict(resumed["model"])
        if "optimizer" in resumed:  # not after a restart from a release
            opt.load_state_dict(resumed["optimizer"])
        state = resumed["state"]
    # After a restart from a release the average starts from its weights (the model's, now).
    average = WeightAverage(model, train.ema_decay) if train.ema_decay else None
    if resumed is not None and "optimizer" in resumed and (average is None) != ("ema" not in resumed):
        kept = "with" if "ema" in resumed else "without"
        raise InvalidArgumentError(f"{out} was trained {kept} a weight average (ema_decay); keep it so")
    if average is not None and resumed is not None and "ema" in resumed:
        average.load_state_dict(resumed["ema"])
    earlier_bf16 = bool(resumed and resumed["generator_config"].get("bf16"))
    cfg = replace(cfg, bf16=record_sitting(state, precision, earlier_bf16))  # a record, not an order
    pipe.config = cfg
    lat = latent_set(data, pipe, progress, set_stats=resumed is None)
    train_seeds = list(data.seeds)
    del data  # the latents are what training reads: the decoded videos (11 GB for 2000) can go
    model.train()
    net = workers.wrap(model)
    schedule: Any = DDPMScheduler(**noise_schedule(cfg))  # diffusers' config metaclass hides its attributes
    alphas = schedule.alphas_cumprod
    snr = alphas / (1 - alphas)
    weight = torch.clamp(snr + 1, max=train.min_snr_gamma).to(workers.device)
    draw_t = timestep_sampler(train, cfg)

    def checkpoint() -> None:
        if not workers.is_main:
            return
        save_checkpoint(
            out,
            {
                "schema": GENERATOR_SCHEMA,
                "generator_config": cfg.to_dict(),
                "train_config": train.to_dict(),
                "autoencoder": ae.state_dict(),
                "model": model.state_dict(),
                "optimizer": opt.state_dict(),
                **({"ema": average.state_dict()} if average is not None else {}),
                "state": state,
                "train_seeds": train_seeds,
                "val_seeds": list(val.seeds) if val else [],
            },
        )

    gen = torch.Generator().manual_seed(train.seed + 104729 * state["step"])

    def step() -> float:
        # Every process draws the whole global batch, so the generator stays in step, and keeps its slice.
        drawn = training_batch(lat, cfg, train.batch, gen)
        noise = initial_noise(tuple(drawn.x0.shape), cfg.noise_sharing, gen)
        t = draw_t(train.batch, gen)
        x0, frames = drawn.x0[mine].to(workers.device), drawn.frames[mine].to(workers.device)
        noise, t = noise[mine].to(workers.device), t[mine].to(workers.device)
        c = {k: None if v is None else v[mine].to(workers.device) for k, v in drawn.cond.items()}
        xt = schedule.add_noise(x0, noise, t)
        with precision.autocast():
            inputs = (
                c["reference"],
                c["text"],
                c["text_valid"],
                c["objects"],
                c["base"],
                frames,
                c["control"],
            )
            pred = net(xt, t, *inputs)
        assert c["base"] is not None
        # What moves weighs more: most of a frame is the static scene of the first frame.
        moving = (x0 - c["base"][:, :, :, None]).abs().amax((1, 2), keepdim=True) > train.change_threshold
        element = 1.0 + (train.change_weight - 1.0) * moving.float()
        if train.object_loss_weight:  # the object's cells, a small share of what moves
            on_object = drawn.objects[mine].to(workers.device)[:, None, None]
            element = element + train.object_loss_weight * on_object.float()
        if train.grasp_loss_weight:  # every cell of the frames around the grasp, x(1 + weight)
            near = drawn.near_grasp(train.grasp_frames_before, train.grasp_frames_after)[mine]
            element = (
                element
                * (1.0 + train.grasp_loss_weight * near.to(workers.device).float())[
                    :, None, None, :, None, None
                ]
            )
        per_sample = (element * (pred.float() - x0).pow(2)).flatten(1).mean(1)
        loss = (weight[t] * per_sample).mean()
        lr = cosine_lr(state["step"], train.steps, train.lr, train.warmup_steps)
        optimizer_step(opt, loss, lr, clip=model.parameters())
        if average is not None:
            average.update(model, state["step"])
        return workers.mean(loss.detach())

    validate = validator(pipe, model, val, out.with_name(out.stem + ".samples")) if val is not None else None
    if validate is not None and average is not None:
        plain = validate

        def validate(n: int) -> dict[str, float]:  # the average is what ships: validate it
            assert average is not None
            with average.applied(model):
                return plain(n)

    run_steps(
        state,
        train.steps,
        step,
        checkpoint,
        desc=f"generator {cfg.variant}",
        checkpoint_every=train.checkpoint_every,
        progress=progress,
        validate=validate if workers.is_main else None,
        val_every=train.val_every,
    )
    if workers.is_main:
        out.with_suffix(".log.json").write_text(json.dumps(state["log"], indent=1))
    workers.barrier()  # nobody leaves the group while rank 0 still validates or writes
    return state
