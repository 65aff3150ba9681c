"""``report --table``: the paper's Table 1 shape, paired tests against ours, Markdown and LaTeX."""

from __future__ import annotations

import json

import pytest

from d2a_bench.cli import main
from d2a_bench.evaluation.paper_table import latex_escape, latex_table, markdown_table, table_rows
from d2a_bench.evaluation.report import SCHEMA


def run(method: str, label: str, wins: list[int], *, depth: bool = True, **config: object) -> dict:
    """A results document of 10 cases where the seeds in ``wins`` succeed."""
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
        "depth_ssim": 0.93 if depth else None,
        "depth_psnr_db": 26.0 if depth else None,
        "cases": [{"seed": s, "success": s in wins} for s in range(10)],
    }


def test_rows_are_paired_with_the_first_ours_run_and_twins_are_told_apart():
    runs = [
        run("tora-sim", "Tora (re-implementation) 100% & co_", [0, 1], depth=False),
        run("ours", "ours: full", list(range(8)), checkpoint="aaa", steps=1),
        run("ours", "ours: full", [0, 1, 2, 9], checkpoint="bbb", steps=1),
    ]
    rows = table_rows(runs)
    assert [r.reference for r in rows] == [False, True, False]
    assert (rows[0].only_reference, rows[0].only_this) == (6, 0) and rows[0].p_value == pytest.approx(2 / 64)
    assert (rows[2].only_reference, rows[2].only_this) == (5, 1)
    assert rows[1].label == "ours: full [checkpoint aaa]" and rows[2].label == "ours: full [checkpoint bbb]"
    text = markdown_table(rows)
    assert "Bg. cons." not in text.splitlines()[0] and "Left out, no row has them: Bg. cons. (CLIP)" in text
    assert "| 80.0 (49.0-94.3) | reference |" in text and "| 6 / 0, p = 0.031 |" in text
    assert "| n/a | n/a | 20.0" in text, "the RGB-only row has no depth figures"
    tex = latex_table(rows, caption="Table 1")
    assert r"Tora (re-implementation) 100\% \& co\_" in tex and r"80.0 (49.0--94.3)" in tex
    assert tex.count(r"\\") >= 4 and r"$p$ = 0.031" in tex and tex.startswith(r"\begin{table*}")


def test_latex_escape_leaves_ordinary_text_alone():
    assert latex_escape("ours: Draw2Act (full)") == "ours: Draw2Act (full)"
    assert latex_escape("50% of a_b #1 {x} $") == r"50\% of a\_b \#1 \{x\} \$"


def test_the_command_writes_both_tables_and_refuses_a_reference_not_given(tmp_path, capsys):
    folders = []
    for name, doc in (("a", run("ours", "ours", [0, 1, 2])), ("b", run("first-frame", "ff", [0]))):
        (tmp_path / name).mkdir()
        (tmp_path / name / "results.json").write_text(json.dumps(doc))
        folders.append(str(tmp_path / name))
    out = tmp_path / "table"
    assert main(["report", *folders, "--table", "--out", str(out), "--reference", folders[1]]) == 0
    printed = capsys.readouterr().out
    assert "| ff |" in printed and "reference |" in printed and r"\begin{tabular}" in printed
    assert (out / "table.md").read_text().startswith("| Method |") and (out / "table.tex").is_file()
    assert main(["report", *folders, "--table", "--reference", str(tmp_path)]) == 2
    assert "not one of the runs" in capsys.readouterr().err
