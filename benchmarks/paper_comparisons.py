"""The paper's comparisons as measured here (issue 29): Table 1's simulator rows under both
protocols and Table 3, from the rows ``bench_ablation.py --keep`` wrote, with the paper's
orderings checked claim by claim and a figure of success by row.

Every row is a conditioning scheme on the same tiny U-Net, trained alike (the rows' cards
say how); the ``-sim`` rows re-implement the seed baselines' conditioning, never the
published models. The paper's own figures are printed beside ours for orientation only: they
come from whole systems (other backbones, data and compute). Nothing here is tuned toward the
orderings; a row not measured yet is named and left out.

    python benchmarks/paper_comparisons.py [--results benchmarks/results/baselines] \\
        [--out benchmarks/results/baselines/tables] [--figure docs/paper_comparisons.png] \\
        [--curves docs/paper_comparisons_curves.png]

``--curves`` draws every row's learning curve (validation success and trajectory error on the
24 held-out cases, every 1000 steps) from its committed ``<variant>.log.json``, and ``full``'s
from the shipped checkpoint, so that whether a row had converged at the shared budget can be
judged.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

BASELINES = ("tora-sim", "draganything-sim", "motionctrl-sim", "levitor-sim")
"""The seed baselines' conditioning, in the paper's Table 1 order."""

TABLES: dict[str, tuple[str, tuple[str, ...]]] = {
    "table1-paper-protocol": (
        "Table 1 (simulator), the paper's protocol: the baselines' conditioning generates RGB only, "
        "scored by the RGB judge; full generates RGB + depth, scored by the RGB-D judge",
        (*BASELINES, "full"),
    ),
    "table1-equal-modality": (
        "Table 1 (simulator), equal modality: the same conditioning with depth generated alongside, "
        "every row scored by the RGB-D judge",
        (*(f"{b}-rgbd" for b in BASELINES), "full"),
    ),
    "table3": (
        "Table 3: the conditioning ablation (first frame RGB scored by the RGB judge, as in the paper; "
        "the others generate depth and are scored by the RGB-D judge)",
        ("first-frame", "first-frame-depth", "point", "trajectory-2d", "trajectory-3d", "full"),
    ),
}

PAPER_SUCCESS = {
    "full": 65.2,
    "tora-sim": 36.8,
    "draganything-sim": 31.2,
    "motionctrl-sim": 29.6,
    "levitor-sim": 0.0,
    "first-frame": 15.4,
    "first-frame-depth": 21.0,
    "point": 35.6,
    "trajectory-2d": 52.4,
    "trajectory-3d": 61.8,
}
"""The paper's simulator success [%] (Table 1 for the baselines and Draw2Act, Table 3 for the ablation)."""

PAPER_TRAJ = {
    "full": 19.88,
    "tora-sim": 35.44,
    "draganything-sim": 30.27,
    "motionctrl-sim": 29.83,
    "levitor-sim": 33.52,
}
"""The paper's Table 1 object trajectory error (its own resolution, not comparable in pixels here)."""

CLAIMS: tuple[tuple[str, str, str], ...] = (
    *(("Table 1, paper's protocol", "full", b) for b in BASELINES),
    *(("Table 1, equal modality", "full", f"{b}-rgbd") for b in BASELINES),
    ("Table 3", "full", "trajectory-3d"),
    ("Table 3", "trajectory-3d", "trajectory-2d"),
    ("Table 3", "trajectory-2d", "point"),
    ("Table 3", "point", "first-frame-depth"),
    ("Table 3", "first-frame-depth", "first-frame"),
)
"""The paper's orderings, the row it puts higher first: Draw2Act above each baseline, and
full >= 3-D >= 2-D >= point >= first frame RGB + depth >= first frame RGB."""

MODALITY: tuple[tuple[str, str], ...] = tuple((f"{b}-rgbd", b) for b in BASELINES)
"""Each baseline's scheme with depth generated and the RGB-D judge against RGB only and the
RGB judge: what the modality adds to the same conditioning. d2a-bench's question, not a claim
of the paper's; "holds" reads "the ``-rgbd`` twin does at least as well"."""


ROW_ORDER = tuple(dict.fromkeys(n for _, names in TABLES.values() for n in names))
"""Every row once, in table order (the figures' order)."""


def load_rows(results: Path) -> dict[str, dict[str, Any]]:
    """Every kept row in ``results`` (``<variant>.json``), by variant."""
    from d2a_bench.evaluation.report import load_results

    return {p.stem: load_results(p) for p in sorted(results.glob("*.json")) if not p.stem.endswith(".log")}


def paper_columns(names: tuple[str, ...], rows: dict[str, dict[str, Any]]) -> str:
    """Success and trajectory error here against the paper's, row by row (orientation only)."""
    lines = [
        "| row | success here [%] | paper [%] | traj. L1 here [px, 128x128] | paper (its resolution) |",
        "|---|---|---|---|---|",
    ]
    for name in names:
        doc = rows.get(name)
        here = "not measured yet" if doc is None else f"{100 * doc['success_rate']:.1f}"
        traj = "" if doc is None else f"{doc['traj_l1_px']:.2f}"
        paper_traj = PAPER_TRAJ.get(name.removesuffix("-rgbd"))
        paper = PAPER_SUCCESS.get(name.removesuffix("-rgbd"))
        lines.append(
            f"| {name} | {here} | {'' if paper is None else paper} | {traj} | "
            f"{'' if paper_traj is None else paper_traj} |"
        )
    return "\n".join(lines) + "\n"


