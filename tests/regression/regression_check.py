"""Compare a fresh run's counts with the committed expected counts.

Each (scenario, method, IV policy) cell's collision and success rates are
compared with a pooled two-proportion z-test at level `ALPHA` (two-sided).
With 18 cells x 2 rates, a correct implementation trips the check with
probability at most 36 x ALPHA = 3.6 % (Bonferroni); the runs are seeded, so
any given code either passes or fails every time.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

ALPHA = 0.001
Z_CRITICAL = 3.2905  # two-sided standard normal quantile for ALPHA
EXPECTED_PATH = Path(__file__).with_name("expected_quick.json")
RATES = (("collision_rate", "collisions"), ("success_rate", "successes"))


@dataclass(frozen=True)
class Drift:
    """A rate that moved beyond the tolerance."""

    cell: tuple[str, str, str]
    rate: str
    expected: float
    observed: float
    z: float


def two_proportion_z(x1: int, n1: int, x2: int, n2: int) -> float:
    """Pooled two-proportion z statistic; 0 when both samples agree at 0 or 1."""
    pooled = (x1 + x2) / (n1 + n2)
    se = math.sqrt(pooled * (1 - pooled) * (1 / n1 + 1 / n2))
    if se == 0:
        return 0.0
    return (x1 / n1 - x2 / n2) / se


def load_expected(path: Path = EXPECTED_PATH) -> dict:
    """The committed expected counts and the settings that produced them."""
    return json.loads(path.read_text())


def counts(summary) -> dict[tuple[str, str, str], dict]:
    """Cell results (`repro.metrics.CellResult`) keyed by cell, reduced to
    episodes and outcome counts."""
    return {
        (r.scenario, r.method, r.iv_policy): {
            "episodes": r.episodes,
            "collisions": r.collisions,
            "successes": r.successes,
        }
        for r in summary
    }


def compare(expected: dict, observed: dict, z_critical: float = Z_CRITICAL):
    """Every rate of every observed cell whose |z| exceeds `z_critical`."""
    drifts = []
    for cell, obs in observed.items():
        exp = expected[cell]
        for rate, key in RATES:
            z = two_proportion_z(obs[key], obs["episodes"], exp[key], exp["episodes"])
            if abs(z) > z_critical:
                drifts.append(
                    Drift(
                        cell,
                        rate,
                        exp[key] / exp["episodes"],
                        obs[key] / obs["episodes"],
                        z,
                    )
                )
    return drifts


def expected_cells(data: dict) -> dict[tuple[str, str, str], dict]:
    """The committed cells, keyed like `counts`."""
    return {(c["scenario"], c["method"], c["iv_policy"]): c for c in data["cells"]}
