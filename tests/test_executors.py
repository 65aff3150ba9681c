"""Executors: shard plans, the local pool and Ray give the same bytes, lost workers, bad addresses."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import socket
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

from d2a_bench.cli import main
from d2a_bench.dataset.generate import generate_dataset
from d2a_bench.dataset.validate import validate_dataset
from d2a_bench.errors import ExecutorError, InvalidArgumentError, MissingExtraError
from d2a_bench.evaluation.report import without_run_fields
from d2a_bench.evaluation.runner import SHARDS_DIR, evaluate
from d2a_bench.executors import Shard, make_executor, plan_shards
from d2a_bench.executors.ray_cluster import check_answers

ENV = "D2A-PickPlace-v0"
CASE_SEED = 3_100_000
RAY_TEST_LIMIT_S = 240
"""No Ray test may run longer than this (SIGALRM ends it)."""

PLUGIN = '''
import os
import signal

from d2a_bench.methods.builtin import FirstFrame


class SuddenDeath(FirstFrame):
    """first-frame, except that the first process to reach case 1 dies there (SIGKILL)."""

    name = "sudden-death"

    def __init__(self, marker):
        self.marker = marker

    def config(self):
        return {"marker": self.marker}

    def generate(self, case, truth=None):
        if case.case_id == "case_0001" and not os.path.exists(self.marker):
            with open(self.marker, "w") as f:
                f.write(str(os.getpid()))
            os.kill(os.getpid(), signal.SIGKILL)
        return super().generate(case, truth)
'''


def _tree(root: Path, skip: tuple[str, ...] = ()) -> dict[str, str]:
    """sha256 of every file under ``root`` by relative path."""
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file() and p.name not in skip
    }


def _leftovers(root: Path) -> list[Path]:
    return [p for p in root.rglob("*") if ".tmp-" in p.name]


def test_shards_are_aligned_blocks_of_what_is_left():
    """Blocks of the shard size, aligned to multiples of it, without the finished indices."""
    assert plan_shards(range(7), 3) == [Shard((0, 1, 2)), Shard((3, 4, 5)), Shard((6,))]
    assert plan_shards([9, 1, 2, 5], 4) == [Shard((1, 2)), Shard((5,)), Shard((9,))]
    assert Shard((3, 4, 5)).label == "000003-000005"
    with pytest.raises(InvalidArgumentError, match="--shard-size"):
        plan_shards([1], 0)


def test_unknown_executor_and_local_address_are_refused():
    """Only local and ray exist, and --address belongs to ray."""
    with pytest.raises(InvalidArgumentError, match="known: local, ray"):
        make_executor("slurm")
    with pytest.raises(InvalidArgumentError, match="--executor ray"):
        make_executor("local", address="head:6379")


def test_gpu_generation_needs_ray(tmp_path):
    """--generation-gpus on the local pool is refused rather than ignored."""
    with pytest.raises(InvalidArgumentError, match="--generation-gpus needs --executor ray"):
        evaluate("first-frame", tmp_path / "r", env_id=ENV, episodes=1, seed=CASE_SEED, generation_gpus=1.0)
    with pytest.raises(InvalidArgumentError, match=">= 0"):
        evaluate("first-frame", tmp_path / "s", env_id=ENV, episodes=1, seed=CASE_SEED, generation_gpus=-1.0)


def test_ray_without_the_extra_names_it(monkeypatch, tmp_path, capsys):
    """--executor ray without Ray installed says which extra to install, and records no episode."""
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray now raises ImportError
    with pytest.raises(MissingExtraError, match=r"pip install 'd2a-bench\[ray\]'"):
        make_executor("ray")
    out = tmp_path / "ds"
    code = main(["generate", "--episodes", "1", "--out", str(out), "--executor", "ray"])
    assert code == 2
    assert "d2a-bench[ray]" in capsys.readouterr().err
    assert not list(out.glob("episode_*"))


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_an_address_that_refuses_fails_at_once():
    """Nothing listening: a clear error naming the address, in well under a second."""
    port = _closed_port()
    start = time.monotonic()
    with pytest.raises(ExecutorError, match=rf"no Ray cluster answers at 127.0.0.1:{port}.*ray start --head"):
        check_answers(f"127.0.0.1:{port}", timeout_s=5)
    assert time.monotonic() - start < 1


def test_an_address_that_never_answers_fails_after_the_timeout():
    """A host that accepts but stays silent (a hung head) is given up after the timeout."""
    with socket.socket() as silent:
        silent.bind(("127.0.0.1", 0))
        silent.listen()  # the kernel completes the handshake; nobody ever replies
        port = silent.getsockname()[1]
        start = time.monotonic()
        with pytest.raises(ExecutorError, match=r"within 1 s"):
            check_answers(f"127.0.0.1:{port}", timeout_s=1)
        assert 0.9 < time.monotonic() - start < 5


def test_an_address_that_is_not_ray_is_named_so():
    """A server that answers but speaks no gRPC (here: an HTTP/1 server) is not taken for a Ray head."""
    from http.server import BaseHTTPRequestHandler, HTTPServer

    server = HTTPServer(("127.0.0.1", 0), BaseHTTPRequestHandler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        with pytest.raises(ExecutorError, match="not as a Ray head"):
            check_answers(f"127.0.0.1:{server.server_port}", timeout_s=5)
    finally:
        server.shutdown()
    with pytest.raises(ExecutorError, match="HOST:PORT"):
        check_answers("no-port-here", timeout_s=1)


def test_the_cli_turns_a_dead_address_into_exit_2(tmp_path, capsys):
    """`generate --executor ray --address DEAD` exits 2 with the message and starts nothing."""
    pytest.importorskip("ray")  # without Ray the missing-extra message comes first (tested above)
    port = _closed_port()
    out = tmp_path / "ds"
    dead = ["--executor", "ray", "--address", f"127.0.0.1:{port}", "--connect-timeout", "2"]
    code = main(["generate", "--episodes", "1", "--out", str(out), *dead])
    assert code == 2
    assert f"no Ray cluster answers at 127.0.0.1:{port}" in capsys.readouterr().err


@pytest.fixture(scope="module")
def plugin_dir(tmp_path_factory) -> Path:
    """An installed-looking method plugin (``sudden-death``), importable by Ray's workers."""
    root = tmp_path_factory.mktemp("plugin")
    (root / "d2a_sudden_death.py").write_text(textwrap.dedent(PLUGIN))
    info = root / "d2a_sudden_death-0.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: d2a-sudden-death\nVersion: 0.0\n")
    (info / "entry_points.txt").write_text(
        "[d2a_bench.methods]\nsudden-death = d2a_sudden_death:SuddenDeath\n"
    )
    return root


