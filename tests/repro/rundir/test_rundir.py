"""An output directory knows its run: identity, one writer, paths, modes, manifest.

The command-line tests call `repro.cli.main` in this process with one worker
(fast); the ones that need a second process or a umask of their own start one.
"""

import json
import os
import socket
import stat
import subprocess
import sys

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from repro import rundir
from repro.cli import main
from repro.config import load_config
from repro.rundir import RunDir, RunError
from repro.rundir import identity as identities

CONFIG = load_config()


def _args(out, *extra, methods=("cg-epd", "idm"), episodes=4, seed=0):
    args = ["run", "--scenario", "merging", "--episodes", str(episodes),
            "--seed", str(seed), "--workers", "1", "--out", str(out),
            "--rrd", "none"]  # fmt: skip
    for name in methods:
        args += ["--method", name]
    return [*args, *extra]


def _identity(**changes):
    fields = {
        "config": CONFIG,
        "root_seed": 0,
        "scenarios": ["merging"],
        "methods": {"cg-epd": {"model": "CG-EPD"}},
        "iv_policies": ["uniform"],
        "episodes": 4,
    }
    return identities.identity("run", **(fields | changes))


def _one_error_line(capsys, *needles):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
    for needle in needles:
        assert needle in err[0], err[0]
    return err[0]


def _snapshot(path):
    return {p: p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}


# --- 1. identity -----------------------------------------------------------


def test_identity_holds_what_the_run_is():
    found = _identity(methods=identities.method_params(["qg-u1-1", "idm"]))
    assert found["config"] == json.loads(json.dumps(CONFIG.to_dict()))
    assert len(found["config_sha256"]) == 64
    assert found["protocol"] == found["config"]["protocol"]
    assert found["root_seed"] == 0 and found["episodes"] == 4
    assert found["scenarios"] == ["merging"] and found["iv_policies"] == ["uniform"]
    assert found["methods"]["qg-u1-1"]["model"] == "QG-U1"
    assert "time_headway_s" in json.dumps(found["methods"]["idm"])
    for name in ("python", "qgame-driving", "numpy", "highway-env", "pyarrow"):
        assert found["versions"][name]


@pytest.mark.parametrize(
    ("change", "needles"),
    [
        ({"root_seed": 5}, ["--seed", "root seed 0, not 5"]),
        ({"scenarios": ["roundabout"]}, ["--scenario", "merging, not roundabout"]),
        ({"iv_policies": ["mixed"]}, ["--iv-policy", "never drops rows"]),
        ({"methods": {"cg-epd": {"model": "X"}}}, ["--method cg-epd", "model"]),
        (
            {"episodes": 3},
            ["--episodes", "4 episodes per cell, not 3", "never shrinks"],
        ),
        ({"episodes": 5}, ["--episodes", "to add episodes: --grow"]),
    ],
)
def test_a_resume_with_any_difference_is_refused_naming_it(change, needles):
    message = identities.difference(_identity(), _identity(**change), where="d")
    for needle in needles:
        assert needle in message


def test_another_config_is_named_by_its_first_different_key():
    from repro.config import config_from_dict

    other = json.loads(json.dumps(CONFIG.to_dict()))
    other["merging"]["ev_speed_mps"] = [12.0, 19.0]

    message = identities.difference(
        _identity(), _identity(config=config_from_dict(other)), where="d"
    )
    assert message.startswith("--config: d was made with another config")
    assert "merging.ev_speed_mps: [14.0, 17.0] there, [12.0, 19.0] here" in message


def test_grow_accepts_supersets_only_and_versions_only_warn():
    base = _identity()
    bigger = _identity(
        episodes=9,
        methods={"cg-epd": {"model": "CG-EPD"}, "idm": {}},
        scenarios=["merging", "roundabout"],
    )
    assert identities.difference(base, bigger, where="d", grow=True) is None
    assert identities.growth(base, bigger) == {
        "episodes": [4, 9],
        "scenarios": ["roundabout"],
        "methods": ["idm"],
    }
    assert "never drops rows" in identities.difference(
        bigger, base, where="d", grow=True
    )
    longer = _identity(episodes=9)
    assert "never shrinks" in identities.difference(longer, base, where="d", grow=True)
    older = {**base, "versions": {**base["versions"], "numpy": "1.0"}}
    assert identities.difference(older, base, where="d") is None
    (change,) = identities.version_changes(older["versions"], base["versions"])
    assert change.startswith("numpy 1.0 there")


