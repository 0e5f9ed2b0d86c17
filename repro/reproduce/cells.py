"""The reproduction's grid: which (scenario, method, IV policy) cells run.

The paper's rows (Table III) under the IV its text describes, our ablations
beside them, and, for every registered scenario the paper has no rows for,
every paper method and the ablations in a section of their own.
"""

from __future__ import annotations

from dataclasses import dataclass

from repro import paper
from repro.config import SCENARIOS, load_config, with_engine
from repro.experiments.calibration import calibration_cells
from repro.experiments.experiment import Cell as ExperimentCell
from repro.experiments.experiment import Point, grid_cells
from repro.methods import methods as registered_methods
from repro.methods import shipped_policies

ABLATIONS = (("qg-g4-blind", "uniform"), ("cg-ms", "mixed"))
"""(method, IV policy) cells run in every scenario beside the paper's rows."""

PRESETS = ("uncertain", "paper-calibrated")
"""The robustness section's uncertainty presets (docs/protocol.md)."""
SECTIONS = ("paper", "ablation", "beyond")
"""A cell is a row of the paper's table, our ablation, or beyond the paper."""


@dataclass(frozen=True)
class Cell:
    """One row of the results table: a method under an IV policy in a scenario."""

    scenario: str
    method: str
    iv_policy: str
    section: str  # one of SECTIONS

    def __post_init__(self) -> None:
        if self.section not in SECTIONS:
            raise ValueError(f"cell: unknown section {self.section!r}")

    @property
    def ablation(self) -> bool:
        """True: ours, not a row of the paper's table."""
        return self.section != "paper"

    @property
    def label(self) -> str:
        if self.iv_policy == paper.IV_POLICY:
            return self.method
        return f"{self.method} (IV {self.iv_policy})"


def paper_methods() -> list[str]:
    """Every method the paper reports in some scenario, in its table's order."""
    names = [m for methods in paper.SCENARIO_METHODS.values() for m in methods]
    return list(dict.fromkeys(names))


def beyond_scenarios() -> list[str]:
    """Registered scenarios the paper has no rows for."""
    return [s for s in SCENARIOS if s not in paper.SCENARIO_METHODS]


def paper_cells() -> list[Cell]:
    """The paper's rows (its IV policy) and the ablations, per paper scenario."""
    cells = []
    for scenario, methods in paper.SCENARIO_METHODS.items():
        cells += [Cell(scenario, m, paper.IV_POLICY, "paper") for m in methods]
        cells += [Cell(scenario, m, iv, "ablation") for m, iv in ABLATIONS]
    return cells


def beyond_cells() -> list[Cell]:
    """Every paper method and ablation in each scenario without paper rows."""
    cells = []
    for scenario in beyond_scenarios():
        cells += [Cell(scenario, m, paper.IV_POLICY, "beyond") for m in paper_methods()]
        cells += [Cell(scenario, m, iv, "beyond") for m, iv in ABLATIONS]
    return cells


def all_cells() -> list[Cell]:
    """The whole grid: the paper's section, then beyond the paper."""
    return paper_cells() + beyond_cells()


def robustness_point(preset: str) -> str:
    """The point (and directory) of an uncertainty preset's episodes."""
    return f"robustness/{preset}"


def robustness_points(config_path, engine: str | None = None) -> list[Point]:
    """One point per preset, laid over the run's config, on `engine` (None: the
    config's); not recorded."""
    return [
        Point(
            robustness_point(p),
            with_engine(load_config(config_path, p), engine),
            recorded=False,
        )
        for p in PRESETS
    ]


def robustness_methods() -> list[str]:
    """Every registered method and the shipped learned policy: frozen into the
    run's identity when it starts."""
    return [*registered_methods(), *shipped_policies()]


def robustness_cells(episodes: int, calibration_episodes: int) -> list[ExperimentCell]:
    """Every method against the 50/50 IV in each paper scenario, and the
    calibration of those scenarios, under each preset."""
    scenarios = list(paper.SCENARIO_METHODS)
    cells: list[ExperimentCell] = []
    for preset in PRESETS:
        point = robustness_point(preset)
        cells += grid_cells(
            scenarios, robustness_methods(), [paper.IV_POLICY], episodes, point
        )
        cells += calibration_cells(scenarios, calibration_episodes, point)
    return cells