@pytest.fixture(scope="module")
def local_ray(plugin_dir):
    """A private Ray instance on this machine (2 CPUs, loopback only), shut down after the module.

    It declares one GPU: Ray schedules by declared resources, so GPU-requesting tasks run here.
    """
    ray = pytest.importorskip("ray")
    sys.path.insert(0, str(plugin_dir))
    path = os.pathsep.join([str(plugin_dir), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    ray.init(
        num_cpus=2,
        num_gpus=1,
        object_store_memory=256 * 2**20,  # small: CI machines may have a small /dev/shm
        include_dashboard=False,
        log_to_driver=False,
        runtime_env={"env_vars": {"PYTHONPATH": path}},
    )
    yield ray
    ray.shutdown()
    sys.path.remove(str(plugin_dir))


@pytest.fixture
def bounded():
    """Ends a Ray test that runs past RAY_TEST_LIMIT_S instead of letting it hang CI."""

    def expire(*_: object) -> None:
        raise TimeoutError(f"a Ray test ran past {RAY_TEST_LIMIT_S} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.alarm(RAY_TEST_LIMIT_S)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, previous)


def test_default_shards_share_the_work_out(local_ray):
    """Ray gets about eight shards a worker (at most 10 items each); the local pool one item a task."""
    executor = make_executor("ray", 2)
    assert [executor.default_shard_size(n) for n in (1, 10, 100, 10_000)] == [1, 1, 7, 10]
    assert make_executor("ray").default_shard_size(40) == 3  # no cap: the cluster's 2 CPUs
    assert make_executor("local", 2).default_shard_size(10_000) == 1


def test_a_real_ray_head_passes_the_probe(local_ray):
    """The probe that refuses dead and foreign addresses accepts a live Ray head (its GCS)."""
    check_answers(local_ray.get_runtime_context().gcs_address, timeout_s=5)


def test_ray_writes_the_same_dataset_bytes_as_the_local_pool(local_ray, bounded, small_dataset, tmp_path):
    """`generate --executor ray`: every file equals the in-process run's, byte for byte."""
    out = tmp_path / "ray"
    ray_args = ["--executor", "ray", "--workers", "2", "--shard-size", "2"]
    assert main(["generate", "--episodes", "3", "--seed", "100", "--out", str(out), *ray_args]) == 0
    assert _tree(out) == _tree(small_dataset)


def test_gpu_tasks_the_cluster_cannot_hold_are_refused(local_ray, bounded, tmp_path):
    """Asking each generation task for more GPUs than the cluster has fails at once, not never."""
    with pytest.raises(ExecutorError, match=r"asks for 2 GPU\(s\), but the Ray cluster has 1"):
        evaluate(
            "first-frame",
            tmp_path / "run",
            env_id=ENV,
            episodes=1,
            seed=CASE_SEED,
            executor=make_executor("ray", 2),
            generation_gpus=2.0,
            progress=False,
        )


@pytest.mark.slow
def test_ray_scores_to_the_same_results_as_the_local_pool(local_ray, bounded, tmp_path):
    """Same results.json (less its timing fields), videos and pictures from Ray and from local workers.

    On Ray, generation runs as tasks holding half a GPU each (the instance's logical GPU),
    scoring as CPU tasks reading the videos back: the path a GPU cluster takes.
    """
    local, remote = tmp_path / "local", tmp_path / "ray"
    a = evaluate("oracle", local, env_id=ENV, episodes=3, seed=CASE_SEED, workers=2, progress=False)
    b = evaluate(
        "oracle",
        remote,
        env_id=ENV,
        episodes=3,
        seed=CASE_SEED,
        executor=make_executor("ray", 2),
        shard_size=2,
        generation_gpus=0.5,
        progress=False,
    )
    assert b["timing"]["executor"] == "ray" and a["timing"]["executor"] == "local"
    on_disk = [json.loads((d / "results.json").read_text()) for d in (local, remote)]
    assert json.dumps(without_run_fields(on_disk[0])) == json.dumps(without_run_fields(on_disk[1]))
    assert _tree(local / "videos") == _tree(remote / "videos")
    assert _tree(local / "side_by_side") == _tree(remote / "side_by_side")
    assert sorted(p.name for p in (remote / SHARDS_DIR).iterdir()) == [
        "cases-000000-000001.jsonl",
        "cases-000002-000002.jsonl",
    ]


@pytest.mark.slow
def test_a_worker_killed_mid_shard_costs_only_its_shard(local_ray, bounded, tmp_path):
    """SIGKILL in the middle of a shard: Ray redoes it, the run completes, nothing half-written stays."""
    marker = tmp_path / "killed.pid"
    out = tmp_path / "run"
    doc = evaluate(
        "sudden-death",
        out,
        env_id=ENV,
        episodes=3,
        seed=CASE_SEED,
        method_options={"marker": str(marker)},
        executor=make_executor("ray", 2),
        shard_size=2,
        progress=False,
    )
    assert marker.is_file(), "no worker was killed"
    assert int(marker.read_text()) != os.getpid()  # a Ray worker died, not this process
    assert doc["n_cases"] == 3 and doc["n_errors"] == 0
    reference = evaluate(
        "first-frame", tmp_path / "ff", env_id=ENV, episodes=3, seed=CASE_SEED, progress=False
    )
    for got, want in zip(doc["cases"], reference["cases"], strict=True):
        for key in ("seed", "success", "reason", "traj_l1_px", "replay_traj_l1_px", "depth_psnr_db"):
            assert got[key] == want[key], key
    assert _leftovers(out) == []
    records = [json.loads(line) for p in (out / SHARDS_DIR).iterdir() for line in p.read_text().splitlines()]
    assert sorted(r["index"] for r in records) == [0, 1, 2]


def test_a_killed_generation_worker_leaves_a_complete_dataset(local_ray, bounded, small_dataset, tmp_path):
    """A Ray worker killed while it writes an episode: the dataset still comes out whole and the same."""
    out = tmp_path / "ray"
    executor = make_executor("ray", 2)
    result: dict[str, object] = {}

    def run() -> None:
        try:
            result["manifest"] = generate_dataset(
                ENV, 3, 100, out, executor=executor, shard_size=3, progress=False
            )
        except BaseException as exc:  # re-raised below, in the test's thread
            result["error"] = exc

    thread = threading.Thread(target=run)
    thread.start()
    killed = None
    while thread.is_alive() and killed is None:
        for tmp in out.glob(".episode_*.tmp-*"):  # a worker is writing an episode right now
            pid = int(tmp.name.rsplit("-", 1)[1])
            if pid != os.getpid():
                os.kill(pid, signal.SIGKILL)
                killed = pid
                break
        time.sleep(0.002)
    thread.join()
    executor.close()
    if "error" in result:
        raise result["error"]  # type: ignore[misc]
    assert killed is not None, "the run finished before a writer could be killed"
    assert _leftovers(out) == []
    assert validate_dataset(out, progress=False).ok
    assert _tree(out) == _tree(small_dataset)


@pytest.mark.slow
def test_killing_the_parent_ends_its_local_workers_quietly(tmp_path):
    """kill -9 of an evaluate with two local workers: they end with it, with no traceback or warning."""
    import re
    import select
    import subprocess

    env = {k: v for k, v in os.environ.items() if k != "D2A_ENVS_PATH"}
    argv = ["evaluate", "--method", "first-frame", "--episodes", "30", "--seed", str(CASE_SEED)]
    proc = subprocess.Popen(
        [sys.executable, "-m", "d2a_bench", *argv, "--workers", "2", "--out", str(tmp_path / "r")],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env=env,
    )
    assert proc.stderr is not None
    fd, seen, after = proc.stderr.fileno(), b"", b""
    deadline = time.monotonic() + 180
    scored_two = re.compile(rb"success \d+/(?:[2-9]|\d\d) ")  # the bar's postfix: wins/scored
    while not scored_two.search(seen) and time.monotonic() < deadline:  # workers are busy now
        if select.select([fd], [], [], 1.0)[0]:
            seen += os.read(fd, 4096)
    assert scored_two.search(seen), seen.decode(errors="replace")
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    deadline = time.monotonic() + 60  # EOF: every process that shares this stderr has ended
    while time.monotonic() < deadline:
        if select.select([fd], [], [], 1.0)[0]:
            chunk = os.read(fd, 4096)
            if not chunk:
                break
            after += chunk
    else:
        pytest.fail("workers outlived their parent by a minute")
    proc.stderr.close()
    text = after.decode(errors="replace")
    assert "Traceback" not in text and "leaked" not in text, text
