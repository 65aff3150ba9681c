"""``d2a-bench evaluate``: every case of a run through method -> policy -> replay -> metrics.

Cases are cut into shards (seed blocks) that an executor runs: local spawned
processes by default (each with its own env, method and policies), or Ray
tasks. Each finished shard writes its records to ``DIR/shards/cases-A-B.jsonl``
in one atomic rename, so a killed worker or run loses at most the shards it
held and a re-run does only those. Generated videos are cached under
``DIR/videos/`` by a hash of (method, method config, case), so a re-run with
another policy or replay setting does not regenerate them (``--force`` does).

On Ray with ``--generation-gpus``, a cacheable method's generation is a task
of its own (stage ``generate``, holding GPUs) and scoring another (stage
``score``, on CPUs), which reads the videos back from the cache; otherwise both
run in the same task. Either way every video is scored as read back from the
cache, so the records are the same.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from d2a_bench.checks import check_count
from d2a_bench.errors import D2AError, InvalidArgumentError
from d2a_bench.evaluation.case_eval import VIDEO_CACHE, Generation, obtain_video, read_generated, score_case
from d2a_bench.evaluation.report import SCHEMA, summarise, write_outputs
from d2a_bench.executors import ExecutorLike, Job, Shard, Stage, owned, plan_shards, worker_state
from d2a_bench.methods.base import Video
from d2a_bench.methods.registry import make_method
from d2a_bench.outdir import claim, remove_stale_temporaries, write_text_atomically
from d2a_bench.replay import ReplayConfig
from d2a_bench.versions import versions

IDENTITY_FILE = "evaluation.json"
SHARDS_DIR = "shards"
LEGACY_CASES_FILE = "cases.jsonl"
"""Where runs of d2a-bench 0.1 before executors kept their records (read on resume)."""
SIDE_BY_SIDE_CASES = 4
"""How many of the first cases get a side-by-side picture."""
TORCH_THREADS = 1
"""Torch threads of every evaluation worker, on every executor (results depend on it in the last bits)."""

DEFAULT_REPLAY = ReplayConfig(smoothing_frames=3)
"""The evaluator's replay: a 3-frame moving average over the predicted joints."""


def _load_policies(choice: str | None, outputs_depth: bool) -> dict[str, Any]:
    from d2a_bench.policy.inference import load_policy

    if choice is not None:
        return {choice: load_policy(choice)}
    return (
        {"rgbd": load_policy("rgbd"), "rgb": load_policy("rgb")}
        if outputs_depth
        else {"rgb": load_policy("rgb")}
    )


def _case(index: int) -> tuple[int, Any, Any, float]:
    """(seed, episode, case, set-up seconds) of case ``index``, from this worker's env."""
    from d2a_bench.conditioning.case import case_from_episode
    from d2a_bench.rollout import record_episode

    state = worker_state()
    seed = state["args"]["base_seed"] + index
    start = time.perf_counter()
    episode = record_episode(state["env"], seed, state["expert"])
    case, _ = case_from_episode(episode, f"case_{index:04d}")
    return seed, episode, case, time.perf_counter() - start


def _method() -> Any:
    state = worker_state()
    if "method" not in state:
        args = state["args"]
        state["method"] = make_method(args["method"], **args["method_options"])
    return state["method"]


def _generate_stage(shard: Shard, previous: None = None) -> dict[int, Generation]:
    """The shard's videos into the cache (a task of its own on Ray, where it may hold GPUs)."""
    args = worker_state()["args"]
    method, cache = _method(), Path(args["root"]) / VIDEO_CACHE
    made = {}
    for index in shard.indices:
        seed, episode, case, _ = _case(index)
        _, made[index] = obtain_video(
            method, case, seed, Video(episode.rgb, episode.depth_m), cache, args["force"]
        )
    return made


