"""The robustness section: a factorial of method x loop x safety layer x preset.

For each arm of `cells.ARMS` (an uncertainty preset of docs/protocol.md,
"Protocols under uncertainty", with the decision loop and the safety layer
held fixed for every method), every method registered when the run started
runs in every scenario it drives against the 50/50 IV; each preset's
forced-action calibration runs once beside its arms (the points of
`cells.robustness_points`). The ranking claims of the paper (QG-G4 the lowest
CR, the highest SR, on an equilibrium most often) are tested per arm and
scenario with `claims.ranktest.rank_test` (one-sided Fisher exact against each
competitor in the same arm). `paper-calibrated`, fitted to QG-G4's merging
row only, is judged out of sample on the rows of the other scenario that its
fitted rates can change, each rate with its z (`out_of_sample`), in the arm of
the fit's loop (`FITTED_ARM`).
Outputs: `robustness.csv` and `robustness.md`; its figures are
`robustness_figures`'s.

Past 300 lines for one reason: the section's rows, its ranking tests, what
QG-G4 adds, the out-of-sample check and the tables that print them are one
section's analysis, read together.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

from repro import paper
from repro.experiments import protocol_fit
from repro.experiments.results import Results
from repro.methods import is_learned
from repro.reproduce import learned
from repro.reproduce.cells import ARMS, PRESETS, Arm, Cell, robustness_point
from repro.reproduce.claims.ranktest import holm_rankings, rank_test
from repro.reproduce.claims.stats import ALPHA, Count
from repro.reproduce.table import (
    MEASURE_FIELDS,
    ResultRow,
    measure_values,
    num,
    pct,
    result_row,
)
from repro.rundir import files

CALIBRATED = "paper-calibrated"  # the preset fitted by repro.experiments.protocol_fit
FITTED_ARM = Arm(CALIBRATED, "once", "off")
"""The arm of the fit: QG-G4 decides once, as in its preset's own loop."""
TARGET = "qg-g4"
ADDED_OVER = ("cg-epd", "cg-ms", "qg-g4-blind", "idm", "mobil", "cor-mp")
"""The methods QG-G4's CR is set against, arm by arm, in "what QG-G4 adds"."""


@dataclass(frozen=True)
class RobustnessRow:
    """One method in one scenario in one arm: its results-table row (beside the
    paper's, where the paper has one)."""

    arm: Arm
    row: ResultRow

    @property
    def preset(self) -> str:
        return self.arm.preset


def robustness_rows(results: Results) -> list[RobustnessRow]:
    """Every compared cell of every arm, in the grid's order; each read with its
    preset's calibration."""
    found = []
    for arm in ARMS:
        calibration = results.calibration(robustness_point(arm.preset))
        for cell in results.compared(arm.point):
            section = (
                "paper" if (cell.scenario, cell.method) in paper.RESULTS else "ablation"
            )
            table_cell = Cell(cell.scenario, cell.method, cell.iv_policy, section)
            row = result_row(
                table_cell,
                results.result(arm.point, cell.key),
                results.rows(arm.point, cell.key),
                calibration,
            )
            found.append(RobustnessRow(arm, row))
    return found


