"""One-at-a-time sweeps (`vary`) and their tornado figure."""

from __future__ import annotations

import pyarrow.parquet as pq
import pytest

from repro import sweeps
from repro.config import load_config
from repro.sweeps.spec import point_config
from repro.sweeps.tornado import (
    CENTRE,
    KNOB,
    KNOB_VALUE,
    draw_tornado,
    knob_effects,
    rankings,
)

VARY = {
    "description": "one at a time",
    "episodes": 1,
    "grid": {
        "scenario": ["merging"],
        "protocol": ["uncertain"],
        "method": ["qg-g4", "idm"],
    },
    "vary": {
        "uncertainty.iv_switch_rate_hz": [0.0, 0.2],
        "estimate.unsure": ["yield"],
        "protocol.background_vehicles": [0],
    },
    "figure": {"kind": "tornado", "metrics": ["collision_rate", "success_rate"]},
}

# metric at the centre, then each knob value's shift from it, per method
SHIFTS = {
    "qg-g4": {
        "uncertainty.iv_switch_rate_hz": (-0.05, 0.10),
        "estimate.unsure": (0.30,),
        "protocol.background_vehicles": (-0.02,),
    },
    "idm": {
        "uncertainty.iv_switch_rate_hz": (0.0, 0.01),
        "estimate.unsure": (0.0,),
        "protocol.background_vehicles": (-0.20,),
    },
}
CENTRES = {"qg-g4": 0.20, "idm": 0.10}


def _records(sweep):
    """A synthetic record per cell: CR = centre + shift, SR = 1 - CR."""
    found, seen = [], {}
    for cell in sweep.cells():
        labels = dict(cell.labels)
        knob = labels[KNOB]
        if knob == CENTRE:
            cr = CENTRES[cell.method]
        else:
            k = seen.setdefault((cell.method, knob), 0)
            seen[(cell.method, knob)] = k + 1
            cr = CENTRES[cell.method] + SHIFTS[cell.method][knob][k]
        found.append(
            {
                "scenario": cell.scenario,
                "method": cell.method,
                "collision_rate": cr,
                "collision_rate_ci": (cr - 0.05, cr + 0.05),
                "success_rate": 1 - cr,
                "success_rate_ci": (0.95 - cr, 1.05 - cr),
                "labels": labels,
            }
        )
    return found


def test_the_cells_are_the_centre_and_one_knob_at_a_time():
    sweep = sweeps.sweep_from_dict(VARY, "vary")
    cells = sweep.cells()
    assert len(cells) == 2 * (1 + 2 + 1 + 1)
    centre = load_config(protocol="uncertain")
    for cell in cells:
        labels, config = dict(cell.labels), point_config(sweep.base, cell.overrides)
        if labels[KNOB] == CENTRE:
            assert config == centre
            continue
        changed = {
            f"{section}.{key}"
            for section, values in config.to_dict().items()
            for key, value in values.items()
            if centre.to_dict()[section][key] != value
        }
        assert changed == {labels[KNOB]}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"vary": {"switch": [0.1]}}, "vary.switch: not a run-config key"),
        ({"vary": {"uncertainty.nope": [0.1]}}, "vary.uncertainty.nope: not a run"),
        ({"vary": {"estimate.window_s": []}}, "vary.estimate.window_s: expected a"),
        ({"vary": {"estimate.window_s": [2.0, 2.0]}}, "a value is listed twice"),
        ({"vary": {"estimate.window_s": [1.0]}}, "estimate.window_s: 1 is the centre"),
        ({"vary": {"estimate.window_s": [-1.0]}}, "vary: estimate.window_s: must be"),
        ({"vary": {"protocol.decision": ["x"]}}, "protocol.decision"),
        ({"figure": {"kind": "bars", "x": "method", "y": "method"}}, "'tornado'"),
        ({"figure": {"kind": "tornado", "metrics": ["speed"]}}, "unknown metric"),
        ({"figure": {"kind": "tornado", "rank": "errors"}}, "figure.rank: unknown"),
        ({"figure": {"kind": "tornado", "x": "method"}}, "figure.x: not used"),
    ],
)
def test_a_one_at_a_time_sweep_is_validated_strictly(change, message):
    raw = {**VARY, **change}
    with pytest.raises(sweeps.SweepError, match=message):
        sweeps.sweep_from_dict(raw, "bad")


