"""No figure cuts off its own text or markers: laid out as it is saved, every
drawn artist lies inside the figure and every marker inside its axes."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.markers import MarkerStyle
from synthetic import MEASURES

from repro.experiments.results import Calibration
from repro.metrics import CellResult
from repro.reproduce import figures
from repro.sweeps import figures as sweep_figures
from repro.sweeps.spec import sweep_from_dict

DOCS = Path(__file__).resolve().parents[3] / "docs"
TOLERANCE_PX = 1.0


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def cut_off(fig) -> list[str]:
    """What the drawn figure cuts off: artists beyond its edges, markers beyond
    their axes (each marker's own shape, edge included)."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    found = []
    drawn = fig.get_tightbbox(renderer).transformed(fig.dpi_scale_trans)
    inside = fig.bbox.padded(TOLERANCE_PX)
    if not (inside.containsx(drawn.x0) and inside.containsx(drawn.x1)):
        found.append(f"drawn {drawn} wider than the figure {fig.bbox}")
    if not (inside.containsy(drawn.y0) and inside.containsy(drawn.y1)):
        found.append(f"drawn {drawn} taller than the figure {fig.bbox}")
    for ax in fig.axes:
        box = ax.bbox.padded(TOLERANCE_PX)
        for line in ax.get_lines():
            marked = line.get_marker() not in ("None", None, "", " ")
            if not (marked and line.get_visible() and line.get_clip_on()):
                continue
            style = MarkerStyle(line.get_marker())
            shape = style.get_path().transformed(style.get_transform()).get_extents()
            scale = line.get_markersize() * fig.dpi / 72
            edge = line.get_markeredgewidth() * fig.dpi / 72 / 2
            points = ax.transData.transform(np.column_stack(line.get_data()))
            for x, y in points[np.isfinite(points).all(axis=1)]:
                corners = [
                    (x + shape.x0 * scale - edge, y + shape.y0 * scale - edge),
                    (x + shape.x1 * scale + edge, y + shape.y1 * scale + edge),
                ]
                if not all(box.contains(*c) for c in corners):
                    found.append(f"marker {line.get_label()!r} at ({x:.0f}, {y:.0f})")
    return found


def _laid_out(make):
    """A reproduction figure as `figures.write_all` saves it (tight layout)."""
    fig = make()
    fig.tight_layout()
    return fig


def _calibration() -> Calibration:
    cells = {}
    for scenario in ("merging", "roundabout"):
        for j in (0, 1):
            for k in (0, 1):
                c = 1.0 if (j, k) == (0, 0) else 0.0
                cells[(scenario, j, k)] = CellResult(
                    scenario, f"forced-{j}", f"forced-{k}", 10, 0, round(10 * c),
                    10 - round(10 * c), 0, c, (c, c), 1 - c, (1 - c, 1 - c), 10.0,
                    round(10 * c), 0, c, 0.0, *MEASURES,
                )  # fmt: skip
    return Calibration(cells)


@pytest.mark.parametrize(
    "make",
    [figures.state_probabilities, figures.u1_expected_payoff, figures.gate_pairs],
)
def test_the_papers_figures_cut_nothing_off(make):
    assert cut_off(_laid_out(make)) == []


def test_the_calibration_and_rates_figures_cut_nothing_off(rows):
    assert cut_off(_laid_out(lambda: figures.calibration(_calibration()))) == []
    assert cut_off(_laid_out(lambda: figures.rates(rows))) == []


def _records(sweep, rate: float = 0.3) -> list[dict]:
    return [
        {"scenario": c.scenario, "labels": dict(c.labels),
         "collision_rate": rate, "success_rate": 1 - rate}
        for c in sweep.cells()
    ]  # fmt: skip


def test_the_faceted_sweep_figure_keeps_its_titles_whole():
    """The example of docs/sweeps.md: two scenario columns, a facet over a
    run-config axis whose values are long."""
    text = (DOCS / "sweeps.md").read_text()
    examples = re.findall(r"^```toml\n(.*?)^```", text, re.M | re.S)
    (example,) = [e for e in examples if "facet =" in e]  # the grid's, not [vary]'s
    sweep = sweep_from_dict(tomllib.loads(example), "example")
    assert cut_off(sweep_figures.draw(sweep, _records(sweep))) == []


def test_a_bars_sweep_figure_cuts_nothing_off():
    raw = {
        "description": "every method under each IV policy",
        "episodes": 1,
        "seed": 0,
        "grid": {
            "scenario": ["merging", "roundabout"],
            "method": "all",
            "iv_policy": ["uniform", "mixed", "reactive"],
        },
        "figure": {"kind": "bars", "x": "method", "y": "iv_policy"},
    }
    sweep = sweep_from_dict(raw, "iv-policies")
    assert cut_off(sweep_figures.draw(sweep, _records(sweep))) == []


def test_the_check_sees_a_cut_title_and_a_cut_marker():
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.set_title("a title far too long for a figure of three inches " * 2)
    ax.plot([0.0], [0.0], "^", ms=12, label="edge")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    found = cut_off(fig)
    assert any("wider than the figure" in f for f in found)
    assert any("marker 'edge'" in f for f in found)
