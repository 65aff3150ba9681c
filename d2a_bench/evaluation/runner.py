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

import logging
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from d2a_bench.cases.layout import case_dirname
from d2a_bench.checks import check_count
from d2a_bench.errors import D2AError, InvalidArgumentError
from d2a_bench.evaluation.case_eval import VIDEO_CACHE, Generation, obtain_video, read_generated, score_case
from d2a_bench.evaluation.html import CASE_MEDIA, write_page
from d2a_bench.evaluation.job import EvaluationJob
from d2a_bench.evaluation.records import (
    SHARDS_DIR,
    RunClock,
    finished_records,
    forget_records,
    write_shard_records,
)
from d2a_bench.evaluation.report import PLOT_FILE, SCHEMA, summarise, write_outputs
from d2a_bench.executors import ExecutorLike, Job, Shard, Stage, owned, plan_shards, worker_state
from d2a_bench.methods.registry import make_method
from d2a_bench.outdir import claim, is_fresh, release_claim, remove_stale_temporaries
from d2a_bench.registration import get_env_config
from d2a_bench.replay import EVALUATOR_REPLAY, ReplayConfig
from d2a_bench.versions import versions
from d2a_bench.video import Video

IDENTITY_FILE = "evaluation.json"
SIDE_BY_SIDE_CASES = 4
"""How many of the first cases get a side-by-side picture."""
TORCH_THREADS = 1
"""Torch threads of every evaluation worker, on every executor (results depend on it in the last bits)."""

DEFAULT_REPLAY = EVALUATOR_REPLAY
"""The evaluator's replay: a 3-frame moving average over the predicted joints."""

log = logging.getLogger(__name__)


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
    seed = _job().base_seed + index
    start = time.perf_counter()
    episode = record_episode(state["env"], seed, state["expert"])
    case, _ = case_from_episode(episode, case_dirname(index))
    return seed, episode, case, time.perf_counter() - start


def _job() -> EvaluationJob:
    """This worker's job, rebuilt once from the executor's JSON-ready arguments."""
    state = worker_state()
    if "job" not in state:
        state["job"] = EvaluationJob.from_dict(state["args"])
    job: EvaluationJob = state["job"]
    return job


def _method() -> Any:
    state = worker_state()
    if "method" not in state:
        job = _job()
        state["method"] = make_method(job.method, **job.method_options)
    return state["method"]


def _generate_stage(shard: Shard, previous: None = None) -> dict[int, Generation]:
    """The shard's videos into the cache (a task of its own on Ray, where it may hold GPUs)."""
    job = _job()
    method, cache = _method(), Path(job.root) / VIDEO_CACHE
    made = {}
    for index in shard.indices:
        seed, episode, case, _ = _case(index)
        _, made[index] = obtain_video(
            method, case, seed, Video(episode.rgb, episode.depth_m), cache, job.force
        )
    return made


def _score_stage(shard: Shard, generated: dict[int, Generation] | None = None) -> list[dict[str, Any]]:
    """Scores the shard's cases and writes their records in one atomic file (idempotent).

    ``generated`` is the ``generate`` stage's result when generation ran as a
    task of its own; without it the method generates here.
    """
    state, job = worker_state(), _job()
    if "policies" not in state:
        from d2a_bench.metrics.consistency import consistency_backends

        state["policies"] = _load_policies(job.policy, job.outputs_depth)
        state["consistency"] = consistency_backends()
    root = Path(job.root)
    records = [_score_one(index, root, (generated or {}).get(index)) for index in shard.indices]
    write_shard_records(root, shard.label, records)
    return records


def _score_one(index: int, root: Path, generation: Generation | None) -> dict[str, Any]:
    state, job = worker_state(), _job()
    seed, episode, case, setup_s = _case(index)
    cache = root / VIDEO_CACHE
    video: Video | None
    if generation is None:
        truth = Video(episode.rgb, episode.depth_m)
        video, generation = obtain_video(_method(), case, seed, truth, cache, job.force)
    else:
        try:
            video = read_generated(case, cache, generation)
        except (D2AError, OSError, ValueError) as exc:
            video, generation = None, replace(generation, error=f"{type(exc).__name__}: {exc}")
    scored = score_case(
        index,
        seed,
        episode,
        case,
        video,
        generation,
        state["policies"],
        job.policy,
        state["env"],
        job.replay,
        state["consistency"],
    )
    record = scored.record
    record["timing_s"]["case"] = setup_s
    pictures = index < SIDE_BY_SIDE_CASES or job.videos
    if pictures and scored.video is not None and scored.outcome is not None:
        from d2a_bench.evaluation.pictures import case_media, side_by_side

        start = time.perf_counter()
        frames = scored.outcome.rgb  # the scored replay's own frames
        if index < SIDE_BY_SIDE_CASES:
            side_by_side(root / "side_by_side" / f"{case.case_id}.gif", case, scored.video, frames)
        if job.videos:
            case_media(root / CASE_MEDIA / case.case_id, case, scored.video, frames)
        # Encoding the pictures: the cost of the run page (--no-videos skips most of it).
        record["timing_s"]["media"] = time.perf_counter() - start
    return record


