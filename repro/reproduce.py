"""`python -m repro reproduce`: the paper's evaluation, end to end, beside its numbers.

Steps: build the grid (the paper's rows under the uniform IV, the ablations
`qg-g4-blind` and CG-MS under the `mixed` IV, and the forced-action
calibration), run it with the runner (progress with ETA, resumable, one `.rrd`
per episode), then write under `results/<run>/` the results table, the
figures, the claims, a self-contained HTML report and a manifest, and under
`rrd_out/<run>/` a run-level `.rrd` beside the episodes'.
"""

from __future__ import annotations

import argparse
import base64
import csv
import datetime as dt
import html
import importlib.metadata
import io
import json
import math
import os
import platform
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import pyarrow.parquet as pq

from . import files, paper
from .calibration import calibration_matrix, calibration_tasks
from .chunks import grid
from .config import SCENARIOS, load_config
from .methods import get_method
from .metrics import Z_95, CellResult
from .runner import RunError, run_tasks
from .sweeps import load_sweep, shipped_sweeps

FULL_EPISODES = 1000  # per cell: 95 % Wilson half-width <= 3.1 points at any rate
FULL_CALIBRATION_EPISODES = 500  # per forced joint action and scenario
QUICK_EPISODES = 50
QUICK_CALIBRATION_EPISODES = 20
RRD_MODES = ("all", "failures", "none")
ABLATIONS = (("qg-g4-blind", "uniform"), ("cg-ms", "mixed"))
"""(method, IV policy) cells run in both scenarios beside the paper's rows."""


class ReproduceError(RunError):
    """A reproduction that cannot start (reported in one line, exit status 2)."""


@dataclass(frozen=True)
class Cell:
    """One row of the results table: a method under an IV policy in a scenario."""

    scenario: str
    method: str
    iv_policy: str
    ablation: bool  # True: ours, not a row of the paper's table

    @property
    def label(self) -> str:
        return (
            self.method
            if self.iv_policy == "uniform"
            else (f"{self.method} (IV {self.iv_policy})")
        )


def paper_cells() -> list[Cell]:
    """The paper's rows (uniform IV) and the ablations, per scenario."""
    cells = []
    for scenario in paper.SCENARIO_METHODS:
        for method in paper.SCENARIO_METHODS[scenario]:
            cells.append(Cell(scenario, method, paper.IV_POLICY, False))
        for method, iv_policy in ABLATIONS:
            cells.append(Cell(scenario, method, iv_policy, True))
    return cells


@dataclass(frozen=True)
class Settings:
    """What one reproduction runs and where it writes."""

    run: str
    episodes: int
    calibration_episodes: int
    seed: int = 0
    config_path: str | None = None
    results_dir: str = "results"
    rrd_dir: str = "rrd_out"
    rrd: str = "all"
    workers: int | None = None
    sweeps_dir: str = "sweeps_out"

    @property
    def out(self) -> Path:
        return Path(self.results_dir) / self.run

    @property
    def rrd_root(self) -> Path:
        return Path(self.rrd_dir)


def run(settings: Settings, *, progress: bool | None = None) -> dict:
    """Run the reproduction and write every output; return the manifest.

    `progress`: a progress bar with rate and ETA on stderr (None: on a terminal).
    """
    started = time.time()
    load_start = os.getloadavg()
    cells = paper_cells()
    _check_methods(cells)
    config = load_config(settings.config_path)
    out = settings.out
    out.mkdir(parents=True, exist_ok=True)
    _check_resumable(out, settings, config)
    tasks = [
        task
        for c in cells
        for task in grid(
            [c.scenario], [c.method], [c.iv_policy], settings.episodes, settings.seed
        )
    ]
    tasks += calibration_tasks(
        list(SCENARIOS), settings.calibration_episodes, settings.seed
    )
    print(
        f"reproduce: {len(cells)} cells x {settings.episodes} episodes + calibration "
        f"{settings.calibration_episodes} x 4 joint actions x {len(SCENARIOS)} "
        f"scenarios = {len(tasks)} episodes, {settings.workers or os.cpu_count()} "
        f"workers, rrd={settings.rrd}",
        flush=True,
    )
    recorder = None
    if settings.rrd != "none":
        from .recording import EpisodeRecorder

        recorder = EpisodeRecorder(
            str(settings.rrd_root), settings.run, config, settings.rrd
        )
    summary = run_tasks(
        tasks,
        config,
        out / "episodes",
        workers=settings.workers,
        resume=True,
        progress=progress,
        recorder_factory=recorder,
    )
    calibration = calibration_matrix([r for r in summary if r.iv_policy == "forced"])
    files.write_json(out / "calibration.json", calibration)
    episodes = pq.read_table(out / "episodes" / "episodes.parquet").to_pylist()
    rows = table_rows(cells, summary, episodes, calibration)
    write_table(rows, out)

    from . import claims, figures

    figure_paths = figures.write_all(out / "figures", rows, calibration)
    claim_rows = claims.evaluate(rows, episodes)
    claims.write_markdown(claim_rows, out / "claims.md")
    files.write_json(out / "claims.json", [asdict(c) for c in claim_rows])
    run_rrd = _record_run(settings, rows, config)
    write_report(out / "report.html", settings, rows, figure_paths, claim_rows)
    manifest = _manifest(settings, config, started, tasks, summary, run_rrd)
    manifest["machine"]["load_average_1min"] = {
        "start": load_start[0],
        "end": os.getloadavg()[0],
    }
    files.write_json(out / "manifest.json", manifest)
    return manifest


