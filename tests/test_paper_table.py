"""``report --table``: the paper's Table 1 shape, paired tests against ours, Markdown and LaTeX."""

from __future__ import annotations

import json

import pytest

from d2a_bench.cli import main
from d2a_bench.evaluation.paper_table import latex_escape, latex_table, markdown_table, table_rows
from d2a_bench.evaluation.report import SCHEMA


def run(
    method: str,
    label: str,
    wins: list[int],
    *,
    depth: bool = True,
    training: dict | None = None,
    **config: object,
) -> dict:
    """A results document of 10 cases where the seeds in ``wins`` succeed (the others drop the object)."""
    from d2a_bench.metrics.scores import wilson_interval

    return {
        "schema": SCHEMA,
        "method": method,
        "method_label": label,
        "method_config": config,
        "env_id": "D2A-PickPlace-v0",
        "suite": "smoke",
        "config": {"base_seed": 0},
        "n_cases": 10,
        "success_rate": len(wins) / 10,
        "success_ci95": list(wilson_interval(len(wins), 10)),
        "policies": ["rgbd"],
        "motion_smoothness_linear": 0.99,
        "background_consistency_clip": None,
        "subject_consistency_dinov2": None,
        "flicker": 0.98,
        "traj_l1_px": 3.5,
        "tracker_found": 0.9,
        "replay_traj_l1_px": 2.25,
        "depth_ssim": 0.93 if depth else None,
        "depth_psnr_db": 26.0 if depth else None,
        "failure_reasons": {"dropped": 10 - len(wins)} if len(wins) < 10 else {},
        "cases": [{"seed": s, "success": s in wins} for s in range(10)],
        **({"ablation": training} if training else {}),
    }


def test_rows_are_paired_with_the_first_ours_run_and_twins_are_told_apart():
    runs = [
        run("tora-sim", "Tora (re-implementation) 100% & co_", [0, 1], depth=False),
        run(
            "ours",
            "ours: full",
            list(range(8)),
            training={"steps": 7000, "denoiser_cpu_min": 79.6, "autoencoder_cpu_min": 19.5},
            checkpoint="aaa",
            steps=1,
        ),
        run("ours", "ours: full", [0, 1, 2, 9], checkpoint="bbb", steps=1),
    ]
    rows = table_rows(runs)
    assert [r.reference for r in rows] == [False, True, False]
    assert (rows[0].only_reference, rows[0].only_this) == (6, 0) and rows[0].p_value == pytest.approx(2 / 64)
    assert (rows[2].only_reference, rows[2].only_this) == (5, 1)
    assert rows[1].label == "ours: full [checkpoint aaa]" and rows[2].label == "ours: full [checkpoint bbb]"
    text = markdown_table(rows)
    assert "Bg. cons." not in text.splitlines()[0] and "Left out, no row has them: Bg. cons. (CLIP)" in text
    assert "| 80.0 (49.0-94.3) | dropped 2 | 7000 | 99.1 | reference |" in text
    assert "| dropped 8 | n/a | n/a | 6 / 0, p = 0.031 |" in text, "a row without a training record"
    assert "CPU-min: process CPU minutes" in text
    assert "| n/a | n/a | 20.0" in text, "the RGB-only row has no depth figures"
    tex = latex_table(rows, caption="Table 1")
    assert r"Tora (re-implementation) 100\% \& co\_" in tex and r"80.0 (49.0--94.3) & dropped 2 & 7000" in tex
    assert "| 3.50 | 0.90 | 2.25 | 0.930 |" in text and "Tracked: the fraction of frames" in text
    assert r"\begin{tabular}{lcccccccccccc}" in tex, "a column letter for every heading"
    assert tex.count(r"\\") >= 4 and r"$p$ = 0.031" in tex and tex.startswith(r"\begin{table*}")


def test_latex_escape_leaves_ordinary_text_alone():
    assert latex_escape("ours: Draw2Act (full)") == "ours: Draw2Act (full)"
    assert latex_escape("50% of a_b #1 {x} $") == r"50\% of a\_b \#1 \{x\} \$"


def test_the_command_writes_both_tables_and_refuses_a_reference_not_given(tmp_path, capsys):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "results.json").write_text(json.dumps(run("ours", "ours", [0, 1, 2])))
    (tmp_path / "ff.json").write_text(json.dumps(run("first-frame", "ff", [0])))  # a kept copy
    folders = [str(tmp_path / "a"), str(tmp_path / "ff.json")]
    out = tmp_path / "table"
    assert main(["report", *folders, "--table", "--out", str(out), "--reference", folders[1]]) == 0
    printed = capsys.readouterr().out
    assert "| ff |" in printed and "reference |" in printed and r"\begin{tabular}" in printed
    assert "Steps" not in printed, "no run carries a training record"
    assert (out / "table.md").read_text().startswith("| Method |") and (out / "table.tex").is_file()
    assert main(["report", *folders, "--table", "--reference", str(tmp_path)]) == 2
    assert "not one of the runs" in capsys.readouterr().err


def test_a_dozen_runs_are_plotted_as_rows_with_labels_told_apart(tmp_path):
    """From HORIZONTAL_FROM runs on, the figure has one row per run, twins named by what differs."""
    import matplotlib.image

    from d2a_bench.evaluation.report import HORIZONTAL_FROM, distinct_labels, plot

    runs = [run("ours", f"ours: variant {i}", list(range(i % 10))) for i in range(HORIZONTAL_FROM - 1)]
    runs += [run("ours", "ours: twin", [0], checkpoint=name) for name in ("aaa", "bbb")]
    assert distinct_labels(runs)[-2:] == ["ours: twin [checkpoint aaa]", "ours: twin [checkpoint bbb]"]
    plot(runs[:2], tmp_path / "few.png")
    plot(runs, tmp_path / "many.png")
    few, many = (matplotlib.image.imread(tmp_path / f"{n}.png") for n in ("few", "many"))
    assert few.shape[1] > few.shape[0], "a few runs: columns side by side"
    assert many.shape[0] > few.shape[0] and many.shape[1] < 3.2 * 120 + 2.2 * 120 * len(runs)


def test_an_ordering_is_judged_on_shared_seeds_and_chance_is_named():
    from d2a_bench.evaluation.paper_table import ordering_line

    strong, weak = run("ours", "a", list(range(8))), run("ours", "b", [0, 1])
    for doc, px in ((strong, 2.0), (weak, 5.0)):
        for i, case in enumerate(doc["cases"]):
            case["traj_l1_px"] = px + 0.1 * i
    line = ordering_line("full", strong, "point", weak)
    assert line.startswith("full >= point: success 80.0 vs 20.0 % holds (paired 6 / 0, p = 0.031)")
    assert "trajectory L1 3.50 vs 3.50 px holds, paired difference -3.00 +- 0.00 px" in line
    assert line.endswith(
        "(object tracked in 0.90 vs 0.90 of the frames; the replayed object's path 2.25 vs 2.25 px)"
    )
    near = ordering_line("point", weak, "first-frame", run("ours", "c", [0]))
    assert "holds (paired 1 / 0, p = 1, not told from chance)" in near
    assert "does not hold" in ordering_line("first-frame", weak, "full", strong)
