"""What an experiment gives back: typed episode rows, one `CellResult` per
cell, and the `Calibration` of each point that forced the joint actions.

Every analysis (the reproduction's table, claims, figures and report, the
robustness section, the sweeps' tables) reads these records; none reads a
parquet file back or handles dicts.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np

from repro.engine.episode import EpisodeResult
from repro.engine.iv_policies import get_iv_policy
from repro.engine.outcomes import OUTCOMES
from repro.experiments.experiment import Cell, Experiment
from repro.methods import calibrates, get_method
from repro.metrics import CellResult

JOINT_ACTIONS = ((0, 0), (0, 1), (1, 0), (1, 1))
Key = tuple[str, str, str]  # (scenario, method, IV policy)


@dataclass(frozen=True)
class Calibration:
    """P(outcome | joint action s_jk) per scenario, measured by forcing each s_jk.

    It makes a game model's simulated rates predictable: its expected rate of
    an outcome is sum_jk P_model(s_jk) P(outcome | s_jk).
    """

    cells: Mapping[tuple[str, int, int], CellResult]  # (scenario, j, k) -> counts

    @classmethod
    def of(cls, results: Iterable[CellResult]) -> Calibration | None:
        """The calibration held by `results` (their forced cells), None if none."""
        cells = {}
        for result in results:
            ev = get_method(result.method)
            iv = get_iv_policy(result.iv_policy)
            if ev.traits.calibration and iv.forced is not None:
                cells[(result.scenario, ev.params()["action"], iv.forced)] = result
        return cls(cells) if cells else None

    @property
    def scenarios(self) -> list[str]:
        return list(dict.fromkeys(s for s, _, _ in self.cells))

    def probability(self, scenario: str, j: int, k: int, outcome: str) -> float:
        """P(outcome | s_jk) in `scenario` (NaN if none of its episodes ran)."""
        cell = self.cells[(scenario, j, k)]
        return _count(cell, outcome) / cell.episodes if cell.episodes else math.nan

    def predicted_rate(self, scenario: str, joint: np.ndarray, outcome: str) -> float:
        """sum_jk joint[j, k] * P(outcome | s_jk) for one scenario."""
        return float(
            sum(
                joint[j, k] * self.probability(scenario, j, k, outcome)
                for j, k in JOINT_ACTIONS
            )
        )

    def to_dict(self) -> dict:
        """`calibration.json`: {scenario: {"s00": counts and rates}}, the names
        those quantities have in `CellResult` (docs/glossary.md)."""
        found: dict[str, dict] = {}
        for (scenario, j, k), cell in self.cells.items():
            record = {name: getattr(cell, name) for name in COUNTS}
            record |= {
                f"{name}_rate": self.probability(scenario, j, k, name)
                for name in OUTCOMES
            }
            found.setdefault(scenario, {})[f"s{j}{k}"] = record
        return found


COUNTS = ("episodes", "collisions", "successes", "failures")
_COUNT_OF = dict(zip(OUTCOMES, COUNTS[1:], strict=True))


def _count(cell: CellResult, outcome: str) -> int:
    return getattr(cell, _COUNT_OF[outcome])


@dataclass(frozen=True)
class Results:
    """An experiment's episodes and their summaries, per point."""

    experiment: Experiment
    episodes: Mapping[str, tuple[EpisodeResult, ...]]  # point -> rows in key order
    summaries: Mapping[str, tuple[CellResult, ...]]  # point -> one per cell
    episodes_asked: int  # by this invocation, kept or run
    episodes_run: int  # run by this invocation
    wall_time_s: Mapping[str, float] = field(default_factory=dict)
    """Point -> this invocation's wall time running its episodes (resumed
    episodes cost nothing)."""

    def result(self, point: str, key: Key) -> CellResult:
        """The summary of the cell `key` = (scenario, method, IV policy) at `point`."""
        return next(r for r in self.summaries[point] if _key(r) == key)

    def rows(self, point: str, key: Key) -> list[EpisodeResult]:
        """The error-free episodes of the cell `key` at `point`, in episode order."""
        return [
            row for row in self.episodes[point] if not row.error and _key(row) == key
        ]

    def compared(self, point: str) -> list[Cell]:
        """The cells at `point` whose method decides (no calibration instrument)."""
        return [c for c in self.experiment.cells_at(point) if not calibrates(c.method)]

    def calibration(self, point: str = "") -> Calibration | None:
        """The calibration measured at `point` (None: it forced no joint action)."""
        return Calibration.of(self.summaries[point])

    @property
    def errors(self) -> int:
        """Episodes that raised, at every point."""
        return sum(r.errors for results in self.summaries.values() for r in results)


def _key(record) -> Key:
    return (record.scenario, record.method, record.iv_policy)
