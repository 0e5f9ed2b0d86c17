"""Running a sweep: one resumable run per config point, one tidy table, outputs.

The sweep's directory is opened with `repro.rundir.RunDir`: its identity is
the sweep file's content with the resolved base config, seed, cells' methods
and package versions; a resume must name the same sweep (a sweep never grows:
a changed file is another sweep, in another directory).
"""

from __future__ import annotations

import csv
import hashlib
import io
from pathlib import Path

import pyarrow as pa

from repro import table as tables
from repro.experiments import execute
from repro.experiments.experiment import Cell as ECell
from repro.experiments.experiment import Experiment, Point
from repro.experiments.results import Results
from repro.rundir import files
from repro.rundir import identity as identities
from repro.sweeps.spec import PARAM, SUMMARY_KEYS, Cell, Sweep, point_config
from repro.sweeps.tornado import KNOB, KNOB_VALUE


def sweep_experiment(sweep: Sweep) -> Experiment:
    """One point per distinct override set, one cell per grid point."""
    cells = sweep.cells()
    overrides = _unique(c.overrides for c in cells)
    return Experiment(
        "sweep",
        tuple(
            Point(_point(o), point_config(sweep.base, o), recorded=False)
            for o in overrides
        ),
        tuple(
            ECell(
                c.scenario, c.method, c.iv_policy, sweep.episodes, _point(c.overrides)
            )
            for c in cells
        ),
        sweep.seed,
        facts=(("episodes", sweep.episodes), ("sweep", sweep.raw)),
    )


def run_sweep(
    sweep: Sweep,
    out_dir: Path,
    *,
    workers: int | None = None,
    resume: bool = False,
    backend: str = "local",
    address: str | None = None,
    progress: bool | None = None,
) -> list[dict]:
    """Run every cell into `out_dir`; write the sweep's table, cells and figure."""
    found: dict = {}

    def write(results: Results, run_dir) -> None:
        found["records"] = _write_outputs(sweep, results, out_dir)

    execute.run(
        sweep_experiment(sweep),
        out_dir,
        backend=execute.Backend(backend, workers, address),
        directory=execute.Directory(resume=resume, labels=LABELS),
        progress=progress,
        write=write,
    )
    return found["records"]


LABELS = {key: "--config" for key in [*identities.OPTIONS, "sweep"]} | {"kind": "--out"}
"""A sweep's every field comes from its file (`--config`)."""


def _write_outputs(sweep: Sweep, results: Results, out_dir: Path) -> list[dict]:
    """The sweep's table, its cells' records (CSV) and figure; the records."""
    table = sweep_table(sweep, results)
    files.write_parquet(out_dir / "sweep.parquet", table)
    records = cell_records(sweep, results)
    _write_csv(records, out_dir / "cells.csv")
    if sweep.figure:
        from repro.sweeps.figures import plot

        png = plot(sweep, records, out_dir / f"{sweep.name}.png")
        _record(sweep, records, [png], out_dir)
    return records


def sweep_table(sweep: Sweep, results: Results) -> pa.Table:
    """The episodes of every cell with one column per parameter, in cell order
    (a one-at-a-time sweep's knob and its value as two text columns)."""
    parts = []
    by_group: dict[tuple, dict[str, Cell]] = {}
    for cell in sweep.cells():
        by_group.setdefault(cell.overrides, {})[cell.method] = cell
    varied = dict(sweep.vary)
    for overrides, members in by_group.items():
        episodes = tables.to_table(list(results.episodes[_point(overrides)]))
        names = episodes.column("method").to_pylist()
        for key, value in overrides:
            if key not in varied:
                episodes = episodes.append_column(key, pa.array([value] * len(names)))
        if varied:
            labels = dict(next(iter(members.values())).labels)
            for key in (KNOB, KNOB_VALUE):
                episodes = episodes.append_column(
                    key, pa.array([labels[key]] * len(names))
                )
        param_keys = [k for k, _ in next(iter(members.values())).params]
        for key in param_keys:
            column = [dict(members[n].params)[key] for n in names]
            episodes = episodes.append_column(PARAM + key, pa.array(column))
        parts.append(episodes)
    return pa.concat_tables(parts)


def cell_records(sweep: Sweep, results: Results) -> list[dict]:
    """One summary record per cell (its `CellResult` from the runner), with the
    cell's parameters and its axis labels, in cell order."""
    records = []
    for cell in sweep.cells():
        point = _point(cell.overrides)
        key = (cell.scenario, cell.method, cell.iv_policy)
        record = results.result(point, key).to_dict()
        labels = dict(cell.labels)
        params = {k: v for k, v in cell.overrides if k not in dict(sweep.vary)}
        params |= {k: labels[k] for k in (KNOB, KNOB_VALUE) if k in labels}
        params |= {PARAM + k: v for k, v in cell.params}
        records.append(
            {
                **params,
                **record,
                "labels": labels,
                "overrides": dict(cell.overrides),
            }
        )
    return records


def _point(overrides: tuple) -> str:
    """The point (directory under the sweep's) of one override set."""
    if not overrides:
        return "runs/base"
    return "runs/" + hashlib.sha1(repr(overrides).encode()).hexdigest()[:12]


def _unique(values) -> list:
    return list(dict.fromkeys(values))


def _write_csv(records: list[dict], path: Path) -> None:
    skip = {"labels", "overrides", "collision_rate_ci", "success_rate_ci"}
    fields = [k for k in records[0] if k not in skip]
    stream = io.StringIO()
    writer = csv.writer(stream)
    writer.writerow([*fields, "cr_low", "cr_high", "sr_low", "sr_high"])
    for r in records:
        ci = [*r["collision_rate_ci"], *r["success_rate_ci"]]
        writer.writerow([r[k] for k in fields] + ci)
    files.write_text(path, stream.getvalue())


def _record(sweep: Sweep, records: list[dict], pngs: list[Path], out: Path) -> None:
    """The run-level `.rrd` files, when rerun-sdk is installed."""
    try:
        from repro.recording import record_run
    except ImportError:
        return
    from repro.sweeps.figures import record_figures

    summary = []
    for r in records:
        label = r["method"] + "".join(f" {k}={v}" for k, v in r["overrides"].items())
        summary.append(
            {k: r[k] for k in SUMMARY_KEYS} | {"method": label},
        )
    record_run(out / "sweep.rrd", summary, run=f"sweep {sweep.name}", config=sweep.base)
    record_figures(out / "figures.rrd", pngs, run=f"sweep {sweep.name}")