def _check_methods(cells: list[Cell]) -> None:
    """Fail before any work if a cell's method is not registered."""
    for name in dict.fromkeys(c.method for c in cells):
        try:
            get_method(name)
        except ValueError as error:
            raise ReproduceError(str(error)) from None


def _check_resumable(out: Path, settings: Settings, config) -> None:
    """Refuse to mix runs with different seeds or configs in one directory."""
    identity = {"seed": settings.seed, "config": config.to_dict()}
    path = out / "run.json"
    if path.exists():
        previous = json.loads(path.read_text())
        if previous != json.loads(json.dumps(identity)):
            raise ReproduceError(
                f"{out} holds a run with another seed or config; pass another "
                "--run or --results-dir, or delete it"
            )
        return
    files.write_json(path, identity)


def table_rows(
    cells: list[Cell],
    summary: list[CellResult],
    episodes: list[dict],
    calibration: dict,
) -> list[dict]:
    """One record per cell: our rates with intervals, the paper's values, flags."""
    by_cell = {(r.scenario, r.method, r.iv_policy): r for r in summary}
    grouped: dict[tuple, list[dict]] = {}
    for e in episodes:
        grouped.setdefault((e["scenario"], e["method"], e["iv_policy"]), []).append(e)
    rows = []
    for cell in cells:
        key = (cell.scenario, cell.method, cell.iv_policy)
        ref = None if cell.ablation else paper.RESULTS.get((cell.scenario, cell.method))
        rec = by_cell[key]
        members = [e for e in grouped.get(key, []) if not e["error"]]
        row = {
            "scenario": cell.scenario,
            "method": cell.method,
            "iv_policy": cell.iv_policy,
            "label": cell.label,
            "source": "ours (ablation)" if cell.ablation else "paper",
            "paper_cr": ref.collision_rate if ref else None,
            "paper_sr": ref.success_rate if ref else None,
            "paper_hd_m": ref.mean_headway_m if ref else None,
            "episodes": rec.episodes,
            "errors": rec.errors,
            "cr": rec.collision_rate,
            "cr_ci": list(rec.collision_rate_ci),
            "sr": rec.success_rate,
            "sr_ci": list(rec.success_rate_ci),
            "hd_m": rec.mean_headway_m,
            "hd_ci": _mean_interval([e["headway_m"] for e in members]),
            "ev_first": _share(members, "ev_action", 0),
            "predicted_cr": predicted_collision_rate(members, calibration),
        }
        for name in ("cr", "sr", "hd"):
            ours = row[f"{name}_ci"]
            theirs = row[f"paper_{name}_m" if name == "hd" else f"paper_{name}"]
            row[f"{name}_flag"] = (
                None
                if theirs is None or math.isnan(ours[0])
                else not ours[0] <= theirs <= ours[1]
            )
        rows.append(row)
    return rows


def predicted_collision_rate(members: list[dict], calibration: dict) -> float | None:
    """Calibration's CR for these episodes: the EV's marginal at its decision,
    the IV's realised action, sum_j P_EV(j) P(collision | s_j,k); None without
    a game model."""
    if not members or any(math.isnan(e["p00"]) for e in members):
        return None
    cells = calibration[members[0]["scenario"]]
    total = 0.0
    for e in members:
        k = e["iv_action"]
        ev = (e["p00"] + e["p01"], e["p10"] + e["p11"])
        total += sum(ev[j] * cells[f"s{j}{k}"]["p_collision"] for j in (0, 1))
    return total / len(members)


