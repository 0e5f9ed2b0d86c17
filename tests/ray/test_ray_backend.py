"""The Ray backend: same table as the local pool, resume across backends, worker
deaths retried or recorded. One small local Ray instance serves the module
(`nox -s tests-ray`)."""

import os
import signal

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from repro import sweeps, table
from repro.config import load_config
from repro.execution import ray_backend
from repro.execution.runner import RunError, run_tasks
from repro.execution.tasks import grid, run_chunk

CONFIG = load_config()
TASKS = grid(["merging", "roundabout"], ["cg-ms", "qg-g4"], ["uniform"], 6, 3)


@pytest.fixture(scope="module")
def ray_instance():
    with ray_backend.session(2) as cpus:
        yield cpus


@pytest.fixture(scope="module")
def reference():
    """The episodes of TASKS, run in this process."""
    return table.sort_rows(table.to_table([f.row for f in run_chunk(CONFIG, TASKS)]))


def _episodes(path):
    return pq.read_table(path / "episodes.parquet")


def test_ray_and_local_pool_give_identical_tables(
    tmp_path, ray_instance, reference, same_table
):
    run_tasks(TASKS, CONFIG, tmp_path / "local", workers=2)
    run_tasks(TASKS, CONFIG, tmp_path / "ray", workers=2, backend="ray")
    assert same_table(_episodes(tmp_path / "ray"), _episodes(tmp_path / "local"))
    assert same_table(_episodes(tmp_path / "ray"), reference)
    summary = (tmp_path / "ray" / "summary.json").read_text()
    assert summary == (tmp_path / "local" / "summary.json").read_text()


@pytest.mark.parametrize(("first", "second"), [("ray", "local"), ("local", "ray")])
def test_resume_across_backends_equals_one_run(
    tmp_path, ray_instance, reference, same_table, first, second
):
    half = TASKS[: len(TASKS) // 2]
    run_tasks(half, CONFIG, tmp_path, workers=2, backend=first)
    assert _episodes(tmp_path).num_rows == len(half)
    run_tasks(TASKS, CONFIG, tmp_path, workers=2, resume=True, backend=second)
    assert same_table(_episodes(tmp_path), reference)


def test_unknown_backend_is_refused_before_any_work(tmp_path):
    with pytest.raises(RunError, match="backend: unknown 'spark'"):
        run_tasks(TASKS, CONFIG, tmp_path, backend="spark")
    assert not (tmp_path / "parts").exists()


def _dying_recorder_factory(episode: int, marker=None):
    """A recorder that kills its worker process at `episode` of cg-ms in merging:
    always, or only while `marker` does not exist yet (then it creates it)."""

    def recorder(row, trace):
        if (row.scenario, row.method, row.episode) != ("merging", "cg-ms", episode):
            return
        if marker is None or not marker.exists():
            if marker is not None:
                marker.touch()
            os._exit(1)

    return lambda: recorder


def test_a_worker_that_dies_once_is_retried(
    tmp_path, ray_instance, reference, same_table
):
    factory = _dying_recorder_factory(2, tmp_path / "died")
    rows = [
        f.row for chunk in ray_backend.execute(TASKS, CONFIG, 2, factory) for f in chunk
    ]
    assert (tmp_path / "died").exists()
    assert same_table(table.sort_rows(table.to_table(rows)), reference)


def test_a_worker_killed_mid_batch_gives_the_same_table(
    tmp_path, ray_instance, reference, same_table
):
    def sigkill_once(row, trace):  # SIGKILL its own worker, mid-chunk, once
        marker = tmp_path / "killed"
        chosen = (row.scenario, row.method, row.episode) == ("roundabout", "qg-g4", 3)
        if chosen and not marker.exists():
            marker.touch()
            os.kill(os.getpid(), signal.SIGKILL)

    stats = []
    run_tasks(
        TASKS,
        CONFIG,
        tmp_path / "run",
        workers=2,
        backend="ray",
        recorder_factory=lambda: sigkill_once,
        on_stats=stats.append,
    )
    assert (tmp_path / "killed").exists()
    assert same_table(_episodes(tmp_path / "run"), reference)
    assert stats[0].workers == 2 and stats[0].ran == len(TASKS)


def test_an_episode_that_keeps_killing_its_worker_is_an_error_row(
    ray_instance, reference, same_table
):
    factory = _dying_recorder_factory(2)
    rows = [
        f.row for chunk in ray_backend.execute(TASKS, CONFIG, 2, factory) for f in chunk
    ]
    got = table.sort_rows(table.to_table(rows)).to_pylist()
    expected = reference.to_pylist()
    assert len(got) == len(expected)
    for row, want in zip(got, expected, strict=True):
        if (row["scenario"], row["method"], row["episode"]) == ("merging", "cg-ms", 2):
            assert row["outcome"] == "error"
            assert row["seed"] == want["seed"]
            assert row["error"].startswith("WorkerCrashedError")
        else:
            assert same_table(pa.Table.from_pylist([row]), pa.Table.from_pylist([want]))


def test_a_sweep_on_ray_equals_the_sweep_on_the_local_pool(
    tmp_path, ray_instance, same_table
):
    sweep = sweeps.sweep_from_dict(
        {
            "episodes": 3,
            "family": "qg-u1",
            "grid": {
                "scenario": ["roundabout"],
                "gamma": ["0", "pi/2"],
                "merging.ev_speed_mps": [[14.0, 17.0], [12.0, 19.0]],
            },
        },
        "tiny",
    )
    local = sweeps.run_sweep(sweep, tmp_path / "local", workers=2)
    remote = sweeps.run_sweep(sweep, tmp_path / "ray", workers=2, backend="ray")
    assert local == remote
    ray_table = pq.read_table(tmp_path / "ray" / "sweep.parquet")
    assert same_table(ray_table, pq.read_table(tmp_path / "local" / "sweep.parquet"))
    assert ray_table.num_rows == 2 * 2 * 3