def validation_curves(
    results: Path, names: tuple[str, ...], shipped_full: bool = True
) -> dict[str, list[dict[str, Any]]]:
    """Each row's validation entries (those with ``val_success``), in step order: from
    ``<name>.log.json`` in ``results``, and ``full``'s, where it has none there, from the shipped
    checkpoint's log (unless ``shipped_full`` is False)."""
    import json

    curves = {}
    for name in names:
        path = results / f"{name}.log.json"
        if path.is_file():
            log = json.loads(path.read_text())
        elif name == "full" and shipped_full:
            from d2a_bench.generator.checkpoint import read_checkpoint, resolve_generator

            log = read_checkpoint(resolve_generator("full"))["state"]["log"]
        else:
            continue
        curves[name] = sorted((e for e in log if "val_success" in e), key=lambda e: e["step"])
    return curves


def plot_curves(curves: dict[str, list[dict[str, Any]]], out: Path, cases: int = 24) -> None:
    """Validation success (left) and trajectory error (right) against the denoiser's step, over
    ``cases`` held-out cases."""
    from matplotlib.ticker import FormatStrFormatter

    sys.path.insert(0, str(Path(__file__).parent))
    from curve_figure import finish, two_panels

    fig, ax_s, ax_t = two_panels()
    fig.set_size_inches(13.5, 4.6)
    for i, (name, entries) in enumerate(curves.items()):
        steps = [e["step"] for e in entries]
        # Ten colours, then the same ten dashed.
        style = {"marker": "o", "markersize": 3, "label": name, "color": f"C{i % 10}"}
        style["linestyle"] = "-" if i < 10 else "--"
        ax_s.plot(steps, [100 * e["val_success"] for e in entries], **style)
        ax_t.plot(steps, [e["val_traj_l1_px"] for e in entries], **style)
    ax_s.set(
        xlabel="denoiser step", ylabel=f"validation replays succeeding [%] ({cases} cases)", ylim=(0, 102)
    )
    ax_t.set(xlabel="denoiser step", ylabel="validation trajectory L1 [px]", yscale="log")
    for axis in (ax_t.yaxis.set_major_formatter, ax_t.yaxis.set_minor_formatter):
        axis(FormatStrFormatter("%g"))
    finish(fig, (ax_s, ax_t), out, shared_legend=True)


def main() -> None:
    from d2a_bench.evaluation.paper_table import latex_table, markdown_table, ordering_line, table_rows
    from d2a_bench.evaluation.report import plot

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", default="benchmarks/results/baselines", help="the kept rows")
    parser.add_argument("--out", help="write <table>.md, <table>.tex and orderings.md here")
    parser.add_argument("--figure", help="write the figure of success by row here (PNG)")
    parser.add_argument("--curves", help="write the rows' learning curves here (PNG)")
    args = parser.parse_args()

    rows = load_rows(Path(args.results))
    out = Path(args.out) if args.out else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    for name, (caption, names) in TABLES.items():
        present = [n for n in names if n in rows]
        missing = [n for n in names if n not in rows]
        print(f"## {caption}\n")
        if "full" not in present or len(present) < 2:
            print(f"not enough rows measured yet (missing: {', '.join(missing)})\n")
            continue
        runs = [rows[n] for n in present]
        table = table_rows(runs, reference=present.index("full"))
        markdown = markdown_table(table)
        if missing:
            markdown += f"\nNot measured yet: {', '.join(missing)}.\n"
        markdown += "\n" + paper_columns(names, rows)
        print(markdown)
        if out is not None:
            (out / f"{name}.md").write_text(f"# {caption}\n\n{markdown}")
            (out / f"{name}.tex").write_text(latex_table(table, caption=f"d2a-bench, standard. {caption}."))

    def compared(strong: str, weak: str) -> str:
        if strong in rows and weak in rows:
            return ordering_line(strong, rows[strong], weak, rows[weak])
        return f"{strong} >= {weak}: not measured yet"

    lines = ["## The paper's orderings, as measured\n"]
    lines += [f"- {table}: {compared(strong, weak)}" for table, strong, weak in CLAIMS]
    lines.append("\n## What the modality adds to each scheme (not a paper claim)\n")
    lines += [f"- {compared(twin, rgb)}" for twin, rgb in MODALITY]
    text = "\n".join(lines) + "\n"
    print(text)
    if out is not None:
        (out / "orderings.md").write_text(text)
    if args.figure:
        shown = [n for n in ROW_ORDER if n in rows]
        plot([rows[n] for n in shown], Path(args.figure))
        print(f"wrote {args.figure} ({len(shown)} rows)")
    if args.curves:
        plot_curves(validation_curves(Path(args.results), ROW_ORDER), Path(args.curves))


if __name__ == "__main__":
    main()
