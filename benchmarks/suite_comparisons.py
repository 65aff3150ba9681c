"""The paper's claims, each on the suite that tests it (issue 47; ``paper_comparisons.py``'s
successor for the rows trained on the mix): each suite's table, the per-claim verdicts, a figure
of success by row and suite, the learning curves.

Every row is a conditioning scheme on the same tiny U-Net, trained alike on
``D2A-PickPlace-Mix-v0`` (``benchmarks/mix_rows.py``; the rows' cards say how), and scored on the
same 100 cases of each suite. The verdicts are paired: on each case, what one row (or group of
rows) did against another, with the exact two-sided sign test on the cases where they differ and
Wilson intervals on each rate. Nothing here is tuned toward either outcome; a row or suite not
measured yet is named and left out.

    python benchmarks/suite_comparisons.py [--results benchmarks/results/mix_rows] \\
        [--out benchmarks/results/mix_rows/tables] [--figure docs/suite_comparisons.png] \\
        [--curves docs/suite_comparisons_curves.png]

The controls (ground truth replayed, the first frame held) come from issue 46's runs in
``benchmarks/results/paths/<suite>/``: the instrument each verdict is read against.
"""

from __future__ import annotations

import argparse
import itertools
import sys
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from mix_rows import ROWS, SUITES

from d2a_bench.evaluation.claims import (
    CaseFlag,
    collided,
    moved_other_in_replay,
    rank_correlation,
    succeeded,
    wrong_object_in_video,
    wrong_support,
)

DEPTH_ROWS = ("full", "trajectory-3d", "levitor-sim")
"""The schemes given the path's depth (heights' 3-D claim)."""
FLAT_ROWS = ("trajectory-2d", "tora-sim", "motionctrl-sim", "draganything-sim")
"""The schemes given a 2-D path only."""
FEATURE_ROWS = ("full", "draganything-sim")
"""The schemes given the object's appearance (look-alikes' claim)."""
PLAIN_ROWS = ("trajectory-3d", "tora-sim")
"""Their counterparts without it."""
TABLE3 = ("full", "trajectory-3d", "trajectory-2d", "point")
"""Table 3's ordering, strongest first (the first-frame rows are the controls here)."""
BASELINES = ("tora-sim", "motionctrl-sim", "draganything-sim", "levitor-sim")
"""Table 1's re-implemented seed baselines (RGB only, the RGB judge: the paper's protocol)."""
JUDGE_NAMES = {"rgbd": "RGB-D", "rgb": "RGB"}
SHIP_FLOOR = 0.88
"""``full`` on the mix ships as ``ours`` only if it replays at least this share of ``standard``
(issue 47: 88/100, against the shipped generator's 90 with issue 27's judges)."""
NEW_SUITES = SUITES[1:]
"""The suites beyond ``standard``, where the beyond-the-paper row must lead ``full`` to ship."""


def load_rows(results: Path) -> dict[str, dict[str, dict[str, Any]]]:
    """suite -> row -> ``results.json`` of every kept row (``<results>/<suite>/<row>.json``)."""
    from d2a_bench.evaluation.report import load_results

    found: dict[str, dict[str, dict[str, Any]]] = {}
    for suite in SUITES:
        for name in ROWS:
            path = results / suite / f"{name}.json"
            if path.is_file():
                found.setdefault(suite, {})[name] = load_results(path)
    return found


def load_controls(paths: Path) -> dict[str, dict[str, dict[str, Any]]]:
    """suite -> control -> ``results.json`` of issue 46's oracle and first-frame runs."""
    from d2a_bench.evaluation.report import load_results

    out: dict[str, dict[str, dict[str, Any]]] = {}
    for suite in SUITES:
        for control in ("oracle", "first-frame"):
            path = paths / suite / f"{control}.json"
            if path.is_file():
                out.setdefault(suite, {})[control] = load_results(path)
    return out


def load_shipped(paths: Path) -> dict[str, dict[str, Any]]:
    """suite -> ``results.json`` of the shipped ``ours`` (trained on ``standard``; issue 46's runs)."""
    from d2a_bench.evaluation.report import load_results

    return {s: load_results(paths / s / "ours.json") for s in SUITES if (paths / s / "ours.json").is_file()}


