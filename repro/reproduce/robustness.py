"""The robustness section: every method under the uncertainty presets, ranked by test.

For each preset in `cells.PRESETS` (docs/protocol.md, "Protocols under
uncertainty"), every method registered when the run started runs in every
scenario the paper evaluates against the 50/50 IV, beside that preset's
forced-action calibration (the points of `cells.robustness_points`). The
ranking claims of the paper (QG-G4 the lowest CR, the highest SR, on an
equilibrium most often) are tested per preset with `claims.ranktest.rank_test`
(one-sided Fisher exact against each competitor), and under
`paper-calibrated`, fitted to QG-G4's merging row only, every other paper row
is an out-of-sample check.
Outputs: `robustness.csv`, `robustness.md`, `figures/fig_robustness.png`,
`figures/fig_safety_efficiency_<preset>.png` (CR against time to goal) and
`figures/fig_calibration_<preset>.png`.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

from repro import paper
from repro.experiments.results import Results
from repro.methods import is_learned
from repro.reproduce import learned
from repro.reproduce.cells import PRESETS, Cell, robustness_point
from repro.reproduce.claims.ranktest import holm_rankings, rank_test
from repro.reproduce.claims.stats import Count
from repro.reproduce.table import (
    MEASURE_FIELDS,
    ResultRow,
    measure_values,
    num,
    pct,
    result_row,
)
from repro.rundir import files

FULL_EPISODES = 400  # per cell and preset: Wilson half-width <= 4.9 points
QUICK_EPISODES = 20
TARGET = "qg-g4"


@dataclass(frozen=True)
class RobustnessRow:
    """One method in one scenario under one preset: its results-table row
    (beside the paper's, where the paper has one)."""

    preset: str
    row: ResultRow


def robustness_rows(results: Results) -> list[RobustnessRow]:
    """Every non-calibration cell of every preset's point, in the grid's order."""
    found = []
    for preset in PRESETS:
        point = robustness_point(preset)
        calibration = results.calibration(point)
        for cell in results.compared(point):
            section = (
                "paper" if (cell.scenario, cell.method) in paper.RESULTS else "ablation"
            )
            table_cell = Cell(cell.scenario, cell.method, cell.iv_policy, section)
            row = result_row(
                table_cell,
                results.result(point, cell.key),
                results.rows(point, cell.key),
                calibration,
            )
            found.append(RobustnessRow(preset, row))
    return found


def rankings(rows: list[RobustnessRow]) -> list[tuple[str, str, object]]:
    """(preset, scenario, Ranking) for CR lowest, SR highest, equilibrium most
    often, among the methods that are not learned (`repro.reproduce.learned`)."""
    found = []
    for preset in PRESETS:
        for scenario in paper.SCENARIO_METHODS:
            cell = [
                r.row
                for r in rows
                if (r.preset, r.row.scenario) == (preset, scenario)
                and not is_learned(r.row.method)
            ]
            if not any(r.method == TARGET for r in cell):
                continue
            effects = {
                r.method: (
                    paper.RESULTS[(scenario, TARGET)].collision_rate,
                    r.paper.collision_rate,
                )
                for r in cell
                if r.paper and r.method != TARGET
            }
            tests = (
                (
                    "CR",
                    True,
                    {r.method: Count(r.collisions, r.episodes) for r in cell},
                    effects,
                ),
                (
                    "SR",
                    False,
                    {r.method: Count(r.successes, r.episodes) for r in cell},
                    None,
                ),
                (
                    "equilibrium",
                    False,
                    {r.method: Count(r.equilibrium_count, r.episodes) for r in cell},
                    None,
                ),
            )
            for quantity, lower, counts, effect in tests:
                ranking = rank_test(
                    TARGET, counts, lower=lower, quantity=quantity, effects=effect
                )
                found.append((preset, scenario, ranking))
    return _holm(found)


def _holm(found: list[tuple[str, str, object]]) -> list[tuple[str, str, object]]:
    """The rankings Holm-adjusted within their preset (the family each status
    reads), then across every preset together (Holm 1979)."""
    within = []
    for preset in PRESETS:
        members = [f for f in found if f[0] == preset]
        family = f"ranking tests, preset {preset}"
        adjusted = holm_rankings([r for _, _, r in members], family)
        within += [(p, s, r) for (p, s, _), r in zip(members, adjusted, strict=True)]
    across = holm_rankings([r for _, _, r in within], "ranking tests, all presets")
    return [(p, s, r) for (p, s, _), r in zip(within, across, strict=True)]


CSV_FIELDS = (
    "preset", "scenario", "method", "episodes", "collision_rate", "collision_rate_low",
    "collision_rate_high", "paper_collision_rate", "iv_collision_rate",
    "traffic_collision_rate", "success_rate", "success_rate_low",
    "success_rate_high", "paper_success_rate", "mean_headway_m", "equilibria",
)  # fmt: skip
CSV_FIELDS += MEASURE_FIELDS
MEASURE_HEAD = (
    "T goal s [95% CI]", "progress", "unnecessary yield [95% CI]",
    "min TTC s (median)", "PET s (median)",
)  # fmt: skip
HEAD = (
    "scenario", "method", "n", "CR [95% CI]", "CR paper", "CR IV", "CR traffic",
    "SR [95% CI]", "SR paper", "HD m", "on an equilibrium", *MEASURE_HEAD,
)  # fmt: skip
RANKING_NOTE = (
    "Ranking claims (one-sided Fisher exact against each competitor, 5 %, with "
    "the Newcombe interval of each difference; the status reads the p-value "
    "Holm-adjusted within the preset, and the p-value adjusted across every "
    "preset follows; a tie is not a win):"
)
NOTE = (
    "CR IV and CR traffic: the collisions with the IV and with background "
    "traffic (the rest of CR: the ramp's end obstacle). "
    "`!` after a paper value: it lies outside our 95 % Wilson interval. Under "
    "`paper-calibrated` the preset was fitted to QG-G4's merging row alone "
    "(`python -m repro.experiments.protocol_fit`); every other paper row is out "
    "of sample."
)


def table_cells(r: ResultRow) -> list[str]:
    """One row of a preset's table, as text (columns `HEAD`)."""
    cr_low, cr_high = r.collision_rate_ci
    sr_low, sr_high = r.success_rate_ci
    share = r.equilibrium_count / r.episodes if r.episodes else None
    return [
        r.scenario,
        r.method,
        str(r.episodes),
        f"{pct(r.collision_rate)} [{pct(cr_low)}, {pct(cr_high)}]",
        _paper(r, "collision_rate"),
        pct(r.iv_collision_rate),
        pct(r.traffic_collision_rate),
        f"{pct(r.success_rate)} [{pct(sr_low)}, {pct(sr_high)}]",
        _paper(r, "success_rate"),
        num(r.mean_headway_m),
        pct(share),
        *measure_cells(r),
    ]


def measure_cells(r: ResultRow) -> list[str]:
    """The efficiency and surrogate-safety cells of a row, as text (`MEASURE_HEAD`)."""
    t_low, t_high = r.mean_time_to_goal_s_ci
    y_low, y_high = r.unnecessary_yield_rate_ci
    return [
        f"{num(r.mean_time_to_goal_s)} [{num(t_low)}, {num(t_high)}]",
        num(r.mean_progress_ratio),
        f"{pct(r.unnecessary_yield_rate)} [{pct(y_low)}, {pct(y_high)}]",
        num(r.median_min_ttc_s),
        num(r.median_pet_s),
    ]


def write_tables(rows: list[RobustnessRow], results: Results, out: Path) -> list:
    """robustness.csv, robustness.md (with the ranking tests) and each preset's
    calibration.json; return the rankings."""
    for preset in PRESETS:
        point = robustness_point(preset)
        calibration = results.calibration(point)
        files.write_json(out / point / "calibration.json", calibration.to_dict())
    stream = io.StringIO()
    writer = csv.writer(stream)
    writer.writerow(CSV_FIELDS)
    for robust in rows:
        r = robust.row
        writer.writerow(
            [
                robust.preset, r.scenario, r.method, r.episodes, r.collision_rate,
                *r.collision_rate_ci, _blank(r.paper_value("collision_rate")),
                r.iv_collision_rate, r.traffic_collision_rate,
                r.success_rate, *r.success_rate_ci,
                _blank(r.paper_value("success_rate")), r.mean_headway_m,
                r.equilibrium_count, *measure_values(r).values(),
            ]
        )  # fmt: skip
    files.write_text(out / "robustness.csv", stream.getvalue())
    found = rankings(rows)
    compared = learned.comparisons(rows, TARGET)
    lines = ["# Robustness: every method under uncertainty", ""]
    for preset in PRESETS:
        lines += [
            f"## Preset `{preset}`",
            "",
            "| " + " | ".join(HEAD) + " |",
            "|" + "---|" * len(HEAD),
        ]
        lines += [
            "| " + " | ".join(table_cells(r.row)) + " |"
            for r in rows
            if r.preset == preset
        ]
        lines += ["", RANKING_NOTE, ""]
        lines += [
            f"- {scenario}: **{ranking.status}**: {ranking.describe()}"
            for p, scenario, ranking in found
            if p == preset
        ]
        mine = [c.describe() for c in compared if c.preset == preset]
        if mine:
            lines += ["", learned.NOTE, "", *(f"- {text}" for text in mine)]
        lines.append("")
    lines += [NOTE, ""]
    files.write_text(out / "robustness.md", "\n".join(lines))
    return found


def _blank(value: float | None) -> float | str:
    return "" if value is None else value


def _paper(row: ResultRow, name: str) -> str:
    if row.paper is None:
        return "-"
    return f"{pct(row.paper_value(name))}{' !' if row.outside(name) else ''}"


def write_figures(rows: list[RobustnessRow], results: Results, out: Path) -> list[Path]:
    """CR per method per preset with intervals, and each preset's calibration."""
    import matplotlib.pyplot as plt
    import numpy as np

    from repro.reproduce import figures

    scenarios = list(paper.SCENARIO_METHODS)
    names = list(dict.fromkeys(r.row.method for r in rows))
    fig, axes = plt.subplots(len(scenarios), 1, figsize=(13, 4.5 * len(scenarios)))
    width = 0.8 / len(PRESETS)
    for ax, scenario in zip(np.atleast_1d(axes), scenarios, strict=True):
        for k, preset in enumerate(PRESETS):
            by = {
                r.row.method: r.row
                for r in rows
                if (r.preset, r.row.scenario) == (preset, scenario)
            }
            x = np.arange(len(names)) + (k - (len(PRESETS) - 1) / 2) * width
            cr = np.array([by[m].collision_rate for m in names])
            ci = np.array([by[m].collision_rate_ci for m in names])
            ax.bar(x, cr, width, label=preset, alpha=0.8)
            ax.errorbar(
                x,
                cr,
                yerr=np.clip([cr - ci[:, 0], ci[:, 1] - cr], 0, None),
                fmt="none",
                c="k",
            )
        ax.set_xticks(np.arange(len(names)), names, rotation=30, ha="right")
        ax.set_ylim(-0.02, 1.02)
        ax.set_ylabel("collision rate")
        ax.set_title(f"{scenario}: CR per method under each preset (95 % Wilson)")
        ax.legend(fontsize=8)
    paths = [figures._save(fig, out / "figures" / "fig_robustness.png")]
    for preset in PRESETS:
        fig = figures.safety_efficiency(
            [r.row for r in rows if r.preset == preset], f"preset {preset}"
        )
        name = f"fig_safety_efficiency_{preset}.png"
        paths.append(figures._save(fig, out / "figures" / name))
        fig = figures.calibration(results.calibration(robustness_point(preset)))
        fig.suptitle(f"Calibration under preset {preset}: P(outcome | joint action)")
        paths.append(
            figures._save(fig, out / "figures" / f"fig_calibration_{preset}.png")
        )
    return paths
