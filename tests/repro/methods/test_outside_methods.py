"""Methods from outside the project: an installed entry point and a
`package.module:factory` spec run through `python -m repro run` and `sweep`,
and a bad spec is a one-line error with exit status 2."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from repro import methods
from repro.methods import MethodError, get_method

EXAMPLE = Path(__file__).resolve().parents[3] / "examples" / "timid-driver"


def _repro(*args, env=None, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "repro", *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=cwd,
    )


def _pip(*args) -> None:
    subprocess.run(
        [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q", *args],
        check=True,
    )


@pytest.fixture(scope="module")
def installed_example():
    """The example package installed into this environment, removed afterwards."""
    _pip("install", "--no-deps", str(EXAMPLE))
    methods.methods.cache_clear()
    try:
        yield
    finally:
        _pip("uninstall", "-y", "timid-driver")
        methods.methods.cache_clear()


def test_an_installed_method_is_listed_run_and_swept(installed_example, tmp_path):
    listed = _repro("methods")
    assert listed.returncode == 0 and "timid" in listed.stdout
    run = _repro(
        "run", "--scenario", "intersection", "--method", "timid", "--method",
        "cg-epd", "--episodes", "3", "--workers", "2", "--rrd", "none",
        "--out", str(tmp_path / "run"),
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    table = pq.read_table(tmp_path / "run" / "episodes.parquet").to_pylist()
    timid = [r for r in table if r["method"] == "timid"]
    assert len(timid) == 3 and all(r["error"] == "" for r in timid)
    sweep_file = tmp_path / "timid.toml"
    sweep_file.write_text(
        'description = "timid beside cg-epd"\nepisodes = 2\n'
        '[grid]\nmethod = ["timid", "cg-epd"]\nscenario = ["intersection"]\n'
    )
    sweep = _repro(
        "sweep", "--config", str(sweep_file), "--workers", "1",
        "--out", str(tmp_path / "sweep"),
    )  # fmt: skip
    assert sweep.returncode == 0, sweep.stderr
    cells = (tmp_path / "sweep" / "cells.csv").read_text()
    assert "timid" in cells and "cg-epd" in cells


def test_a_factory_spec_runs_without_installing(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(EXAMPLE)}
    spec = "timid_driver:make_policy"
    run = _repro(
        "run", "--scenario", "merging", "--method", spec, "--episodes", "2",
        "--workers", "1", "--rrd", "none", "--out", str(tmp_path / "run"),
    env=env)  # fmt: skip
    assert run.returncode == 0, run.stderr
    rows = pq.read_table(tmp_path / "run" / "episodes.parquet").to_pylist()
    assert [r["method"] for r in rows] == [spec, spec]
    assert all(r["error"] == "" and r["n_decisions"] > 1 for r in rows)


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("no_such_pkg.mod:make", "cannot import no_such_pkg.mod"),
        ("json:no_factory", "json has no callable no_factory"),
        ("bad spec:x", "not package.module:factory"),
        ("json:loads", "the factory raised TypeError"),
        ("collections:OrderedDict", "lacks name, description, traits, decide"),
    ],
)
def test_a_bad_spec_is_a_one_line_error(spec, message, tmp_path):
    with pytest.raises(MethodError, match=message):
        get_method(spec)
    run = _repro(
        "run", "--method", spec, "--episodes", "1", "--out", str(tmp_path / "r")
    )
    assert run.returncode == 2
    assert run.stderr.count("\n") == 1 and message in run.stderr
    assert "Traceback" not in run.stderr
