"""Rerun recordings of episodes and runs, written to `.rrd` files for audit.

One episode gives one `.rrd` (`record_episode`): the road drawn from the
scenario's highway-env network, the config, method parameters and seed as
recording properties, and on the `sim_time` and `step` timelines the two
vehicles as oriented boxes, their speeds and accelerations, the EV-IV
distance, the decision distribution at each decision and the episode's events.
A run gives one more `.rrd` (`record_run`) with its summary metrics per method.
Each file is written through rerun-sdk's file sink by its own
`RecordingStream` into a temporary name and then renamed, so a failed write
never leaves a partial file or replaces an existing one. Layout and entity
paths: `docs/recording.md`.
"""

from __future__ import annotations

import functools
import json
import math
import uuid
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from highway_env.road.lane import LineType, StraightLane
from highway_env.vehicle.kinematics import Vehicle

from . import files
from .config import RunConfig
from .episode import EpisodeResult, Trace
from .scenarios import SCENARIO_CLASSES, Scenario, get_scenario

APPLICATION_ID = "qgame-driving"
NAMESPACE = uuid.UUID("5b0c6d0e-3f57-4d0a-9d55-0f4f1c2a7e11")  # of recording ids
TIMELINE = "sim_time"
STEP_TIMELINE = "step"
EV_COLOUR = (235, 110, 40)
IV_COLOUR = (60, 140, 235)
LINE_COLOUR = (200, 200, 200)
OBSTACLE_COLOUR = (220, 40, 40)
SAMPLE_M = 2.0  # spacing of the points drawn along curved lanes
STRIPE_M = 3.0  # dash length of striped lane lines
GAP_M = 4.33  # gap between dashes (highway-env's rendering)
SERIES_NAMES = (
    "EV speed (m/s)",
    "IV speed (m/s)",
    "EV acceleration (m/s²)",
    "IV acceleration (m/s²)",
    "EV-IV distance (m)",
)
SERIES_COLOURS = (
    EV_COLOUR,
    IV_COLOUR,
    (250, 180, 120),
    (150, 200, 250),
    (230, 230, 230),
)
MARGINAL_ABSCISSA = (5.0, 6.0)  # the EV's marginal is drawn right of s00..s11
TRAJECTORY_EVERY = 3  # the static trajectories keep every third step
LEVELS = {"INFO": rr.TextLogLevel.INFO, "WARN": rr.TextLogLevel.WARN}
LEVELS["ERROR"] = rr.TextLogLevel.ERROR


class RecordingError(OSError):
    """An `.rrd` that could not be written; the message names the path."""


def recording_id(result: EpisodeResult) -> str:
    """The episode's recording id: a UUID5 of (scenario, method, IV policy, ...)."""
    key = "/".join(
        str(v)
        for v in (
            result.scenario,
            result.method,
            result.iv_policy,
            result.episode,
            result.seed,
        )
    )
    return str(uuid.uuid5(NAMESPACE, key))


def episode_rrd_path(root: str | Path, run: str, result: EpisodeResult) -> Path:
    """`root/<run>/<scenario>/<method>/ep<episode:05d>_<iv_policy>_seed<seed>.rrd`."""
    name = f"ep{result.episode:05d}_{result.iv_policy}_seed{result.seed}.rrd"
    return Path(root) / run / result.scenario / result.method / name


def record_episode(
    path: str | Path,
    result: EpisodeResult,
    trace: Trace,
    config: RunConfig,
    scenario_name: str,
    method_params: Mapping[str, object],
) -> Path:
    """Write one episode's recording to `path` and return the path.

    `trace` is the one `run_episode` filled for `result`. Raises
    `RecordingError` if `path` cannot be written.
    """
    scenario = get_scenario(scenario_name, config)
    rec = _stream(recording_id(result))

    dt = 1.0 / config.protocol.simulation_frequency_hz
    times = trace.arrays()["time_s"]
    index = [
        rr.TimeColumn(TIMELINE, duration=times),
        rr.TimeColumn(STEP_TIMELINE, sequence=np.rint(times / dt).astype(np.int64)),
    ]

    def write() -> None:
        _log_properties(rec, result, config, scenario_name, method_params)
        _log_road(rec, scenario_name)
        _log_motion(rec, result, trace, index)
        _log_decisions(rec, trace, dt)
        _log_events(rec, result, trace, scenario)

    return _write(Path(path), rec, write, episode_blueprint(scenario_name))