def pooled(
    rows: dict[str, dict[str, dict[str, Any]]], name: str, suites: tuple[str, ...]
) -> dict[str, Any] | None:
    """One run of ``name``'s cases over ``suites`` (their seeds are disjoint), or None when a suite
    has not measured it yet."""
    if any(name not in rows.get(suite, {}) for suite in suites):
        return None
    return {"cases": [c for suite in suites for c in rows[suite][name]["cases"]]}


def _success_verdict(runs: dict[str, dict[str, Any]], first: str, second: str) -> str | None:
    """``first``'s success against ``second``'s, paired (``Comparison.verdict``); None when either
    is not measured."""
    from d2a_bench.evaluation.claims import compare

    found = compare(runs, (first,), (second,), succeeded)
    return None if found is None else found.verdict


def ship_rule(rows: dict[str, dict[str, dict[str, Any]]], shipped: dict[str, dict[str, Any]]) -> str:
    """What ships, by the rule the issue fixed before any row was measured: ``full`` on the mix
    replaces the shipped ``ours`` if it replays >= :data:`SHIP_FLOOR` of ``standard`` and no
    baseline row beats it on ``heights`` (paired sign test, p < 0.05); ``full-displacement``'s
    weights ship too if, pooled over :data:`NEW_SUITES`, it beats ``full`` (p < 0.05) and loses
    to it on none of them."""
    from d2a_bench.evaluation.claims import compare

    lines = ["## What ships (the rule fixed before the rows were measured)\n"]
    full = rows.get("standard", {}).get("full")
    if full is None:
        return "\n".join([*lines, "full not measured on standard yet", ""])
    holds = full["success_rate"] >= SHIP_FLOOR
    lines.append(
        f"- standard: full {_rate(full, succeeded)}, the floor {100 * SHIP_FLOOR:.0f} % "
        + ("held" if holds else "missed")
    )
    lines.append("- full on the mix against the shipped ours (trained on standard), paired:")
    for suite, doc in shipped.items():
        mine = rows.get(suite, {}).get("full")
        if mine is not None:
            found = compare({"full": mine, "shipped-ours": doc}, ("full",), ("shipped-ours",), succeeded)
            lines.append(f"  - {suite}: {found.describe() if found else 'no shared cases'}")
    heights = rows.get("heights", {})
    said = {base: _success_verdict(heights, "full", base) for base in BASELINES}
    beaten = [base for base, verdict in said.items() if verdict == "lower"]
    untold = [base for base, verdict in said.items() if verdict is None]
    if beaten:
        lines.append(f"- heights: full is beaten by {', '.join(beaten)} (p < 0.05)")
    if not holds or beaten:
        verdict = "full on the mix does not ship"
    elif untold:
        verdict = f"undecided: {', '.join(untold)} not measured on heights yet"
    else:
        verdict = "full on the mix ships as ours (d2a_bench/generator/checkpoints/full.pt)"
    lines.append(f"- verdict: {verdict}")
    displacement, reference = pooled(rows, "full-displacement", NEW_SUITES), pooled(rows, "full", NEW_SUITES)
    if displacement is None or reference is None:
        lines.append("- full-displacement: not measured on every new suite yet")
    else:
        found = compare(
            {"full-displacement": displacement, "full": reference},
            ("full-displacement",),
            ("full",),
            succeeded,
        )
        assert found is not None
        lost = [s for s in NEW_SUITES if _success_verdict(rows[s], "full-displacement", "full") == "lower"]
        leads = found.verdict == "higher" and not lost
        lines.append(f"- full-displacement against full over {', '.join(NEW_SUITES)}: {found.describe()}")
        if lost:
            lines.append(f"  - it loses to full on {', '.join(lost)} (p < 0.05)")
        lines.append("  - its weights " + ("ship too" if leads else "do not ship"))
    return "\n".join(lines) + "\n"


