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
