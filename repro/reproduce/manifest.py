"""The run's identity (`run.json`) and its manifest (`manifest.json`).

Moved here unchanged from the single-module reproduce; timings and machine
details live in the manifest, never in the claims.
"""

from __future__ import annotations

import datetime as dt
import importlib.metadata
import json
import os
import platform
import subprocess
import sys
import time
from dataclasses import asdict
from pathlib import Path

from .. import files
from .cli import ReproduceError, Settings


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