def test_cli_resume_with_another_seed_or_config_or_fewer_methods_is_refused(
    tmp_path, capsys
):
    out = tmp_path / "run"
    assert main(_args(out)) == 0
    before = _snapshot(out)
    capsys.readouterr()
    assert main(_args(out, "--resume", seed=5)) == 2
    _one_error_line(capsys, "--seed", "root seed 0, not 5")
    config = tmp_path / "other.toml"
    config.write_text("[merging]\nev_speed_mps = [12.0, 19.0]\n")
    assert main(_args(out, "--resume", "--config", str(config))) == 2
    _one_error_line(capsys, "--config", "merging.ev_speed_mps")
    assert main(_args(out, "--resume", methods=["cg-epd"])) == 2
    _one_error_line(capsys, "--method", "cg-epd, idm, not cg-epd")
    assert main(_args(out, "--resume", episodes=6)) == 2
    _one_error_line(capsys, "--episodes", "--grow")
    after = _snapshot(out)
    manifest = out / "manifest.json"
    assert {p: b for p, b in after.items() if p != manifest} == {
        p: b for p, b in before.items() if p != manifest
    }  # nothing written by the refused invocations (not even the manifest)
    assert after[manifest] == before[manifest]


def test_cli_grow_keeps_every_row_and_equals_a_run_of_the_grown_size(
    tmp_path, capsys, same_table
):
    out = tmp_path / "grown"
    assert main(_args(out, methods=["cg-epd"], episodes=3)) == 0
    first = pq.read_table(out / "episodes.parquet")
    assert main(_args(out, "--grow", methods=["cg-epd", "idm"], episodes=5)) == 0
    grown = pq.read_table(out / "episodes.parquet")
    assert main(_args(tmp_path / "whole", methods=["cg-epd", "idm"], episodes=5)) == 0
    assert same_table(grown, pq.read_table(tmp_path / "whole" / "episodes.parquet"))
    kept = [
        r for r in grown.to_pylist() if r["method"] == "cg-epd" and r["episode"] < 3
    ]
    assert same_table(pa.Table.from_pylist(kept, schema=first.schema), first)
    identity = json.loads((out / "identity.json").read_text())
    assert identity["episodes"] == 5 and set(identity["methods"]) == {"cg-epd", "idm"}
    last = json.loads((out / "manifest.json").read_text())["invocations"][-1]
    assert last["grown"] == {"episodes": [3, 5], "methods": ["idm"]}
    assert last["episodes"] == {"asked": 10, "kept": 3, "ran": 7}
    capsys.readouterr()
    assert main(_args(out, "--grow", methods=["cg-epd"], episodes=5)) == 2
    _one_error_line(capsys, "--method", "never drops rows")


def test_calibrate_resume_with_another_seed_is_refused(tmp_path, capsys):
    args = ["calibrate", "--scenario", "merging", "--episodes", "1", "--workers",
            "1", "--out", str(tmp_path)]  # fmt: skip
    assert main(args) == 0
    capsys.readouterr()
    assert main([*args, "--resume", "--seed", "1"]) == 2
    _one_error_line(capsys, "--seed")


def test_results_without_identity_are_not_adopted(tmp_path, capsys):
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "part-0.parquet").write_bytes(b"from elsewhere")
    assert main(_args(tmp_path, "--resume")) == 2
    _one_error_line(capsys, "--out", "no identity.json")
    assert not (tmp_path / "identity.json").exists()


# --- 2. one writer per directory ---------------------------------------------


