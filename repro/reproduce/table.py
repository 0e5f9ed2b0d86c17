"""The results table: one typed row per cell, ours beside the paper's Table III.

`ResultRow` extends the runner's `CellResult` with what the table and the
claims need (the paper's values, the headway interval, the joint-action
shares, the calibration's prediction); every quantity has one name from the
summary to the CSV, the claims and the figures.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from repro import paper
from repro.engine.episode import EpisodeResult
from repro.experiments.results import Calibration, Results
from repro.metrics import Z_95, CellResult
from repro.paper import PaperRow
from repro.reproduce.cells import Cell
from repro.rundir import files

QUANTITIES = ("collision_rate", "success_rate", "mean_headway_m")
"""The quantities the paper's table reports, by their names here."""
MEASURES = (
    "mean_time_to_goal_s", "mean_progress_ratio", "unnecessary_yield_rate",
    "median_min_ttc_s", "median_pet_s",
)  # fmt: skip
"""Ours beyond the paper: efficiency and surrogate safety (docs/protocol.md)."""
WITH_INTERVALS = ("mean_time_to_goal_s", "unnecessary_yield_rate")
MEASURE_FIELDS = tuple(
    name
    for q in MEASURES
    for name in ((q, f"{q}_low", f"{q}_high") if q in WITH_INTERVALS else (q,))
)
"""The measures' CSV columns: each value, then its interval's ends if it has one."""
STATES = ("s00", "s01", "s10", "s11")
SOURCES = {"paper": "paper", "ablation": "ours (ablation)", "beyond": "ours (beyond)"}


@dataclass(frozen=True)
class ResultRow(CellResult):
    """One row of the results table (a cell's `CellResult` and more).

    `state_counts`: episodes per joint action s00..s11 at the first decision
    (episodes whose IV plays no action of the game, the reactive IV's, left out).
    `predicted_collision_rate`: the calibration's prediction, None for a
    method without a game model.
    """

    label: str
    section: str  # "paper", "ablation" or "beyond" (cells.SECTIONS)
    paper: PaperRow | None
    mean_headway_m_ci: tuple[float, float]
    headway_sd_m: float
    ev_first_share: float
    state_counts: tuple[int, int, int, int]
    predicted_collision_rate: float | None

    @property
    def source(self) -> str:
        return SOURCES[self.section]

    @property
    def played(self) -> int:
        """Episodes with a joint action of the game (the sum of `state_counts`)."""
        return sum(self.state_counts)

    @property
    def state_shares(self) -> tuple[float, float, float, float]:
        n = self.played
        return tuple(c / n if n else math.nan for c in self.state_counts)

    @property
    def equilibrium_count(self) -> int:
        """Episodes whose joint action is s01 or s10 (the pure N.E. of both games)."""
        return self.state_counts[1] + self.state_counts[2]

    @property
    def equilibrium_share(self) -> float:
        return self.equilibrium_count / self.played if self.played else math.nan

    def interval(self, quantity: str) -> tuple[float, float]:
        """Our 95 % interval of `quantity` (one of QUANTITIES)."""
        return getattr(self, f"{quantity}_ci")

    def paper_value(self, quantity: str) -> float | None:
        return None if self.paper is None else getattr(self.paper, quantity)

    def outside(self, quantity: str) -> bool | None:
        """The paper's value lies outside our interval (None: nothing to compare)."""
        theirs = self.paper_value(quantity)
        low, high = self.interval(quantity)
        if theirs is None or math.isnan(low):
            return None
        return not low <= theirs <= high


def result_row(
    cell: Cell,
    result: CellResult,
    members: list[EpisodeResult],
    calibration: Calibration | None,
) -> ResultRow:
    """The row of `cell` from its summary, its error-free episodes and calibration."""
    headways = [e.headway_m for e in members if not math.isnan(e.headway_m)]
    played = [e for e in members if e.iv_action in (0, 1)]
    counts = tuple(
        sum((e.ev_action, e.iv_action) == (j, k) for e in played)
        for j in (0, 1)
        for k in (0, 1)
    )
    ref = (
        paper.RESULTS.get((cell.scenario, cell.method))
        if cell.section == "paper"
        else None
    )
    return ResultRow(
        **{f.name: getattr(result, f.name) for f in dataclasses.fields(CellResult)},
        label=cell.label,
        section=cell.section,
        paper=ref,
        mean_headway_m_ci=mean_interval(headways),
        headway_sd_m=_sd(headways),
        ev_first_share=_share(members, 0),
        state_counts=counts,
        predicted_collision_rate=predicted_collision_rate(members, calibration),
    )


def table_rows(cells: list[Cell], results: Results, point: str) -> list[ResultRow]:
    """One row per cell at `point` of the results, in the grid's order."""
    calibration = results.calibration(point)
    rows = []
    for cell in cells:
        key = (cell.scenario, cell.method, cell.iv_policy)
        result, members = results.result(point, key), results.rows(point, key)
        rows.append(result_row(cell, result, members, calibration))
    return rows


def predicted_collision_rate(
    members: list[EpisodeResult], calibration: Calibration | None
) -> float | None:
    """Calibration's CR for these episodes: the EV's marginal at its decision,
    the IV's realised action, sum_j P_EV(j) P(collision | s_j,k); None without
    a game model."""
    if (
        calibration is None
        or not members
        or any(math.isnan(e.p00) or e.iv_action not in (0, 1) for e in members)
    ):
        return None
    total = 0.0
    for e in members:
        ev = np.array([e.p00 + e.p01, e.p10 + e.p11])
        joint = np.outer(ev, np.eye(2)[e.iv_action])  # the IV's realised action
        total += calibration.predicted_rate(e.scenario, joint, "collision")
    return total / len(members)