def _compare(
    runs: dict[str, dict[str, Any]],
    first: tuple[str, ...],
    second: tuple[str, ...],
    flag: CaseFlag,
    seeds: set[int] | None = None,
) -> str:
    from d2a_bench.evaluation.claims import compare

    found = compare(runs, first, second, flag, seeds)
    if found is None:
        return f"{' + '.join(first)} vs {' + '.join(second)}: not measured yet"
    return found.describe()


def _rate(run: dict[str, Any], flag: CaseFlag) -> str:
    from d2a_bench.evaluation.claims import case_flags, rate_text

    values = case_flags(run, flag).values()
    return rate_text(sum(values), len(values))


def suite_table(suite: str, docs: dict[str, dict[str, Any]], out: Path | None) -> str:
    """The suite's table: every measured row in :data:`ROWS` order, paired with ``full``."""
    from d2a_bench.evaluation.paper_table import latex_table, markdown_table, table_rows

    present = [n for n in ROWS if n in docs]
    missing = [n for n in ROWS if n not in docs]
    if "full" not in present:
        return f"`full` not measured on {suite} yet\n"
    # Rows named as in the verdicts, with their judge (the method labels repeat across the swap).
    named = [{**docs[n], "method_label": f"{n} ({JUDGE_NAMES[ROWS[n].judge]} judge)"} for n in present]
    table = table_rows(named, reference=present.index("full"))
    markdown = markdown_table(table)
    if missing:
        markdown += f"\nNot measured yet: {', '.join(missing)}.\n"
    if out is not None:
        caption = f"d2a-bench, {suite}: every row trained alike on the mix, paired with full"
        (out / f"{suite}.md").write_text(f"# {suite}\n\n{markdown}")
        (out / f"{suite}.tex").write_text(latex_table(table, caption=caption + "."))
    return markdown


def summary_table(rows: dict[str, dict[str, dict[str, Any]]]) -> str:
    """Every row against every suite on one screen (the README's comparison): success with its
    Wilson interval and, beside ``full``'s, the cases only ``full`` / only the row replays with the
    sign test's p; then the row's training steps and CPU minutes."""
    from d2a_bench.evaluation.claims import compare

    names = [n for n in ROWS if any(n in docs for docs in rows.values())]
    lines = [
        "| row (judge) | " + " | ".join(SUITES) + " | steps | CPU-min |",
        "|---|" + "---|" * (len(SUITES) + 2),
    ]
    for name in names:
        cells, record = [], None
        for suite in SUITES:
            doc = rows.get(suite, {}).get(name)
            if doc is None:
                cells.append("")
                continue
            record = record or doc.get("ablation")
            low, high = (100 * v for v in doc["success_ci95"])
            cell = f"{100 * doc['success_rate']:.0f} ({low:.0f}-{high:.0f})"
            test = None if name == "full" else compare(rows[suite], ("full",), (name,), succeeded)
            if test is not None:
                cell += f"; {test.first_higher} / {test.first_lower}, p = {test.p_value:.2g}"
            cells.append(cell)
        record = record or {}
        cpu = f"{record['denoiser_cpu_min']:.0f}" if "denoiser_cpu_min" in record else ""
        if "weights_of" in record:
            cpu = f"{record['weights_of']}'s weights"
        steps = str(record.get("steps", ""))
        label = f"`{name}` ({JUDGE_NAMES[ROWS[name].judge]})"
        lines.append(f"| {label} | " + " | ".join(cells) + f" | {steps} | {cpu} |")
    return "\n".join(lines) + "\n"


def _decoy_split(docs: dict[str, dict[str, Any]]) -> tuple[set[int], set[int]]:
    """heights' seeds with a decoy surface on the target's ray, and the rest."""
    from path_figures import layout_kinds

    doc = next(iter(docs.values()))
    kinds = layout_kinds(doc["env_id"], [c["seed"] for c in doc["cases"]])
    decoy = {s for s, k in kinds.items() if k == "decoy"}
    return decoy, set(kinds) - decoy


def _mean(doc: dict[str, Any], key: str) -> str:
    value = doc.get(key)
    return "n/a" if value is None else f"{value:.2f}"