def test_a_tornado_needs_a_vary_table_and_shows_every_varied_axis():
    no_vary = {k: v for k, v in VARY.items() if k != "vary"}
    with pytest.raises(sweeps.SweepError, match="'tornado' draws a sweep with a"):
        sweeps.sweep_from_dict(no_vary, "bad")
    grid = {**VARY["grid"], "iv_policy": ["uniform", "mixed"]}
    with pytest.raises(sweeps.SweepError, match="axis 'iv_policy' has 2 values"):
        sweeps.sweep_from_dict({**VARY, "grid": grid}, "bad")


def test_knob_effects_are_shifts_from_the_centre_ordered_by_size():
    sweep = sweeps.sweep_from_dict(VARY, "vary")
    effects = knob_effects(_records(sweep), "collision_rate")
    qg = effects[("merging", "qg-g4")]
    assert list(qg) == [
        "estimate.unsure",
        "uncertainty.iv_switch_rate_hz",
        "protocol.background_vehicles",
    ]
    assert qg["uncertainty.iv_switch_rate_hz"] == [
        ("0", pytest.approx(-0.05)),
        ("0.2", pytest.approx(0.10)),
    ]
    assert list(effects[("merging", "idm")])[0] == "protocol.background_vehicles"


def test_rankings_put_the_best_first_for_each_metric():
    sweep = sweeps.sweep_from_dict(VARY, "vary")
    rows, methods, ranks = rankings(_records(sweep), "collision_rate")["merging"]
    assert methods == ["qg-g4", "idm"] and rows[0] == CENTRE
    assert ranks[0].tolist() == [2, 1]  # idm's CR 0.10 < qg-g4's 0.20
    unsure = rows.index("estimate.unsure = yield")
    assert ranks[unsure].tolist() == [2, 1]
    by_sr = rankings(_records(sweep), "success_rate")["merging"][2]
    assert by_sr.tolist() == ranks.tolist()  # SR = 1 - CR: the same order


def test_the_tornado_draws_a_panel_per_method_and_metric_bars_by_effect():
    sweep = sweeps.sweep_from_dict(VARY, "vary")
    fig = draw_tornado(sweep, _records(sweep))
    panels, rank_panels = fig.axes[:4], fig.axes[4:]
    assert len(panels) == 2 * 2 and len(rank_panels) == 1
    top_down = [t.get_text() for t in panels[0].get_yticklabels()][::-1]
    assert top_down == ["unsure", "iv_switch_rate_hz", "background_vehicles"]
    bars = [round(p.get_width(), 6) for c in panels[0].containers for p in c]
    assert sorted(bars) == sorted([-0.05, 0.10, 0.30, -0.02])
    assert panels[0].get_title().startswith("qg-g4, merging: collision rate")


def test_a_one_at_a_time_sweep_writes_its_knob_columns_and_figure(tmp_path):
    raw = {
        **VARY,
        "grid": {**VARY["grid"], "method": ["idm"]},
        "vary": {"uncertainty.iv_switch_rate_hz": [0.0]},
    }
    sweep = sweeps.sweep_from_dict(raw, "tiny")
    records = sweeps.run_sweep(sweep, tmp_path, workers=1, progress=False)
    assert [r[KNOB] for r in records] == [CENTRE, "uncertainty.iv_switch_rate_hz"]
    table = pq.read_table(tmp_path / "sweep.parquet").to_pylist()
    assert [(r[KNOB], r[KNOB_VALUE]) for r in table] == [
        (CENTRE, ""),
        ("uncertainty.iv_switch_rate_hz", "0"),
    ]
    assert all(r["protocol"] == "uncertain" for r in table)
    assert (tmp_path / "tiny.png").stat().st_size > 0


def test_a_bad_vary_value_exits_2_in_one_line_at_the_command_line(tmp_path, capsys):
    from repro.cli import main

    path = tmp_path / "bad.toml"
    path.write_text(
        'episodes = 1\n[grid]\nscenario = ["merging"]\nmethod = ["idm"]\n'
        '[vary]\n"estimate.threshold_mps2" = [0.5]\n[figure]\nkind = "tornado"\n'
    )
    assert main(["sweep", "--config", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "vary.estimate.threshold_mps2: 0.5 is the centre's value" in err


def test_a_nan_metric_leaves_its_bars_out_and_its_ranks_blank():
    import math

    sweep = sweeps.sweep_from_dict(VARY, "vary")
    records = _records(sweep)
    records[1]["collision_rate"] = math.nan  # qg-g4, switch rate 0
    rows, _, ranks = rankings(records, "collision_rate")["merging"]
    assert all(math.isnan(v) for v in ranks[1]) and ranks[0].tolist() == [2, 1]
    fig = draw_tornado(sweep, records)
    texts = [t.get_text() for t in fig.axes[-1].texts]
    assert texts.count("-") == 2
