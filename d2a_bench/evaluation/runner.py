"""``d2a-bench evaluate``: every case of a run through method -> policy -> replay -> metrics.

Cases run in worker processes (each with its own env, method and policies).
Each finished case is appended to ``DIR/cases.jsonl`` as it arrives, so a
killed run resumes where it stopped; generated videos are cached under
``DIR/videos/`` by a hash of (method, method config, case), so a re-run with
another policy or replay setting does not regenerate them (``--force`` does).
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from d2a_bench.checks import check_count
from d2a_bench.errors import InvalidArgumentError
from d2a_bench.evaluation.case_eval import VIDEO_CACHE, score_case
from d2a_bench.evaluation.report import SCHEMA, summarise, write_outputs
from d2a_bench.methods.registry import make_method
from d2a_bench.outdir import claim
from d2a_bench.parallel import run_indexed, worker_state
from d2a_bench.replay import ReplayConfig
from d2a_bench.versions import versions

IDENTITY_FILE = "evaluation.json"
CASES_FILE = "cases.jsonl"
SIDE_BY_SIDE_CASES = 4
"""How many of the first cases get a side-by-side picture."""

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


def _evaluate_one(index: int) -> dict[str, Any]:
    from d2a_bench.conditioning.case import case_from_episode
    from d2a_bench.rollout import record_episode

    state = worker_state()
    args = state["args"]
    if "method" not in state:
        state["method"] = make_method(args["method"], **args["method_options"])
        state["policies"] = _load_policies(args["policy"], state["method"].outputs_depth)
        from d2a_bench.metrics.consistency import consistency_backends

        state["consistency"] = consistency_backends()
    seed = args["base_seed"] + index
    start = time.perf_counter()
    episode = record_episode(state["env"], seed, state["expert"])
    case, _ = case_from_episode(episode, f"case_{index:04d}")
    setup_s = time.perf_counter() - start
    scored = score_case(
        index,
        seed,
        episode,
        case,
        state["method"],
        state["policies"],
        args["policy"],
        state["env"],
        ReplayConfig(**args["replay"]),
        Path(args["root"]) / VIDEO_CACHE,
        args["force"],
        state["consistency"],
    )
    record = scored.record
    record["timing_s"]["case"] = setup_s
    if index < SIDE_BY_SIDE_CASES and scored.video is not None and scored.outcome is not None:
        from d2a_bench.evaluation.pictures import side_by_side

        replay_frames = _replay_frames(state["env"], seed, scored.joints, scored.outcome.gripper_commands)
        side_by_side(
            Path(args["root"]) / "side_by_side" / f"{case.case_id}.gif", case, scored.video, replay_frames
        )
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
) -> dict[str, Any]:
    """Evaluates ``method`` on cases ``0 .. episodes-1`` (seeds ``seed + i``) and writes ``out``.

    Returns:
        The content of ``out/results.json``.
    """
    check_count("--episodes", episodes)
    check_count("--seed", seed, minimum=0)
    check_count("--workers", workers)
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
        "replay": replay_config.to_dict(),
        "force": force,
    }
    with (out / CASES_FILE).open("a") as log:
        wins = sum(bool(r["success"]) for r in done.values())
        counted = len(done)

        def postfix(record: dict[str, Any]) -> str:
            nonlocal wins, counted
            wins += bool(record["success"])
            counted += 1
            return f"success {wins}/{counted} ({100 * wins / counted:.0f} %)"

        results = run_indexed(
            env_id,
            _evaluate_one,
            todo,
            workers=workers,
            args=args,
            desc=f"evaluate {method}",
            total=episodes,
            progress=progress,
            postfix=postfix,
            unit="case",
        )
        for record in results:
            done[record["index"]] = record
            log.write(json.dumps(record) + "\n")
            log.flush()
    wall_s = time.perf_counter() - started
    cases = [done[i] for i in range(episodes)]
    results_doc = summarise(cases, config, wall_s=wall_s, workers=workers, versions=versions())
    write_outputs(out, results_doc)
    return results_doc


def _finished(out: Path) -> dict[int, dict[str, Any]]:
    done: dict[int, dict[str, Any]] = {}
    path = out / CASES_FILE
    if path.is_file():
        for line in path.read_text().splitlines():
            try:
                record = json.loads(line)
                done[int(record["index"])] = record
            except (ValueError, KeyError):
                continue  # a line cut short by a killed run
    return done
