"""The runner: seeding tree, worker-count independence, resume, error rows, and
part files that are checked before they are read (kills:
tests/repro/execution/test_chaos.py)."""

import json
import tempfile

import pyarrow.parquet as pq
import pytest

from repro.config import load_config
from repro.execution import runner
from repro.execution.runner import connected, execute_local, run_tasks
from repro.execution.tasks import Task, episode_seed, grid

CONFIG = load_config()


def _table(path):
    return pq.read_table(path / "episodes.parquet")


def test_episode_seeds_are_seedsequence_children():
    import numpy as np

    children = np.random.SeedSequence(5).spawn(3)
    expected = [
        int(c.generate_state(1, np.uint64)[0] >> np.uint64(1)) for c in children
    ]
    assert [episode_seed(5, i) for i in range(3)] == expected
    assert episode_seed(5, 0) != episode_seed(6, 0)


def test_same_seed_and_any_worker_count_give_identical_tables(tmp_path, same_table):
    tasks = grid(
        ["merging", "roundabout"], ["cg-epd", "qg-g4-blind"], ["uniform"], 6, 3
    )
    run_tasks(tasks, CONFIG, tmp_path / "w1", workers=1)
    run_tasks(tasks, CONFIG, tmp_path / "w1b", workers=1)
    run_tasks(tasks, CONFIG, tmp_path / "w2", workers=2)
    assert same_table(_table(tmp_path / "w1"), _table(tmp_path / "w1b"))
    assert same_table(_table(tmp_path / "w1"), _table(tmp_path / "w2"))
    other = grid(
        ["merging", "roundabout"], ["cg-epd", "qg-g4-blind"], ["uniform"], 6, 4
    )
    run_tasks(other, CONFIG, tmp_path / "s4", workers=1)
    assert not same_table(_table(tmp_path / "w1"), _table(tmp_path / "s4"))


def test_summary_counts_match_the_table(tmp_path):
    tasks = grid(["merging"], ["qg-u1-1"], ["uniform"], 20, 0)
    (record,) = run_tasks(tasks, CONFIG, tmp_path, workers=1).summary
    rows = _table(tmp_path).to_pylist()
    assert record.episodes == 20
    assert record.collisions == sum(r["outcome"] == "collision" for r in rows)
    low, high = record.collision_rate_ci
    assert low <= record.collision_rate <= high
    (written,) = json.loads((tmp_path / "summary.json").read_text())
    assert written == record.to_dict()


def test_existing_results_need_resume(tmp_path):
    tasks = grid(["merging"], ["cg-epd"], ["uniform"], 2, 0)
    run_tasks(tasks, CONFIG, tmp_path, workers=1)
    with pytest.raises(RuntimeError, match="--resume"):
        run_tasks(tasks, CONFIG, tmp_path, workers=1)


def test_an_episode_that_raises_is_recorded_and_the_run_goes_on(tmp_path):
    tasks = [Task("merging", "no-such-method", "uniform", 0, 1)]
    tasks += grid(["merging"], ["cg-epd"], ["uniform"], 2, 0)
    summary = run_tasks(tasks, CONFIG, tmp_path, workers=1).summary
    by_method = {r.method: r for r in summary}
    assert by_method["no-such-method"].errors == 1
    assert by_method["cg-epd"].episodes == 2
    (bad,) = [r for r in _table(tmp_path).to_pylist() if r["error"]]
    assert "no-such-method" in bad["error"] and bad["outcome"] == "error"


