"""`python -m repro`: run episodes, calibrate the scenarios, list the methods.

A user mistake gets one line on stderr and exit status 2 before any work
starts (bad values, unusable paths, a directory that holds another run or is
being written, a missing optional extra); episodes that raise are recorded,
and the command then exits 1. Ctrl-C is one line saying what was kept and
how to resume, exit status 130. `run` and `calibrate` open `--out` with
`repro.rundir.RunDir`: identity, lock, manifest of invocations.

Past 300 lines for one reason: it parses every subcommand in one place, and
each subcommand's work is a call into the module that does it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from repro import anchors, reproduce, rundir, show, sweeps
from repro.config import (
    ENGINES,
    SCENARIOS,
    ConfigError,
    load_config,
    protocol_presets,
    with_engine,
)
from repro.engine.iv_policies import IV_POLICIES
from repro.engine.outcomes import OUTCOMES
from repro.experiments import calibration, execute, grid
from repro.experiments.experiment import Recording
from repro.extras import install_hint
from repro.methods import get_method, methods, shipped_policies
from repro.metrics import CellResult
from repro.recording_options import RRD_LAYOUTS, RRD_MODES
from repro.rundir import RunError


class UsageError(Exception):
    """A command-line mistake: reported in one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):
        raise UsageError(message)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="python -m repro", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(
        dest="command", required=True, parser_class=_Parser
    )

    run = commands.add_parser("run", help="run methods over seeded episodes")
    _common(run)
    run.add_argument(
        "--method", action="append", required=True, help="method name (repeatable)"
    )
    run.add_argument(
        "--iv-policy",
        action="append",
        choices=list(IV_POLICIES),
        help="IV policy (repeatable; default: uniform)",
    )
    _backend_options(run)
    run.add_argument(
        "--rrd",
        choices=RRD_MODES,
        default="all",
        help="which episodes get a Rerun .rrd (default: all)",
    )
    run.add_argument(
        "--rrd-dir",
        default="rrd_out",
        help="root of the .rrd files: RRD_DIR/<name of --out>/... (default: rrd_out)",
    )
    run.add_argument(
        "--rrd-layout",
        choices=RRD_LAYOUTS,
        default="cell",
        help="one .rrd per cell holding its episodes, or one per episode "
        "(default: cell)",
    )

    sweep = commands.add_parser("sweep", help="run a parameter sweep (repro/sweeps/)")
    sweeps.add_arguments(sweep)
    engine_option(sweep)
    _backend_options(sweep)

    cal = commands.add_parser("calibrate", help="measure P(outcome | joint action)")
    _common(cal)

    commands.add_parser("methods", help="list every method with a one-line description")
    commands.add_parser("protocols", help="list the shipped protocol presets")

    anchors.add_arguments(
        commands.add_parser(
            "anchor", help="idm-stock beside highway-env's stock env, IDM ego"
        )
    )
    reproducing = commands.add_parser(
        "reproduce", help="the paper's table, figures and claims, side by side"
    )
    reproduce.add_arguments(reproducing)
    engine_option(reproducing)
    show.add_arguments(
        commands.add_parser(
            "show", help="open chosen episodes of a run in the Rerun viewer"
        )
    )
    return parser


def _backend_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--backend",
        choices=["local", "ray"],
        default="local",
        help="local process pool (default) or Ray",
    )
    parser.add_argument(
        "--address",
        default=None,
        help="Ray address (auto, ray://host:port; default: start a local Ray)",
    )