def record_run(
    path: str | Path,
    summary_records: Iterable[Mapping[str, object]],
    *,
    run: str,
    config: RunConfig | None = None,
) -> Path:
    """Write the run-level recording of `summary_records` to `path`.

    Each record is one summary row with string keys `scenario` and `method`
    (and optionally `iv_policy`) and numeric metrics (rates, headway, counts).
    Every metric becomes a bar chart over the methods at `summary/<scenario>/
    <iv_policy>/<metric>` and each row a property; `config` is stored beside.
    """
    records = [dict(r) for r in summary_records]
    for r in records:
        if "scenario" not in r or "method" not in r:
            raise ValueError(f"record_run: a summary record lacks scenario/method: {r}")
    rec = _stream(str(uuid.uuid5(NAMESPACE, f"run/{run}")))

    def write() -> None:
        rec.send_property("run", rr.AnyValues(name=run, n_rows=len(records)))
        if config is not None:
            rec.send_property("config", rr.AnyValues(**_flatten(config.to_dict())))
        groups: dict[tuple[str, str], list[dict]] = {}
        for r in records:
            groups.setdefault((r["scenario"], r.get("iv_policy", "all")), []).append(r)
        lines = [f"# Run {run}", ""]
        for (scenario, iv_policy), rows in sorted(groups.items()):
            methods = [str(r["method"]) for r in rows]
            metrics = [
                k for k, v in rows[0].items() if _is_number(v) and k != "episode"
            ]
            lines += [
                f"## {scenario}, IV {iv_policy}",
                "",
                "| metric | " + " | ".join(methods) + " |",
                "|---" * (len(methods) + 1) + "|",
            ]
            for metric in metrics:
                values = [float(r.get(metric, math.nan)) for r in rows]
                rec.log(
                    f"summary/{scenario}/{iv_policy}/{metric}",
                    rr.BarChart(values),
                    static=True,
                    strict=True,
                )
                cells = " | ".join(f"{v:.4g}" for v in values)
                lines.append(f"| {metric} | {cells} |")
            lines += ["", "bar order: " + ", ".join(methods), ""]
            for r in rows:
                rec.send_property(
                    f"summary/{scenario}/{iv_policy}/{r['method']}",
                    rr.AnyValues(**{k: v for k, v in r.items() if v is not None}),
                )
        rec.log(
            "summary/table",
            rr.TextDocument("\n".join(lines), media_type=rr.MediaType.MARKDOWN),
            static=True,
            strict=True,
        )

    bp = rrb.Blueprint(
        rrb.Horizontal(
            rrb.TextDocumentView(origin="summary/table", name="summary"),
            rrb.Grid(
                *(
                    rrb.BarChartView(origin=f"summary/{s}/{i}", name=f"{s} / {i}")
                    for s, i in sorted(
                        {(r["scenario"], r.get("iv_policy", "all")) for r in records}
                    )
                )
            ),
        ),
        collapse_panels=True,
    )
    return _write(Path(path), rec, write, bp)


def episode_blueprint(scenario_name: str) -> rrb.Blueprint:
    """The default layout: the road on top; decision bars, time series, text log."""
    x_range, y_range = SCENARIO_CLASSES[scenario_name].view_bounds_m
    return rrb.Blueprint(
        rrb.Vertical(
            rrb.Spatial2DView(
                origin="road",
                visual_bounds=rrb.VisualBounds2D(x_range=x_range, y_range=y_range),
            ),
            rrb.Horizontal(
                rrb.BarChartView(origin="decision"),
                rrb.TimeSeriesView(origin="series"),
                rrb.TextLogView(origin="events"),
            ),
        ),
    )


def _stream(rid: str) -> rr.RecordingStream:
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=rid, send_properties=False)
    rec.set_log_time_enabled(False)
    return rec


def _write(path: Path, rec: rr.RecordingStream, write, blueprint) -> Path:
    """Stream `write()`'s data into `path` atomically (`repro.files`)."""

    def stream(tmp: Path) -> None:
        with rec:
            rec.save(tmp, default_blueprint=blueprint)
            write()

    try:
        return files.write_atomic(path, stream)
    except (OSError, RuntimeError) as error:  # the file sink raises RuntimeError
        reason = getattr(error, "strerror", None) or str(error).splitlines()[0]
        raise RecordingError(
            f"cannot write recording {str(path)!r}: {reason}"
        ) from None