def _ordering(docs: dict[str, dict[str, Any]], strong: str, weak: str) -> str:
    """``paper_table.ordering_line`` for two rows of a suite, or that one is not measured yet."""
    from d2a_bench.evaluation.paper_table import ordering_line

    if strong in docs and weak in docs:
        return ordering_line(strong, docs[strong], weak, docs[weak])
    return f"{strong} >= {weak}: not measured yet"


def verdicts(
    rows: dict[str, dict[str, dict[str, Any]]], controls: dict[str, dict[str, dict[str, Any]]]
) -> str:
    """Every claim on its suite, in the words the measurement allows."""
    lines = ["# The paper's claims, each on its suite (issue 47)\n"]
    heights = rows.get("heights", {})
    lines.append("## 3-D over 2-D (heights)\n")
    if heights:
        decoy, plain = _decoy_split(heights)
        for label, seeds in (("without a decoy", plain), ("decoy cases", decoy)):
            lines.append(f"### {label} ({len(seeds)} cases)\n")
            lines.append(f"- success: {_compare(heights, DEPTH_ROWS, FLAT_ROWS, succeeded, seeds)}")
            wrong = _compare(heights, DEPTH_ROWS, FLAT_ROWS, wrong_support, seeds)
            lines.append(f"- placed on the wrong support: {wrong}")
            for a in DEPTH_ROWS:
                for b in FLAT_ROWS:
                    lines.append(f"  - success, {_compare(heights, (a,), (b,), succeeded, seeds)}")
            lines.append("")
    else:
        lines.append("not measured yet\n")
    lines.append("## Object features (look-alikes)\n")
    look = rows.get("lookalikes", {})
    for label, flag in (
        ("moved another object (replay)", moved_other_in_replay),
        ("wrong object moved (video)", wrong_object_in_video),
    ):
        lines.append(f"- {label}: {_compare(look, FEATURE_ROWS, PLAIN_ROWS, flag)} (lower is better)")
        for a in FEATURE_ROWS:
            for b in PLAIN_ROWS:
                lines.append(f"  - {_compare(look, (a,), (b,), flag)}")
    for control, doc in controls.get("lookalikes", {}).items():
        lines.append(
            f"- control {control}: wrong object moved (video) {_mean(doc, 'wrong_object_moved_video')}"
        )
    lines.append("\n## Occlusion (obstacle)\n")
    obstacle = rows.get("obstacle", {})
    if obstacle:
        lines.append("| row | success | collided | tracked | tracked while hidden | tracked after hiding |")
        lines.append("|---|---|---|---|---|---|")
        for name, doc in {**controls.get("obstacle", {}), **obstacle}.items():
            lines.append(
                f"| {name} | {_rate(doc, succeeded)} | {_rate(doc, collided)} | "
                f"{_mean(doc, 'tracker_found')} | {_mean(doc, 'tracker_found_hidden')} | "
                f"{_mean(doc, 'tracker_found_after_hidden')} |"
            )
        lines.append("")
        for name in obstacle:
            if name != "full":
                lines.append(f"- collided, {_compare(obstacle, ('full',), (name,), collided)}")
    else:
        lines.append("not measured yet")
    lines.append("\n## Table 3's ordering (full >= 3-D >= 2-D >= point), each suite\n")
    for suite in SUITES:
        docs = rows.get(suite, {})
        for strong, weak in itertools.pairwise(TABLE3):
            lines.append(f"- {suite}: {_ordering(docs, strong, weak)}")
    lines.append("\n## Table 1's ordering (full above each baseline), each suite\n")
    for suite in SUITES:
        docs = rows.get(suite, {})
        for base in BASELINES:
            lines.append(f"- {suite}: {_ordering(docs, 'full', base)}")
    lines.append("\n## The judge swap: full's RGB frames read by the RGB judge, each suite\n")
    lines += [f"- {suite}: {_ordering(rows.get(suite, {}), 'full', 'full-rgb-judge')}" for suite in SUITES]
    lines.append("\n## Beyond the paper: does full-displacement lead every row, each suite?\n")
    for suite in SUITES:
        docs = rows.get(suite, {})
        for other in (n for n in ROWS if n != "full-displacement"):
            lines.append(f"- {suite}: {_ordering(docs, 'full-displacement', other)}")
    lines.append("\n## Do the suites re-rank the rows? (Spearman's rho of success against standard)\n")
    standard = rows.get("standard", {})
    for suite in SUITES[1:]:
        docs = rows.get(suite, {})
        shared = [n for n in ROWS if n in standard and n in docs]
        if len(shared) < 3:
            lines.append(f"- {suite}: fewer than 3 rows on both")
            continue
        rho, p = rank_correlation(
            [standard[n]["success_rate"] for n in shared], [docs[n]["success_rate"] for n in shared]
        )
        lines.append(f"- {suite}: rho = {rho:.2f} over {len(shared)} rows (permutation p = {p:.2g})")
    return "\n".join(lines) + "\n"


