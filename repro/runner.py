"""Run many episodes: seeded, parallel, resumable, written as they complete.

Seeds form a tree: episode i of a run with root seed r gets the seed drawn from
`SeedSequence(r).spawn(...)[i]`, the same for every (scenario, method, IV
policy) cell, so cells share initial conditions episode by episode and no row
depends on worker count or completion order. Finished chunks are written as
part files atomically (`parts/part-*.parquet`); `--resume` skips every episode
already in a part file; at the end the parts are merged into `episodes.parquet`
and summarised into `summary.json`.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import functools
import hashlib
import multiprocessing
import os
import sys
import traceback
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import files
from . import table as tables
from .config import RunConfig
from .episode import EpisodeResult, Trace, run_episode
from .metrics import summarize

CHUNK_EPISODES = 20  # episodes per worker task: small enough for steady progress
RECYCLE_CHUNKS = 50  # with recordings, a worker is replaced after this many chunks:
# rerun-sdk keeps ~1 MB per written recording alive in the writing process


@dataclass(frozen=True)
class Task:
    """One episode to run."""

    scenario: str
    method: str
    iv_policy: str
    episode: int
    seed: int
    forced_actions: tuple[int, int] | None = None

    @property
    def key(self) -> tuple[str, str, str, int]:
        return (self.scenario, self.method, self.iv_policy, self.episode)


class RunError(RuntimeError):
    """A run that cannot start (for example: results exist and resume was not asked)."""


def episode_seed(root_seed: int, episode: int) -> int:
    """Seed of episode `episode`: the episode-th child of SeedSequence(root_seed)."""
    child = np.random.SeedSequence(root_seed, spawn_key=(episode,))
    return int(child.generate_state(1, np.uint64)[0] >> np.uint64(1))


def grid(
    scenarios: Iterable[str],
    methods: Iterable[str],
    iv_policies: Iterable[str],
    episodes: int,
    root_seed: int,
) -> list[Task]:
    """Every (scenario, method, IV policy, episode) task of a run."""
    seeds = [episode_seed(root_seed, i) for i in range(episodes)]
    return [
        Task(scenario, method, iv_policy, i, seeds[i])
        for scenario in scenarios
        for method in methods
        for iv_policy in iv_policies
        for i in range(episodes)
    ]


Recorder = Callable[[EpisodeResult, Trace], None]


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
) -> list[dict]:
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
    files.write_json(out_dir / "summary.json", summary)
    return summary


def _part_name(rows: list[EpisodeResult]) -> str:
    digest = hashlib.sha1(repr([_key(r) for r in rows]).encode()).hexdigest()[:16]
    return f"part-{digest}.parquet"


def _key(row: EpisodeResult) -> tuple:
    return (row.scenario, row.method, row.iv_policy, row.episode)


def _backend(name: str, address: str | None) -> Callable:
    """The `_execute`-like generator of backend `name`."""
    if name == "local":
        return _execute
    if name != "ray":
        raise RunError(f"backend: unknown {name!r}; allowed: local, ray")
    try:
        from . import ray_backend
    except ImportError:
        raise RunError(
            "backend ray: Ray is not installed; pip install 'qgame-driving[ray]'"
        ) from None
    return functools.partial(ray_backend.execute, address=address)


def _chunks(tasks: list[Task], size: int) -> Iterator[list[Task]]:
    for start in range(0, len(tasks), size):
        yield tasks[start : start + size]


def _execute(
    tasks: list[Task],
    config: RunConfig,
    workers: int,
    recorder_factory: Callable[[], Recorder | None] | None,
) -> Iterator[list[EpisodeResult]]:
    """Yield finished chunks; at most 2 x workers chunks are in flight."""
    chunks = _chunks(tasks, CHUNK_EPISODES)
    if workers == 1:
        for chunk in chunks:
            yield run_chunk(config, chunk, recorder_factory)
        return
    context = multiprocessing.get_context("spawn")
    recycle = RECYCLE_CHUNKS if recorder_factory else None
    with cf.ProcessPoolExecutor(
        workers, mp_context=context, max_tasks_per_child=recycle
    ) as pool:
        pending: set[cf.Future] = set()
        for chunk in chunks:
            pending.add(pool.submit(run_chunk, config, chunk, recorder_factory))
            if len(pending) >= 2 * workers:
                finished, pending = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
                yield from (future.result() for future in finished)
        for future in cf.as_completed(pending):
            yield future.result()


def run_chunk(
    config: RunConfig,
    tasks: list[Task],
    recorder_factory: Callable[[], Recorder | None] | None = None,
) -> list[EpisodeResult]:
    """Run a chunk of episodes in this process; an episode that raises is recorded."""
    recorder = recorder_factory() if recorder_factory else None
    rows = []
    for task in tasks:
        trace = Trace() if recorder else None
        try:
            row = run_episode(
                config,
                task.scenario,
                task.method,
                task.iv_policy,
                task.seed,
                task.episode,
                forced_actions=task.forced_actions,
                trace=trace,
            )
        except Exception as error:  # recorded, the run goes on
            row = _error_row(task, error)
        else:
            if recorder:
                recorder(row, trace)
        rows.append(row)
    return rows


def _error_row(task: Task, error: Exception) -> EpisodeResult:
    last = traceback.extract_tb(error.__traceback__)[-1]
    message = (
        f"{type(error).__name__}: {error} ({Path(last.filename).name}:{last.lineno})"
    )
    nan = float("nan")
    values = {
        f.name: (nan if f.type == "float" else -1 if f.type == "int" else "")
        for f in dataclasses.fields(EpisodeResult)
    }
    values.update(
        scenario=task.scenario,
        method=task.method,
        iv_policy=task.iv_policy,
        episode=task.episode,
        seed=task.seed,
        outcome="error",
        violation=False,
        n_decisions=0,
        error=message,
    )
    return EpisodeResult(**values)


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