def test_a_second_writer_is_refused_naming_the_owner(tmp_path, capsys):
    with RunDir(tmp_path, _identity(), resume=False):
        lock = json.loads((tmp_path / ".lock").read_text())
        assert lock["pid"] == os.getpid() and lock["host"] == socket.gethostname()
        assert main(_args(tmp_path, "--resume")) == 2
        _one_error_line(capsys, "--out", f"pid {os.getpid()} on host")
    assert not (tmp_path / ".lock").exists()


def test_a_lock_whose_process_is_gone_is_taken_over_with_a_warning(tmp_path, capsys):
    assert main(_args(tmp_path)) == 0
    gone = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    pid = int(gone.stdout)
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    manifest["invocations"].append({"status": "running", "pid": pid})
    (tmp_path / "manifest.json").write_text(json.dumps(manifest))
    record = {"pid": pid, "host": socket.gethostname(), "since": "then"}
    (tmp_path / ".lock").write_text(json.dumps(record))
    capsys.readouterr()
    assert main(_args(tmp_path, "--resume")) == 0
    err = capsys.readouterr().err
    assert f"warning: {tmp_path}: took over the lock of pid {pid}" in err
    invocations = json.loads((tmp_path / "manifest.json").read_text())["invocations"]
    assert [i["status"] for i in invocations] == ["finished", "killed", "finished"]
    assert invocations[-1]["lock_taken_over_from"]["pid"] == pid
    assert not (tmp_path / ".lock").exists()


def test_a_lock_left_by_another_host_is_refused(tmp_path):
    record = {"pid": 1, "host": "elsewhere.example", "since": "then"}
    (tmp_path / ".lock").write_text(json.dumps(record))
    with pytest.raises(RunError, match="locked by pid 1 on host elsewhere.example"):
        RunDir(tmp_path, _identity(), resume=True).__enter__()
    assert not (tmp_path / "identity.json").exists()


def test_a_second_process_is_refused_while_a_run_holds_the_lock(tmp_path):
    with RunDir(tmp_path / "busy", _identity(), resume=False):
        result = subprocess.run(
            [sys.executable, "-m", "repro", *_args(tmp_path / "busy", "--resume")],
            capture_output=True,
            text=True,
        )
    assert result.returncode == 2
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith("error: --out:") and f"pid {os.getpid()}" in line


# --- 4. paths checked before any work ----------------------------------------


@pytest.mark.parametrize(
    ("extra", "needles"),
    [
        (["--out", ""], ["--out: empty"]),
        (["--out", "   "], ["--out: empty"]),
        (["--out", "afile"], ["--out: afile exists and is not a directory"]),
        (["--out", "o", "--config", "."], ["--config: . is not a file"]),
        (["--out", "o", "--config", ""], ["--config: empty"]),
        (["--out", "o", "--config", "none.toml"], ["--config: no such file"]),
        (["--out", "o", "--rrd", "all", "--rrd-dir", ""], ["--rrd-dir: empty"]),
        (
            ["--out", "o", "--rrd", "all", "--rrd-dir", "/dev/null"],
            ["--rrd-dir: /dev/null exists and is not a directory"],
        ),
        (
            ["--out", "o/p", "--rrd", "all", "--rrd-dir", "afile/x"],
            ["--rrd-dir: cannot create afile/x: ", "afile is not a directory"],
        ),
        (["--out", "afile/o"], ["--out: cannot create afile/o: "]),
    ],
)
def test_unusable_paths_exit_2_in_one_line_and_write_nothing(tmp_path, extra, needles):
    (tmp_path / "afile").write_text("keep")
    args = ["run", "--method", "cg-epd", "--episodes", "1", "--rrd", "none", *extra]
    result = subprocess.run(
        [sys.executable, "-m", "repro", *args],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert result.returncode == 2
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith("error: ") and "Traceback" not in result.stderr
    for needle in needles:
        assert needle in line
    assert [p.name for p in tmp_path.rglob("*")] == ["afile"]  # no directory made
    assert (tmp_path / "afile").read_text() == "keep"


def test_sweep_and_calibrate_check_their_paths_too(tmp_path, capsys):
    assert main(["sweep", "--config", "gate-pairs", "--out", ""]) == 2
    _one_error_line(capsys, "--out: empty")
    assert main(["calibrate", "--episodes", "1", "--out", ""]) == 2
    _one_error_line(capsys, "--out: empty")
    assert main(["calibrate", "--episodes", "1", "--out", "x", "--config", "."]) == 2
    _one_error_line(capsys, "--config: . is not a file")


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--run", "../../etc"], "--run: '../../etc' is not a run name"),
        (["--run", "a/b"], "--run: 'a/b' is not a run name"),
        (["--config", "."], "--config: . is not a file"),
        (["--results-dir", ""], "--results-dir: empty"),
    ],
)
def test_reproduce_checks_its_paths_before_any_work(tmp_path, extra, needle):
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "repro",
            "reproduce",
            "--quick",
            "--rrd",
            "none",
            *extra,
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert result.returncode == 2
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith("error: ") and needle in line
    assert not (tmp_path / "results").exists() or not any(
        (tmp_path / "results").iterdir()
    )
    assert not (tmp_path.parent / "etc").exists()