def _share(members: list[EpisodeResult], ev_action: int) -> float:
    if not members:
        return 0.0
    return sum(e.ev_action == ev_action for e in members) / len(members)


def _sd(xs: list[float]) -> float:
    if len(xs) < 2:
        return math.nan
    mean = sum(xs) / len(xs)
    return math.sqrt(sum((x - mean) ** 2 for x in xs) / (len(xs) - 1))


def mean_interval(values: list[float]) -> tuple[float, float]:
    """Normal-approximation 95 % interval of a mean."""
    xs = [v for v in values if not math.isnan(v)]
    if len(xs) < 2:
        return (math.nan, math.nan)
    mean = sum(xs) / len(xs)
    half = Z_95 * _sd(xs) / math.sqrt(len(xs))
    return (mean - half, mean + half)


CSV_FIELDS = [
    "scenario",
    "label",
    "method",
    "iv_policy",
    "source",
    "episodes",
    "errors",
]
for _q in QUANTITIES:
    CSV_FIELDS += [_q, f"{_q}_low", f"{_q}_high", f"paper_{_q}", f"{_q}_flag"]
CSV_FIELDS += ["equilibrium_share", "predicted_collision_rate"]
CSV_FIELDS += MEASURE_FIELDS


def csv_record(row: ResultRow) -> dict:
    """The row as the flat record of `table.csv` (columns CSV_FIELDS)."""
    flat = {k: getattr(row, k) for k in CSV_FIELDS[:5]}
    flat.update(episodes=row.episodes, errors=row.errors)
    for q in QUANTITIES:
        low, high = row.interval(q)
        flat.update({q: getattr(row, q), f"{q}_low": low, f"{q}_high": high})
        flat[f"paper_{q}"] = row.paper_value(q)
        flat[f"{q}_flag"] = row.outside(q)
    flat["equilibrium_share"] = row.equilibrium_share
    flat["predicted_collision_rate"] = row.predicted_collision_rate
    flat.update(measure_values(row))
    return flat


def measure_values(row: CellResult) -> dict[str, float]:
    """The row's `MEASURE_FIELDS`, by name."""
    found = {}
    for q in MEASURES:
        found[q] = getattr(row, q)
        if q in WITH_INTERVALS:
            found[f"{q}_low"], found[f"{q}_high"] = getattr(row, f"{q}_ci")
    return found


def write_table(rows: list[ResultRow], out: Path) -> None:
    """table.csv (machine-readable) and table.md (the paper's table, side by side)."""
    stream = io.StringIO()
    writer = csv.DictWriter(stream, CSV_FIELDS)
    writer.writeheader()
    for row in rows:
        writer.writerow(csv_record(row))
    files.write_text(out / "table.csv", stream.getvalue())
    files.write_text(out / "table.md", markdown_table(rows))


_HEAD = [
    "| scenario | method | source | n | CR ours [95% CI] | CR paper | "
    "SR ours [95% CI] | SR paper | HD ours m [95% CI] | HD paper m |",
    "|---|---|---|---|---|---|---|---|---|---|",
]


def markdown_table(rows: list[ResultRow]) -> str:
    """The results table in Markdown; `!` marks a paper value outside our interval.

    The paper's scenarios come first (its Table III and our ablations), then, in
    a section of their own, the scenarios the paper has no rows for.
    """
    ours = [r for r in rows if r.section != "beyond"]
    beyond = [r for r in rows if r.section == "beyond"]
    lines = ["## The paper's scenarios (Table III)", "", *_HEAD]
    lines += [_markdown_row(r) for r in ours]
    lines += [
        "",
        "`!` after a paper value: it lies outside our 95 % interval (Wilson for "
        "rates, normal for headway). `-`: the paper gives no value. Ablation rows "
        "are ours; the paper has none. Our headway is the mean straight-line "
        "distance between the EV's and the IV's centres, sampled after every "
        "simulation step from the EV's first decision to the episode's end "
        "(docs/protocol.md; the paper does not define its own).",
        "",
    ]
    if beyond:
        lines += [
            "## Beyond the paper",
            "",
            "Scenarios the paper has no rows for: every paper method and the "
            "ablations, ours only.",
            "",
            *_HEAD,
            *[_markdown_row(r) for r in beyond],
            "",
        ]
    return "\n".join(lines)


def _markdown_row(r: ResultRow) -> str:
    cells = [r.scenario, r.label, r.source, str(r.episodes)]
    for q, fmt in zip(QUANTITIES, (pct, pct, num), strict=True):
        low, high = r.interval(q)
        cells.append(f"{fmt(getattr(r, q))} [{fmt(low)}, {fmt(high)}]")
        cells.append(
            f"{fmt(r.paper_value(q))} !" if r.outside(q) else fmt(r.paper_value(q))
        )
    return "| " + " | ".join(cells) + " |"


def pct(value) -> str:
    return "-" if value is None or math.isnan(value) else f"{100 * value:.1f}%"


def num(value) -> str:
    return "-" if value is None or math.isnan(value) else f"{value:.2f}"
