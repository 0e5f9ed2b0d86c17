"""Figures of a sweep: collision and success rates per cell, one panel per
(metric, scenario); a heatmap over two axes, grouped bars over one axis and
a second (hue) axis, or (kind "noise") lines against the noise level p of
each cell's method, one panel per channel; a one-at-a-time sweep's tornado
is `repro.sweeps.tornado`. Also their run-level Rerun recording."""

from __future__ import annotations

import math
import uuid
from pathlib import Path

import matplotlib

from qgame.noise import CHANNELS
from repro.methods.names import noise_level
from repro.rundir import files

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

METRIC_TITLES = {"collision_rate": "collision rate", "success_rate": "success rate"}
AXIS_TITLES = {
    "gamma": "γ",
    "theta_ev": "θ_EV",
    "theta_iv": "θ_IV",
    "ev_gate": "EV gate",
    "iv_gate": "IV gate",
    "iv_policy": "IV policy",
    "protocol": "protocol",
}
ANNOTATE_MAX_CELLS = 100  # heatmap panels up to this size get their values written


def plot(sweep, records: list[dict], path: Path) -> Path:
    """Draw `records` (from `repro.sweeps.cell_records`) as the sweep's figure
    at `path`."""
    fig = draw(sweep, records)
    files.save_figure(path, fig, dpi=110)
    plt.close(fig)
    return path


def draw(sweep, records: list[dict]):
    """The sweep's figure of `records`: one panel per (metric, facet value) row
    and scenario column, each title on two lines when faceted so that it fits
    its panel."""
    figure = dict(sweep.figure)
    if figure["kind"] == "noise":
        return draw_noise(sweep, records)
    if figure["kind"] == "tornado":
        from repro.sweeps.tornado import draw_tornado

        return draw_tornado(sweep, records)
    x, y, facet = figure["x"], figure["y"], figure.get("facet")
    scenarios = _unique(r["scenario"] for r in records)
    xs = _unique(r["labels"][x] for r in records)
    ys = _unique(r["labels"][y] for r in records)
    facets = _unique(r["labels"][facet] for r in records) if facet else [None]
    panels = [(metric, value) for value in facets for metric in METRIC_TITLES]
    wide = figure["kind"] == "bars" and len(xs) * len(ys) > 12
    fig, axes = plt.subplots(
        len(panels),
        len(scenarios),
        figsize=(5.2 * len(scenarios) * (1.5 if wide else 1), 4.0 * len(panels)),
        squeeze=False,
        constrained_layout=True,
    )
    for row, (metric, value) in enumerate(panels):
        for col, scenario in enumerate(scenarios):
            values = {
                (r["labels"][y], r["labels"][x]): r[metric]
                for r in records
                if r["scenario"] == scenario
                and (facet is None or r["labels"][facet] == value)
            }
            ax = axes[row][col]
            title = f"{scenario}: {METRIC_TITLES[metric]}"
            if facet:
                title += f"\n{AXIS_TITLES.get(facet, facet)} = {value}"
            if figure["kind"] == "heatmap":
                image = _heatmap(ax, values, xs, ys)
                fig.colorbar(image, ax=ax, shrink=0.8)
            else:
                _bars(ax, values, xs, ys, y)
            ax.set_title(title)
            ax.set_xlabel(AXIS_TITLES.get(x, x))
            if figure["kind"] == "heatmap":
                ax.set_ylabel(AXIS_TITLES.get(y, y))
    fig.suptitle(f"{sweep.name}: {sweep.description} ({sweep.episodes} ep/cell)")
    return fig


def draw_noise(sweep, records: list[dict]):
    """CR and SR against p: a panel per (facet value, scenario, metric) and
    channel (`noise_panels`); a line with 95 % Wilson intervals per method
    named with noise, a level line with its band per reference."""
    facet = dict(sweep.figure).get("facet")
    found, noisy = noise_panels(records, facet)
    channels = list(next(iter(found.values())))
    rows = [(key, metric) for key in found for metric in METRIC_TITLES]
    fig, axes = plt.subplots(
        len(rows),
        len(channels),
        figsize=(4.2 * len(channels), 2.9 * len(rows)),
        squeeze=False,
        sharex=True,
        constrained_layout=True,
    )
    methods = _unique(
        m for panels in found.values() for ls in panels.values() for m in ls
    )
    colours = dict(zip(methods, plt.cm.tab10.colors, strict=False))
    for i, ((value, scenario), metric) in enumerate(rows):
        for j, channel in enumerate(channels):
            ax = axes[i][j]
            for method, line in found[(value, scenario)][channel].items():
                _noise_line(ax, line, metric, colours[method], method, method in noisy)
            title = f"{scenario}: {METRIC_TITLES[metric]}, {channel}"
            ax.set_title(title + (f"\n{facet} {value}" if facet else ""), fontsize=9)
            ax.set_xlim(-0.03, 1.03)
            ax.set_ylim(-0.02, 1.02)
            if i == len(rows) - 1:
                ax.set_xlabel("noise p")
    axes[0][0].legend(fontsize=7)
    fig.suptitle(f"{sweep.name}: {sweep.description} ({sweep.episodes} ep/cell)")
    return fig


