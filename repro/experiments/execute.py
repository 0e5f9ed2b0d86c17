"""Run an experiment: the one function every writing command calls.

`run` opens the run directory (`repro.rundir.RunDir`: lock, identity,
manifest), runs every point's episodes with the runner on the chosen backend
(resumable, each point in its own directory), hands the `Results` to the
kind's `write` while the directory is still held, and returns them. Ctrl-C
becomes `Interrupted`, whose message says what was kept and how to resume.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from repro.execution import parts
from repro.execution.runner import connected, run_tasks
from repro.experiments.experiment import Experiment
from repro.experiments.results import Results
from repro.rundir import RunDir
from repro.rundir.identity import OPTIONS


@dataclass(frozen=True)
class Backend:
    """Where episodes run: a local process pool or a Ray instance."""

    name: str = "local"  # local | ray
    workers: int | None = None  # processes (local) or CPUs (Ray); None: all
    address: str | None = None  # Ray's address (None: start a local Ray)


@dataclass(frozen=True)
class Directory:
    """How a command opens its run directory (`repro.rundir.RunDir`)."""

    resume: bool = False
    grow: bool = False
    option: str = "--out"  # the option that named it, for messages
    grow_hint: str = "--grow"
    labels: dict = field(default_factory=lambda: dict(OPTIONS))
    resume_hint: str = "run the same command with --resume to continue"


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during a run: its one line says what was kept and how to resume."""


Writer = Callable[[Results, RunDir], None]


def run(
    experiment: Experiment,
    out_dir: Path,
    *,
    backend: Backend = Backend(),
    directory: Directory = Directory(),
    progress: bool | None = None,
    write: Writer | None = None,
) -> Results:
    """Run `experiment` into `out_dir`; `write(results, run_dir)` writes the
    kind's outputs before the directory is released."""
    recording, store = experiment.recording, None
    if recording.on:  # before the directory is claimed: rerun may be missing
        from repro.recording import RecordingStore

        store = RecordingStore(str(recording.root), recording.run, recording.layout)
    run_dir = RunDir(
        out_dir,
        experiment.identity(),
        resume=directory.resume,
        grow=directory.grow,
        labels=directory.labels,
        option=directory.option,
        grow_hint=directory.grow_hint,
    )
    try:
        return _run(experiment, run_dir, store, backend, progress, write)
    except KeyboardInterrupt:  # the directory is released, its manifest says so
        kept = sum(
            parts.recorded_rows(out_dir / p.name / "parts") for p in experiment.points
        )
        raise Interrupted(
            f"{kept} of {experiment.episodes} episodes are kept in {out_dir}; "
            f"{directory.resume_hint}"
        ) from None


def _run(
    experiment: Experiment,
    run_dir: RunDir,
    store,
    backend: Backend,
    progress: bool | None,
    write: Writer | None,
) -> Results:
    """`run`'s work inside the claimed directory."""
    recording, out_dir = experiment.recording, run_dir.path
    with run_dir:
        if recording.on:
            run_dir.note(
                rrd=recording.mode,
                rrd_dir=str(recording.root.resolve()),
                rrd_layout=recording.layout,
                rrd_run=recording.run,
            )
        episodes, summaries, seconds = {}, {}, {}
        workers = backend.workers or os.cpu_count() or 1
        with connected(backend.name, workers, backend.address):
            for point in experiment.points:
                records = store if store and point.recorded else None
                where = out_dir / point.name
                started = time.perf_counter()
                ran = run_tasks(
                    experiment.tasks(point.name),
                    point.config,
                    where,
                    workers=backend.workers,
                    resume=run_dir.resume,
                    progress=progress,
                    recorder_factory=(
                        records.recorder(point.config, recording.mode)
                        if records
                        else None
                    ),
                    recordings=records,
                    backend=backend.name,
                    address=backend.address,
                    on_stats=run_dir.add,
                )
                episodes[point.name], summaries[point.name] = ran.rows, ran.summary
                seconds[point.name] = round(time.perf_counter() - started, 1)
        counts = run_dir.entry["episodes"]
        results = Results(
            experiment, episodes, summaries, counts["asked"], counts["ran"], seconds
        )
        run_dir.note(episode_errors=results.errors, point_wall_time_s=seconds)
        if write:
            write(results, run_dir)
    return results