def plot_suites(rows: dict[str, dict[str, dict[str, Any]]], out: Path) -> None:
    """Success [%] by row (one group per row), one marker per suite with its Wilson interval."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [n for n in ROWS if any(n in docs for docs in rows.values())]
    fig, ax = plt.subplots(figsize=(12, 4.2), layout="constrained")
    width = 0.8 / len(SUITES)
    for k, suite in enumerate(SUITES):
        docs = rows.get(suite, {})
        xs, ys, err = [], [], []
        for i, name in enumerate(names):
            if name in docs:
                doc = docs[name]
                value = 100 * doc["success_rate"]
                low, high = (100 * v for v in doc["success_ci95"])
                xs.append(i - 0.4 + width * (k + 0.5))
                ys.append(value)
                err.append((max(value - low, 0.0), max(high - value, 0.0)))
        if xs:
            ax.errorbar(xs, ys, yerr=np.array(err).T, fmt="o", capsize=3, markersize=5, label=suite)
    ax.set_xticks(range(len(names)), names, rotation=20, ha="right", fontsize=9)
    ax.set_ylabel("replays succeeding [%] (95 % Wilson)")
    ax.set_ylim(-3, 103)
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8, ncols=len(SUITES), loc="lower center", bbox_to_anchor=(0.5, 1.0), frameon=False)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


def main() -> None:
    from paper_comparisons import plot_curves, validation_curves

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", default="benchmarks/results/mix_rows", help="the kept rows")
    parser.add_argument("--controls", default="benchmarks/results/paths", help="issue 46's control runs")
    parser.add_argument("--out", help="write <suite>.md / .tex and verdicts.md here")
    parser.add_argument("--figure", help="write the figure of success by row and suite here (PNG)")
    parser.add_argument("--curves", help="write the rows' learning curves here (PNG)")
    args = parser.parse_args()

    results = Path(args.results)
    if not results.is_dir():
        parser.error(f"--results {results} is not a folder (mix_rows.py score keeps the rows there)")
    out = Path(args.out) if args.out else None
    if out is not None and out.exists() and not out.is_dir():
        parser.error(f"--out {out} is a file, not a folder")
    rows = load_rows(results)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    summary = summary_table(rows)
    print("## Every row on every suite\n\n" + summary)
    if out is not None:
        (out / "summary.md").write_text(f"# Every row on every suite (success [%], Wilson 95 %)\n\n{summary}")
    for suite in SUITES:
        print(f"## {suite}\n")
        print(suite_table(suite, rows.get(suite, {}), out) if suite in rows else "not measured yet\n")
    text = verdicts(rows, load_controls(Path(args.controls)))
    text += "\n" + ship_rule(rows, load_shipped(Path(args.controls)))
    print(text)
    if out is not None:
        (out / "verdicts.md").write_text(text)
    if args.figure and rows:
        plot_suites(rows, Path(args.figure))
    if args.curves:
        trained = tuple(n for n, r in ROWS.items() if r.trains)
        plot_curves(validation_curves(results, trained, shipped_full=False), Path(args.curves), cases=40)


if __name__ == "__main__":
    main()
