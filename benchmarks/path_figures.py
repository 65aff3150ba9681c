"""Issue 46's figures of every run, as tables: the object's path in the video (2-D and 3-D), which
object moved, the replayed object's path, and what scoring a case cost.

Reads ``RUNS/<suite>/<method>/results.json`` (as ``d2a-bench evaluate --suite S --method M --out
RUNS/S/M`` writes it) or ``RUNS/<suite>/<method>.json`` (a kept copy) for every suite and method
present, and prints one Markdown table per group of figures, headed as the figure registry heads
them (``d2a_bench.metrics.figures``).

    python benchmarks/path_figures.py RUNS [--suites standard heights ...] [--methods oracle ours ...]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

SUITES = ("standard", "heights", "lookalikes", "obstacle", "hard")
METHODS = ("oracle", "first-frame", "mismatched", "decoy", "other-object", "ours")
TABLES = {
    "The object's path in the video": (
        "traj_l1_px", "tracker_found", "traj_hsd_px", "traj_ndtw_px", "wrong_object_moved_video",
    ),
    "The path in 3-D, from the method's depth video": (
        "traj3d_l1_m", "traj_depth_err_m", "traj3d_hsd_m", "traj3d_ndtw_m", "traj3d_hsd_score",
        "traj3d_ndtw_score",
    ),
    "The replayed object's path (simulator)": (
        "replay_traj_l1_px", "replay_traj_hsd_px", "replay_traj_ndtw_px", "replay_traj3d_l1_m",
        "replay_traj3d_hsd_score", "replay_traj3d_ndtw_score",
    ),
}  # fmt: skip
STAGES = ("case", "generate", "policy", "replay", "metrics", "media")
# Split by the layout's kind (decoy on the target's ray, along the ray, plain): where a pixel error
# cannot see the depth that separates a target from its decoy, the 3-D figures must.
BY_KIND = ("traj_l1_px", "traj_depth_err_m", "traj3d_l1_m", "replay_traj_l1_px", "replay_traj3d_l1_m")
KIND_SUITES = ("heights", "hard")


def _load(runs: Path, suite: str, method: str) -> dict[str, Any] | None:
    for path in (runs / suite / method / "results.json", runs / suite / f"{method}.json"):
        if path.is_file():
            return json.loads(path.read_text())
    return None


def _wrong_object_cell(doc: dict[str, Any]) -> str:
    """The rate and how many cases it is over (those with copies of the object)."""
    flags = [c.get("wrong_object_moved_video") for c in doc["cases"] if not c.get("error")]
    flags = [f for f in flags if f is not None]
    return f"{sum(flags)}/{len(flags)}" if flags else "n/a"


def _success(doc: dict[str, Any]) -> str:
    return f"{round(doc['success_rate'] * doc['n_cases'])}/{doc['n_cases']}"


def _mean(values: list[Any]) -> float | None:
    kept = [v for v in values if v is not None]
    return sum(kept) / len(kept) if kept else None


def layout_kinds(env_id: str, seeds: list[int]) -> dict[int, str]:
    """Each case's layout kind, from the env's layout of its seed (a reset, no episode)."""
    import d2a_bench

    env = d2a_bench.make_env(env_id)
    kinds = {}
    for seed in seeds:
        env.reset(seed=seed)
        kinds[seed] = env.unwrapped.layout.kind
    env.close()
    return kinds


def _by_kind(found: list[tuple[str, str, dict[str, Any]]]) -> None:
    from d2a_bench.metrics.figures import figure

    rows = [(s, m, doc) for s, m, doc in found if s in KIND_SUITES]
    if not rows:
        return
    print("### By the layout's kind (decoy: a surface of another height on the target's ray)\n")
    head = ["suite", "method", "kind", "success", "placed on the wrong support"]
    head += [figure(k).heading() for k in BY_KIND]
    print("| " + " | ".join(head) + " |\n|" + "---|" * len(head))
    kinds_of: dict[str, dict[int, str]] = {}
    for suite, method, doc in rows:
        cases = [c for c in doc["cases"] if not c.get("error")]
        if suite not in kinds_of:
            kinds_of[suite] = layout_kinds(doc["env_id"], [c["seed"] for c in cases])
        kinds = kinds_of[suite]
        for kind in sorted({kinds[c["seed"]] for c in cases}):
            group = [c for c in cases if kinds[c["seed"]] == kind]
            wrong = sum(c.get("reason") == "placed on the wrong support" for c in group)
            cells = [f"`{suite}`", method, kind, f"{sum(bool(c['success']) for c in group)}/{len(group)}"]
            cells.append(f"{wrong}/{len(group)}")
            cells += [figure(k).cell(_mean([c.get(k) for c in group])) for k in BY_KIND]
            print("| " + " | ".join(cells) + " |")
    print()


def _failures(found: list[tuple[str, str, dict[str, Any]]]) -> None:
    print("### Why the cases failed\n")
    print("| suite | method | success | failure reasons (cases) |\n|---|---|---|---|")
    for suite, method, doc in found:
        by_count = sorted(doc["failure_reasons"].items(), key=lambda item: -item[1])
        reasons = "; ".join(f"{reason} {n}" for reason, n in by_count) or "none"
        print(f"| `{suite}` | {method} | {_success(doc)} | {reasons} |")
    print()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path)
    parser.add_argument("--suites", nargs="+", default=list(SUITES))
    parser.add_argument("--methods", nargs="+", default=list(METHODS))
    args = parser.parse_args()
    from d2a_bench.metrics.figures import figure

    found = [
        (s, m, doc) for s in args.suites for m in args.methods if (doc := _load(args.runs, s, m)) is not None
    ]
    if not found:
        parser.error(f"no results under {args.runs} for suites {args.suites} and methods {args.methods}")
    for title, keys in TABLES.items():
        print(f"### {title}\n")
        head = ["suite", "method", "judge", "success"] + [figure(k).heading() for k in keys]
        print("| " + " | ".join(head) + " |\n|" + "---|" * len(head))
        for suite, method, doc in found:
            cells = [f"`{suite}`", method, ", ".join(doc["policies"]) or "n/a"]
            cells.append(_success(doc))
            for k in keys:
                cells.append(
                    _wrong_object_cell(doc) if k == "wrong_object_moved_video" else figure(k).cell(doc.get(k))
                )
            print("| " + " | ".join(cells) + " |")
        print()
    _failures(found)
    _by_kind(found)
    print("### What scoring a case cost [s a case, mean; wall time in a worker]\n")
    print("| suite | method | " + " | ".join(STAGES) + " | total | metrics share | trajectory absent | CPU |")
    print("|" + "---|" * (len(STAGES) + 6))
    for suite, method, doc in found:
        per = doc["timing"]["mean_per_case_s"]
        total = sum(per.get(k, 0.0) for k in STAGES)
        cpu = (doc.get("compute") or {}).get("cpu_capability", "?")
        cells = [f"{per[k]:.2f}" if k in per else "n/a" for k in STAGES]
        share = per.get("metrics", 0.0) / total if total else 0.0
        absent = doc.get("trajectory_absent_cases", "n/a")
        print(
            f"| `{suite}` | {method} | "
            + " | ".join(cells)
            + f" | {total:.2f} | {share:.0%} | {absent} | {cpu} |"
        )


if __name__ == "__main__":
    main()
