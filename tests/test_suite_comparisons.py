"""Issue 47's drivers: ``benchmarks/mix_rows.py`` and ``benchmarks/suite_comparisons.py``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).parents[1] / "benchmarks"


@pytest.fixture(scope="module")
def scripts():
    sys.path.insert(0, str(BENCH))
    try:
        import mix_rows
        import suite_comparisons
    finally:
        sys.path.remove(str(BENCH))
    return mix_rows, suite_comparisons


def test_every_rows_commands_parse_and_name_a_registered_variant(scripts):
    """The rows' train command lines are ones ``d2a-bench`` accepts, every row names a variant of
    the registry with the modality its judge reads, and only the judge swap trains nothing."""
    from d2a_bench.cli import build_parser
    from d2a_bench.generator.variants import VARIANTS

    mix_rows, comparisons = scripts
    args = argparse.Namespace(
        data="data/mix2000",
        val="data/mixval100",
        work="w",
        steps=14000,
        val_cases=40,
        val_every=None,
        restart_from=None,
    )
    for name, row in mix_rows.ROWS.items():
        assert row.variant in VARIANTS and row.judge in ("rgb", "rgbd")
        parsed = build_parser().parse_args(mix_rows.train_argv(args, name))
        assert parsed.variant == row.variant and parsed.steps == 14000
        assert parsed.val_every == (1000 if name == "full" else 2000)
        assert VARIANTS[row.variant].depth or row.judge == "rgb"
        assert row.trains == (name != "full-rgb-judge")
    assert mix_rows.checkpoint(args, "full-rgb-judge") == mix_rows.checkpoint(args, "full")
    restarted = argparse.Namespace(**{**vars(args), "restart_from": "r.release.pt"})
    assert build_parser().parse_args(mix_rows.train_argv(restarted, "point")).restart_from == "r.release.pt"
    claimed = comparisons.DEPTH_ROWS + comparisons.FLAT_ROWS + comparisons.TABLE3 + comparisons.BASELINES
    assert set(claimed) <= set(mix_rows.ROWS)


def test_a_row_is_scored_with_its_work_checkpoint_else_its_kept_release(scripts, tmp_path, monkeypatch):
    """The work folder lost after a row completed: the row (and its judge swap) reads the float16
    release kept beside its results; a row with neither has no weights to score."""
    mix_rows, _ = scripts
    monkeypatch.setattr(mix_rows, "RESULTS", tmp_path / "results")
    args = argparse.Namespace(work=str(tmp_path / "work"))
    assert mix_rows.weights(args, "full") == tmp_path / "work" / "full.pt"  # neither: where it will be
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "full.release.pt").write_bytes(b"")
    assert mix_rows.weights(args, "full-rgb-judge") == tmp_path / "results" / "full.release.pt"
    (tmp_path / "work").mkdir()
    (tmp_path / "work" / "full.pt").write_bytes(b"")
    assert mix_rows.weights(args, "full") == tmp_path / "work" / "full.pt"
    assert mix_rows.weights(args, "point") == tmp_path / "work" / "point.pt"


def _run(successes: list[bool], seed0: int) -> dict:
    cases = [{"seed": seed0 + i, "success": ok} for i, ok in enumerate(successes)]
    return {"success_rate": sum(successes) / len(successes), "cases": cases}


def test_the_ship_rule_follows_standards_floor_the_baselines_on_heights_and_the_new_suites(scripts):
    """full ships only at >= 88 % of standard and unbeaten on heights; undecided while a baseline
    is missing; full-displacement's weights ship only when it beats full pooled over the new
    suites and loses on none."""
    _, comparisons = scripts
    suites = {s: 1_000_000 * (k + 2) for k, s in enumerate(comparisons.SUITES)}
    good = [True] * 90 + [False] * 10
    rows = {"standard": {"full": _run(good, suites["standard"])}}
    rows["heights"] = {"full": _run([True] * 50 + [False] * 50, suites["heights"])}
    shipped = {"standard": _run([True] * 91 + [False] * 9, suites["standard"])}
    text = comparisons.ship_rule(rows, shipped)
    assert "undecided: tora-sim, motionctrl-sim, draganything-sim, levitor-sim" in text
    assert "standard: full 90/100" in text and "shipped-ours" in text
    for base in comparisons.BASELINES:  # one baseline ties, the others trail
        tied = base == "tora-sim"
        rows["heights"][base] = _run(
            [True] * (50 if tied else 20) + [False] * (50 if tied else 80), suites["heights"]
        )
    assert "verdict: full on the mix ships" in comparisons.ship_rule(rows, shipped)
    # A baseline 30 cases ahead on heights: beaten, whatever standard says.
    rows["heights"]["levitor-sim"] = _run([True] * 80 + [False] * 20, suites["heights"])
    text = comparisons.ship_rule(rows, shipped)
    assert "beaten by levitor-sim" in text and "verdict: full on the mix does not ship" in text
    rows["heights"]["levitor-sim"] = _run([False] * 100, suites["heights"])
    rows["standard"]["full"] = _run([True] * 87 + [False] * 13, suites["standard"])
    assert "floor 88 % missed" in comparisons.ship_rule(rows, shipped)
    # full-displacement: ahead on every new suite ships; behind on one (p < 0.05) does not.
    assert "not measured on every new suite yet" in comparisons.ship_rule(rows, shipped)
    for suite in comparisons.NEW_SUITES:
        rows.setdefault(suite, {})["full"] = _run([True] * 50 + [False] * 50, suites[suite])
        rows[suite]["full-displacement"] = _run([True] * 60 + [False] * 40, suites[suite])
    assert "its weights ship too" in comparisons.ship_rule(rows, shipped)
    rows["hard"]["full-displacement"] = _run([False] * 100, suites["hard"])
    text = comparisons.ship_rule(rows, shipped)
    assert "loses to full on hard" in text and "its weights do not ship" in text


def test_the_summary_table_pairs_each_row_with_full_on_each_suite(scripts):
    """One line a row: success and interval on each suite it has, the paired counts against
    full's cases there, its steps and CPU minutes; a judge swap names the weights it reads."""
    _, comparisons = scripts

    def doc(successes, record):
        run = _run(successes, 2_000_000)
        return {
            **run,
            "env_id": "D2A-PickPlace-v0",
            "method_label": f"run {sum(successes)}",
            "success_ci95": (0.5, 0.9),
            **record,
        }

    train = {"ablation": {"steps": 14000, "denoiser_cpu_min": 358.4}}
    rows = {
        "standard": {
            "full": doc([True] * 9 + [False], train),
            "tora-sim": doc([False] * 8 + [True] * 2, train),
            "full-rgb-judge": doc([True] * 10, {"ablation": {"steps": 14000, "weights_of": "full"}}),
        }
    }
    lines = comparisons.summary_table(rows).splitlines()
    assert lines[0].startswith("| row (judge) | standard | heights |")
    full, tora, swap = lines[2], lines[3], lines[4]
    assert full.startswith("| `full` (RGB-D) | 90 (50-90) |") and full.endswith("| 14000 | 358 |")
    assert "| 20 (50-90); 8 / 1, p = 0.039 |" in tora and tora.startswith("| `tora-sim` (RGB)")
    assert swap.endswith("| 14000 | full's weights |") and "0 / 1, p = 1 |" in swap


@pytest.mark.parametrize(
    ("script", "argv", "said"),
    [
        ("mix_rows.py", ["--steps", "0", "status"], "--steps must be at least 1, not 0"),
        ("mix_rows.py", ["--val-cases", "-2", "status"], "--val-cases must be at least 1, not -2"),
        ("mix_rows.py", ["score", "full", "--restart-from", "r.pt"], "train or queue, one row"),
        ("mix_rows.py", ["train", "--restart-from", "r.pt"], "train or queue, one row"),
        ("mix_rows.py", ["train", "point", "--restart-from", "no.pt"], "no.pt: not a release file"),
        ("suite_comparisons.py", ["--results", "no/such/folder"], "is not a folder"),
    ],
)
def test_the_drivers_refuse_bad_input_in_one_line(tmp_path, script, argv, said):
    import subprocess

    done = subprocess.run(
        [sys.executable, str(BENCH / script), *argv], capture_output=True, text=True, cwd=tmp_path
    )
    assert done.returncode == 2 and said in done.stderr.strip().splitlines()[-1]