def _compute(probe: Any) -> dict[str, Any]:
    """What the run computed on: the CPU's capability, and the dtype of the method's networks
    (as resolved in this process; local workers run on the same CPU) and of the policy."""
    from d2a_bench.precision import cpu_capability

    return {
        "cpu_capability": cpu_capability(),
        "torch_threads": TORCH_THREADS,
        "method": probe.compute(),
        "policy": {"dtype": "float32"},  # the judges run without autocast
    }


def _resolve_cases(
    probe: Any, env_id: str | None, episodes: int | None, seed: int | None, suite: str | None
) -> tuple[str, int, int, str | None]:
    """(env id, episodes, seed, suite) of the run: as asked, or the method's own cases when none are."""
    from d2a_bench.registration import DEFAULT_ENV_ID

    bound = probe.bound_cases()
    if episodes is None:
        if bound is None:
            videos = getattr(probe, "videos", None)
            if videos is not None:  # external without its cases.json: say what is missing
                raise InvalidArgumentError(
                    f"--videos {videos} has no cases.json, so the cases its videos were made for are "
                    "unknown: copy the cases.json that export-cases wrote beside the case folders, or "
                    "give --suite NAME or --episodes N [--seed S]"
                )
            raise InvalidArgumentError("give --suite NAME or --episodes N [--seed S]")
        if env_id is not None and env_id != bound.env_id:
            raise InvalidArgumentError(
                f"--env {env_id} differs from the env of the method's cases ({bound.describe()}, "
                f"{bound.source}); drop --env"
            )
        return bound.env_id, bound.n_cases, bound.base_seed, bound.suite
    env_id = env_id or DEFAULT_ENV_ID
    seed = 0 if seed is None else seed
    if bound is not None:
        bound.check_request(env_id, episodes, seed, f"the outputs of method {probe.name!r}")
    elif not probe.cacheable:
        log.warning(
            "d2a-bench evaluate: %s: no cases.json beside the videos, so they cannot be checked against "
            "the cases asked for; copy the cases.json that export-cases wrote into the videos folder",
            probe.label or probe.name,
        )
    return env_id, episodes, seed, suite


