"""The runner: seeding tree, worker-count independence, resume, error rows."""

import json
import os
import signal
import subprocess
import sys
import time

import pyarrow.parquet as pq
import pytest

from repro.chunks import Task, episode_seed, grid
from repro.config import load_config
from repro.runner import run_tasks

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


def test_same_seed_and_any_worker_count_give_identical_tables(tmp_path):
    tasks = grid(
        ["merging", "roundabout"], ["cg-epd", "qg-g4-blind"], ["uniform"], 6, 3
    )
    run_tasks(tasks, CONFIG, tmp_path / "w1", workers=1)
    run_tasks(tasks, CONFIG, tmp_path / "w1b", workers=1)
    run_tasks(tasks, CONFIG, tmp_path / "w2", workers=2)
    assert _table(tmp_path / "w1").equals(_table(tmp_path / "w1b"))
    assert _table(tmp_path / "w1").equals(_table(tmp_path / "w2"))
    other = grid(
        ["merging", "roundabout"], ["cg-epd", "qg-g4-blind"], ["uniform"], 6, 4
    )
    run_tasks(other, CONFIG, tmp_path / "s4", workers=1)
    assert not _table(tmp_path / "w1").equals(_table(tmp_path / "s4"))


def test_summary_counts_match_the_table(tmp_path):
    tasks = grid(["merging"], ["qg-u1-1"], ["uniform"], 20, 0)
    (record,) = run_tasks(tasks, CONFIG, tmp_path, workers=1)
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
    summary = run_tasks(tasks, CONFIG, tmp_path, workers=1)
    by_method = {r.method: r for r in summary}
    assert by_method["no-such-method"].errors == 1
    assert by_method["cg-epd"].episodes == 2
    (bad,) = [r for r in _table(tmp_path).to_pylist() if r["error"]]
    assert "no-such-method" in bad["error"] and bad["outcome"] == "error"


def _cli(out, *extra):
    return [
        sys.executable, "-m", "repro", "run", "--scenario", "merging",
        "--method", "cg-epd", "--method", "qg-u1-2", "--episodes", "60",
        "--seed", "11", "--workers", "1", "--out", str(out), "--rrd", "none", *extra,
    ]  # fmt: skip


def test_sigkill_then_resume_equals_an_uninterrupted_run(tmp_path):
    subprocess.run(_cli(tmp_path / "whole"), check=True, capture_output=True)
    process = subprocess.Popen(_cli(tmp_path / "cut"), stdout=subprocess.DEVNULL)
    parts = tmp_path / "cut" / "parts"
    deadline = time.monotonic() + 60
    while not list(parts.glob("part-*.parquet")) and time.monotonic() < deadline:
        time.sleep(0.05)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    assert not (tmp_path / "cut" / "episodes.parquet").exists()
    subprocess.run(_cli(tmp_path / "cut", "--resume"), check=True, capture_output=True)
    cut, whole = _table(tmp_path / "cut"), _table(tmp_path / "whole")
    assert cut.num_rows == 120
    assert cut.equals(whole)
