"""Sweeps: strict sweep files, one resumable table."""

import math

import pyarrow.parquet as pq
import pytest

from repro import sweeps
from repro.cli import main
from repro.execution.runner import RunError
from repro.methods import get_method

TINY = {
    "description": "tiny",
    "episodes": 2,
    "family": "qg-u1",
    "params": {"theta_iv": "pi/4"},
    "grid": {
        "scenario": ["merging"],
        "gamma": ["0", "pi/2"],
        "protocol.decision": ["once", "receding"],
    },
    "figure": {"kind": "heatmap", "x": "gamma", "y": "protocol.decision"},
}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"episode": 3}, "episode: unknown key"),
        ({"grid": {"gama": ["0"]}}, "grid.gama: unknown axis"),
        ({"params": {"theta": "0"}}, "params.theta: unknown key"),
        ({"grid": {"protocol.speed": [1.0]}}, "grid.protocol.speed: not a run-config"),
        ({"grid": {"protocol.decision": ["sometimes"]}}, "protocol.decision"),
        ({"grid": {"iv_policy": ["polite"]}}, "grid.iv_policy: unknown 'polite'"),
        ({"grid": {"gamma": []}}, "grid.gamma: expected a non-empty list"),
        ({"grid": {"gamma": ["0", "0"]}}, "grid.gamma: a value is listed twice"),
        ({"grid": {"gamma": ["pi"]}}, "gamma"),
        ({"figure": {"kind": "pie", "x": "gamma", "y": "gamma"}}, "figure.kind"),
        ({"figure": {"kind": "bars", "x": "gamma"}}, "figure.y: must name"),
        ({"figure": {"kind": "bars", "x": "gamma", "y": "iv_policy"}}, "'protocol"),
        ({"params": {"gamma": "0"}}, "params.gamma: also a grid axis"),
        ({"family": "qg-u2"}, "family: unknown 'qg-u2'"),
    ],
)
def test_sweep_files_are_validated_strictly(change, message):
    raw = {**TINY, **change, "grid": {**TINY["grid"], **change.get("grid", {})}}
    with pytest.raises(sweeps.SweepError, match=message):
        sweeps.sweep_from_dict(raw, "bad")


def test_shipped_sweeps_load_with_their_cell_counts():
    shipped = ["decoherence", "gate-pairs", "iv-policies", "qg-u1-gamma-theta"]
    shipped += ["uncertainty"]
    assert sweeps.shipped_sweeps() == shipped
    assert len(sweeps.load_sweep("qg-u1-gamma-theta").cells()) == 5 * 9 * 2
    pairs = sweeps.load_sweep("sweeps/gate-pairs.toml").cells()
    assert len(pairs) == 25 * 2
    assert len({c.method for c in pairs}) == 25
    every = sweeps.load_sweep("iv-policies")
    assert {c.iv_policy for c in every.cells()} == {"uniform", "mixed", "reactive"}


def test_a_sweep_writes_one_table_with_its_parameters_and_resumes(tmp_path, same_table):
    sweep = sweeps.sweep_from_dict(TINY, "tiny")
    records = sweeps.run_sweep(sweep, tmp_path / "a", workers=1)
    assert len(records) == 4
    table = pq.read_table(tmp_path / "a" / "sweep.parquet")
    assert table.num_rows == 4 * 2
    rows = table.to_pylist()
    assert {(r["param.gamma"], r["protocol.decision"]) for r in rows} == {
        (0.0, "once"),
        (0.0, "receding"),
        (math.pi / 2, "once"),
        (math.pi / 2, "receding"),
    }
    assert {r["param.theta_iv"] for r in rows} == {math.pi / 4}
    assert all(get_method(r["method"]).model.gamma == r["param.gamma"] for r in rows)
    assert (tmp_path / "a" / "tiny.png").stat().st_size > 0
    assert (tmp_path / "a" / "cells.csv").read_text().count("\n") == 1 + 4

    with pytest.raises(RunError, match="pass --resume"):
        sweeps.run_sweep(sweep, tmp_path / "a", workers=1)
    other = sweeps.sweep_from_dict({**TINY, "episodes": 3}, "tiny")
    with pytest.raises(RunError, match=r"--config: .* another sweep \(episodes: 2"):
        sweeps.run_sweep(other, tmp_path / "a", workers=1, resume=True)

    # an interrupted sweep: the first config point finished, the second not started
    first = sweep.cells()[0].overrides
    partial = tmp_path / "b"
    sweeps.run_sweep(sweep, partial, workers=1)
    for run in (partial / "runs").iterdir():
        if f"runs/{run.name}" != sweeps.run._point(first):
            for part in (run / "parts").iterdir():
                part.unlink()
    assert sweeps.run_sweep(sweep, partial, workers=1, resume=True) == records
    assert same_table(pq.read_table(partial / "sweep.parquet"), table)


def test_cli_sweep_reports_usage_errors_in_one_line(tmp_path, capsys):
    assert main(["sweep", "--config", "nonesuch", "--out", str(tmp_path)]) == 2
    assert "no such file or shipped sweep 'nonesuch'" in capsys.readouterr().err
    assert main(["sweep", "--config", "gate-pairs", "--address", "auto"]) == 2
    assert "--address: only with --backend ray" in capsys.readouterr().err


def test_a_faceted_figure_draws_one_panel_row_per_metric_and_facet(tmp_path):
    import matplotlib.image

    raw = {
        **TINY,
        "grid": {**TINY["grid"], "uncertainty.iv_switch_rate_hz": [0.0, 1.0]},
        "figure": {**TINY["figure"], "facet": "uncertainty.iv_switch_rate_hz"},
    }
    sweep = sweeps.sweep_from_dict(raw, "faceted")
    assert len(sweep.cells()) == 8
    sweeps.run_sweep(sweep, tmp_path, workers=1)
    image = matplotlib.image.imread(tmp_path / "faceted.png")
    assert image.shape[0] > 1.5 * image.shape[1]  # four panel rows, one column
    with pytest.raises(sweeps.SweepError, match="figure.facet: must name"):
        sweeps.sweep_from_dict({**raw, "figure": {**raw["figure"], "facet": "x"}}, "b")


def test_the_shipped_uncertainty_sweep_covers_every_method():
    from repro.methods import methods

    sweep = sweeps.load_sweep("uncertainty")
    assert {c.method for c in sweep.cells()} == set(methods())
    assert len(sweep.cells()) == len(methods()) * 3 * 3 * 2


def test_a_protocol_preset_is_laid_over_the_sweeps_base(tmp_path):
    from repro.config import load_config

    sweep = sweeps.sweep_from_dict(TINY, "tiny", protocol="noisy-perception")
    assert sweep.base == load_config(protocol="noisy-perception")
    code = main(
        ["sweep", "--config", "qg-u1-gamma-theta", "--protocol", "nonsense",
         "--out", str(tmp_path / "s")]
    )  # fmt: skip
    assert code == 2
