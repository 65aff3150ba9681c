"""The command line: exit codes and messages a user sees."""

from __future__ import annotations

import pytest

from d2a_bench.cli import main


def test_generate_validate_preview(tmp_path, capsys):
    """generate, validate and preview run end to end and say where things went."""
    out = tmp_path / "ds"
    assert main(["generate", "--episodes", "2", "--seed", "5", "--out", str(out)]) == 0
    assert "2 episodes" in capsys.readouterr().out
    assert main(["validate", str(out)]) == 0
    assert main(["preview", str(out), "--out", str(tmp_path / "pv")]) == 0
    assert (tmp_path / "pv" / "contact_sheet.png").stat().st_size > 1000
    assert (tmp_path / "pv" / "episodes.gif").stat().st_size > 1000


def test_validate_fails_on_broken_data(small_dataset, tmp_path, capsys):
    """validate exits 1 and names the broken file."""
    import shutil

    root = tmp_path / "copy"
    shutil.copytree(small_dataset, root)
    victim = root / "episode_000000" / "episode.json"
    victim.write_text(victim.read_text().replace('"seed": 100', '"seed": 7'))
    assert main(["validate", str(root)]) == 1
    assert str(victim) in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["generate", "--env", "D2A-Nope-v0", "--episodes", "1", "--out", "x"],
            "known ids: D2A-PickPlace",
        ),
        (["generate", "--episodes", "-2", "--out", "x"], "--episodes must be an integer >= 1"),
        (
            ["generate", "--episodes", "2", "--seed", "-1", "--out", "x"],
            "--seed must be an integer >= 0",
        ),
        (["validate", "/nonexistent/ds"], "not a d2a-bench dataset"),
        (["check", "--suite", "smoke", "--benchmarks", "nope.yaml"], "nope.yaml: no such file"),
        (["evaluate", "--method", "first-frame", "--seed", "3", "--out", "r"], "--seed needs --episodes"),
    ],
)
def test_bad_input_gets_a_message_and_exit_2(tmp_path, monkeypatch, capsys, argv, message):
    """Bad input is a one-line error and exit status 2, never a traceback."""
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_non_integer_count_is_an_argparse_error(capsys):
    """A count that is not an integer is refused by the parser."""
    with pytest.raises(SystemExit) as exc:
        main(["generate", "--episodes", "two", "--out", "x"])
    assert exc.value.code == 2
    assert "invalid int value" in capsys.readouterr().err


def test_preview_shows_up_to_eight_episodes_by_default(small_dataset, tmp_path):
    """preview draws one row per episode: all of a small dataset's (3 here), at most 8."""
    from PIL import Image

    assert main(["preview", str(small_dataset), "--out", str(tmp_path / "pv")]) == 0
    one = tmp_path / "one"
    assert main(["preview", str(small_dataset), "--out", str(one), "--episodes", "1"]) == 0
    rows = (
        Image.open(tmp_path / "pv" / "contact_sheet.png").height
        / Image.open(one / "contact_sheet.png").height
    )
    assert rows == 3


def test_envs_lists_the_registered_ids(capsys):
    """`d2a-bench envs` names every registered env."""
    assert main(["envs"]) == 0
    out = capsys.readouterr().out
    assert "D2A-PickPlace-v0: 128x128" in out and "D2A-PickPlace-320-v0: 320x320" in out


def test_training_commands_run_a_step_into_a_new_folder(small_dataset, tmp_path, capsys):
    """train-policy and train-generator (the shipped configs) take one step each and write their
    checkpoints into folders that did not exist; the generator then resumes onto a second step."""
    policy = tmp_path / "new" / "policy.pt"
    argv = ["--data", str(small_dataset), "--steps", "1", "--ae-steps", "1"]
    assert main(["train-policy", *argv, "--out", str(policy), "--variant", "rgb"]) == 0
    assert policy.is_file() and "1 steps" in capsys.readouterr().out
    generator = tmp_path / "deeper" / "dir" / "gen.pt"
    assert main(["train-generator", *argv, "--out", str(generator), "--device", "cpu"]) == 0
    assert generator.is_file() and generator.with_name("gen.autoencoder.pt").is_file()
    ae_from = ["--autoencoder-from", str(generator)]
    again = [*argv[:3], "2", *argv[4:], "--out", str(generator), *ae_from]
    assert main(["train-generator", *again]) == 0
    assert "full generator, 2 steps" in capsys.readouterr().out


