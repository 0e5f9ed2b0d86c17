"""What one reproduction records in the run's `manifest.json` (its entry's
`reproduce`); its identity is its experiment's (`repro.experiments`).

Timings and machine details live in the manifest, never in the claims.
"""

from __future__ import annotations

import datetime as dt
import os
import platform
import sys
import time
from dataclasses import asdict
from pathlib import Path

from repro.rundir import identity

REPORT_PACKAGES = ("rerun-sdk", "matplotlib", "scipy")
"""Packages the report depends on, recorded beside the identity's."""


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def _manifest(settings, results, started, run_rrd) -> dict:
    rrd_files = sorted((settings.rrd_root / settings.run).glob("*/*/*.rrd"))
    found = identity.versions(REPORT_PACKAGES)
    ended = time.time()
    return {
        "command": [sys.executable, "-m", "repro", *sys.argv[1:]],
        "settings": asdict(settings),
        "root_seed": settings.seed,
        "config": results.experiment.points[0].config.to_dict(),
        "versions": {k: v for k, v in found.items() if k != "git_commit"},
        "git_commit": found["git_commit"],
        "machine": {
            "platform": platform.platform(),
            "cpu": _cpu_model(),
            "cpu_count": os.cpu_count(),
        },
        "started": _iso(started),
        "ended": _iso(ended),
        "wall_time_s": round(ended - started, 1),
        "episodes": results.episodes_asked,
        "episodes_run": results.episodes_run,
        "episode_errors": results.errors,
        "rrd": {
            "mode": settings.rrd,
            "layout": settings.rrd_layout,
            "run_rrd": run_rrd,
            "files": len(rrd_files),
            "recordings": _recordings(rrd_files),
            "bytes": sum(f.stat().st_size for f in rrd_files),
        },
    }


GRID = "paper grid and calibration"
"""The section of the main point: the paper's grid, the intersection and the
calibration."""


def section_times(wall_time_s, outputs_s: float) -> dict[str, float]:
    """This invocation's wall time per section, in running order: the paper's
    grid with its calibration, the robustness section per preset (its
    calibration and its arms, `cells.robustness_points`: under
    `robustness/<preset>`), then writing the tables, figures and report."""
    sections: dict[str, float] = {}
    for point, seconds in wall_time_s.items():
        within = point.split("/")
        name = f"robustness, {within[1]}" if within[0] == "robustness" else GRID
        sections[name] = round(sections.get(name, 0.0) + seconds, 1)
    sections["tables, figures and report"] = round(outputs_s, 1)
    return sections


def _recordings(paths) -> int:
    """How many episode recordings the files hold (read from their footers)."""
    if not paths:
        return 0
    from repro.recording import recording_ids

    return sum(len(recording_ids(path)) for path in paths)


def _iso(seconds: float) -> str:
    return dt.datetime.fromtimestamp(seconds, dt.UTC).isoformat(timespec="seconds")
