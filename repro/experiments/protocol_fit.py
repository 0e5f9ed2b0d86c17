"""Fit the `paper-calibrated` preset's misreading model in one scenario, test it
in the other.

The model (`repro.engine.uncertainty`, `MISREADINGS`): the EV misreads the IV's
behaviour, with one rate per reading: `misread_going_rate`, the chance that an
IV read as accelerating (going) is read as not, and `misread_yielding_rate`,
the chance that an IV read as not accelerating (yielding) is read as
accelerating. Under the paper protocol QG-G4 reads the IV perfectly (CR 0,
SR 1), so the first rate is what can make it collide (s00) and the second what
can make it fail (s11, both yield).

Fit: QG-G4 in merging against the 50/50 IV, the paper's row CR 2.8 %, SR
90.15 % (Table III), every other knob at its paper value. The search is a
fixed grid, `GOING_GRID` x `YIELDING_GRID` (25 points), each point running the
same episodes (root seed 0; the misreading draws have their own stream, so
the points differ in the misreadings only); the point whose (CR, SR) has the
smallest sum of squared two-proportion z against the row at
`paper.ASSUMED_EPISODES` is chosen.

Test: at the chosen point, every paper row of the other scenario (roundabout)
that the fitted rates can change, each rate with its two-proportion z. Those
rows are the methods that decide on the reading (`Traits.reads_iv_reading`,
`changeable_methods`): only QG-G4. The other rows run exactly the same
episodes whatever the rates (tests/repro/experiments/test_protocol_fit.py),
so they test nothing and are not counted.

Usage: python -m repro.experiments.protocol_fit [--episodes N] [--test-episodes N]
[--workers W] [--out DIR]
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

from repro import paper
from repro.config import ConfigError, config_from_dict
from repro.experiments import execute
from repro.experiments.experiment import Cell, Experiment, Point
from repro.methods import get_method

SCENARIO, METHOD = "merging", "qg-g4"  # the one row fitted
TEST_SCENARIO = "roundabout"  # where the fitted rates are tested
GOING_GRID = (0.0, 0.03, 0.06, 0.09, 0.12)
YIELDING_GRID = (0.0, 0.075, 0.15, 0.225, 0.3)
ROOT_SEED = 0
RATES = ("collision_rate", "success_rate")
TARGET = paper.RESULTS[(SCENARIO, METHOD)]  # the rates the fit aims at


def z_score(ours: float, n: int, theirs: float) -> float:
    """Two-proportion z (pooled) of our rate over n episodes against the
    paper's over `paper.ASSUMED_EPISODES`; positive when ours is higher."""
    m = paper.ASSUMED_EPISODES
    pooled = (ours * n + theirs * m) / (n + m)
    se = math.sqrt(max(pooled * (1 - pooled), 1e-12) * (1 / n + 1 / m))
    return (ours - theirs) / se


def z_distance(
    collision_rate: float, success_rate: float, n: int, target: paper.PaperRow = TARGET
) -> float:
    """Sum of squared two-proportion z of (CR, SR) against the target row."""
    return z_score(collision_rate, n, target.collision_rate) ** 2 + (
        z_score(success_rate, n, target.success_rate) ** 2
    )


def changeable_methods(scenario: str) -> list[str]:
    """The paper's methods in `scenario` that the misreading rates can change:
    those that decide on the reading of the IV's behaviour."""
    return [
        m
        for m in paper.SCENARIO_METHODS[scenario]
        if get_method(m).traits.reads_iv_reading
    ]


def misreading(going: float, yielding: float) -> dict:
    """The `[uncertainty]` section of the misreading model at these rates."""
    return {"misread_going_rate": going, "misread_yielding_rate": yielding}


def fit_experiment(
    episodes: int, going=GOING_GRID, yielding=YIELDING_GRID, seed: int = ROOT_SEED
) -> Experiment:
    """One point per grid pair, QG-G4 in merging against the 50/50 IV."""
    pairs = [(g, y) for g in going for y in yielding]
    points = tuple(
        Point(
            f"going-{g}-yielding-{y}",
            config_from_dict({"uncertainty": misreading(g, y)}),
            recorded=False,
        )
        for g, y in pairs
    )
    cells = tuple(
        Cell(SCENARIO, METHOD, paper.IV_POLICY, episodes, point.name)
        for point in points
    )
    return Experiment(
        "protocol-fit", points, cells, seed, facts=(("episodes", episodes),)
    )


