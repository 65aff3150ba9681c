"""Cases: the record, the d2a folder format, the baselines' formats, and export-cases."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from d2a_bench.cases import layout as L
from d2a_bench.cases.export import export_cases
from d2a_bench.cases.formats import FORMATS, parse_formats, write_formats
from d2a_bench.cases.io import read_case, write_case
from d2a_bench.cli import main
from d2a_bench.conditioning.case import Case, case_from_episode
from d2a_bench.conditioning.trajectory_ops import resample
from d2a_bench.dataset.reader import iter_episodes
from d2a_bench.errors import DatasetError, InvalidArgumentError

ENV = "D2A-PickPlace-v0"


@pytest.fixture(scope="module")
def case(small_dataset) -> Case:
    episode = next(iter_episodes(small_dataset))
    return case_from_episode(episode, "case_0000")[0]


def test_a_case_holds_no_simulator_state(case):
    """A Case has images, prompt, trajectory and camera, but no seed or simulator handle."""
    fields = {f.name for f in dataclasses.fields(Case)}
    assert not {"seed", "env", "model", "data", "layout"} & fields
    assert case.trajectory.shape == (case.n_frames, 3)
    assert case.mask.any() and case.first_rgb.shape == (128, 128, 3)


def test_a_case_rejects_inconsistent_inputs(case):
    """An empty mask or a trajectory of the wrong length cannot make a Case."""
    with pytest.raises(InvalidArgumentError, match="mask is empty"):
        dataclasses.replace(case, mask=np.zeros_like(case.mask))
    with pytest.raises(InvalidArgumentError, match="frames"):
        dataclasses.replace(case, trajectory=case.trajectory[:10])


def test_case_folder_round_trip(case, tmp_path):
    """Writing a case and reading it back gives the same inputs (depth to the millimetre)."""
    write_case(tmp_path, case)
    back = read_case(tmp_path)
    np.testing.assert_array_equal(back.first_rgb, case.first_rgb)
    np.testing.assert_array_equal(back.mask, case.mask)
    np.testing.assert_allclose(back.trajectory, case.trajectory, atol=1e-4)
    near = case.first_depth_m < 60
    assert np.abs(back.first_depth_m[near] - case.first_depth_m[near]).max() <= 0.0005 + 1e-6
    assert back.prompt == case.prompt
    for name, image in case.references.items():
        np.testing.assert_array_equal(back.references[name], image)
    doc = json.loads((tmp_path / "trajectory.json").read_text())
    assert "top-left" in doc["conventions"]


@pytest.mark.parametrize("name", list(FORMATS))
def test_baseline_formats_round_trip_within_a_pixel(case, tmp_path, name):
    """A known trajectory, written in a baseline's format and read back its way, moves less than a pixel."""
    fmt = FORMATS[name]
    write_formats(case, tmp_path, [name])
    folder = tmp_path / name
    assert (folder / "README.txt").is_file()
    back = fmt.read(folder, case.width, case.height)
    expected = resample(case.trajectory, fmt.frames)
    assert back.shape[0] == fmt.frames
    assert np.abs(back[:, :2] - expected[:, :2]).max() < 1.0
    if back.shape[1] == 3:  # LeviTor carries depth: smaller = nearer, as ours
        np.testing.assert_allclose(back[:, 2], expected[:, 2], atol=1e-3)


def test_draganything_json_has_its_layout(case, tmp_path):
    """demo.json maps an id to a mask file name and a list of [x, y] points."""
    write_formats(case, tmp_path, ["draganything"])
    data = json.loads((tmp_path / "draganything" / "demo.json").read_text())
    (entry,) = data.values()
    assert (tmp_path / "draganything" / entry["mask_name"]).is_file()
    assert all(len(p) == 2 for p in entry["trajectory"])
    assert (tmp_path / "draganything" / "demo.jpg").is_file()


def test_unknown_format_is_rejected():
    """--format accepts the known names, comma lists and 'all'; anything else is named in the error."""
    assert parse_formats(["tora,levitor", "tora"]) == ["tora", "levitor"]
    assert parse_formats(["all"]) == list(FORMATS)
    with pytest.raises(InvalidArgumentError, match="unknown --format 'sora'"):
        parse_formats(["sora"])


