"""Run many episodes: seeded, parallel, resumable, written as they complete.

Tasks and seeds come from `repro.chunks` (no row depends on worker count or
completion order). Finished chunks are written as
part files atomically (`parts/part-*.parquet`); `--resume` skips every episode
already in a part file; at the end the parts are merged into `episodes.parquet`
and summarised into `summary.json`.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import functools
import hashlib
import multiprocessing
import os
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

from . import files
from . import table as tables
from .chunks import CHUNK_EPISODES, RECYCLE_CHUNKS, Recorder, Task, chunks, run_chunk
from .config import RunConfig
from .episode import EpisodeResult
from .metrics import CellResult, summarize


class RunError(RuntimeError):
    """A run that cannot start (for example: results exist and resume was not asked)."""


def run_tasks(
    tasks: list[Task],
    config: RunConfig,
    out_dir: Path,
    *,
    workers: int | None = None,
    resume: bool = False,
    progress: bool | None = None,
    recorder_factory: Callable[[], Recorder | None] | None = None,
    backend: str = "local",
    address: str | None = None,
) -> list[CellResult]:
    """Run `tasks` into `out_dir`; return the summary records (also in summary.json).

    `backend` is "local" (a process pool) or "ray" (`repro.ray_backend`, on the
    Ray instance at `address`, or a local one if None). Raises `RunError` before
    any work if `out_dir` holds results and not `resume`.
    """
    execute = _backend(backend, address)
    parts_dir = out_dir / "parts"
    done = tables.read_parts(parts_dir)
    if done.num_rows and not resume:
        raise RunError(
            f"--out: {out_dir} already holds {done.num_rows} episodes; "
            "pass --resume to continue that run or choose another directory"
        )
    done_keys = set(zip(*(done.column(k).to_pylist() for k in tables.KEY), strict=True))
    todo = [task for task in tasks if task.key not in done_keys]
    workers = workers or os.cpu_count() or 1
    show = sys.stderr.isatty() if progress is None else progress
    with _progress_bar(len(tasks), len(tasks) - len(todo), show) as bar:
        for rows in execute(todo, config, workers, recorder_factory):
            files.write_parquet(parts_dir / _part_name(rows), tables.to_table(rows))
            bar.update(len(rows))
    merged = tables.read_parts(parts_dir)
    wanted = {task.key for task in tasks}
    keys = zip(*(merged.column(k).to_pylist() for k in tables.KEY), strict=True)
    mask = [key in wanted for key in keys]
    episodes = tables.sort_rows(merged.filter(mask))
    files.write_parquet(out_dir / "episodes.parquet", episodes)
    summary = summarize(episodes)
    files.write_json(out_dir / "summary.json", [r.to_dict() for r in summary])
    return summary


def _part_name(rows: list[EpisodeResult]) -> str:
    digest = hashlib.sha1(repr([_key(r) for r in rows]).encode()).hexdigest()[:16]
    return f"part-{digest}.parquet"


def _key(row: EpisodeResult) -> tuple:
    return (row.scenario, row.method, row.iv_policy, row.episode)


def _backend(name: str, address: str | None) -> Callable:
    """The `execute_local`-like generator of backend `name`."""
    if name == "local":
        return execute_local
    if name != "ray":
        raise RunError(f"backend: unknown {name!r}; allowed: local, ray")
    return functools.partial(_ray().execute, address=address)


def _ray():
    """`repro.ray_backend` (Ray is an optional extra: imported only when asked)."""
    try:
        from . import ray_backend
    except ImportError:
        raise RunError(
            "backend ray: Ray is not installed; pip install 'qgame-driving[ray]'"
        ) from None
    return ray_backend


@contextlib.contextmanager
def connected(backend: str, workers: int, address: str | None):
    """Hold one Ray connection across several runs (nothing for local)."""
    if backend != "ray":
        yield
        return
    with _ray().session(workers, address):
        yield


def execute_local(
    tasks: list[Task],
    config: RunConfig,
    workers: int,
    recorder_factory: Callable[[], Recorder | None] | None,
) -> Iterator[list[EpisodeResult]]:
    """Yield finished chunks; at most 2 x workers chunks are in flight."""
    pieces = chunks(tasks, CHUNK_EPISODES)
    if workers == 1:
        for chunk in pieces:
            yield run_chunk(config, chunk, recorder_factory)
        return
    context = multiprocessing.get_context("spawn")
    recycle = RECYCLE_CHUNKS if recorder_factory else None
    with cf.ProcessPoolExecutor(
        workers, mp_context=context, max_tasks_per_child=recycle
    ) as pool:
        pending: set[cf.Future] = set()
        for chunk in pieces:
            pending.add(pool.submit(run_chunk, config, chunk, recorder_factory))
            if len(pending) >= 2 * workers:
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
