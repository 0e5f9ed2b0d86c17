"""The paper's reported numbers, as data (its results table, Table III).

Rates are fractions in [0, 1]; headway is in metres; `None` marks a cell the
paper leaves empty ("-"). Keys are (scenario, method) with the project's
method names.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PaperRow:
    """One row of the paper's results table."""

    collision_rate: float
    success_rate: float
    mean_headway_m: float | None


RESULTS: dict[tuple[str, str], PaperRow] = {
    ("merging", "cor-mp"): PaperRow(0.035, 0.841, None),
    ("merging", "mobil"): PaperRow(0.031, 0.839, None),
    ("merging", "cg-epd"): PaperRow(0.2523, 0.5019, None),
    ("merging", "cg-ms"): PaperRow(0.4801, 0.4302, None),
    ("merging", "qg-g4"): PaperRow(0.028, 0.9015, None),
    ("merging", "qg-u1-1"): PaperRow(0.5007, 0.4993, None),
    ("merging", "qg-u1-2"): PaperRow(0.2529, 0.4954, None),
    ("roundabout", "cor-mp"): PaperRow(0.205, 0.795, 7.13),
    ("roundabout", "idm"): PaperRow(0.079, 0.921, 12.14),
    ("roundabout", "cg-epd"): PaperRow(0.475, 0.525, 8.28),
    ("roundabout", "cg-ms"): PaperRow(0.286, 0.714, 6.02),
    ("roundabout", "qg-g4"): PaperRow(0.013, 0.987, 12.53),
    ("roundabout", "qg-u1-1"): PaperRow(0.19, 0.81, 5.06),
    ("roundabout", "qg-u1-2"): PaperRow(0.332, 0.668, 4.79),
}
"""The results table (Table quantitativeresults), row by row."""

IV_POLICY = "uniform"
"""The IV policy the paper's text describes for every row (50/50)."""

ASSUMED_EPISODES = 1000
"""Episodes behind each paper cell for tests on its numbers. The paper only says
each use case ran "thousands of times"; 1000 is the smallest such count, so
tests that treat the paper's rates as samples are as lenient as that reading allows.
"""

SCENARIO_METHODS = {
    scenario: [method for s, method in RESULTS if s == scenario]
    for scenario in dict.fromkeys(s for s, _ in RESULTS)
}
"""The methods the paper reports per scenario, in its table's order (a scenario
the paper does not evaluate has no entry)."""
