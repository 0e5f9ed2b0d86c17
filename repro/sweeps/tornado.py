"""The tornado figure of a one-at-a-time sweep (`vary`): how far each knob, moved
alone from the centre, moves each method's metrics, and the methods' ranking;
with its `[figure]` keys (`tornado_figure`) and the labels of its cells.

One tornado panel per (method, scenario, metric): a horizontal bar per knob
value from 0 to its effect (the metric at that value minus the metric at the
centre), knobs ordered by their largest effect, the largest on top, over the
centre's 95 % interval shifted to 0 (grey) so that an effect within sampling
error reads as one. Below, per scenario, the methods' rank at the centre and
at every knob value by the figure's `rank` metric (1 = best; ties share the
lower rank, `scipy.stats.rankdata(method="min")`).
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np

from repro.metrics import CellResult
from repro.sweeps.errors import SweepError

CENTRE = "centre"  # the knob label of a one-at-a-time sweep's centre cells
KNOB, KNOB_VALUE = "knob", "knob_value"  # its table's columns for the varied knob
METRICS = ("collision_rate", "success_rate")  # the figure's default metrics
HIGHER_IS_BETTER = ("success_rate",)
"""Metrics a method ranks first on by having the largest value (others: smallest)."""
VALUE_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red")
"""A knob's values in the order the sweep lists them."""


def tornado_figure(raw: dict, axes: tuple) -> tuple:
    """The `[figure]` of a tornado, validated: the metrics it draws (numeric
    `CellResult` fields) and the one it ranks by; only scenario and method vary."""
    numeric = [f.name for f in fields(CellResult) if f.type in ("float", float)]
    metrics = raw.get("metrics", list(METRICS))
    if not isinstance(metrics, list) or not metrics:
        raise SweepError("figure.metrics: expected a non-empty list of metrics")
    rank = raw.get("rank", metrics[0])
    for key, value in [*(("metrics", m) for m in metrics), ("rank", rank)]:
        if value not in numeric:
            raise SweepError(
                f"figure.{key}: unknown metric {value!r}; allowed: {', '.join(numeric)}"
            )
    for key in ("x", "y", "facet"):
        if key in raw:
            raise SweepError(f"figure.{key}: not used by kind 'tornado'")
    for axis, values in axes:
        if len(values) > 1 and axis not in ("scenario", "method"):
            raise SweepError(
                f"figure: axis {axis!r} has {len(values)} values but is not on the "
                "figure (a tornado shows scenario, method and the vary knobs)"
            )
    return (("kind", "tornado"), ("metrics", tuple(metrics)), ("rank", rank))


def knob_effects(records: list[dict], metric: str) -> dict:
    """{(scenario, method): {knob: [(value, effect), ...]}}, each effect the
    metric at the knob's value minus the metric at the centre, and the knobs
    ordered by their largest absolute effect, largest first (NaN counts as 0)."""
    centres = {
        (r["scenario"], r["method"]): r[metric]
        for r in records
        if r["labels"][KNOB] == CENTRE
    }
    found: dict = {}
    for r in records:
        knob = r["labels"][KNOB]
        if knob == CENTRE:
            continue
        effect = r[metric] - centres[(r["scenario"], r["method"])]
        cell = found.setdefault((r["scenario"], r["method"]), {})
        cell.setdefault(knob, []).append((r["labels"][KNOB_VALUE], effect))
    return {
        key: dict(sorted(knobs.items(), key=lambda item: -_size(item[1])))
        for key, knobs in found.items()
    }


def _size(values: list[tuple[str, float]]) -> float:
    return max((abs(e) for _, e in values if not math.isnan(e)), default=0.0)


def rankings(records: list[dict], metric: str) -> dict:
    """{scenario: (rows, methods, ranks)}: each row (the centre, then every
    knob value as `knob = value`) ranks the methods by `metric`, 1 = best (a
    row where some method's metric is NaN, no time to goal say, is NaN)."""
    from scipy.stats import rankdata

    sign = -1.0 if metric in HIGHER_IS_BETTER else 1.0
    found: dict = {}
    for r in records:
        knob = r["labels"][KNOB]
        row = CENTRE if knob == CENTRE else f"{knob} = {r['labels'][KNOB_VALUE]}"
        rows = found.setdefault(r["scenario"], {})
        rows.setdefault(row, {})[r["method"]] = r[metric]
    out = {}
    for scenario, rows in found.items():
        methods = list(next(iter(rows.values())))
        ranks = np.array(
            [
                rankdata([sign * rows[row][m] for m in methods], method="min")
                for row in rows
            ]
        )
        out[scenario] = (list(rows), methods, ranks)
    return out


