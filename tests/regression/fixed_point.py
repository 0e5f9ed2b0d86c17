"""The default protocol's episodes table at a small size: the project's fixed point.

Usage: python tests/regression/fixed_point.py   (rewrites fixed_point.parquet)

Every registered method in every registered scenario under every IV policy,
plus the forced-action calibration, `EPISODES` episodes per cell, root seed 0.
A refactor or a speed-up must leave this table unchanged, row for row
(`test_fixed_point.py`); regenerate it only when an issue asks for a number to move.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from repro.config import SCENARIOS, RunConfig, with_overrides
from repro.engine.iv_policies import IV_POLICIES
from repro.experiments import execute
from repro.experiments.calibration import calibration_cells
from repro.experiments.experiment import Experiment, Point, grid_cells
from repro.methods import methods

PATH = Path(__file__).with_name("fixed_point.parquet")
EPISODES = 6
ROOT_SEED = 0
FLOAT_REL_TOL = 1e-12
"""Float cells may differ by this much, relative; every other cell must be equal.
numpy computes float64 sin and cos with its own SIMD loops on AVX-512 machines
(`numpy.show_runtime()`: X86_V4) and with libm elsewhere; the two differ in the
last bit, so the roundabout's curved trajectories, and with them `headway_m`,
differ by up to 4.1e-16 relative between the two kinds of CPU."""


def experiment(engine: str = "highway-env") -> Experiment:
    """The fixed point's grid, with only the project's own methods, run on
    `engine` (`protocol.engine`: both must give the committed table)."""
    own = [name for name, policy in methods().items() if _own(policy)]
    cells = grid_cells(SCENARIOS, own, list(IV_POLICIES), EPISODES)
    cells += calibration_cells(SCENARIOS, EPISODES)
    return Experiment(
        "run",
        (Point("", with_overrides(RunConfig(), {"protocol.engine": engine})),),
        cells,
        ROOT_SEED,
        facts=(("episodes", EPISODES),),
    )


def _own(policy) -> bool:
    return type(policy).__module__.split(".")[0] in ("repro", "baselines")


def run(out_dir: Path, workers: int = 2, engine: str = "highway-env") -> pa.Table:
    backend = execute.Backend(workers=workers)
    execute.run(experiment(engine), out_dir, backend=backend, progress=False)
    return pq.read_table(out_dir / "episodes.parquet")


def differences(expected: pa.Table, observed: pa.Table) -> list[str]:
    """Cell-by-cell differences, NaN equal to NaN (the baselines' p00..p11 are NaN),
    floats within `FLOAT_REL_TOL`."""
    if expected.schema != observed.schema:
        return [f"schema: {expected.schema} != {observed.schema}"]
    if expected.num_rows != observed.num_rows:
        return [f"rows: {expected.num_rows} != {observed.num_rows}"]
    found = []
    for name in expected.column_names:
        for i, (a, b) in enumerate(
            zip(expected[name].to_pylist(), observed[name].to_pylist(), strict=True)
        ):
            if not _same(a, b):
                found.append(f"row {i} {name}: {a!r} != {b!r}")
    return found


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        both_nan = math.isnan(a) and math.isnan(b)
        return both_nan or math.isclose(a, b, rel_tol=FLOAT_REL_TOL, abs_tol=0.0)
    return a == b


if __name__ == "__main__":
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        table = run(Path(tmp))
    pq.write_table(table, PATH)
    print(f"wrote {PATH} ({table.num_rows} rows)", file=sys.stderr)