def test_export_writes_cases_index_and_docs(tmp_path):
    """export-cases writes one folder per case, cases.json with the replay seeds, FORMAT.md and a legend."""
    out = tmp_path / "cases"
    index = export_cases(ENV, 2, 300, out, ["all"], progress=False)
    assert [c["seed"] for c in index["cases"]] == [300, 301]
    assert json.loads((out / L.INDEX_FILE).read_text())["n_cases"] == 2
    doc = (out / L.FORMAT_FILE).read_text()
    assert "rgb.mp4" in doc and "depth.npz" in doc and "49 frames" in doc
    assert (out / L.COLOURBAR_FILE).is_file()
    for c in index["cases"]:
        folder = out / c["path"]
        assert read_case(folder).case_id == c["case_id"]
        assert all((folder / f).is_dir() for f in FORMATS)
    # A re-run finds everything done and changes nothing.
    stamp = (out / "case_0000" / "first_frame.png").stat().st_mtime_ns
    export_cases(ENV, 2, 300, out, ["all"], progress=False)
    assert (out / "case_0000" / "first_frame.png").stat().st_mtime_ns == stamp


def test_export_refuses_a_folder_with_other_files(tmp_path):
    """An output folder that already holds other files is left alone."""
    (tmp_path / "mine.txt").write_text("x")
    with pytest.raises(DatasetError, match="not empty"):
        export_cases(ENV, 1, 0, tmp_path, progress=False)


def test_export_cases_cli_with_a_suite(tmp_path, capsys):
    """--suite reads its env, seed and size from a benchmarks file; mixing it with --episodes is refused."""
    bench = tmp_path / "b.yaml"
    bench.write_text(
        "schema: d2a-bench/benchmarks/1\nsuites:\n  tiny: {env: D2A-PickPlace-v0, seed: 7000, episodes: 1}\n"
    )
    out = tmp_path / "c"
    assert main(["export-cases", "--suite", "tiny", "--benchmarks", str(bench), "--out", str(out)]) == 0
    assert "1 cases" in capsys.readouterr().out
    assert json.loads((out / L.INDEX_FILE).read_text())["suite"] == "tiny"
    assert main(["export-cases", "--suite", "tiny", "--episodes", "3", "--out", str(tmp_path / "d")]) == 2
    assert "not both" in capsys.readouterr().err
    assert main(["export-cases", "--episodes", "1", "--format", "sora", "--out", str(tmp_path / "e")]) == 2


def test_export_is_resumable_after_a_lost_case(tmp_path):
    """A case folder lost after a crash is regenerated on the next run, identically."""
    out = tmp_path / "cases"
    export_cases(ENV, 2, 400, out, progress=False)
    before = (out / "case_0001" / "trajectory.json").read_text()
    import shutil

    shutil.rmtree(out / "case_0001")
    (out / L.INDEX_FILE).unlink()
    export_cases(ENV, 2, 400, out, progress=False)
    assert (out / "case_0001" / "trajectory.json").read_text() == before
    assert Path(out / "case_0000" / "case.json").is_file()


def test_case_set_of_an_export_ties_videos_to_their_cases(tmp_path):
    """cases.json names env and seeds; a prefix of its cases is accepted, other cases are refused."""
    from d2a_bench.cases.index import read_case_set

    out = tmp_path / "cases"
    export_cases(ENV, 2, 500, out, progress=False)
    found = read_case_set(out)
    assert found is not None and (found.env_id, found.base_seed, found.n_cases) == (ENV, 500, 2)
    found.check_request(ENV, 1, 500, "the videos")
    for episodes, seed in ((3, 500), (2, 501)):
        with pytest.raises(InvalidArgumentError, match=r"seeds 500\.\.501 .*but the run asks for"):
            found.check_request(ENV, episodes, seed, "the videos")
    assert read_case_set(tmp_path) is None
    (tmp_path / L.INDEX_FILE).write_text('{"schema": "other"}')
    with pytest.raises(DatasetError, match=r"not the cases\.json"):
        read_case_set(tmp_path)