def draw_tornado(sweep, records: list[dict]):
    """The figure: a row of tornado panels per method, a ranking row below."""
    import matplotlib.pyplot as plt

    figure = dict(sweep.figure)
    metrics, rank = list(figure["metrics"]), figure["rank"]
    scenarios = list(dict.fromkeys(r["scenario"] for r in records))
    methods = list(dict.fromkeys(r["method"] for r in records))
    knobs = len(sweep.vary)
    columns = [(s, m) for s in scenarios for m in metrics]
    ranked = rankings(records, rank)
    rows_of_rank = len(next(iter(ranked.values()))[0])
    panel_h, rank_h = 0.3 * knobs + 1.0, 0.17 * rows_of_rank + 1.0
    fig = plt.figure(
        figsize=(4.8 * len(columns), panel_h * len(methods) + rank_h + 0.6),
        constrained_layout=True,
    )
    grid = fig.add_gridspec(
        len(methods) + 1,
        len(columns),
        height_ratios=[panel_h] * len(methods) + [rank_h],
    )
    effects = {metric: knob_effects(records, metric) for metric in metrics}
    centres = {
        (r["scenario"], r["method"]): r for r in records if r["labels"][KNOB] == CENTRE
    }
    for i, method in enumerate(methods):
        for j, (scenario, metric) in enumerate(columns):
            ax = fig.add_subplot(grid[i, j])
            centre = centres[(scenario, method)]
            _tornado_panel(ax, effects[metric][(scenario, method)], centre, metric)
            ax.set_title(
                f"{method}, {scenario}: {_title(metric)}\n"
                f"centre {_value(centre[metric])}",
                fontsize=8,
            )
    for k, scenario in enumerate(scenarios):
        span = grid[len(methods), k * len(metrics) : (k + 1) * len(metrics)]
        _rank_panel(fig.add_subplot(span), *ranked[scenario])
        fig.axes[-1].set_title(
            f"{scenario}: rank by {_title(rank)} (1 = best)",
            fontsize=9,
        )
    fig.suptitle(f"{sweep.name}: {sweep.description} ({sweep.episodes} ep/cell)")
    return fig


def _tornado_panel(ax, knobs: dict, centre: dict, metric: str) -> None:
    names = list(knobs)[::-1]  # largest effect at the top
    interval = centre.get(f"{metric}_ci")
    if interval is not None and not math.isnan(centre[metric]):
        low, high = (float(v) - centre[metric] for v in interval)
        ax.axvspan(low, high, color="0.85", lw=0)
    ax.axvline(0.0, color="k", lw=0.8)
    height = 0.8 / max(len(v) for v in knobs.values())
    for y, name in enumerate(names):
        values = knobs[name]
        for k, (value, effect) in enumerate(values):
            offset = (k - (len(values) - 1) / 2) * height
            ax.barh(y + offset, effect, height, color=VALUE_COLOURS[k % 4])
            if not math.isnan(effect):
                ax.text(effect, y + offset, f" {value} ", va="center", fontsize=6,
                        ha="left" if effect >= 0 else "right")  # fmt: skip
    ax.set_yticks(range(len(names)), [n.partition(".")[2] for n in names], fontsize=7)
    ax.tick_params(axis="x", labelsize=7)
    ax.margins(x=0.25)


def _rank_panel(ax, rows: list[str], methods: list[str], ranks) -> None:
    ax.imshow(ranks, cmap="RdYlGn_r", aspect="auto", vmin=1, vmax=len(methods))
    for i, row in enumerate(ranks):
        for j, value in enumerate(row):
            text = "-" if math.isnan(value) else f"{int(value)}"
            ax.text(j, i, text, ha="center", va="center", fontsize=7)
    ax.set_xticks(range(len(methods)), methods, fontsize=7)
    labels = [r.partition(".")[2] or r for r in rows]
    ax.set_yticks(range(len(rows)), labels, fontsize=6)


def _title(metric: str) -> str:
    """A metric's name as words: `collision_rate` -> "collision rate"."""
    return metric.replace("_", " ")


def _value(value: float) -> str:
    return "nan" if math.isnan(value) else f"{value:.3g}"
