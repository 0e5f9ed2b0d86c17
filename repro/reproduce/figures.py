"""The paper's figures regenerated from `qgame.analysis`, and ours from the runs.

Each function returns a matplotlib figure whose title names the paper figure
or table it reproduces by its printed number (or says "ours"); `write_all`
saves them as PNG (Agg backend) through `repro.rundir.files`.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import qgame  # noqa: E402
from qgame import analysis  # noqa: E402
from qgame.gates import GATES  # noqa: E402
from repro.engine.outcomes import OUTCOMES  # noqa: E402
from repro.experiments.results import JOINT_ACTIONS, Calibration  # noqa: E402
from repro.rundir import files  # noqa: E402

STATES = ("s00", "s01", "s10", "s11")
GATE_LABELS = {"I": "I", "X": "σx", "Y": "σy", "Z": "σz", "H": "H"}


def state_probabilities():
    """Fig. 5: QG-U1 P(s_jk) over θ (θ_EV = θ_IV) and γ, merging game."""
    thetas = np.linspace(0.0, np.pi, 181)
    gammas = np.linspace(0.0, np.pi / 2, 7)
    probs = analysis.u1_state_probabilities(thetas, gammas, "uniform")
    ms = qgame.mixed_strategy(qgame.MERGING).joint()
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True, sharey=True)
    colours = plt.cm.viridis(np.linspace(0.15, 0.85, len(gammas)))
    for index, ax in enumerate(axes.flat):
        j, k = divmod(index, 2)
        for g, gamma in enumerate(gammas):
            edge = g in (0, len(gammas) - 1)
            ax.plot(
                thetas,
                probs[g, :, j, k],
                color=("tab:orange" if g == 0 else "tab:blue") if edge else colours[g],
                lw=2.0 if edge else 0.8,
                label=f"QG-U1 γ={gamma:.2f}" if edge else None,
            )
        ax.axhline(0.25, color="tab:red", ls="--", label="CG-EPD")
        ax.axhline(ms[j, k], color="tab:green", ls="--", label="CG-MS")
        ax.set_title(f"{STATES[index]}")
        ax.set_xlabel("θ_EV = θ_IV (rad)")
        ax.set_ylabel("probability")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(
        "Reproduces the paper's Fig. 5: merging-game state "
        "probabilities, |ψ0|² uniform (thin lines: intermediate γ)"
    )
    return fig


def u1_expected_payoff():
    """Fig. 6(a): QG-U1 E[u_EV] over γ × θ_EV, θ_IV = 0, merging game."""
    gammas = np.linspace(0.0, np.pi / 2, 91)
    thetas = np.linspace(0.0, np.pi, 181)
    grid = analysis.u1_expected_ev_payoff(qgame.MERGING, gammas, thetas, 0.0)
    fig, ax = plt.subplots(figsize=(7, 5))
    image = ax.pcolormesh(thetas, gammas, grid, shading="auto", cmap="magma")
    fig.colorbar(image, label="E[u_EV]")
    ax.plot(np.pi / 2, 0.0, "c^", ms=10, mec="k", label="QG-U1-1 (maximum)")
    ax.plot(0.0, np.pi / 2, "wv", ms=10, mec="k", label="QG-U1-2 (a minimum)")
    ax.set_xlim(-0.1, np.pi + 0.1)  # room for the markers on the map's edges
    ax.set_ylim(-0.08, np.pi / 2 + 0.08)
    ax.set_xlabel("θ_EV (rad)")
    ax.set_ylabel("γ (rad)")
    ax.legend(loc="center right", fontsize=8)
    ax.set_title(
        "Reproduces the paper's Fig. 6(a): QG-U1, merging,\n"
        f"θ_IV = 0, |ψ0|² uniform (range {grid.min():.2f} to {grid.max():.2f})"
    )
    return fig


def gate_pairs():
    """Fig. 6(b), (c): the 5 × 5 gate-pair E[u_EV] from |10>, merging game."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    labels = [GATE_LABELS[g] for g in GATES]
    for ax, (gamma, name) in zip(
        axes, ((np.pi / 2, "(b): γ = π/2"), (0.0, "(c): γ = 0")), strict=True
    ):
        table = analysis.gate_pair_ev_payoffs(qgame.MERGING, gamma, "10")
        ax.imshow(table, cmap="viridis", vmin=0, vmax=10)
        for a in range(5):
            for b in range(5):
                ax.text(
                    b,
                    a,
                    f"{round(float(table[a, b]), 3) + 0.0:g}",
                    ha="center",
                    va="center",
                    color="w" if table[a, b] < 6 else "k",
                )
        ax.set_xticks(range(5), labels)
        ax.set_yticks(range(5), labels)
        ax.set_xlabel("IV gate")
        ax.set_ylabel("EV gate")
        ax.set_title(f"Reproduces the paper's Fig. 6{name}")
    fig.suptitle("QG-G4 E[u_EV], merging game, |ψ0|² = [0, 0, 1, 0]")
    return fig