def noise_panels(records: list[dict], facet: str | None) -> tuple[dict, set[str]]:
    """The noise figure's data: {(facet value, scenario): {channel: {method:
    [(p, record), ...] by p}}}, facet-major, with each method without its noise
    (`noise_level`), its noiseless cell at p = 0 of every channel; and the
    methods named with noise somewhere (the others are references)."""
    levels = [(r, *noise_level(r["method"])) for r in records]
    noisy = {method for _, method, channel, _ in levels if channel}
    channels = sorted(
        {channel for _, _, channel, _ in levels if channel},
        key=lambda ch: (list(CHANNELS).index(ch.partition("@")[0]), ch),
    )
    found: dict = {}
    for r, method, channel, p in levels:
        key = (r["labels"][facet] if facet else None, r["scenario"])
        panels = found.setdefault(key, {ch: {} for ch in channels})
        for ch in channels if not channel else [channel]:
            panels[ch].setdefault(method, []).append((p, r))
    for panels in found.values():
        for lines in panels.values():
            for line in lines.values():
                line.sort(key=lambda point: point[0])
    values = _unique(value for value, _ in found)
    scenarios = _unique(scenario for _, scenario in found)
    order = sorted(found, key=lambda k: (values.index(k[0]), scenarios.index(k[1])))
    return {key: found[key] for key in order}, noisy


def _noise_line(ax, line, metric: str, colour, label: str, noisy: bool) -> None:
    """One method's rates against p with their intervals, or a reference level."""
    rates = [r[metric] for _, r in line]
    low = [r[metric] - r[f"{metric}_ci"][0] for _, r in line]
    high = [r[f"{metric}_ci"][1] - r[metric] for _, r in line]
    if noisy:
        ax.errorbar(
            [p for p, _ in line], rates, yerr=[low, high], color=colour,
            marker="o", ms=3, capsize=2, lw=1.2, label=label,
        )  # fmt: skip
        return
    (lo, hi), rate = line[0][1][f"{metric}_ci"], rates[0]
    ax.axhline(rate, color=colour, ls="--", lw=1, label=f"{label} (no noise)")
    ax.axhspan(lo, hi, color=colour, alpha=0.12, lw=0)


def _heatmap(ax, values: dict, xs: list[str], ys: list[str]):
    grid = [[values.get((yv, xv), math.nan) for xv in xs] for yv in ys]
    image = ax.imshow(grid, origin="lower", vmin=0.0, vmax=1.0, cmap="viridis")
    ax.set_xticks(range(len(xs)), xs, rotation=45 if len(xs) > 5 else 0)
    ax.set_yticks(range(len(ys)), ys)
    if len(xs) * len(ys) <= ANNOTATE_MAX_CELLS:
        for i, row in enumerate(grid):
            for j, value in enumerate(row):
                colour = "black" if value > 0.6 else "white"
                text = f"{value:.0%}"
                ax.text(j, i, text, ha="center", va="center", color=colour, size=7)
    return image


def _bars(ax, values: dict, xs: list[str], hues: list[str], hue_axis: str) -> None:
    width = 0.8 / len(hues)
    for k, hue in enumerate(hues):
        heights = [values.get((hue, xv), math.nan) for xv in xs]
        positions = [i + (k - (len(hues) - 1) / 2) * width for i in range(len(xs))]
        ax.bar(
            positions,
            heights,
            width,
            label=f"{AXIS_TITLES.get(hue_axis, hue_axis)} {hue}",
        )
    ax.set_xticks(range(len(xs)), xs, rotation=45, ha="right")
    ax.set_ylim(0.0, 1.0)
    ax.legend(fontsize=7)


def record_figures(path: Path, pngs: list[Path], *, run: str) -> Path:
    """Write the figure PNGs as images into a run-level `.rrd` at `path`."""
    import rerun as rr

    from repro.recording import APPLICATION_ID, NAMESPACE

    rid = str(uuid.uuid5(NAMESPACE, f"figures/{run}"))
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=rid, send_properties=False)
    rec.set_log_time_enabled(False)

    def write(tmp: Path) -> None:
        with rec:
            rec.save(tmp)
            rec.send_recording_name(f"{run} figures")
            for png in pngs:
                rec.log(f"figures/{png.stem}", rr.EncodedImage(path=png), static=True)

    return files.write_atomic(path, write)


def _unique(values) -> list:
    return list(dict.fromkeys(values))