def rankings(rows: list[RobustnessRow]) -> list[tuple[Arm, str, object]]:
    """(arm, scenario, Ranking) for CR lowest, SR highest, equilibrium most
    often, among the methods that are not learned (`repro.reproduce.learned`)."""
    found = []
    for arm in ARMS:
        for scenario in dict.fromkeys(r.row.scenario for r in rows):
            cell = [
                r.row
                for r in rows
                if (r.arm, r.row.scenario) == (arm, scenario)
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
                    effects or None,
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
                found.append((arm, scenario, ranking))
    return _holm(found)


def _holm(found: list[tuple[Arm, str, object]]) -> list[tuple[Arm, str, object]]:
    """The rankings Holm-adjusted within their arm (the family each status
    reads), then across every arm together (Holm 1979)."""
    within = []
    for arm in ARMS:
        members = [f for f in found if f[0] == arm]
        family = f"ranking tests, {arm.label}"
        adjusted = holm_rankings([r for _, _, r in members], family)
        within += [(a, s, r) for (a, s, _), r in zip(members, adjusted, strict=True)]
    across = holm_rankings([r for _, _, r in within], "ranking tests, all arms")
    return [(a, s, r) for (a, s, _), r in zip(within, across, strict=True)]


def added(found: list[tuple[Arm, str, object]]) -> list[list[str]]:
    """What QG-G4 adds with the rest held fixed: per arm and scenario, QG-G4's
    CR minus each of `ADDED_OVER`'s in the same arm, in points with the 95 %
    Newcombe interval, and the unadjusted one-sided Fisher verdict (table rows
    under `ADDED_HEAD`)."""
    lines = []
    for arm, scenario, ranking in found:
        if ranking.quantity != "CR":
            continue
        by = {c.competitor: c for c in ranking.comparisons}
        cells = [_added(by[m]) if m in by else "-" for m in ADDED_OVER]
        lines.append([arm.label, scenario, *cells])
    return lines


ADDED_HEAD = ("arm", "scenario", *(f"vs {m}" for m in ADDED_OVER))


def _added(c) -> str:
    d = c.difference
    word = "lower" if c.p_value < ALPHA else "higher" if c.p_reverse < ALPHA else "~"
    if d.difference is None:
        return word
    return f"{100 * d.difference:+.1f} [{100 * d.low:+.1f}, {100 * d.high:+.1f}] {word}"


CSV_FIELDS = (
    "preset", "loop", "safety", "scenario", "method", "episodes", "collision_rate",
    "collision_rate_low",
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
    "Ranking claims (one-sided Fisher exact against each competitor in the same "
    "arm, 5 %, with the Newcombe interval of each difference; the status reads "
    "the p-value Holm-adjusted within the arm, and the p-value adjusted across "
    "every arm follows; a tie is not a win):"
)
ADDED_NOTE = (
    "What QG-G4 adds with the loop, the safety layer and the preset held fixed: "
    "its CR minus each method's in the same arm and scenario, in points with the "
    "95 % Newcombe interval; 'lower' or 'higher' where a one-sided Fisher exact "
    "test finds it at 5 % (unadjusted; the ranking claims above carry the Holm "
    "correction), '~' otherwise."
)
NOTE = (
    "CR IV and CR traffic: the collisions with the IV and with background "
    "traffic (the rest of CR: the ramp's end obstacle). "
    "`!` after a paper value: it lies outside our 95 % Wilson interval."
)


def out_of_sample(rows: list[RobustnessRow]) -> list[str]:
    """The calibrated preset judged out of sample, in the fit's arm: which paper
    rows its fitted rates can change, and each such rate of the test scenario
    with its z (`protocol_fit.z_score`) against the paper's."""
    mine = {(r.row.scenario, r.row.method): r.row for r in rows if r.arm == FITTED_ARM}
    fitted = mine.get((protocol_fit.SCENARIO, protocol_fit.METHOD))
    test = protocol_fit.TEST_SCENARIO
    changeable = protocol_fit.changeable_methods(test)
    tested = [mine[(test, m)] for m in changeable if (test, m) in mine]
    if fitted is None or not tested:
        return []
    fixed = [m for m in paper.SCENARIO_METHODS[test] if m not in changeable]
    parts = []
    for r in tested:
        for rate, label in (("collision_rate", "CR"), ("success_rate", "SR")):
            ours, theirs = getattr(r, rate), r.paper_value(rate)
            z = protocol_fit.z_score(ours, r.episodes, theirs)
            parts.append(
                f"{r.method} {label} {pct(ours)} (paper {pct(theirs)}, z = {z:+.2f})"
            )
    return [
        f"Out of sample: `{CALIBRATED}`'s misreading rates were fitted to "
        f"{protocol_fit.METHOD}'s {protocol_fit.SCENARIO} row alone (in sample: CR "
        f"{pct(fitted.collision_rate)}, SR {pct(fitted.success_rate)}; "
        "`python -m repro.experiments.protocol_fit`). They can change only the "
        "rows of the methods that decide on the reading of the IV's behaviour "
        f"({', '.join(changeable)}). In the {test}: " + "; ".join(parts) + ". "
        f"The other {len(fixed)} {test} rows ({', '.join(fixed)}) run the same "
        "episodes whatever the rates, so they test nothing and are not counted.",
        "",
    ]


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
    """robustness.csv, robustness.md (with the ranking tests and what QG-G4
    adds) and each preset's calibration.json; return the rankings."""
    for preset in PRESETS:
        point = robustness_point(preset)
        calibration = results.calibration(point)
        files.write_json(out / point / "calibration.json", calibration.to_dict())
    stream = io.StringIO()
    writer = csv.writer(stream)
    writer.writerow(CSV_FIELDS)
    for robust in rows:
        r, arm = robust.row, robust.arm
        writer.writerow(
            [
                arm.preset, arm.loop, arm.safety, r.scenario, r.method, r.episodes,
                r.collision_rate, *r.collision_rate_ci,
                _blank(r.paper_value("collision_rate")),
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
    lines += [
        "## What QG-G4 adds",
        "",
        ADDED_NOTE,
        "",
        "| " + " | ".join(ADDED_HEAD) + " |",
        "|" + "---|" * len(ADDED_HEAD),
        *("| " + " | ".join(cells) + " |" for cells in added(found)),
        "",
    ]
    for preset in PRESETS:
        lines += [f"## Preset `{preset}`", ""]
        for arm in (a for a in ARMS if a.preset == preset):
            lines += [
                f"### Loop `{arm.loop}`, safety layer `{arm.safety}`",
                "",
                "| " + " | ".join(HEAD) + " |",
                "|" + "---|" * len(HEAD),
            ]
            lines += [
                "| " + " | ".join(table_cells(r.row)) + " |"
                for r in rows
                if r.arm == arm
            ]
            lines += ["", RANKING_NOTE, ""]
            lines += [
                f"- {scenario}: **{ranking.status}**: {ranking.describe()}"
                for a, scenario, ranking in found
                if a == arm
            ]
            mine = [c.describe() for c in compared if c.arm == arm]
            if mine:
                lines += ["", learned.NOTE, "", *(f"- {text}" for text in mine)]
            lines.append("")
    lines += out_of_sample(rows)
    lines += [NOTE, ""]
    files.write_text(out / "robustness.md", "\n".join(lines))
    return found


def _blank(value: float | None) -> float | str:
    return "" if value is None else value


def _paper(row: ResultRow, name: str) -> str:
    if row.paper is None:
        return "-"
    return f"{pct(row.paper_value(name))}{' !' if row.outside(name) else ''}"
