"""What a run's page costs: per-case time of its pictures and the size of ``cases/`` on disk.

Reads a finished ``d2a-bench evaluate`` folder (nothing is run again):

    python benchmarks/bench_run_page.py runs/ablation/eval-point

The time is each case's ``timing_s.media`` (writing the reference image, two MP4s and two GIFs
from the generated video and the scored replay's own frames), against the whole per-case time
beside it.
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="an evaluate --out folder")
    args = parser.parse_args()
    doc = json.loads((args.run / "results.json").read_text())
    media = [c["timing_s"]["media"] for c in doc["cases"] if "media" in c.get("timing_s", {})]
    if not media:
        raise SystemExit(
            f"{args.run}: no case timed its pictures (it ran with --no-videos, or before media was timed)"
        )
    per_case = doc["timing"]["mean_per_case_s"]
    from d2a_bench.evaluation.html import CASE_MEDIA

    files = [f for f in (args.run / CASE_MEDIA).rglob("*") if f.is_file()]
    total = sum(f.stat().st_size for f in files)
    by_kind = {
        ext: sum(f.stat().st_size for f in files if f.suffix == ext) for ext in (".mp4", ".gif", ".png")
    }
    n = len(doc["cases"])
    print(f"| {doc['method_label']}, {n} cases ({doc.get('suite') or 'seeds'}) | value |")
    print("|---|---|")
    spread = f"{min(media):.2f}-{max(media):.2f}"
    print(f"| pictures, per case (mean, min-max) | {statistics.mean(media):.2f} s ({spread}) |")
    print(f"| whole case, per case (sum of stages) | {sum(per_case.values()):.2f} s |")
    print(f"| cases/ on disk | {total / 1e6:.1f} MB ({total / n / 1e6:.2f} MB a case) |")
    for ext, size in by_kind.items():
        print(f"| of which {ext} | {size / 1e6:.1f} MB ({100 * size / max(total, 1):.0f} %) |")


if __name__ == "__main__":
    main()