def _score_stage(shard: Shard, generated: dict[int, Generation] | None = None) -> list[dict[str, Any]]:
    """Scores the shard's cases and writes their records in one atomic file (idempotent).

    ``generated`` is the ``generate`` stage's result when generation ran as a
    task of its own; without it the method generates here.
    """
    state = worker_state()
    args = state["args"]
    if "policies" not in state:
        from d2a_bench.metrics.consistency import consistency_backends

        state["policies"] = _load_policies(args["policy"], args["outputs_depth"])
        state["consistency"] = consistency_backends()
    root = Path(args["root"])
    records = [_score_one(index, root, (generated or {}).get(index)) for index in shard.indices]
    (root / SHARDS_DIR).mkdir(exist_ok=True)
    write_text_atomically(
        root / SHARDS_DIR / f"cases-{shard.label}.jsonl", "".join(json.dumps(r) + "\n" for r in records)
    )
    return records


def _score_one(index: int, root: Path, generation: Generation | None) -> dict[str, Any]:
    state = worker_state()
    args = state["args"]
    seed, episode, case, setup_s = _case(index)
    cache = root / VIDEO_CACHE
    video: Video | None
    if generation is None:
        truth = Video(episode.rgb, episode.depth_m)
        video, generation = obtain_video(_method(), case, seed, truth, cache, args["force"])
    else:
        try:
            video = read_generated(case, cache, generation)
        except (D2AError, OSError, ValueError) as exc:
            video, generation = None, Generation(error=f"{type(exc).__name__}: {exc}")
    scored = score_case(
        index,
        seed,
        episode,
        case,
        video,
        generation,
        state["policies"],
        args["policy"],
        state["env"],
        ReplayConfig(**args["replay"]),
        state["consistency"],
    )
    record = scored.record
    record["timing_s"]["case"] = setup_s
    if index < SIDE_BY_SIDE_CASES and scored.video is not None and scored.outcome is not None:
        from d2a_bench.evaluation.pictures import side_by_side

        replay_frames = _replay_frames(state["env"], seed, scored.joints, scored.outcome.gripper_commands)
        side_by_side(root / "side_by_side" / f"{case.case_id}.gif", case, scored.video, replay_frames)
    return record


def _replay_frames(env: Any, seed: int, joints: Any, commands: Any) -> Any:
    """The replay's frames, re-run for the picture (the scored replay does not render)."""
    import numpy as np

    from d2a_bench.replay import smooth

    obs, _ = env.reset(seed=seed)
    frames = [obs["rgb"]]
    targets = smooth(joints, DEFAULT_REPLAY.smoothing_frames)[1:]
    for target, g in zip(targets, commands, strict=False):
        obs, _, terminated, _, _ = env.step(np.r_[target, g].astype(np.float32))
        frames.append(obs["rgb"])
        if terminated:
            break
    while len(frames) < len(joints):
        frames.append(frames[-1])
    return np.stack(frames)


