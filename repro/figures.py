"""The paper's figures regenerated from `qgame.analysis`, and ours from the runs.

Each figure's title names the paper figure it reproduces (or says "ours").
Written as PNG with matplotlib's non-interactive Agg backend.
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

from . import files  # noqa: E402
from .outcomes import OUTCOMES  # noqa: E402

STATES = ("s00", "s01", "s10", "s11")
GATE_LABELS = {"I": "I", "X": "σx", "Y": "σy", "Z": "σz", "H": "H"}


def state_probabilities(path: Path) -> Path:
    """Paper Fig. probabilities-QG-U1: QG-U1 P(s_jk) over θ and γ, merging game."""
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
        "Reproduces paper Fig. probabilities-QG-U1: merging-game state "
        "probabilities, |ψ0|² uniform (thin lines: intermediate γ)"
    )
    return _save(fig, path)


def u1_expected_payoff(path: Path) -> Path:
    """Paper Fig. expected_payoff (a): QG-U1 E[u_EV] over γ × θ_EV, θ_IV = 0."""
    gammas = np.linspace(0.0, np.pi / 2, 91)
    thetas = np.linspace(0.0, np.pi, 181)
    grid = analysis.u1_expected_ev_payoff(qgame.MERGING, gammas, thetas, 0.0)
    fig, ax = plt.subplots(figsize=(7, 5))
    image = ax.pcolormesh(thetas, gammas, grid, shading="auto", cmap="magma")
    fig.colorbar(image, label="E[u_EV]")
    ax.plot(np.pi / 2, 0.0, "c^", ms=10, clip_on=False, label="QG-U1-1 (maximum)")
    ax.plot(0.0, np.pi / 2, "wv", ms=10, clip_on=False, label="QG-U1-2")
    ax.set_xlabel("θ_EV (rad)")
    ax.set_ylabel("γ (rad)")
    ax.legend(loc="center right", fontsize=8)
    ax.set_title(
        "Reproduces paper Fig. expected_payoff (a): QG-U1, merging,\n"
        f"θ_IV = 0, |ψ0|² uniform (range {grid.min():.2f} to {grid.max():.2f})"
    )
    return _save(fig, path)


def gate_pairs(path: Path) -> Path:
    """Paper Fig. expected_payoff (b), (c): 5x5 gate-pair E[u_EV] from |10>."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    labels = [GATE_LABELS[g] for g in GATES]
    for ax, (gamma, name) in zip(
        axes, ((np.pi / 2, "(b) γ = π/2"), (0.0, "(c) γ = 0")), strict=True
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
        ax.set_title(f"Reproduces paper Fig. expected_payoff {name}")
    fig.suptitle("QG-G4 E[u_EV], merging game, |ψ0|² = [0, 0, 1, 0]")
    return _save(fig, path)


def calibration(path: Path, matrix: dict) -> Path:
    """Ours: P(outcome | forced joint action) per scenario."""
    scenarios = list(matrix)
    fig, axes = plt.subplots(1, len(scenarios), figsize=(5 * len(scenarios), 4))
    for ax, scenario in zip(np.atleast_1d(axes), scenarios, strict=True):
        cells = matrix[scenario]
        table = np.array([[cells[s][f"p_{o}"] for o in OUTCOMES] for s in STATES])
        ax.imshow(table, cmap="Blues", vmin=0, vmax=1)
        for a in range(4):
            for b in range(3):
                ax.text(b, a, f"{table[a, b]:.0%}", ha="center", va="center")
        ax.set_xticks(range(3), OUTCOMES)
        ax.set_yticks(range(4), [f"{s} (n={cells[s]['episodes']})" for s in STATES])
        ax.set_title(scenario)
    fig.suptitle("Ours (no paper figure): calibration, P(outcome | joint action)")
    return _save(fig, path)


def rates(path: Path, rows: list[dict]) -> Path:
    """Ours: CR and SR per method with 95 % intervals, the paper's values beside."""
    scenarios = sorted({r["scenario"] for r in rows})
    fig, axes = plt.subplots(
        len(scenarios), 2, figsize=(13, 4.5 * len(scenarios)), squeeze=False
    )
    for row_axes, scenario in zip(axes, scenarios, strict=True):
        members = [r for r in rows if r["scenario"] == scenario]
        x = np.arange(len(members))
        for ax, name, title in zip(
            row_axes, ("cr", "sr"), ("collision rate", "success rate"), strict=True
        ):
            ours = np.array([r[name] for r in members])
            ci = np.array([r[f"{name}_ci"] for r in members])
            ax.bar(x, ours, color="tab:blue", alpha=0.7, label="ours")
            ax.errorbar(
                x,
                ours,
                yerr=np.clip([ours - ci[:, 0], ci[:, 1] - ours], 0, None),
                fmt="none",
                c="k",
            )
            theirs = [r[f"paper_{name}"] for r in members]
            shown = [(i, v) for i, v in enumerate(theirs) if v is not None]
            if shown:
                ax.plot(*zip(*shown, strict=True), "r_", ms=22, mew=3, label="paper")
            ax.set_xticks(x, [r["label"] for r in members], rotation=35, ha="right")
            ax.set_ylim(0, 1)
            ax.set_title(f"{scenario}: {title}")
            ax.legend(fontsize=8)
    fig.suptitle("Ours vs paper Table quantitativeresults (95 % Wilson intervals)")
    return _save(fig, path)


def write_all(directory: Path, rows: list[dict], matrix: dict) -> list[Path]:
    """Every figure, into `directory`; returns their paths."""
    directory.mkdir(parents=True, exist_ok=True)
    return [
        state_probabilities(directory / "fig_state_probabilities.png"),
        u1_expected_payoff(directory / "fig_u1_expected_payoff.png"),
        gate_pairs(directory / "fig_gate_pairs.png"),
        calibration(directory / "fig_calibration.png", matrix),
        rates(directory / "fig_rates.png", rows),
    ]


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    files.save_figure(path, fig, dpi=110)
    plt.close(fig)
    return path