def _share(members: list[dict], column: str, value) -> float:
    return sum(e[column] == value for e in members) / len(members) if members else 0.0


def _mean_interval(values: list[float]) -> list[float]:
    """Normal-approximation 95 % interval of a mean."""
    xs = [v for v in values if not math.isnan(v)]
    if len(xs) < 2:
        return [math.nan, math.nan]
    mean = sum(xs) / len(xs)
    sd = math.sqrt(sum((x - mean) ** 2 for x in xs) / (len(xs) - 1))
    half = Z_95 * sd / math.sqrt(len(xs))
    return [mean - half, mean + half]


CSV_FIELDS = [
    "scenario",
    "label",
    "method",
    "iv_policy",
    "source",
    "episodes",
    "errors",
    "cr",
    "cr_low",
    "cr_high",
    "paper_cr",
    "cr_flag",
    "sr",
    "sr_low",
    "sr_high",
    "paper_sr",
    "sr_flag",
    "hd_m",
    "hd_low",
    "hd_high",
    "paper_hd_m",
    "hd_flag",
    "predicted_cr",
]


def write_table(rows: list[dict], out: Path) -> None:
    """table.csv (machine-readable) and table.md (the paper's table, side by side)."""
    stream = io.StringIO()
    writer = csv.DictWriter(stream, CSV_FIELDS)
    writer.writeheader()
    for row in rows:
        flat = {k: row.get(k) for k in CSV_FIELDS}
        for name in ("cr", "sr", "hd"):
            low, high = row.get(f"{name}_ci") or (None, None)
            flat[f"{name}_low"], flat[f"{name}_high"] = low, high
        writer.writerow(flat)
    files.write_text(out / "table.csv", stream.getvalue())
    files.write_text(out / "table.md", markdown_table(rows))


def markdown_table(rows: list[dict]) -> str:
    """The results table in Markdown; `!` marks a paper value outside our interval."""
    lines = [
        "| scenario | method | source | n | CR ours [95% CI] | CR paper | "
        "SR ours [95% CI] | SR paper | HD ours m [95% CI] | HD paper m |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['scenario']} | {r['label']} | {r['source']} | {r['episodes']} | "
            f"{_pct(r['cr'])} [{_pct(r['cr_ci'][0])}, {_pct(r['cr_ci'][1])}] | "
            f"{_flagged(_pct(r['paper_cr']), r['cr_flag'])} | "
            f"{_pct(r['sr'])} [{_pct(r['sr_ci'][0])}, {_pct(r['sr_ci'][1])}] | "
            f"{_flagged(_pct(r['paper_sr']), r['sr_flag'])} | "
            f"{_num(r['hd_m'])} [{_num(r['hd_ci'][0])}, {_num(r['hd_ci'][1])}] | "
            f"{_flagged(_num(r['paper_hd_m']), r['hd_flag'])} |"
        )
    lines += [
        "",
        "`!` after a paper value: it lies outside our 95 % interval (Wilson for "
        "rates, normal for headway). `-`: the paper gives no value. Ablation rows "
        "are ours; the paper has none. Our headway is the mean EV-IV centre "
        "distance from the EV's decision to the episode's end (the paper does "
        "not define its own).",
        "",
    ]
    return "\n".join(lines)


def _pct(value) -> str:
    return "-" if value is None or math.isnan(value) else f"{100 * value:.1f}%"


def _num(value) -> str:
    return "-" if value is None or math.isnan(value) else f"{value:.2f}"


def _flagged(text: str, flag) -> str:
    return f"{text} !" if flag else text


def _record_run(settings: Settings, rows: list[dict], config) -> str | None:
    """The run-level `.rrd`: summary metrics per method (skipped with --rrd none)."""
    if settings.rrd == "none":
        return None
    from .recording import record_run

    records = [
        {
            "scenario": r["scenario"],
            "method": r["label"],
            "iv_policy": "all",
            "episodes": r["episodes"],
            "collision_rate": r["cr"],
            "success_rate": r["sr"],
            "mean_headway_m": r["hd_m"],
        }
        for r in rows
    ]
    path = settings.rrd_root / settings.run / "run.rrd"
    return str(record_run(path, records, run=settings.run, config=config))


