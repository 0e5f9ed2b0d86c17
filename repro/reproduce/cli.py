"""The `reproduce` subcommand's options and the `Settings` they make."""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

from repro.config import ConfigError, resolve_protocol
from repro.execution.runner import RunError
from repro.recording_options import RRD_LAYOUTS, RRD_MODES

FULL_EPISODES = 1000  # per cell: 95 % Wilson half-width <= 3.1 points at any rate
FULL_CALIBRATION_EPISODES = 500  # per forced joint action and scenario
QUICK_EPISODES = 50
QUICK_CALIBRATION_EPISODES = 20
ROBUST_FULL = 200  # per cell and arm of the robustness section: half-width <= 6.9 pt
ROBUST_QUICK = 20


class ReproduceError(RunError):
    """A reproduction that cannot start (reported in one line, exit status 2)."""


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
    rrd_layout: str = "cell"
    workers: int | None = None
    sweeps_dir: str = "sweeps_out"
    protocol: str | None = None  # preset of the main grid (None: the paper's)
    engine: str | None = None  # `protocol.engine` of every point (None: the config's)
    robustness_episodes: int = 0  # per cell and arm (0: no section)

    @property
    def out(self) -> Path:
        return Path(self.results_dir) / self.run

    @property
    def rrd_root(self) -> Path:
        return Path(self.rrd_dir)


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
    parser.add_argument(
        "--rrd-layout",
        choices=RRD_LAYOUTS,
        default="cell",
        help="one .rrd per cell holding its episodes, or one per episode "
        "(default: cell)",
    )
    parser.add_argument("--config", default=None, help="TOML run config")
    parser.add_argument(
        "--workers", type=int, default=None, help="processes (default: all cores)"
    )
    parser.add_argument(
        "--protocol",
        default=None,
        help="protocol preset of the main grid (default: paper; "
        "python -m repro protocols lists them)",
    )
    parser.add_argument(
        "--robustness-episodes",
        type=int,
        default=None,
        help=f"episodes per cell of the robustness section (default "
        f"{ROBUST_FULL}, {ROBUST_QUICK} with --quick; 0 skips it)",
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
    robustness = args.robustness_episodes
    if robustness is None:
        robustness = ROBUST_QUICK if args.quick else ROBUST_FULL
    if robustness < 0:
        raise ReproduceError(f"--robustness-episodes: must be >= 0, got {robustness}")
    if args.protocol is not None:
        try:
            resolve_protocol(args.protocol)
        except ConfigError as error:
            message = str(error).removeprefix("protocol: ")
            raise ReproduceError(f"--protocol: {message}") from None
    return Settings(
        run=args.run or ("quick" if args.quick else "full"),
        episodes=episodes,
        calibration_episodes=calibration,
        seed=args.seed,
        config_path=args.config,
        results_dir=args.results_dir,
        rrd_dir=args.rrd_dir,
        rrd=args.rrd,
        rrd_layout=args.rrd_layout,
        workers=args.workers,
        sweeps_dir=args.sweeps_dir,
        protocol=args.protocol,
        engine=getattr(args, "engine", None),
        robustness_episodes=robustness,
    )