def _log_properties(rec, result, config, scenario_name, method_params) -> None:
    """One property: a one-line summary, the row and the parameters as JSON."""
    params = {
        "method": {k: _plain(v) for k, v in method_params.items()},
        "protocol": asdict(config.protocol),
        scenario_name: asdict(config.scenario(scenario_name)),
    }
    rec.send_property(
        "episode",
        rr.AnyValues(
            summary=f"{result.scenario} {result.method} IV {result.iv_policy} "
            f"episode {result.episode} seed {result.seed}: {result.outcome}",
            row=json.dumps(asdict(result)),
            params=json.dumps(params),
        ),
    )


def road_lines(scenario: Scenario) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The road's continuous lines and stripe dashes as (n, 2) polylines."""
    solid, dashes = [], []
    for tos in scenario.network.graph.values():
        for lanes in tos.values():
            for lane in lanes:
                for side, kind in zip((-0.5, 0.5), lane.line_types, strict=True):
                    if kind in (LineType.CONTINUOUS, LineType.CONTINUOUS_LINE):
                        solid.append(_polyline(lane, side, 0.0, lane.length))
                    elif kind == LineType.STRIPED:
                        starts = np.arange(0.0, lane.length, STRIPE_M + GAP_M)
                        dashes += [
                            _polyline(lane, side, s, min(s + STRIPE_M, lane.length))
                            for s in starts
                        ]
    return solid, dashes


def _polyline(lane, side: float, s0: float, s1: float) -> np.ndarray:
    n = 2 if isinstance(lane, StraightLane) else max(2, math.ceil((s1 - s0) / SAMPLE_M))
    return np.array(
        [lane.position(s, side * lane.width_at(s)) for s in np.linspace(s0, s1, n)]
    )


def box_outlines(states: np.ndarray) -> np.ndarray:
    """Closed outlines (n, 5, 2) of vehicle boxes at rows [x, y, heading, ...]."""
    half = 0.5 * np.array([Vehicle.LENGTH, Vehicle.WIDTH])
    local = np.array([[1, 1], [1, -1], [-1, -1], [-1, 1], [1, 1]]) * half
    c, s = np.cos(states[:, 2:3]), np.sin(states[:, 2:3])
    x = states[:, None, 0] + c * local[:, 0] - s * local[:, 1]
    y = states[:, None, 1] + s * local[:, 0] + c * local[:, 1]
    return np.stack([x, y], axis=-1)


@functools.cache
def _road_archetype(scenario_name: str) -> rr.LineStrips2D:
    """The road's lines and obstacle outline, converted once per scenario."""
    scenario = get_scenario(scenario_name, RunConfig())
    solid, dashes = road_lines(scenario)
    strips = solid + dashes
    colours = [LINE_COLOUR] * len(strips)
    radii = [0.15] * len(solid) + [0.1] * len(dashes)
    for x, y in scenario.obstacle_positions():
        strips.append(box_outlines(np.array([[x, y, 0.0]]))[0])
        colours.append(OBSTACLE_COLOUR)
        radii.append(0.3)
    return rr.LineStrips2D(strips, colors=colours, radii=radii, draw_order=1.0)


def _log_road(rec, scenario_name: str) -> None:
    rec.log(
        "road/lines",
        _road_archetype(scenario_name),
        static=True,
        strict=True,
    )


def _log_motion(rec, result: EpisodeResult, trace: Trace, index: list) -> None:
    arrays = trace.arrays()
    ev, iv = arrays["ev"], arrays["iv"]
    rec.log(
        "road/trajectories",
        rr.LineStrips2D(
            [ev[::TRAJECTORY_EVERY, :2], iv[::TRAJECTORY_EVERY, :2]],
            colors=[(*EV_COLOUR, 120), (*IV_COLOUR, 120)],
            radii=0.08,
            draw_order=2.0,
        ),
        static=True,
        strict=True,
    )
    rec.log(
        "road/vehicles",
        rr.LineStrips2D.from_fields(
            colors=[EV_COLOUR, IV_COLOUR],
            labels=["EV", "IV"],
            radii=[0.25],
            draw_order=10.0,
        ),
        static=True,
        strict=True,
    )
    outlines = np.stack([box_outlines(ev), box_outlines(iv)], axis=1)
    rec.send_columns(
        "road/vehicles",
        indexes=index,
        columns=rr.LineStrips2D.columns(strips=outlines.reshape(-1, 5, 2)).partition(
            np.full(len(ev), 2)
        ),
        strict=True,
    )
    distance = np.hypot(*(ev[:, :2] - iv[:, :2]).T)
    series = np.stack([ev[:, 3], iv[:, 3], ev[:, 4], iv[:, 4], distance], axis=1)
    rec.log(
        "series/kinematics",
        rr.SeriesLines(colors=SERIES_COLOURS, names=SERIES_NAMES),
        static=True,
        strict=True,
    )
    rec.send_columns(
        "series/kinematics",
        indexes=index,
        columns=rr.Scalars.columns(scalars=series.reshape(-1)).partition(
            np.full(len(series), len(SERIES_NAMES))
        ),
        strict=True,
    )


