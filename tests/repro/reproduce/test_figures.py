"""Each figure function returns a figure with the expected axes and series."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest
from synthetic import MEASURES, replace

from repro.experiments.results import Calibration
from repro.metrics import CellResult
from repro.reproduce import figures


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _titles(fig) -> str:
    return " ".join(
        [fig._suptitle.get_text() if fig._suptitle else ""]
        + [ax.get_title() for ax in fig.axes]
    )


@pytest.mark.parametrize(
    ("make", "number"),
    [
        (figures.state_probabilities, "Fig. 5"),
        (figures.u1_expected_payoff, "Fig. 6(a)"),
        (figures.gate_pairs, "Fig. 6(b)"),
    ],
)
def test_paper_figures_cite_the_printed_numbers(make, number):
    fig = make()
    text = _titles(fig)
    assert number in text
    assert "probabilities-QG-U1" not in text and "expected_payoff" not in text


def test_state_probabilities_has_four_states_with_both_classical_lines():
    fig = figures.state_probabilities()
    assert [ax.get_title() for ax in fig.axes] == ["s00", "s01", "s10", "s11"]
    labels = fig.axes[0].get_legend_handles_labels()[1]
    assert {"CG-EPD", "CG-MS"} <= set(labels)


def test_u1_markers_are_inside_the_axes():
    ax = figures.u1_expected_payoff().axes[0]
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    for line in ax.get_lines():
        for x, y in zip(*line.get_data(), strict=True):
            assert x0 < x < x1 and y0 < y < y1


def test_calibration_labels_are_readable_on_dark_cells():
    rates = {(0, 0): 1.0, (0, 1): 0.0, (1, 0): 0.0, (1, 1): 0.2}
    measured = Calibration(
        {
            ("merging", j, k): CellResult(
                "merging", f"forced-{j}", f"forced-{k}", 10, 0, round(10 * c),
                10 - round(10 * c), 0, c, (c, c), 1 - c, (1 - c, 1 - c), 10.0,
                round(10 * c), 0, c, 0.0, *MEASURES,
            )
            for (j, k), c in rates.items()
        }
    )  # fmt: skip
    fig = figures.calibration(measured)
    colours = {t.get_text(): t.get_color() for t in fig.axes[0].texts}
    assert colours["100%"] == "w" and colours["20%"] == "k"


def test_rates_plots_every_row_with_the_papers_values(rows):
    rows = replace(rows, "merging", "qg-g4", collision_rate=1.0, success_rate=0.0)
    fig = figures.rates(rows)
    assert "Table III" in fig._suptitle.get_text()
    assert "quantitativeresults" not in fig._suptitle.get_text()
    scenarios = list(dict.fromkeys(r.scenario for r in rows))
    axes = np.array(fig.axes[: 2 * len(scenarios)]).reshape(len(scenarios), 2)
    for (cr_ax, sr_ax), scenario in zip(axes, scenarios, strict=True):
        members = [r for r in rows if r.scenario == scenario]
        heights = [p.get_height() for p in cr_ax.patches]
        assert heights == pytest.approx([r.collision_rate for r in members])
        assert [t.get_text() for t in cr_ax.get_xticklabels()] == [
            r.label for r in members
        ]
        assert cr_ax.get_ylim()[0] < 0 and cr_ax.get_ylim()[1] > 1
        assert "success rate" in sr_ax.get_title()


def test_safety_efficiency_plots_cr_against_time_to_goal_with_both_intervals(rows):
    rows = replace(rows, "merging", "qg-g4", mean_time_to_goal_s=12.0,
                   mean_time_to_goal_s_ci=(11.0, 13.5), collision_rate=0.2,
                   collision_rate_ci=(0.1, 0.35))  # fmt: skip
    rows = replace(rows, "merging", "cg-epd", mean_time_to_goal_s=float("nan"))
    fig = figures.safety_efficiency(rows, "preset uncertain")
    assert "preset uncertain" in fig._suptitle.get_text()
    scenarios = list(dict.fromkeys(r.scenario for r in rows))
    assert len(fig.axes) == len(scenarios)
    ax = fig.axes[scenarios.index("merging")]
    assert "no success: cg-epd" in ax.get_title()
    labels = ax.get_legend_handles_labels()[1]
    merging = [r.label for r in rows if r.scenario == "merging"]
    assert labels == [m for m in merging if m != "cg-epd"]
    line, _, (x_bars, y_bars) = ax.containers[labels.index("qg-g4")]
    assert (line.get_xdata()[0], line.get_ydata()[0]) == (12.0, 0.2)
    assert np.allclose(x_bars.get_segments()[0], [[11.0, 0.2], [13.5, 0.2]])
    assert np.allclose(y_bars.get_segments()[0], [[12.0, 0.1], [12.0, 0.35]])