def evaluate(
    method: str,
    out: Path,
    *,
    env_id: str | None = None,
    episodes: int | None = None,
    seed: int | None = None,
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
    videos: bool = True,
) -> dict[str, Any]:
    """Evaluates ``method`` on cases ``0 .. episodes-1`` (seeds ``seed + i``) and writes ``out``.

    A re-run resumes: a case already scored is kept unless what was scored has
    changed (the method's :meth:`~d2a_bench.methods.base.VideoGenerator.inputs_digest`,
    e.g. an external video file edited or deleted), which scores it again.

    Args:
        env_id: The env of the cases (default ``D2A-PickPlace-v0``).
        episodes: Number of cases. None takes the cases the method's outputs were made
            for (``external`` with a ``cases.json`` beside its videos); a method bound to
            cases refuses others.
        seed: Case ``i`` replays seed ``seed + i`` (default 0).
        force: Generate every video again and score every case again.
        workers: Local worker processes (when no ``executor`` is given).
        executor: Where the shards run: an executor, a factory of one, or None for a local
            pool of ``workers`` (see :data:`d2a_bench.executors.ExecutorLike`).
        shard_size: Cases a task (None: the executor's default, see
            :meth:`d2a_bench.executors.Executor.default_shard_size`).
        generation_gpus: GPUs each generation task asks Ray for (Ray only). With GPUs, a
            cacheable method's generation runs as tasks of their own, apart from scoring, and
            the scoring task sets the case up again (~0.5 s a case here); without, one task
            does both.
        videos: Write every case's reference image and videos for ``index.html`` (from the
            scored replay's frames; about 0.2 s a case here); without, the first 4 cases still
            get their side-by-side GIF.

    Returns:
        The content of ``out/results.json``.
    """
    check_count("--workers", workers)
    if shard_size is not None:
        check_count("--shard-size", shard_size)
    if not generation_gpus >= 0:
        raise InvalidArgumentError(f"--generation-gpus must be >= 0, got {generation_gpus!r}")
    options = dict(method_options or {})
    probe = make_method(method, **options)  # fails fast on an unknown method or bad options
    try:
        env_id, episodes, seed, suite = _resolve_cases(probe, env_id, episodes, seed, suite)
        check_count("--episodes", episodes)
        check_count("--seed", seed, minimum=0)
        if policy is not None and policy == "rgbd" and not probe.outputs_depth:
            raise InvalidArgumentError(
                f"method {method!r} outputs no depth; it can only be scored with --policy rgb"
            )
        out = Path(out)
        job = EvaluationJob(
            method=method,
            method_config=probe.config(),
            method_label=probe.label or method,
            outputs_depth=probe.outputs_depth,
            env_id=env_id,
            base_seed=seed,
            suite=suite,
            policy=policy,
            replay=replay_config,
            root=str(out),
            method_options=options,
            force=force,
            videos=videos,
        )
        _load_policies(policy, job.outputs_depth)  # a missing or broken checkpoint fails here
        get_env_config(env_id)  # an unknown env fails here, before the folder is claimed
        fresh = is_fresh(out)
        claim(out, IDENTITY_FILE, {"schema": SCHEMA, **job.identity()}, "evaluation")
        done = {} if force else finished_records(out)
        # A case whose inputs changed since it was scored (an edited or deleted video) is scored again.
        done = {
            i: r
            for i, r in done.items()
            if i < episodes and r.get("inputs_digest") == probe.inputs_digest(case_dirname(i))
        }
        probe_cacheable = probe.cacheable
        compute = _compute(probe)
    finally:
        probe.close()
    todo = [i for i in range(episodes) if i not in done]
    forget_records(out, todo)  # one record a case: the old ones of cases scored again go
    clock = RunClock(out)
    wins = sum(bool(done[i]["success"]) for i in range(episodes) if i in done)
    counted = episodes - len(todo)

    def postfix(records: list[dict[str, Any]]) -> str:
        nonlocal wins, counted
        wins += sum(bool(r["success"]) for r in records)
        counted += len(records)
        clock.tick(len(records))
        return f"success {wins}/{counted} ({100 * wins / counted:.0f} %)"

    try:
        with owned(executor, workers) as runner:
            stages: tuple[Stage, ...] = (Stage("score", _score_stage),)
            if generation_gpus and not runner.places_by_resources:
                raise InvalidArgumentError(f"--generation-gpus needs --executor ray (not {runner.name})")
            if generation_gpus and probe_cacheable:
                stages = (Stage("generate", _generate_stage, gpus=generation_gpus), *stages)
            work = Job(env_id, job.to_dict(), stages, torch_threads=TORCH_THREADS, desc=f"evaluate {method}")
            size = shard_size or runner.default_shard_size(len(todo))
            shards = plan_shards(todo, size)
            for _, records in runner.execute(
                work, shards, total=episodes, progress=progress, postfix=postfix, unit="case"
            ):
                done.update((r["index"], r) for r in records)
            ran = runner.describe()
    except BaseException:
        if fresh:  # nothing was scored into a folder this call created: the next try starts clean
            release_claim(out, IDENTITY_FILE)
        raise
    for folder in (
        out,
        out / SHARDS_DIR,
        out / VIDEO_CACHE,
        out / "side_by_side",
        *(out / CASE_MEDIA).glob("*"),
    ):
        remove_stale_temporaries(folder)  # what killed writers left; every writer has finished
    clock.tick()
    cases = [done[i] for i in range(episodes)]
    results_doc = summarise(
        cases,
        job.identity(),
        wall_s=clock.elapsed_s(),
        wall_s_all_runs=clock.total_s(),
        n_runs=clock.n_runs,
        workers=ran.pop("workers", None),
        versions=versions(),
        executor=ran,
        shard_size=size,
        compute=compute,
    )
    write_outputs(out, results_doc)
    write_page([(out, results_doc)], out, plot_file=PLOT_FILE)
    return results_doc