def write_report(
    path: Path,
    settings: Settings,
    rows: list[dict],
    figure_paths: list[Path],
    claim_rows: list,
) -> None:
    """One self-contained HTML page: the table, the figures inline, the claims."""
    from .claims import STATUSES

    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        f"<title>Reproduction {html.escape(settings.run)}</title>",
        "<style>body{font-family:sans-serif;max-width:1100px;margin:auto}"
        "table{border-collapse:collapse;font-size:13px}"
        "td,th{border:1px solid #bbb;padding:3px 6px}img{max-width:100%}"
        ".flag{color:#b00;font-weight:bold}</style></head><body>",
        f"<h1>Reproduction of the paper's evaluation: run "
        f"<code>{html.escape(settings.run)}</code></h1>",
        f"<p>{settings.episodes} episodes per cell, root seed {settings.seed}; "
        f"calibration {settings.calibration_episodes} episodes per joint action.</p>",
        "<h2>Results table</h2>",
        _html_table(rows),
        "<h2>Claims</h2><table><tr><th>id</th><th>claim</th><th>status</th>"
        "<th>numbers</th><th>shown by</th></tr>",
    ]
    for c in claim_rows:
        parts.append(
            f"<tr><td>{c.id}</td><td>{html.escape(c.claim)}</td>"
            f"<td>{html.escape(c.status)}</td><td>{html.escape(c.numbers)}</td>"
            f"<td><code>{html.escape(c.evidence)}</code></td></tr>"
        )
    counts = {s: sum(c.status == s for c in claim_rows) for s in STATUSES}
    parts.append(
        "</table><p>"
        + ", ".join(f"{n} {html.escape(s)}" for s, n in counts.items())
        + "</p><h2>Figures</h2>"
    )
    for figure in figure_paths:
        parts.append(f"<h3>{html.escape(figure.stem)}</h3>{_inline_png(figure)}")
    parts += sweep_section(Path(settings.sweeps_dir))
    parts.append("</body></html>\n")
    files.write_text(path, "\n".join(parts))


def sweep_section(sweeps_dir: Path) -> list[str]:
    """HTML for the shipped sweeps: a finished one's figure inline, else its command."""
    parts = ["<h2>Sweeps</h2>"]
    for name in shipped_sweeps():
        figure = sweeps_dir / name / f"{name}.png"
        description = html.escape(load_sweep(name).description)
        parts.append(f"<h3>{html.escape(name)}: {description}</h3>")
        if figure.is_file():
            parts.append(_inline_png(figure))
        else:
            parts.append(
                f"<p>not run yet: <code>python -m repro sweep --config "
                f"{html.escape(name)}</code> writes "
                f"<code>{html.escape(str(figure))}</code></p>"
            )
    return parts


def _inline_png(path: Path) -> str:
    """An <img> carrying the PNG at `path` itself (the page stays self-contained)."""
    data = base64.b64encode(path.read_bytes()).decode()
    return f"<img alt='{html.escape(path.stem)}' src='data:image/png;base64,{data}'>"


def _html_table(rows: list[dict]) -> str:
    head = (
        "<table><tr><th>scenario</th><th>method</th><th>source</th><th>n</th>"
        "<th>CR ours [95% CI]</th><th>CR paper</th><th>SR ours [95% CI]</th>"
        "<th>SR paper</th><th>HD ours m</th><th>HD paper m</th></tr>"
    )
    body = []
    for r in rows:
        cells = [r["scenario"], html.escape(r["label"]), r["source"], r["episodes"]]
        for name, fmt in (("cr", _pct), ("sr", _pct), ("hd", _num)):
            paper_key = "paper_hd_m" if name == "hd" else f"paper_{name}"
            ours = r["hd_m"] if name == "hd" else r[name]
            low, high = r[f"{name}_ci"]
            cells.append(f"{fmt(ours)} [{fmt(low)}, {fmt(high)}]")
            mark = " class='flag'" if r[f"{name}_flag"] else ""
            cells.append(f"<span{mark}>{fmt(r[paper_key])}</span>")
        body.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
    note = "<p>Red: the paper's value lies outside our 95 % interval.</p>"
    return head + "".join(body) + "</table>" + note