def evaluate(
    method: str,
    out: Path,
    *,
    env_id: str,
    episodes: int,
    seed: int,
    suite: str | None = None,
    method_options: dict[str, Any] | None = None,
    policy: str | None = None,
    workers: int = 1,
    force: bool = False,
    replay_config: ReplayConfig = DEFAULT_REPLAY,
    progress: bool = True,
    executor: ExecutorLike = None,
    shard_size: int | None = None,
    generation_gpus: float = 0.0,
) -> dict[str, Any]:
    """Evaluates ``method`` on cases ``0 .. episodes-1`` (seeds ``seed + i``) and writes ``out``.

    Args:
        workers: Local worker processes (when no ``executor`` is given).
        executor: Where the shards run: an executor, a factory of one, or None for a local
            pool of ``workers`` (see :data:`d2a_bench.executors.ExecutorLike`).
        shard_size: Cases a task (None: the executor's default, see
            :meth:`d2a_bench.executors.Executor.default_shard_size`).
        generation_gpus: GPUs each generation task asks Ray for (Ray only). With GPUs, a
            cacheable method's generation runs as tasks of their own, apart from scoring, and
            the scoring task sets the case up again (~0.5 s a case here); without, one task
            does both.

    Returns:
        The content of ``out/results.json``.
    """
    check_count("--episodes", episodes)
    check_count("--seed", seed, minimum=0)
    check_count("--workers", workers)
    if shard_size is not None:
        check_count("--shard-size", shard_size)
    if not generation_gpus >= 0:
        raise InvalidArgumentError(f"--generation-gpus must be >= 0, got {generation_gpus!r}")
    options = dict(method_options or {})
    probe = make_method(method, **options)  # fails fast on an unknown method or bad options
    if policy is not None and policy == "rgbd" and not probe.outputs_depth:
        raise InvalidArgumentError(
            f"method {method!r} outputs no depth; it can only be scored with --policy rgb"
        )
    config = {
        "method": method,
        "method_config": probe.config(),
        "method_label": probe.label or method,
        "outputs_depth": probe.outputs_depth,
        "env_id": env_id,
        "base_seed": seed,
        "suite": suite,
        "policy": policy,
        "replay": replay_config.to_dict(),
    }
    probe_cacheable = probe.cacheable
    probe.close()
    _load_policies(policy, bool(config["outputs_depth"]))  # a missing or broken checkpoint fails here
    out = Path(out)
    claim(out, IDENTITY_FILE, {"schema": SCHEMA, **config}, "evaluation")
    done = _finished(out)
    todo = [i for i in range(episodes) if i not in done]
    started = time.perf_counter()
    args = {
        "root": str(out),
        "base_seed": seed,
        "method": method,
        "method_options": options,
        "policy": policy,
        "outputs_depth": config["outputs_depth"],
        "replay": replay_config.to_dict(),
        "force": force,
    }
    wins = sum(bool(r["success"]) for r in done.values())
    counted = len(done)

    def postfix(records: list[dict[str, Any]]) -> str:
        nonlocal wins, counted
        wins += sum(bool(r["success"]) for r in records)
        counted += len(records)
        return f"success {wins}/{counted} ({100 * wins / counted:.0f} %)"

    with owned(executor, workers) as runner:
        stages: tuple[Stage, ...] = (Stage("score", _score_stage),)
        if generation_gpus and not runner.places_by_resources:
            raise InvalidArgumentError(f"--generation-gpus needs --executor ray (not {runner.name})")
        if generation_gpus and probe_cacheable:
            stages = (Stage("generate", _generate_stage, gpus=generation_gpus), *stages)
        job = Job(env_id, args, stages, torch_threads=TORCH_THREADS, desc=f"evaluate {method}")
        size = shard_size or runner.default_shard_size(len(todo))
        shards = plan_shards(todo, size)
        for _, records in runner.execute(
            job, shards, total=episodes, progress=progress, postfix=postfix, unit="case"
        ):
            done.update((r["index"], r) for r in records)
        ran = runner.describe()
    for folder in (out, out / SHARDS_DIR, out / VIDEO_CACHE, out / "side_by_side"):
        remove_stale_temporaries(folder)  # what killed writers left; every writer has finished
    wall_s = time.perf_counter() - started
    cases = [done[i] for i in range(episodes)]
    results_doc = summarise(
        cases,
        config,
        wall_s=wall_s,
        workers=ran.pop("workers", None),
        versions=versions(),
        executor=ran,
        shard_size=size,
    )
    write_outputs(out, results_doc)
    return results_doc


def _finished(out: Path) -> dict[int, dict[str, Any]]:
    """Records already on disk: every shard file, and the log of runs made before shards."""
    done: dict[int, dict[str, Any]] = {}
    for path in [out / LEGACY_CASES_FILE, *sorted((out / SHARDS_DIR).glob("cases-*.jsonl"))]:
        if not path.is_file():
            continue
        for line in path.read_text().splitlines():
            try:
                record = json.loads(line)
                done[int(record["index"])] = record
            except (ValueError, KeyError):
                continue  # a line cut short by a killed run
    return done