def _log_decisions(rec, trace: Trace, dt: float) -> None:
    if not trace.decisions:
        return
    times = np.array([t for t, _ in trace.decisions])
    index = [
        rr.TimeColumn(TIMELINE, duration=times),
        rr.TimeColumn(STEP_TIMELINE, sequence=np.rint(times / dt).astype(np.int64)),
    ]
    decisions = [d for _, d in trace.decisions]
    rec.send_columns(
        "decision/ev_action",
        indexes=index,
        columns=rr.Scalars.columns(scalars=[float(d.ev_action) for d in decisions]),
        strict=True,
    )
    # Tensors do not batch in rerun-sdk: one BarChart per decision (not per step).
    for t, decision in trace.decisions:
        if decision.joint is None:
            continue
        joint = np.asarray(decision.joint, dtype=float)
        rec.set_time(TIMELINE, duration=t)
        rec.set_time(STEP_TIMELINE, sequence=round(t / dt))
        rec.log("decision/joint", rr.BarChart(joint.reshape(4)), strict=True)
        rec.log(
            "decision/ev_marginal",
            rr.BarChart(joint.sum(axis=1), abscissa=MARGINAL_ABSCISSA),
            strict=True,
        )
    rec.reset_time()


def _log_events(rec, result: EpisodeResult, trace: Trace, scenario: Scenario) -> None:
    game = scenario.game
    events = [(0.0, "INFO", _iv_text(result, game))]
    gates = {t: d.detail.get("iv_gate", "") for t, d in trace.decisions}
    for t, level, text in trace.events:
        if text.startswith("decision: EV action "):
            action = int(text.rsplit(" ", 1)[1])
            text = f"{text} ({game.ev_actions[action]})"
            gate = gates.get(t)
            text += f", IV gate {gate}" if gate else ""
        elif text.startswith("outcome: "):
            if result.collided_with:
                text += f" with {result.collided_with}"
            text += f"; headway {result.headway_m:.1f} m, t = {result.sim_time_s:.2f} s"
        events.append((t, level, text))
    events.sort(key=lambda e: e[0])
    rec.send_columns(
        "events",
        indexes=[rr.TimeColumn(TIMELINE, duration=[e[0] for e in events])],
        columns=rr.TextLog.columns(
            text=[e[2] for e in events], level=[LEVELS[e[1]] for e in events]
        ),
        strict=True,
    )


def _iv_text(result: EpisodeResult, game) -> str:
    if result.iv_action < 0:
        return f"IV policy {result.iv_policy}: reactive"
    return (
        f"IV policy {result.iv_policy}: action {result.iv_action} "
        f"({game.iv_actions[result.iv_action]})"
    )


def _flatten(tree: Mapping, prefix: str = "") -> dict[str, object]:
    out: dict[str, object] = {}
    for key, value in tree.items():
        if isinstance(value, Mapping):
            out.update(_flatten(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = _plain(value)
    return out


def _plain(value: object) -> object:
    if value is None:
        return "none"
    if isinstance(value, tuple | list):
        return [float(v) for v in value] if all(map(_is_number, value)) else str(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


def _is_number(value: object) -> bool:
    return isinstance(value, int | float | np.number) and not isinstance(value, bool)


RRD_MODES = ("all", "failures", "none")


@dataclass(frozen=True)
class EpisodeRecorder:
    """Picklable recorder factory for the runner: one `.rrd` per episode.

    `mode` is "all" or "failures" (every episode that did not succeed);
    forced-action (calibration) episodes are not recorded.
    """

    root: str
    run: str
    config: RunConfig
    mode: str = "all"

    def __post_init__(self) -> None:
        if self.mode not in RRD_MODES[:2]:
            raise ValueError(
                f"--rrd: {self.mode!r} not allowed here; allowed: all, failures"
            )

    def __call__(self):
        return self.record

    def record(self, row: EpisodeResult, trace: Trace) -> None:
        if row.iv_policy == "forced" or row.error:
            return
        if self.mode == "failures" and row.outcome == "success":
            return
        from .methods import get_method

        path = episode_rrd_path(self.root, self.run, row)
        params = get_method(row.method).params()
        record_episode(path, row, trace, self.config, row.scenario, params)