def _versions() -> dict[str, str]:
    versions = {"python": sys.version.split()[0]}
    for dist in (
        "qgame-driving",
        "numpy",
        "highway-env",
        "gymnasium",
        "rerun-sdk",
        "matplotlib",
        "pyarrow",
    ):
        try:
            versions[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            versions[dist] = "not installed"
    return versions


def _git_commit() -> str | None:
    try:
        result = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            cwd=Path(__file__).parent,
            check=True,
        )
    except (OSError, subprocess.CalledProcessError):
        return None
    return result.stdout.strip()


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def _manifest(settings, config, started, tasks, summary, run_rrd) -> dict:
    rrd_files = list((settings.rrd_root / settings.run).rglob("*.rrd"))
    ended = time.time()
    return {
        "command": [sys.executable, "-m", "repro", *sys.argv[1:]],
        "settings": asdict(settings),
        "root_seed": settings.seed,
        "config": config.to_dict(),
        "versions": _versions(),
        "git_commit": _git_commit(),
        "machine": {
            "platform": platform.platform(),
            "cpu": _cpu_model(),
            "cpu_count": os.cpu_count(),
        },
        "started": _iso(started),
        "ended": _iso(ended),
        "wall_time_s": round(ended - started, 1),
        "episodes": len(tasks),
        "episode_errors": sum(r.errors for r in summary),
        "rrd": {
            "mode": settings.rrd,
            "run_rrd": run_rrd,
            "files": len(rrd_files),
            "bytes": sum(f.stat().st_size for f in rrd_files),
        },
    }


def _iso(seconds: float) -> str:
    return dt.datetime.fromtimestamp(seconds, dt.UTC).isoformat(timespec="seconds")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The `reproduce` subcommand's options."""
    parser.add_argument(
        "--quick",
        action="store_true",
        help=f"smoke-test size: {QUICK_EPISODES} episodes per cell, "
        f"{QUICK_CALIBRATION_EPISODES} per calibration cell",
    )
    parser.add_argument("--episodes", type=int, help="episodes per cell (overrides)")
    parser.add_argument(
        "--calibration-episodes", type=int, help="episodes per forced joint action"
    )
    parser.add_argument("--seed", type=int, default=0, help="root seed (default 0)")
    parser.add_argument("--run", help="run name (default: full, or quick with --quick)")
    parser.add_argument("--results-dir", default="results", help="default: results")
    parser.add_argument("--rrd-dir", default="rrd_out", help="default: rrd_out")
    parser.add_argument(
        "--rrd",
        choices=RRD_MODES,
        default="all",
        help="which episodes get an .rrd (default: all)",
    )
    parser.add_argument("--config", default=None, help="TOML run config")
    parser.add_argument(
        "--workers", type=int, default=None, help="processes (default: all cores)"
    )
    parser.add_argument(
        "--sweeps-dir",
        default="sweeps_out",
        help="where finished sweeps are read for the report (default: sweeps_out)",
    )


def settings_from_args(args: argparse.Namespace) -> Settings:
    """Settings from parsed arguments; a bad value raises ReproduceError."""
    episodes = args.episodes
    if episodes is None:
        episodes = QUICK_EPISODES if args.quick else FULL_EPISODES
    calibration = args.calibration_episodes
    if calibration is None:
        calibration = (
            QUICK_CALIBRATION_EPISODES if args.quick else FULL_CALIBRATION_EPISODES
        )
    if episodes < 1:
        raise ReproduceError(f"--episodes: must be >= 1, got {episodes}")
    if calibration < 1:
        raise ReproduceError(f"--calibration-episodes: must be >= 1, got {calibration}")
    if args.workers is not None and args.workers < 1:
        raise ReproduceError(f"--workers: must be >= 1, got {args.workers}")
    if args.seed < 0:
        raise ReproduceError(f"--seed: must be >= 0, got {args.seed}")
    return Settings(
        run=args.run or ("quick" if args.quick else "full"),
        episodes=episodes,
        calibration_episodes=calibration,
        seed=args.seed,
        config_path=args.config,
        results_dir=args.results_dir,
        rrd_dir=args.rrd_dir,
        rrd=args.rrd,
        workers=args.workers,
        sweeps_dir=args.sweeps_dir,
    )


def main(args: argparse.Namespace) -> int:
    """Run from parsed CLI arguments; print the table and where everything went."""
    settings = settings_from_args(args)
    manifest = run(settings, progress=True)
    out = settings.out
    print((out / "table.md").read_text())
    print(f"results:  {out}/ (table.md, table.csv, claims.md, report.html, ...)")
    print(f"report:   {out / 'report.html'}")
    print(f"episodes: {out / 'episodes' / 'episodes.parquet'}")
    rrd = manifest["rrd"]
    print(
        f"rrd:      {settings.rrd_root / settings.run}/ ({rrd['files']} files, "
        f"{rrd['bytes'] / 1e6:.0f} MB)"
    )
    print(
        f"wall time {manifest['wall_time_s']:.0f} s for {manifest['episodes']} "
        "episodes (this invocation)"
    )
    if manifest["episode_errors"]:
        print(
            f"error: {manifest['episode_errors']} episodes raised; see the "
            "'error' column",
            file=sys.stderr,
        )
        return 1
    return 0
