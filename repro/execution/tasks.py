"""Episodes as tasks, and running a chunk of them in one process.

This is what every backend runs (the local process pool of `repro.execution.runner`,
Ray's workers in `repro.execution.ray_backend`): a chunk of `Task`s in, one `Finished`
per task out (the `EpisodeResult` and, if it was recorded, its `.rrd` bytes for
the driver to write), an episode that raises recorded as an error row.
Seeds form a tree: episode i of a run with root seed r gets the seed drawn from
`SeedSequence(r)`'s i-th child, the same for every (scenario, method, IV
policy) cell, so no row depends on worker count or completion order.
"""

from __future__ import annotations

import dataclasses
import traceback
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from repro.config import RunConfig
from repro.engine.episode import EpisodeResult, Trace, run_episode

CHUNK_EPISODES = 20  # episodes per worker task: small enough for steady progress
RECYCLE_CHUNKS = 50  # with recordings, a worker is replaced after this many chunks:
# rerun-sdk keeps memory per encoded recording alive in the encoding process


@dataclass(frozen=True)
class Task:
    """One episode to run."""

    scenario: str
    method: str
    iv_policy: str
    episode: int
    seed: int

    @property
    def key(self) -> tuple[str, str, str, int]:
        return (self.scenario, self.method, self.iv_policy, self.episode)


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


Recorder = Callable[[EpisodeResult, Trace], bytes | None]


class Finished(NamedTuple):
    """One episode's row and its recording's `.rrd` bytes (None: not recorded)."""

    row: EpisodeResult
    rrd: bytes | None = None


def chunks(tasks: list[Task], size: int) -> Iterator[list[Task]]:
    for start in range(0, len(tasks), size):
        yield tasks[start : start + size]


def run_chunk(
    config: RunConfig,
    tasks: list[Task],
    recorder_factory: Callable[[], Recorder | None] | None = None,
) -> list[Finished]:
    """Run a chunk of episodes in this process; an episode that raises is recorded."""
    recorder = recorder_factory() if recorder_factory else None
    done = []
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
                trace=trace,
            )
        except Exception as error:  # recorded, the run goes on
            done.append(Finished(error_row(task, error)))
        else:
            done.append(Finished(row, recorder(row, trace) if recorder else None))
    return done


def error_row(task: Task, error: Exception) -> EpisodeResult:
    last = traceback.extract_tb(error.__traceback__)[-1]
    message = (
        f"{type(error).__name__}: {error} ({Path(last.filename).name}:{last.lineno})"
    )
    nan = float("nan")
    blank = {"float": nan, "int": -1, "bool": False}
    values = {f.name: blank.get(f.type, "") for f in dataclasses.fields(EpisodeResult)}
    values.update(
        scenario=task.scenario,
        method=task.method,
        iv_policy=task.iv_policy,
        episode=task.episode,
        seed=task.seed,
        outcome="error",
        n_decisions=0,
        error=message,
    )
    return EpisodeResult(**values)