def calibration(measured: Calibration):
    """Ours: P(outcome | forced joint action) per scenario."""
    scenarios = measured.scenarios
    fig, axes = plt.subplots(1, len(scenarios), figsize=(5 * len(scenarios), 4))
    for ax, scenario in zip(np.atleast_1d(axes), scenarios, strict=True):
        table = np.array(
            [
                [measured.probability(scenario, j, k, o) for o in OUTCOMES]
                for j, k in JOINT_ACTIONS
            ]
        )
        counts = [measured.cells[(scenario, j, k)].episodes for j, k in JOINT_ACTIONS]
        ax.imshow(table, cmap="Blues", vmin=0, vmax=1)
        for a in range(4):
            for b in range(3):
                ax.text(
                    b,
                    a,
                    f"{table[a, b]:.0%}",
                    ha="center",
                    va="center",
                    color="w" if table[a, b] > 0.5 else "k",  # readable on dark cells
                )
        ax.set_xticks(range(3), OUTCOMES)
        ax.set_yticks(
            range(4), [f"{s} (n={n})" for s, n in zip(STATES, counts, strict=True)]
        )
        ax.set_title(scenario)
    fig.suptitle("Ours (no paper figure): calibration, P(outcome | joint action)")
    return fig


def rates(rows):
    """Ours: CR and SR per method with 95 % intervals, Table III's values beside."""
    scenarios = list(dict.fromkeys(r.scenario for r in rows))
    fig, axes = plt.subplots(
        len(scenarios), 2, figsize=(13, 4.5 * len(scenarios)), squeeze=False
    )
    for row_axes, scenario in zip(axes, scenarios, strict=True):
        members = [r for r in rows if r.scenario == scenario]
        beyond = all(r.section == "beyond" for r in members)
        x = np.arange(len(members))
        for ax, name, title in zip(
            row_axes,
            ("collision_rate", "success_rate"),
            ("collision rate", "success rate"),
            strict=True,
        ):
            ours = np.array([getattr(r, name) for r in members])
            ci = np.array([r.interval(name) for r in members])
            ax.bar(x, ours, color="tab:blue", alpha=0.7, label="ours")
            ax.errorbar(
                x,
                ours,
                yerr=np.clip([ours - ci[:, 0], ci[:, 1] - ours], 0, None),
                fmt="none",
                c="k",
            )
            theirs = [r.paper_value(name) for r in members]
            shown = [(i, v) for i, v in enumerate(theirs) if v is not None]
            if shown:
                ax.plot(*zip(*shown, strict=True), "r_", ms=22, mew=3, label="paper")
            ax.set_xticks(x, [r.label for r in members], rotation=35, ha="right")
            ax.set_ylim(-0.03, 1.05)  # bars and markers at 0 % and 100 % stay whole
            where = " (beyond the paper)" if beyond else ""
            ax.set_title(f"{scenario}{where}: {title}")
            ax.legend(fontsize=8)
    fig.suptitle("Ours vs the paper's Table III (95 % Wilson intervals)")
    return fig


def safety_efficiency(rows, where: str):
    """Ours: CR against mean time to goal per method, one panel per scenario, with
    95 % intervals (Wilson for CR, Student-t over the successes for the time).
    A method without a success has no time to goal and is listed in the title."""
    scenarios = list(dict.fromkeys(r.scenario for r in rows))
    fig, axes = plt.subplots(
        1, len(scenarios), figsize=(5.5 * len(scenarios) + 2.5, 5.5), squeeze=False
    )
    labels = list(dict.fromkeys(r.label for r in rows))
    markers = "osD^v<>PXh*"  # 11 markers against 10 colours: every pair differs
    handles = {}
    for ax, scenario in zip(axes[0], scenarios, strict=True):
        missing = []
        for r in (r for r in rows if r.scenario == scenario):
            x, y = r.mean_time_to_goal_s, r.collision_rate
            if np.isnan(x):
                missing.append(r.label)
                continue
            i = labels.index(r.label)
            handles[r.label] = ax.errorbar(
                x,
                y,
                xerr=_half_widths(x, r.mean_time_to_goal_s_ci),
                yerr=_half_widths(y, r.collision_rate_ci),
                fmt=markers[i % len(markers)],
                color=plt.cm.tab10(i % 10),
                capsize=3,
                label=r.label,
            )
        ax.set_ylim(-0.03, 1.03)
        ax.set_xlabel("mean time to goal of the successes (s)")
        ax.set_ylabel("collision rate")
        none = f"\nno success: {', '.join(missing)}" if missing else ""
        ax.set_title(f"{scenario}{none}", fontsize=10)
    shown = [label for label in labels if label in handles]
    axes[0][-1].legend(
        [handles[label] for label in shown],
        shown,
        loc="upper left",
        bbox_to_anchor=(1.02, 1.0),
        fontsize=8,
    )  # one legend for every panel, beside the last
    fig.suptitle(
        f"Ours: safety against efficiency, {where} (95 % Wilson and Student-t)"
    )
    return fig


def _half_widths(value: float, interval) -> list[list[float]]:
    """Error-bar lengths below and above `value` (0 where the interval is NaN)."""
    low, high = interval
    return [[0.0 if np.isnan(low) else max(value - low, 0.0)],
            [0.0 if np.isnan(high) else max(high - value, 0.0)]]  # fmt: skip


def write_all(directory: Path, rows, measured: Calibration) -> list[Path]:
    """Every figure, into `directory`; returns their paths."""
    figures = {
        "fig_state_probabilities": state_probabilities(),
        "fig_u1_expected_payoff": u1_expected_payoff(),
        "fig_gate_pairs": gate_pairs(),
        "fig_calibration": calibration(measured),
        "fig_rates": rates(rows),
        "fig_safety_efficiency": safety_efficiency(rows, "the paper's grid"),
    }
    return [_save(fig, directory / f"{name}.png") for name, fig in figures.items()]


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    files.save_figure(path, fig, dpi=110)
    plt.close(fig)
    return path
