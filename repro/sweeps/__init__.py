"""Parameter sweeps: a grid of cells, each a (config point, scenario, method, IV
policy), run on either backend, resumable, written as one tidy table.

A sweep file (TOML, `repro/sweeps/*.toml`, loaded by name or path) names a
method `family` ("qg-u1" or "qg-g4") whose parameters the grid sweeps, or a
`method` axis of named methods ("all": every registered method). Grid axes:
the family's parameters (`noise` among them), `scenario`, `iv_policy`,
`method`, `protocol` (protocol presets, each laid over the base config before
the cell's other overrides) and any run-config key written as `section.key`
(for example `"protocol.decision"` or `"merging.ev_speed_mps"`). Every
unknown key is an error that names it. A `vary` table of run-config keys makes
it one knob at a time: each grid point at its centre, then at each listed
value of one key with the others at the centre's. The figure is a heatmap,
bars, `noise`: CR and SR against the noise level of each cell's method
(`repro.methods.names.noise_level`), a panel per channel, or, for a `vary`
sweep, `tornado` (`repro.sweeps.tornado`).

A cell's method is named with its parameters, `qg-u1[gamma=pi/4,theta_ev=0]`;
`repro.methods.get_method` builds it in the worker (`repro.methods.names`).
Outputs in the sweep's directory: `runs/<config point>/` (one resumable run
each), `sweep.parquet` (the episodes table plus one column per run-config
override, `section.key`, one for a protocol axis, `protocol`, and one per
family parameter, `param.<name>`), `cells.csv` (one summary row per cell),
`<name>.png` (the figure) and, when rerun-sdk is installed, `sweep.rrd` (the
cells' summary) and `figures.rrd` (the figure).
"""

from repro.sweeps.cli import add_arguments, main
from repro.sweeps.run import cell_records, run_sweep, sweep_table
from repro.sweeps.spec import (
    Cell,
    Sweep,
    SweepError,
    load_sweep,
    resolve,
    shipped_sweeps,
    sweep_from_dict,
)

__all__ = [
    "Cell",
    "Sweep",
    "SweepError",
    "add_arguments",
    "cell_records",
    "load_sweep",
    "main",
    "resolve",
    "run_sweep",
    "shipped_sweeps",
    "sweep_from_dict",
    "sweep_table",
]