def engine_option(parser: argparse.ArgumentParser) -> None:
    """`--engine`, for every command that runs episodes."""
    parser.add_argument(
        "--engine",
        choices=ENGINES,
        default=None,
        help="what steps the simulation; the two engines give the same episodes "
        "(default: the config's protocol.engine, fast)",
    )


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--scenario",
        action="append",
        choices=list(SCENARIOS),
        help="scenario (repeatable; default: every one)",
    )
    parser.add_argument("--episodes", type=int, required=True, help="episodes per cell")
    parser.add_argument("--seed", type=int, default=0, help="root seed (default 0)")
    parser.add_argument("--out", required=True, help="output directory")
    parser.add_argument(
        "--workers", type=int, default=None, help="processes (default: all cores)"
    )
    parser.add_argument("--config", default=None, help="TOML run config")
    parser.add_argument(
        "--protocol",
        default=None,
        help="protocol preset laid over the config: a shipped name "
        "(python -m repro protocols) or a .toml file (default: paper)",
    )
    engine_option(parser)
    parser.add_argument(
        "--resume",
        action="store_true",
        help="continue the run in --out (refused if it was made otherwise)",
    )
    parser.add_argument(
        "--grow",
        action="store_true",
        help="continue the run in --out with more episodes, scenarios, methods or "
        "IV policies (every earlier row is kept)",
    )


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
        if args.command == "methods":
            for name, policy in methods().items():
                print(f"{name:12s} {policy.description}")
            for name in shipped_policies():
                print(f"{name:12s} {get_method(name).description}")
            return 0
        if args.command == "protocols":
            for name, description in protocol_presets().items():
                print(f"{name:17s} {description}")
            return 0
        if getattr(args, "address", None) and args.backend != "ray":
            raise UsageError("--address: only with --backend ray")
        if args.command == "sweep":
            return sweeps.main(args)
        if args.command == "reproduce":
            _check_reproduce_paths(args)
            return reproduce.main(args)
        if args.command == "show":
            return show.main(args)
        if args.command == "anchor":
            try:
                config = anchors.check(args)
            except ValueError as error:
                raise UsageError(str(error)) from None
            return anchors.main(args, config)
        config = _validate(args)
        if args.command == "calibrate":
            return _calibrate(args, config)
        return _run(args, config)
    except (UsageError, ConfigError, RunError, show.ShowError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except ModuleNotFoundError as error:
        hint = install_hint(error)
        if hint is None:
            raise
        print(f"error: {hint}", file=sys.stderr)
        return 2
    except OSError as error:  # a recording or table that could not be written
        print(f"error: {error}; finished episodes are kept in --out", file=sys.stderr)
        return 1
    except execute.Interrupted as stop:  # Ctrl-C during a run: 128 + SIGINT
        print(f"interrupted: {stop}", file=sys.stderr)
        return 130
    except KeyboardInterrupt:  # Ctrl-C before or after a run: nothing to resume
        print("interrupted: no run was in progress", file=sys.stderr)
        return 130


def _run(args, config) -> int:
    recording = Recording(
        args.rrd, Path(args.rrd_dir), args.out.resolve().name, args.rrd_layout
    )
    experiment = grid.grid_experiment(
        config,
        _unique(args.scenario or SCENARIOS),
        _unique(args.method),
        _unique(args.iv_policy or ["uniform"]),
        args.episodes,
        args.seed,
        recording,
    )
    results = execute.run(
        experiment,
        args.out,
        backend=execute.Backend(args.backend, args.workers, args.address),
        directory=execute.Directory(resume=args.resume, grow=args.grow),
        write=grid.write,
    )
    _print_summary(results.summaries[""])
    print(f"wrote {args.out / 'episodes.parquet'} and {args.out / 'summary.json'}")
    if recording.on:
        print(
            f"wrote .rrd files under {recording.root / recording.run} "
            f"(run-level: {grid.run_rrd(recording)})"
        )
    if results.errors:
        print(
            f"error: {results.errors} episodes raised; see the 'error' column",
            file=sys.stderr,
        )
        return 1
    return 0


def _calibrate(args, config) -> int:
    experiment = calibration.calibration_experiment(
        config, _unique(args.scenario or SCENARIOS), args.episodes, args.seed
    )
    results = execute.run(
        experiment,
        args.out,
        backend=execute.Backend(workers=args.workers),
        directory=execute.Directory(resume=args.resume, grow=args.grow),
        write=calibration.write,
    )
    _print_calibration(results.calibration().to_dict())
    print(f"wrote {args.out / 'calibration.json'}")
    return 0


def _validate(args):
    """Check every argument before any work starts; return the run config."""
    if args.episodes < 1:
        raise UsageError(f"--episodes: must be >= 1, got {args.episodes}")
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers: must be >= 1, got {args.workers}")
    if args.seed < 0:
        raise UsageError(f"--seed: must be >= 0, got {args.seed}")
    for name in getattr(args, "method", None) or []:
        try:
            get_method(name)
        except ValueError as error:
            message = str(error).removeprefix("method: ")
            raise UsageError(f"--method {name!r}: {message}") from None
    config = load_config(rundir.config_file("--config", args.config), args.protocol)
    config = with_engine(config, args.engine)
    args.out = rundir.out_dir("--out", args.out)
    if getattr(args, "rrd", "none") != "none":
        args.rrd_dir = rundir.out_dir("--rrd-dir", args.rrd_dir)
    return config


def _check_reproduce_paths(args) -> None:
    """`reproduce`'s paths, before any work: a safe `--run` name (it becomes a
    directory under --results-dir and --rrd-dir), usable directories, a
    readable `--config`."""
    if args.run is not None:
        rundir.run_name("--run", args.run)
    rundir.config_file("--config", args.config)
    rundir.out_dir("--results-dir", args.results_dir)
    if args.rrd != "none":
        rundir.out_dir("--rrd-dir", args.rrd_dir)


def _unique(values) -> list:
    return list(dict.fromkeys(values))


ROW = "{:11s} {:12s} {:9s} {:>6} {:>7} {:>7} {:>7} {:>7} {:>6}"


def _print_summary(summary: list[CellResult]) -> None:
    print(
        ROW.format(
            "scenario", "method", "iv", "n", "CR", "CR IV", "CR trf", "SR", "HD m"
        )
    )
    for r in summary:
        cr, sr, hd = r.collision_rate, r.success_rate, r.mean_headway_m
        cell = (r.scenario, r.method, r.iv_policy, r.episodes)
        rates = (cr, r.iv_collision_rate, r.traffic_collision_rate, sr)
        print(ROW.format(*cell, *(f"{rate:.1%}" for rate in rates), f"{hd:.2f}"))


def _print_calibration(matrix: dict) -> None:
    for scenario, cells in matrix.items():
        for state, cell in cells.items():
            rates = " ".join(f"{o} {cell[o + '_rate']:6.1%}" for o in OUTCOMES)
            print(f"{scenario:11s} {state} n={cell['episodes']:5d} {rates}")
