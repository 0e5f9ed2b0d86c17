"""The reproduction's grid: which (scenario, method, IV policy) cells run.

The paper's rows (Table III) under the IV its text describes, our ablations
beside them, and, for every registered scenario the paper has no rows for,
every paper method and the ablations in a section of their own.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from repro import paper
from repro.config import SCENARIOS, RunConfig, load_config, with_engine
from repro.experiments.calibration import calibration_cells
from repro.experiments.experiment import Cell as ExperimentCell
from repro.experiments.experiment import Point, grid_cells
from repro.methods import drives, shipped_policies
from repro.methods import methods as registered_methods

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


@dataclass(frozen=True)
class Arm:
    """One arm of the robustness factorial: an uncertainty preset, the decision
    loop every method runs in (`protocol.decision`) and the shared safety layer
    (`safety.surrogate`), all held fixed across the arm's methods."""

    preset: str
    loop: str  # one of LOOPS
    safety: str  # one of SAFETY_LAYERS

    @property
    def point(self) -> str:
        """The point (and directory) of the arm's episodes."""
        return f"{robustness_point(self.preset)}/{self.loop}-safety-{self.safety}"

    @property
    def label(self) -> str:
        return f"{self.preset}, loop {self.loop}, safety layer {self.safety}"

    @property
    def slug(self) -> str:
        """The arm in a file name."""
        return f"{self.preset}_{self.loop}-safety-{self.safety}"

    def config(self, preset_config: RunConfig) -> RunConfig:
        """The preset's config with the arm's loop and safety layer."""
        return dataclasses.replace(
            preset_config,
            protocol=dataclasses.replace(preset_config.protocol, decision=self.loop),
            safety=dataclasses.replace(preset_config.safety, surrogate=self.safety),
        )


LOOPS = ("once", "receding")
"""The factorial's decision loops (docs/protocol.md, "The decision loop")."""
SAFETY_LAYERS = ("off", "ttc")
"""The factorial's safety layers: none, and the TTC veto (docs/protocol.md)."""
ARMS = tuple(
    Arm(preset, loop, safety)
    for preset in PRESETS
    for loop in LOOPS
    for safety in SAFETY_LAYERS
)
"""Method x loop x safety layer x preset: every arm of the robustness section."""


def robustness_point(preset: str) -> str:
    """The point (and directory) of a preset's calibration; its arms lie below."""
    return f"robustness/{preset}"


def robustness_points(config_path, engine: str | None = None) -> list[Point]:
    """Per preset, its calibration's point (the preset as it is: forced actions
    decide the same in either loop, and no safety layer vetoes them), then one
    point per arm; on `engine` (None: the config's); none recorded."""
    points = []
    for preset in PRESETS:
        config = with_engine(load_config(config_path, preset), engine)
        points.append(Point(robustness_point(preset), config, recorded=False))
        points += [
            Point(arm.point, arm.config(config), recorded=False)
            for arm in ARMS
            if arm.preset == preset
        ]
    return points


def robustness_methods() -> list[str]:
    """Every registered method and the shipped learned policy: frozen into the
    run's identity when it starts."""
    return [*registered_methods(), *shipped_policies()]


def robustness_cells(episodes: int, calibration_episodes: int) -> list[ExperimentCell]:
    """Every method against the 50/50 IV in every scenario it drives, per arm,
    and the calibration of every scenario, per preset."""
    cells: list[ExperimentCell] = []
    for preset in PRESETS:
        cells += calibration_cells(
            SCENARIOS, calibration_episodes, robustness_point(preset)
        )
    for arm in ARMS:
        for scenario in SCENARIOS:
            methods = [m for m in robustness_methods() if drives(m, scenario)]
            cells += grid_cells(
                [scenario], methods, [paper.IV_POLICY], episodes, arm.point
            )
    return cells