TASKS = grid(["merging"], ["cg-epd", "idm"], ["uniform"], 20, 0)  # two parts


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The episodes table of TASKS, run once without interruption."""
    out = tmp_path_factory.mktemp("reference")
    run_tasks(TASKS, CONFIG, out, workers=1)
    return pq.read_table(out / "episodes.parquet")


def _truncate(path):
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def _flip_a_byte(path):
    data = bytearray(path.read_bytes())
    data[len(data) // 3] ^= 0xFF
    path.write_bytes(bytes(data))


def _drop_record(path):
    path.with_suffix(".json").unlink()


def _spoil_record(path):
    path.with_suffix(".json").write_text("{")


@pytest.mark.parametrize(
    "damage", [_truncate, _flip_a_byte, _drop_record, _spoil_record]
)
def test_a_damaged_part_is_set_aside_reported_and_run_again(
    tmp_path, capsys, reference, same_table, damage
):
    run_tasks(TASKS, CONFIG, tmp_path, workers=1)
    parts = sorted((tmp_path / "parts").glob("part-*.parquet"))
    assert len(parts) == 2 and all(p.with_suffix(".json").exists() for p in parts)
    damage(parts[0])
    capsys.readouterr()
    stats = []
    run_tasks(TASKS, CONFIG, tmp_path, workers=1, resume=True, on_stats=stats.append)
    err = capsys.readouterr().err
    assert f"{parts[0].name} set aside: " in err and "run again" in err
    assert (tmp_path / "parts" / "rejected" / parts[0].name).exists()
    (done,) = stats
    assert (done.kept, done.ran, len(done.rejected_parts)) == (20, 20, 1)
    assert same_table(pq.read_table(tmp_path / "episodes.parquet"), reference)


@pytest.fixture
def half_done(tmp_path):
    """A run with its first part written (before the disk fills up)."""
    run_tasks(TASKS[:20], CONFIG, tmp_path, workers=1)
    return tmp_path


def test_a_full_disk_during_a_part_write_keeps_every_earlier_part(
    half_done, full_disk, monkeypatch, reference, same_table
):
    before = {p.name: p.read_bytes() for p in (half_done / "parts").iterdir()}
    with pytest.raises(OSError):
        run_tasks(TASKS, CONFIG, half_done, workers=1, resume=True)
    after = {p.name: p.read_bytes() for p in (half_done / "parts").iterdir()}
    assert after == before  # nothing half-written, nothing lost
    monkeypatch.undo()  # room on the disk again
    run_tasks(TASKS, CONFIG, half_done, workers=1, resume=True)
    assert same_table(pq.read_table(half_done / "episodes.parquet"), reference)


_real_mkstemp = tempfile.mkstemp


def test_a_permission_error_during_a_part_write_leaves_the_run_resumable(
    tmp_path, monkeypatch, reference, same_table
):
    calls = []

    def refuse_the_third_file(*args, **kwargs):  # part, record, then this part
        calls.append(kwargs.get("prefix"))
        if len(calls) == 3:
            raise PermissionError(13, "Permission denied")
        return _real_mkstemp(*args, **kwargs)

    monkeypatch.setattr("repro.rundir.files.tempfile.mkstemp", refuse_the_third_file)
    with pytest.raises(PermissionError):
        run_tasks(TASKS, CONFIG, tmp_path, workers=1)
    names = sorted(p.name for p in (tmp_path / "parts").iterdir())
    assert len(names) == 2 and {n.rsplit(".", 1)[1] for n in names} == {
        "json",
        "parquet",
    }
    monkeypatch.undo()
    run_tasks(TASKS, CONFIG, tmp_path, workers=1, resume=True)
    assert same_table(pq.read_table(tmp_path / "episodes.parquet"), reference)


def test_runs_in_one_connected_block_share_its_worker_processes(tmp_path, same_table):
    """The second run of a block reuses the first run's pool (the same worker
    processes) and gives the table a run on its own gives; a run stopped early
    drops the pool, a run with another worker count replaces it, and the
    block's end shuts the last one."""
    tasks = grid(["merging"], ["cg-epd", "qg-g4-blind"], ["uniform"], 20, 7)
    run_tasks(tasks, CONFIG, tmp_path / "alone", workers=2)
    with connected("local", 2, None):
        run_tasks(tasks[:40], CONFIG, tmp_path / "first", workers=2)
        (pool,) = runner._SHARED[-1].values()
        processes = set(pool._processes)
        run_tasks(tasks, CONFIG, tmp_path / "second", workers=2)
        assert runner._SHARED[-1] == {(2, None): pool}
        assert set(pool._processes) == processes and len(processes) == 2
        stopped = execute_local(tasks, CONFIG, 2, None)
        next(stopped)
        stopped.close()
        assert runner._SHARED[-1] == {}
        run_tasks(tasks[:40], CONFIG, tmp_path / "third", workers=2)
        (fresh,) = runner._SHARED[-1].values()
        assert fresh is not pool
        run_tasks(tasks[:60], CONFIG, tmp_path / "three", workers=3)
        (other,) = runner._SHARED[-1].values()  # one pool at a time
        with pytest.raises(RuntimeError, match="shutdown"):
            fresh.submit(int)
    assert runner._SHARED == []
    with pytest.raises(RuntimeError, match="shutdown"):
        other.submit(int)
    assert same_table(_table(tmp_path / "alone"), _table(tmp_path / "second"))