def search(
    episodes: int,
    workers: int | None,
    out: Path,
    *,
    going=GOING_GRID,
    yielding=YIELDING_GRID,
    target: paper.PaperRow = TARGET,
    seed: int = ROOT_SEED,
) -> list[dict]:
    """One run per grid pair; the rows of the search, nearest `target` first
    (ties: the grid's order)."""
    results = execute.run(
        fit_experiment(episodes, going, yielding, seed),
        out,
        backend=execute.Backend(workers=workers),
        progress=False,
    )
    rows = []
    for point in results.experiment.points:
        (result,) = results.summaries[point.name]
        u = point.config.uncertainty
        rows.append(
            {
                "misread_going_rate": u.misread_going_rate,
                "misread_yielding_rate": u.misread_yielding_rate,
                "collision_rate": result.collision_rate,
                "success_rate": result.success_rate,
                "z_distance": z_distance(
                    result.collision_rate, result.success_rate, result.episodes, target
                ),
            }
        )
    return sorted(rows, key=lambda r: r["z_distance"])


def out_of_sample(
    going: float, yielding: float, episodes: int, workers: int | None, out: Path
) -> list[dict]:
    """Each changeable paper row of `TEST_SCENARIO` at the fitted rates: each
    rate ours, the paper's and their z."""
    point = Point(
        "test", config_from_dict({"uncertainty": misreading(going, yielding)}), False
    )
    methods = changeable_methods(TEST_SCENARIO)
    cells = tuple(
        Cell(TEST_SCENARIO, m, paper.IV_POLICY, episodes, point.name) for m in methods
    )
    results = execute.run(
        Experiment(
            "protocol-test", (point,), cells, ROOT_SEED, facts=(("episodes", episodes),)
        ),
        out,
        backend=execute.Backend(workers=workers),
        progress=False,
    )
    found = []
    for result in results.summaries[point.name]:
        theirs = paper.RESULTS[(TEST_SCENARIO, result.method)]
        for rate in RATES:
            ours, value = getattr(result, rate), getattr(theirs, rate)
            found.append(
                {
                    "method": result.method,
                    "rate": rate,
                    "ours": ours,
                    "episodes": result.episodes,
                    "paper": value,
                    "z": z_score(ours, result.episodes, value),
                }
            )
    return found


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m repro.experiments.protocol_fit")
    parser.add_argument("--episodes", type=int, default=300)
    parser.add_argument("--test-episodes", type=int, default=400)
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    for option in ("episodes", "test_episodes", "workers"):
        value = getattr(args, option)
        if value is not None and value < 1:
            flag = "--" + option.replace("_", "-")
            print(f"error: {flag}: must be >= 1, got {value}", file=sys.stderr)
            return 2
    with tempfile.TemporaryDirectory() as tmp:
        root = args.out or Path(tmp)
        try:
            rows = search(args.episodes, args.workers, root / "fit")
        except ConfigError as error:
            print(f"error: {error}", file=sys.stderr)
            return 2
        best = rows[0]
        going, yielding = best["misread_going_rate"], best["misread_yielding_rate"]
        tested = out_of_sample(
            going, yielding, args.test_episodes, args.workers, root / "test"
        )
    print(f"fit: {METHOD} in {SCENARIO}, {args.episodes} episodes per point")
    print("misread_going_rate  misread_yielding_rate  CR      SR      z_distance")
    for r in sorted(
        rows, key=lambda r: (r["misread_going_rate"], r["misread_yielding_rate"])
    ):
        print(
            f"{r['misread_going_rate']:18.3f}  {r['misread_yielding_rate']:21.3f}  "
            f"{r['collision_rate']:6.1%}  {r['success_rate']:6.1%}  "
            f"{r['z_distance']:.2f}"
        )
    print(f"nearest: misread_going_rate = {going}, misread_yielding_rate = {yielding}")
    print(f"test: {TEST_SCENARIO}, the rows the rates can change, {args.test_episodes}")
    for t in tested:
        print(
            f"{t['method']} {t['rate']}: ours {t['ours']:.1%} (n={t['episodes']}), "
            f"paper {t['paper']:.1%}, z = {t['z']:+.2f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
