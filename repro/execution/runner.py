"""Run many episodes: seeded, parallel, resumable, written as they complete.

Tasks and seeds come from `repro.execution.tasks` (no row depends on worker count or
completion order). Finished chunks are written as part files with their
checksums (`repro.execution.parts`), each after its recordings (the bytes the workers
return, written by a `repro.recording.RecordingStore`); `--resume` skips every
episode already in a verified part file and runs again the episodes of a part
that is not; at the end the parts are merged into `episodes.parquet` and
summarised into `summary.json`, and the store writes its per-cell files. The
command around a run (its identity, lock and manifest) is `repro.rundir`'s.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import functools
import multiprocessing
import os
import signal
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import NamedTuple

from repro import table as tables
from repro.config import RunConfig
from repro.engine.episode import EpisodeResult
from repro.execution import parts
from repro.execution.tasks import (
    CHUNK_EPISODES,
    RECYCLE_CHUNKS,
    Finished,
    Recorder,
    Task,
    chunks,
    run_chunk,
)
from repro.metrics import CellResult, summarize
from repro.rundir import RunError, RunStats, files, warn

__all__ = ["Ran", "RunError", "connected", "execute_local", "run_tasks"]


class Ran(NamedTuple):
    """What a run gives back: its rows in key order and one summary per cell."""

    rows: tuple[EpisodeResult, ...]
    summary: tuple[CellResult, ...]


def run_tasks(
    tasks: list[Task],
    config: RunConfig,
    out_dir: Path,
    *,
    workers: int | None = None,
    resume: bool = False,
    progress: bool | None = None,
    recorder_factory: Callable[[], Recorder | None] | None = None,
    recordings=None,
    backend: str = "local",
    address: str | None = None,
    on_stats: Callable[[RunStats], None] | None = None,
) -> Ran:
    """Run `tasks` into `out_dir`; return its rows and summary (also written as
    episodes.parquet and summary.json).

    `backend` is "local" (a process pool) or "ray"
    (`repro.execution.ray_backend`, on the Ray instance at `address`, or a
    local one if None). The workers record with `recorder_factory` and
    `recordings` (a `repro.recording.RecordingStore`) writes what they return.
    Raises `RunError` before any work if `out_dir` holds results and not
    `resume`. `on_stats` gets what this call did (kept, ran, rejected parts,
    workers used), even if it fails.
    """
    execute = _backend(backend, address)
    parts_dir = out_dir / "parts"
    if parts.has_parts(parts_dir) and not resume:
        raise RunError(
            f"--out: {out_dir} already holds episodes; "
            "pass --resume to continue that run or choose another directory"
        )
    stats = RunStats(episodes=len(tasks), backend=backend)
    try:
        done = _read_parts(parts_dir, stats)
        done_keys = set(_keys(done))
        todo = [task for task in tasks if task.key not in done_keys]
        stats.kept = len(tasks) - len(todo)
        workers = workers or os.cpu_count() or 1
        show = sys.stderr.isatty() if progress is None else progress
        if recordings:
            recordings.prune(done_keys)

        def used(count: int) -> None:
            stats.workers = count

        with _progress_bar(len(tasks), stats.kept, show) as bar:
            for finished in execute(todo, config, workers, recorder_factory, used):
                if recordings:
                    recordings.add(finished)
                parts.write_part(parts_dir, [f.row for f in finished])
                stats.ran += len(finished)
                bar.update(len(finished))
        merged = _read_parts(parts_dir, stats)
    finally:
        if on_stats:
            on_stats(stats)
    wanted = {task.key for task in tasks}
    missing = len(wanted - set(_keys(merged)))
    if missing:  # a part was set aside after it was written: never merge a hole
        raise RunError(
            f"--out: {missing} episodes of {out_dir} are in parts set aside during "
            "this run; continue it with --resume"
        )
    episodes = tables.sort_rows(merged.filter([k in wanted for k in _keys(merged)]))
    files.write_parquet(out_dir / "episodes.parquet", episodes)
    rows = tuple(tables.rows(episodes))
    summary = tuple(summarize(rows))
    files.write_json(out_dir / "summary.json", [r.to_dict() for r in summary])
    if recordings:
        recordings.finish()
    return Ran(rows, summary)


def _read_parts(parts_dir: Path, stats: RunStats):
    """The verified parts; every rejected one is reported and counted."""
    table, rejected = parts.read_parts(parts_dir)
    for part in rejected:
        warn(f"{parts_dir / part.name} set aside: {part.reason}; run again")
        stats.rejected_parts.append(str(part))
    return table


def _keys(table) -> list[tuple]:
    return list(zip(*(table.column(k).to_pylist() for k in tables.KEY), strict=True))


def _backend(name: str, address: str | None) -> Callable:
    """The `execute_local`-like generator of backend `name`."""
    if name == "local":
        return execute_local
    if name != "ray":
        raise RunError(f"backend: unknown {name!r}; allowed: local, ray")
    return functools.partial(_ray().execute, address=address)


def _ray():
    """`repro.execution.ray_backend` (Ray is an optional extra: imported only
    when asked)."""
    try:
        from repro.execution import ray_backend
    except ImportError:
        raise RunError(
            "backend ray: Ray is not installed; pip install 'qgame-driving[ray]'"
        ) from None
    return ray_backend


@contextlib.contextmanager
def connected(backend: str, workers: int, address: str | None):
    """Hold one Ray connection, or the local worker processes, across several
    runs: a local pool started for one run is kept for the next ones of the
    block, with what its workers have imported and remembered (the
    unnecessary-yield replays, `repro.engine.episode._go_is_safe`)."""
    if backend == "ray":
        with _ray().session(workers, address):
            yield
        return
    pools: dict[tuple, cf.ProcessPoolExecutor] = {}
    _SHARED.append(pools)
    try:
        yield
    finally:
        _SHARED.pop()  # blocks nest: this one is the innermost
        for pool in pools.values():
            pool.shutdown(wait=True, cancel_futures=True)


_SHARED: list[dict[tuple, cf.ProcessPoolExecutor]] = []  # the open `connected` blocks


def _new_pool(workers: int, recycle: int | None) -> cf.ProcessPoolExecutor:
    return cf.ProcessPoolExecutor(
        workers,
        mp_context=multiprocessing.get_context("spawn"),
        max_tasks_per_child=recycle,
        # Ctrl-C reaches the whole process group: only the driver acts on it
        initializer=signal.signal,
        initargs=(signal.SIGINT, signal.SIG_IGN),
    )


@contextlib.contextmanager
def _pool(workers: int, recycle: int | None) -> Iterator[cf.ProcessPoolExecutor]:
    """A process pool for one run: the open `connected` block's (started on
    first use, and dropped if the run stops early), else one of its own. A
    block holds one pool at a time: a run that needs another kind (recording
    or not, another worker count) shuts the earlier one down first."""
    shared = _SHARED[-1] if _SHARED else None
    key = (workers, recycle)
    if shared is None or key not in shared:
        if shared:
            for earlier in shared.values():
                earlier.shutdown(wait=True)
            shared.clear()
        pool = _new_pool(workers, recycle)
        if shared is not None:
            shared[key] = pool
    else:
        pool = shared[key]
    finished = False
    try:
        yield pool
        finished = True
    finally:  # stopped early (Ctrl-C, an error): drop the chunks not started
        if shared is None or not finished:
            if shared is not None:
                del shared[key]
            pool.shutdown(wait=True, cancel_futures=True)


def execute_local(
    tasks: list[Task],
    config: RunConfig,
    workers: int,
    recorder_factory: Callable[[], Recorder | None] | None,
    on_workers: Callable[[int], None] | None = None,
) -> Iterator[list[Finished]]:
    """Yield finished chunks; at most 2 x workers chunks are in flight.

    `on_workers` is told how many processes run them (at most one per chunk).
    Inside a `connected` block the processes are kept for the block's next run.
    """
    pieces = list(chunks(tasks, CHUNK_EPISODES))
    busy = min(workers, len(pieces))
    if on_workers:
        on_workers(busy)
    if busy <= 1:
        for chunk in pieces:
            yield run_chunk(config, chunk, recorder_factory)
        return
    recycle = RECYCLE_CHUNKS if recorder_factory else None
    # a pool starts its processes as chunks need them: at most `busy` here
    with _pool(workers, recycle) as pool:
        pending: set[cf.Future] = set()
        for chunk in pieces:
            pending.add(pool.submit(run_chunk, config, chunk, recorder_factory))
            if len(pending) >= 2 * busy:
                finished, pending = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
                yield from (future.result() for future in finished)
        for future in cf.as_completed(pending):
            yield future.result()


class _progress_bar:
    """tqdm on a terminal (rate and ETA), silent otherwise."""

    def __init__(self, total: int, initial: int, show: bool):
        self.bar = None
        if show:
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=initial, unit="ep", smoothing=0.1)

    def __enter__(self):
        return self

    def update(self, n: int) -> None:
        if self.bar is not None:
            self.bar.update(n)

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.close()