def test_minari_export_without_the_extra_names_it(monkeypatch, tmp_path, capsys):
    """export-dataset --format minari without Minari installed: exit 2 and one line naming the extra."""
    import sys

    monkeypatch.setitem(sys.modules, "minari", None)  # import minari now raises ImportError
    argv = ["export-dataset", str(tmp_path), "--format", "minari", "--name", "d2a/pickplace/x-v0"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install 'd2a-bench[minari]'" in err[0]


# -- bad input, tried as a new user would (issue 44) -----------------------------------------


@pytest.mark.parametrize(
    "argv",
    [
        ["train-policy", "--steps", "0"],
        ["train-policy", "--steps", "-3"],
        ["train-policy", "--ae-steps", "-1"],
        ["train-policy", "--threads", "0"],
        ["train-generator", "--steps", "-1"],
        ["train-generator", "--sample-steps", "0"],
        ["train-generator", "--batch", "0"],
        ["train-generator", "--threads", "0"],
        ["train-generator", "--widths", "32,abc"],
        ["train-generator", "--blocks", "0"],
    ],
)
def test_a_count_below_one_is_refused_before_training(small_dataset, tmp_path, capsys, argv):
    """Counts of 0 or below exit 2 at once with the flag named, and write no checkpoint."""
    out = tmp_path / "model.pt"
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--data", str(small_dataset), "--out", str(out)])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and f"argument {argv[1]}" in err and "Traceback" not in err
    assert not any(tmp_path.iterdir())


def test_training_settings_refuse_counts_below_one_in_python_too():
    """The library's configs refuse them as well, so a script cannot write an untrained checkpoint."""
    from d2a_bench.errors import InvalidArgumentError
    from d2a_bench.generator.configuration_generator import GeneratorTrainConfig
    from d2a_bench.policy.configuration_policy import TrainConfig

    for make, name in ((TrainConfig, "steps"), (TrainConfig, "ae_steps"), (GeneratorTrainConfig, "batch")):
        with pytest.raises(InvalidArgumentError, match=name):
            make(**{name: 0})


def test_an_untrained_policy_checkpoint_is_refused_by_evaluate(tmp_path, capsys):
    """A policy checkpoint with no policy steps is an error, not a 0 % score."""
    from d2a_bench.checkpoint_io import load_checkpoint, save_checkpoint
    from d2a_bench.policy.inference import resolve_policy

    ckpt = load_checkpoint(resolve_policy("rgb"))
    ckpt["state"] = {**ckpt["state"], "stage": "autoencoder", "step": 0}
    save_checkpoint(tmp_path / "untrained.pt", ckpt)
    argv = ["evaluate", "--method", "first-frame", "--episodes", "1", "--out", str(tmp_path / "r")]
    assert main([*argv, "--policy", str(tmp_path / "untrained.pt")]) == 2
    assert "untrained policy" in capsys.readouterr().err and not (tmp_path / "r").exists()


@pytest.mark.parametrize("command", ["train-policy", "train-generator"])
def test_a_folder_as_out_is_refused_before_training(small_dataset, tmp_path, capsys, command):
    """--out names the checkpoint file: a folder is refused at once and nothing is left behind."""
    folder = tmp_path / "runs"
    folder.mkdir()
    argv = [command, "--data", str(small_dataset), "--out", str(folder), "--steps", "1", "--ae-steps", "1"]
    assert main(argv) == 2
    assert "is a folder" in capsys.readouterr().err and not any(folder.iterdir())
    assert main([*argv[:4], str(tmp_path / "new") + "/", *argv[5:]]) == 2


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["steps=abc"], "the ours method's steps is a whole number, got 'abc'"),
        (["steps=0"], "the ours method's steps must be at least 1"),
        (["bogus=1"], "method 'ours' has no option 'bogus'; its options: variant, checkpoint, steps"),
    ],
)
def test_a_bad_method_option_is_one_line(tmp_path, capsys, options, message):
    """A bad --method-option value or key: exit 2 and a line naming the valid form or keys."""
    argv = ["evaluate", "--method", "ours", "--episodes", "1", "--out", str(tmp_path / "r")]
    assert main([*argv, *(f"--method-option={o}" for o in options)]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_a_refused_evaluate_leaves_nothing_in_the_way(tmp_path, capsys):
    """An unknown env is refused before --out is claimed, so the corrected command runs there."""
    out = tmp_path / "r"
    argv = ["evaluate", "--method", "first-frame", "--episodes", "1", "--out", str(out), "--no-videos"]
    assert main([*argv, "--env", "Nope-v0"]) == 2 and not out.exists()
    assert "unknown env id 'Nope-v0'" in capsys.readouterr().err
    assert main(argv) == 0 and (out / "results.json").is_file()


def test_release_claim_takes_back_only_an_empty_claim(tmp_path):
    """A failed run's fresh folder goes; a folder with anything else in it stays."""
    from d2a_bench.outdir import claim, release_claim

    claim(tmp_path / "a", "id.json", {"x": 1}, "evaluation")
    (tmp_path / "a" / "shards").mkdir()
    release_claim(tmp_path / "a", "id.json")
    assert not (tmp_path / "a").exists()
    claim(tmp_path / "b", "id.json", {"x": 1}, "evaluation")
    (tmp_path / "b" / "kept.jsonl").write_text("{}")
    release_claim(tmp_path / "b", "id.json")
    assert (tmp_path / "b" / "id.json").is_file()


def test_the_top_level_help_is_for_users(capsys):
    """--help describes the tool, lists every method name, and every default is a value."""
    with pytest.raises(SystemExit):
        main(["--help"])
    top = " ".join(capsys.readouterr().out.split())
    assert "benchmark for trajectory-conditioned robot video generation" in top and "``" not in top
    for command, wanted in (("evaluate", ("ours", "mismatched", "first-frame")), ("train-policy", ("1500",))):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        text = " ".join(capsys.readouterr().out.split())
        assert all(w in text for w in wanted) and "TrainConfig." not in text
    with pytest.raises(SystemExit):
        main(["train-generator", "--help"])
    assert "GeneratorTrainConfig." not in capsys.readouterr().out


def test_export_cases_names_its_format_file_once_slashed(tmp_path, capsys):
    """A trailing slash on --out does not double in the printed path."""
    assert main(["export-cases", "--episodes", "1", "--seed", "5", "--out", f"{tmp_path}/cases/"]) == 0
    out = capsys.readouterr().out
    assert f"{tmp_path}/cases/FORMAT.md" in out and "//" not in out


@pytest.mark.parametrize(
    ("victim", "damage"),
    [
        ("dataset.json", "truncate"),
        ("episode_000000/checksums.json", "truncate"),
        ("episode_000000/checksums.json", "delete"),
    ],
)
def test_validate_finds_a_broken_identity_or_checksum_file(small_dataset, tmp_path, capsys, victim, damage):
    """What generate resumes from is checked too: a truncated or deleted file is BROKEN, exit 1."""
    import shutil

    root = tmp_path / "copy"
    shutil.copytree(small_dataset, root)
    path = root / victim
    if damage == "delete":
        path.unlink()
    else:
        path.write_text(path.read_text()[:40])
    assert main(["validate", str(root)]) == 1
    assert f"BROKEN {path}" in capsys.readouterr().out


def test_a_stray_depth_file_is_refused_in_one_line(exported_with_videos, tmp_path, capsys):
    """One case folder with depth among RGB-only ones: refused up front, naming it and the choice."""
    import shutil

    import numpy as np

    videos = tmp_path / "videos"
    shutil.copytree(exported_with_videos, videos)
    np.savez(videos / "case_0001" / "depth.npz", depth_m=np.ones((49, 128, 128), np.float32))
    argv = ["evaluate", "--method", "external", "--videos", str(videos), "--out", str(tmp_path / "r")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "1 of 2 case folders hold a depth video" in err and "case_0001" in err and "depth=no" in err
    assert main([*argv, "--method-option", "depth=no", "--no-videos"]) == 0


def test_errored_external_cases_fail_the_command_and_say_why(exported_with_videos, tmp_path, capsys):
    """A case without its video errors: exit 1, and the reason printed, not only counted."""
    import shutil

    videos = tmp_path / "videos"
    shutil.copytree(exported_with_videos, videos)
    (videos / "case_0001" / "rgb.mp4").unlink()
    argv = ["evaluate", "--method", "external", "--videos", str(videos), "--out", str(tmp_path / "r")]
    assert main([*argv, "--no-videos"]) == 1
    captured = capsys.readouterr()
    assert "ERROR case case_0001" in captured.out and "no video at" in captured.out
    assert "1 of 2 case(s) errored" in captured.err


def test_negative_external_depth_errors_its_case(exported_with_videos, tmp_path, capsys):
    """Depth below zero is a broken file: that case errors, with the reason."""
    import shutil

    import numpy as np

    videos = tmp_path / "videos"
    shutil.copytree(exported_with_videos, videos)
    for name in ("case_0000", "case_0001"):
        np.savez(videos / name / "depth.npz", depth_m=np.full((49, 128, 128), -1.0, np.float32))
    argv = ["evaluate", "--method", "external", "--videos", str(videos), "--out", str(tmp_path / "r")]
    assert main([*argv, "--no-videos"]) == 1
    assert "depth pixels are negative or not finite" in capsys.readouterr().out


def test_videos_without_cases_json_say_what_is_missing(exported_with_videos, tmp_path, capsys):
    """external without --suite/--episodes and no cases.json: the message names the file."""
    import shutil

    videos = tmp_path / "videos"
    shutil.copytree(exported_with_videos, videos)
    (videos / "cases.json").unlink()
    argv = ["evaluate", "--method", "external", "--videos", str(videos), "--out", str(tmp_path / "r")]
    assert main(argv) == 2
    assert "has no cases.json" in capsys.readouterr().err
