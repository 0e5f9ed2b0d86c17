"""The reproduction, end to end: grid, runner, table, figures, claims, report.

Steps: build the grid (`cells`), run it with the runner (progress with ETA,
resumable, one recording per episode, by default one `.rrd` per cell) beside
the forced-action calibration of every registered scenario, then write under
`results/<run>/` the results table, the figures, the claims, a self-contained
HTML report and a manifest, and under `rrd_out/<run>/` a run-level `.rrd`
beside the episodes'.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import qgame
from repro.config import SCENARIOS, load_config, with_engine
from repro.experiments import execute
from repro.experiments.calibration import calibration_cells
from repro.experiments.experiment import Cell as ECell
from repro.experiments.experiment import Experiment, Point, Recording
from repro.experiments.results import Results
from repro.extras import require_for
from repro.methods import get_method
from repro.reproduce.cells import Cell, all_cells, robustness_cells, robustness_points
from repro.reproduce.cli import ReproduceError, Settings, settings_from_args
from repro.reproduce.manifest import _manifest, section_times
from repro.reproduce.table import ResultRow, table_rows, write_table
from repro.rundir import files
from repro.rundir.identity import OPTIONS

MAIN = "episodes"
"""The point of the paper's grid: its episodes go to `results/<run>/episodes/`."""


def reproduce_experiment(settings: Settings, config) -> Experiment:
    """The paper's grid and the calibration of every registered scenario, and,
    with `robustness_episodes`, every method under each uncertainty preset
    beside that preset's calibration (`robustness`)."""
    cells = [
        ECell(c.scenario, c.method, c.iv_policy, settings.episodes, MAIN)
        for c in all_cells()
    ]
    cells += calibration_cells(SCENARIOS, settings.calibration_episodes, MAIN)
    points = [Point(MAIN, config)]
    if settings.robustness_episodes:
        points += robustness_points(settings.config_path, settings.engine)
        cells += robustness_cells(
            settings.robustness_episodes, settings.calibration_episodes
        )
    return Experiment(
        "reproduce",
        tuple(points),
        tuple(cells),
        settings.seed,
        Recording(settings.rrd, settings.rrd_root, settings.run, settings.rrd_layout),
        facts=(
            ("episodes", settings.episodes),
            ("calibration_episodes", settings.calibration_episodes),
            ("robustness_episodes", settings.robustness_episodes),
        ),
    )


def run(settings: Settings, *, progress: bool | None = None) -> dict:
    """Run the reproduction and write every output; return the manifest.

    `progress`: a progress bar with rate and ETA on stderr (None: on a terminal).
    """
    started = time.time()
    load_start = os.getloadavg()
    require_for("reproduce", recordings=settings.rrd != "none")
    _check_methods(all_cells())
    config = with_engine(
        load_config(settings.config_path, settings.protocol), settings.engine
    )
    experiment = reproduce_experiment(settings, config)
    print(
        f"reproduce: {len(experiment.cells)} cells, {experiment.episodes} episodes "
        f"(the paper's grid, the calibration"
        f"{', the robustness section' if settings.robustness_episodes else ''}), "
        f"{settings.workers or os.cpu_count()} workers, rrd={settings.rrd}",
        flush=True,
    )
    found: dict = {}

    def write(results: Results, run_dir) -> None:
        found["manifest"] = _write_outputs(settings, results, started, load_start)
        run_dir.note(reproduce=found["manifest"])

    execute.run(
        experiment,
        settings.out,
        backend=execute.Backend(workers=settings.workers),
        directory=execute.Directory(
            resume=True,
            option="--run",
            grow_hint="another --run",
            resume_hint="run the same command again to continue",
            labels=dict(OPTIONS) | {"methods": "methods"},
        ),
        progress=progress,
        write=write,
    )
    return found["manifest"]