@pytest.mark.parametrize("name", ["../../etc", "a/b", "..", ".", "", ".hidden", "-x"])
def test_unsafe_run_names_are_refused(name):
    with pytest.raises(RunError, match="--run: .* is not a run name"):
        rundir.run_name("--run", name)


@pytest.mark.parametrize("name", ["full", "quick", "seed-5_v2.1", "A1"])
def test_safe_run_names_are_accepted(name):
    assert rundir.run_name("--run", name) == name


# --- 5. file modes follow the umask ------------------------------------------


def test_every_output_of_a_run_gets_the_umask_mode(tmp_path):
    out = tmp_path / "modes"
    code = "import os, sys; os.umask(0o022); from repro.cli import main; "
    code += f"sys.exit(main({_args(out)!r}))"
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)
    written = [p for p in out.rglob("*") if p.is_file()]
    names = {p.name for p in written}
    assert {
        "episodes.parquet",
        "summary.json",
        "identity.json",
        "manifest.json",
    } <= names
    assert any(p.parent.name == "parts" and p.suffix == ".parquet" for p in written)
    assert {p.name: oct(stat.S_IMODE(p.stat().st_mode)) for p in written} == {
        p.name: oct(0o644) for p in written
    }


# --- 6. the manifest records every invocation ----------------------------------


def test_the_manifest_appends_one_entry_per_invocation(tmp_path):
    out = tmp_path / "m"
    args = [*_args(out, episodes=30)]
    args[args.index("--workers") + 1] = "2"
    assert main(args) == 0
    first = json.loads((out / "manifest.json").read_text())["invocations"]
    assert main([*args, "--resume"]) == 0
    entries = json.loads((out / "manifest.json").read_text())["invocations"]
    assert len(entries) == 2 and entries[0] == first[0]  # never overwritten
    earlier, later = entries
    assert earlier["status"] == later["status"] == "finished"
    assert earlier["workers"] == 2 and earlier["backend"] == "local"
    assert earlier["episodes"] == {"asked": 60, "kept": 0, "ran": 60}
    assert later["resumed"] and later["episodes"] == {"asked": 60, "kept": 60, "ran": 0}
    assert later["workers"] == 0  # nothing left to run
    for entry in entries:
        assert entry["started"] <= entry["ended"] and entry["wall_time_s"] >= 0
        assert len(entry["load_average"]["start"]) == 3
        assert len(entry["load_average"]["end"]) == 3
        assert entry["command"]["argv"] and entry["cpu_count"] >= 1


def test_a_failed_invocation_is_recorded_as_failed(tmp_path, monkeypatch):
    def fail(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr("repro.experiments.execute.run_tasks", fail)
    assert main(_args(tmp_path)) == 1
    (entry,) = json.loads((tmp_path / "manifest.json").read_text())["invocations"]
    assert entry["status"] == "failed" and "No space left" in entry["error"]
    assert not (tmp_path / ".lock").exists()
