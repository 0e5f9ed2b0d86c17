"""One episode's recording: road, vehicles, series, decisions and events."""

from __future__ import annotations

import json
import uuid
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from ..config import RunConfig
from ..episode import EpisodeResult, Trace
from ..methods import get_method
from ..scenarios import SCENARIO_CLASSES, Scenario, get_scenario
from .road import box_outlines, log_road
from .streams import (
    NAMESPACE,
    STEP_TIMELINE,
    TIMELINE,
    open_stream,
    plain,
    write_recording,
)

EV_COLOUR = (235, 110, 40)
IV_COLOUR = (60, 140, 235)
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
LEVELS = {
    "INFO": rr.TextLogLevel.INFO,
    "WARN": rr.TextLogLevel.WARN,
    "ERROR": rr.TextLogLevel.ERROR,
}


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
    rec = open_stream(recording_id(result))

    dt = 1.0 / config.protocol.simulation_frequency_hz
    times = trace.arrays()["time_s"]
    index = [
        rr.TimeColumn(TIMELINE, duration=times),
        rr.TimeColumn(STEP_TIMELINE, sequence=np.rint(times / dt).astype(np.int64)),
    ]

    def write() -> None:
        _log_properties(rec, result, config, scenario_name, method_params)
        log_road(rec, scenario_name)
        _log_motion(rec, result, trace, index, dt)
        _log_decisions(rec, trace, dt)
        _log_events(rec, result, trace, scenario)

    return write_recording(Path(path), rec, write, episode_blueprint(scenario_name))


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


def _log_properties(rec, result, config, scenario_name, method_params) -> None:
    """One property: a one-line summary, the row and the parameters as JSON."""
    params = {
        "method": {k: plain(v) for k, v in method_params.items()},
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


def _log_motion(rec, result: EpisodeResult, trace: Trace, index: list, dt) -> None:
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
    for t, x, y, heading in trace.perceived:  # the IV as the EV perceived it
        rec.set_time(TIMELINE, duration=t)
        rec.set_time(STEP_TIMELINE, sequence=int(np.rint(t / dt)))
        rec.log(
            "road/iv_perceived",
            rr.LineStrips2D(
                box_outlines(np.array([[x, y, heading]])),
                colors=[(*IV_COLOUR, 110)],
                labels=["IV perceived"],
                radii=0.12,
                draw_order=9.0,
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
        path = episode_rrd_path(self.root, self.run, row)
        params = get_method(row.method).params()
        record_episode(path, row, trace, self.config, row.scenario, params)