def _write_outputs(settings, results: Results, started, load_start) -> dict:
    """Every output of the reproduction from its `Results`; its manifest record."""
    writing = time.perf_counter()
    out = settings.out
    calibration = results.calibration(MAIN)
    files.write_json(out / "calibration.json", calibration.to_dict())
    rows = table_rows(all_cells(), results, MAIN)
    write_table(rows, out)

    # the figures and the claims need the optional extras plots and analysis
    from repro.reproduce import (
        aggregates,
        claims,
        figures,
        robustness,
        robustness_figures,
    )
    from repro.reproduce.report import write_report

    figure_paths = figures.write_all(out / "figures", rows, calibration)
    noisy = claims.decoherence.read_cells(Path(settings.sweeps_dir))
    claim_rows = claims.evaluate(rows, noisy=noisy)
    claims.write_markdown(claim_rows, out / "claims.md")
    files.write_json(out / "claims.json", [c.to_dict() for c in claim_rows])
    run_rrd = _record_run(settings, rows, results.experiment.points[0].config)
    robust, improvements = [], []
    if settings.robustness_episodes:
        robust = robustness.robustness_rows(results)
        robustness.write_tables(robust, results, out)
        figure_paths += robustness_figures.write_figures(robust, results, out)
        improvements, aggregate_figures = aggregates.write_aggregates(results, out)
        figure_paths += aggregate_figures
    write_report(
        out / "report.html",
        settings,
        rows,
        figure_paths,
        claim_rows,
        robust,
        improvements,
    )
    manifest = _manifest(settings, results, started, run_rrd)
    manifest["machine"]["load_average_1min"] = {
        "start": load_start[0],
        "end": os.getloadavg()[0],
    }
    manifest["sections_s"] = section_times(
        results.wall_time_s, time.perf_counter() - writing
    )
    manifest["timings"] = decision_timings()
    return manifest


def decision_timings(repeats: int = 2000) -> dict:
    """Mean wall time of one decision per qgame preset here (claim C18's numbers).

    Machine-dependent, so it goes to the manifest, never to the claims.
    """
    context = qgame.models.Context(iv_gate="Z")
    timings = {}
    for name in qgame.models.names():
        model = qgame.models.get(name)
        start = time.perf_counter()
        for _ in range(repeats):
            model.joint(qgame.MERGING, context)
        timings[f"{name}_decision_us"] = round(
            (time.perf_counter() - start) / repeats * 1e6, 2
        )
    return timings


def _check_methods(cells: list[Cell]) -> None:
    """Fail before any work if a cell's method is not registered."""
    for name in dict.fromkeys(c.method for c in cells):
        try:
            get_method(name)
        except ValueError as error:
            raise ReproduceError(str(error)) from None


def _record_run(settings: Settings, rows: list[ResultRow], config) -> str | None:
    """The run-level `.rrd`: summary metrics per method (skipped with --rrd none)."""
    if settings.rrd == "none":
        return None
    from repro.recording import record_run

    records = [
        {
            "scenario": r.scenario,
            "method": r.label,
            "iv_policy": "all",
            "episodes": r.episodes,
            "collision_rate": r.collision_rate,
            "success_rate": r.success_rate,
            "mean_headway_m": r.mean_headway_m,
        }
        for r in rows
    ]
    path = settings.rrd_root / settings.run / "run.rrd"
    return str(record_run(path, records, run=settings.run, config=config))


def main(args: argparse.Namespace) -> int:
    """Run from parsed CLI arguments; print the table and where everything went."""
    settings = settings_from_args(args)
    manifest = run(settings, progress=True)
    out = settings.out
    print((out / "table.md").read_text())
    from repro.reproduce import claims

    banner = claims.power_banner(claims.read_json(out / "claims.json"))
    if banner:
        print(banner)
    print(f"results:  {out}/ (table.md, table.csv, claims.md, report.html, ...)")
    print(f"report:   {out / 'report.html'}")
    print(f"episodes: {out / 'episodes' / 'episodes.parquet'}")
    rrd = manifest["rrd"]
    if settings.rrd == "none":
        print("rrd:      none written (--rrd none)")
    else:
        print(
            f"rrd:      {settings.rrd_root / settings.run}/ ({rrd['recordings']} "
            f"episodes in {rrd['files']} files, {rrd['bytes'] / 1e6:.0f} MB)"
        )
    print(
        f"wall time {manifest['wall_time_s']:.0f} s for {manifest['episodes']} "
        f"episodes ({manifest['episodes_run']} run by this invocation): "
        + ", ".join(f"{name} {s:.0f} s" for name, s in manifest["sections_s"].items())
    )
    if manifest["episode_errors"]:
        print(
            f"error: {manifest['episode_errors']} episodes raised; see the "
            "'error' column",
            file=sys.stderr,
        )
        return 1
    return 0
