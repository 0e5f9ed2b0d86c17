"""The robustness section's figures: `figures/fig_robustness.png` (CR per
method in every arm, a panel per scenario and preset),
`figures/fig_safety_efficiency_<arm>.png` (CR against time to goal) and
`figures/fig_calibration_<preset>.png`."""

from __future__ import annotations

import itertools
from pathlib import Path

from repro.experiments.results import Results
from repro.reproduce.cells import ARMS, PRESETS, robustness_point
from repro.reproduce.robustness import RobustnessRow


def write_figures(rows: list[RobustnessRow], results: Results, out: Path) -> list[Path]:
    """CR per method in every arm with intervals (a panel per scenario and
    preset), CR against time to goal per arm, and each preset's calibration."""
    import matplotlib.pyplot as plt
    import numpy as np

    from repro.reproduce import figures

    scenarios = list(dict.fromkeys(r.row.scenario for r in rows))
    names = list(dict.fromkeys(r.row.method for r in rows))
    fig, axes = plt.subplots(
        len(scenarios),
        len(PRESETS),
        figsize=(9 * len(PRESETS), 4.5 * len(scenarios)),
        squeeze=False,
    )
    for (i, scenario), (j, preset) in itertools.product(
        enumerate(scenarios), enumerate(PRESETS)
    ):
        ax = axes[i, j]
        arms = [a for a in ARMS if a.preset == preset]
        width = 0.8 / len(arms)
        for k, arm in enumerate(arms):
            by = {
                r.row.method: r.row
                for r in rows
                if (r.arm, r.row.scenario) == (arm, scenario)
            }
            x = np.arange(len(names)) + (k - (len(arms) - 1) / 2) * width
            nan = (np.nan, np.nan)
            cr = np.array([by[m].collision_rate if m in by else np.nan for m in names])
            ci = np.array([by[m].collision_rate_ci if m in by else nan for m in names])
            label = f"{arm.loop}, safety {arm.safety}"
            ax.bar(x, cr, width, label=label, alpha=0.8)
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
        ax.set_title(
            f"{scenario}, preset {preset}:\nCR per method in each arm (95 % Wilson)"
        )
        ax.legend(fontsize=8)
    fig.tight_layout()
    paths = [figures._save(fig, out / "figures" / "fig_robustness.png")]
    for arm in ARMS:
        fig = figures.safety_efficiency(
            [r.row for r in rows if r.arm == arm], arm.label
        )
        name = f"fig_safety_efficiency_{arm.slug}.png"
        paths.append(figures._save(fig, out / "figures" / name))
    for preset in PRESETS:
        fig = figures.calibration(results.calibration(robustness_point(preset)))
        fig.suptitle(f"Calibration under preset {preset}: P(outcome | joint action)")
        paths.append(
            figures._save(fig, out / "figures" / f"fig_calibration_{preset}.png")
        )
    return paths
