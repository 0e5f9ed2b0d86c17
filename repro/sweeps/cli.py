"""`python -m repro sweep`: its options and its main."""

from __future__ import annotations

import argparse
import math

from repro import rundir
from repro.sweeps.run import run_sweep
from repro.sweeps.spec import (
    DEFAULT_OUT,
    SweepError,
    load_sweep,
    resolve,
    shipped_sweeps,
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The `python -m repro sweep` options (the backend ones are added by the CLI)."""
    parser.add_argument(
        "--config",
        required=True,
        help=f"sweep TOML: a path or a shipped name ({', '.join(shipped_sweeps())})",
    )
    parser.add_argument(
        "--out", default=None, help="output directory (default: sweeps_out/<name>)"
    )
    parser.add_argument(
        "--workers", type=int, default=None, help="processes (default: all cores)"
    )
    parser.add_argument(
        "--resume", action="store_true", help="continue a sweep in --out"
    )
    parser.add_argument(
        "--protocol",
        default=None,
        help="protocol preset laid over the sweep's base config: a shipped name "
        "(python -m repro protocols) or a .toml file (default: paper)",
    )


def main(args: argparse.Namespace) -> int:
    """Run the sweep the parsed `args` name; print its cells; exit status."""
    if args.workers is not None and args.workers < 1:
        raise SweepError(f"--workers: must be >= 1, got {args.workers}")
    sweep = load_sweep(
        rundir.config_file("--config", resolve(args.config)),
        args.protocol,
        getattr(args, "engine", None),
    )
    out = DEFAULT_OUT / sweep.name if args.out is None else args.out
    out = rundir.out_dir("--out", out)
    records = run_sweep(
        sweep,
        out,
        workers=args.workers,
        resume=args.resume,
        backend=args.backend,
        address=args.address,
    )
    print(f"{'scenario':11s} {'iv':9s} {'n':>5} {'CR':>6} {'SR':>6}  method")
    for r in records:
        cr, sr = r["collision_rate"], r["success_rate"]
        cr_text = "nan" if math.isnan(cr) else f"{cr:.1%}"
        sr_text = "nan" if math.isnan(sr) else f"{sr:.1%}"
        print(
            f"{r['scenario']:11s} {r['iv_policy']:9s} {r['episodes']:5d} "
            f"{cr_text:>6} {sr_text:>6}  {r['method']}"
        )
    print(f"wrote {out / 'sweep.parquet'} and {out / 'cells.csv'}")
    errors = sum(r["errors"] for r in records)
    if errors:
        print(f"error: {errors} episodes raised; see the 'error' column")
        return 1
    return 0
