"""A run on a real two-node Ray cluster (`--backend ray --address auto`) gives the
local pool's table, every episode's recording reaches the driver's rrd
directory, and chunks run on both nodes (`nox -s tests-cluster`).

The cluster is started on this machine for the module: each node is a
`ray start --block` of its own, in a process group of its own, under a
temporary directory of its own (`--temp-dir`), with one CPU and a custom
resource naming it. Drivers reach it through `Cluster.env`: `RAY_ADDRESS`
(which Ray reads first when it resolves `--address auto`) and the cluster's
own authentication token, so neither `~/.ray` nor another Ray instance on the
machine is read or touched.

The teardown runs whatever happened (also when start-up failed halfway): it
sends each node SIGTERM (`ray start --block` then stops the processes it
started), kills what is left in each node's process group, and checks that no
process naming the cluster's directory survives. `ray stop` is not used: it
stops every Ray instance of the user on the machine.
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace

import pyarrow.parquet as pq
import pytest

from repro import recording

RAY = Path(sys.executable).with_name("ray")
HANG_GUARD = 180  # seconds; only against a hang, never a timing check
NODES_ALIVE = """
import sys, time, ray
ray.init(log_to_driver=False)
deadline = time.monotonic() + float(sys.argv[1])
while sum(n["Alive"] for n in ray.nodes()) < 2 and time.monotonic() < deadline:
    time.sleep(0.5)
print(sum(n["Alive"] for n in ray.nodes()))
"""
GRID = ["--scenario", "merging", "--method", "qg-g4", "--method", "idm"]
EPISODES = 40  # per cell: 80 episodes, four 20-episode chunks
RUN_TIMEOUT = 600  # seconds; only against a hang


@dataclass
class Cluster:
    """A running two-node cluster: its directory and a driver's environment."""

    root: Path
    address: str
    env: dict[str, str]
    nodes: list[subprocess.Popen] = field(default_factory=list)

    def logs(self) -> str:
        return "\n".join(
            f"--- {log.name}\n{log.read_text(errors='replace')[-3000:]}"
            for log in sorted(self.root.glob("*.log"))
        )


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _start_node(cluster: Cluster, name: str, *args: str) -> None:
    """`ray start --block` for one node; wait until it reports itself started
    (it writes `ray_current_cluster` into its temp dir once its processes are up)."""
    temp_dir = cluster.root / name
    temp_dir.mkdir()
    with open(cluster.root / f"{name}.log", "wb") as log:
        node = subprocess.Popen(
            [str(RAY), "start", "--block", f"--temp-dir={temp_dir}", *args],
            env=cluster.env,
            stdin=subprocess.DEVNULL,
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,  # a process group of its own, for the teardown
        )
    cluster.nodes.append(node)
    deadline = time.monotonic() + HANG_GUARD
    while not (temp_dir / "ray_current_cluster").exists():
        if node.poll() is not None:
            pytest.fail(
                f"ray start ({name}) exited {node.returncode}\n{cluster.logs()}"
            )
        if time.monotonic() > deadline:
            pytest.fail(f"ray start ({name}) did not come up\n{cluster.logs()}")
        time.sleep(0.2)


def _own_processes(root: Path) -> list[int]:
    """Processes whose command line names the cluster's directory."""
    found = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit() or int(proc.name) == os.getpid():
            continue
        with contextlib.suppress(OSError):
            if str(root).encode() in (proc / "cmdline").read_bytes():
                found.append(int(proc.name))
    return found


def _stop(cluster: Cluster) -> None:
    for node in reversed(cluster.nodes):  # the second node first, the head last
        if node.poll() is None:
            node.terminate()  # `ray start --block` stops its processes on SIGTERM
        with contextlib.suppress(subprocess.TimeoutExpired):
            node.wait(timeout=HANG_GUARD / 3)
        with contextlib.suppress(ProcessLookupError):
            os.killpg(node.pid, signal.SIGKILL)  # whatever is left in its group
        node.wait()
    deadline = time.monotonic() + HANG_GUARD / 3
    while (left := _own_processes(cluster.root)) and time.monotonic() < deadline:
        for pid in left:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        time.sleep(0.2)
    assert not _own_processes(cluster.root), "Ray processes outlived the cluster"


@pytest.fixture(scope="module")
def cluster():
    """A head node (`head_node` resource) and a second node (`second_node`),
    one CPU each; stopped at the end of the module whatever happens."""
    if sys.platform != "linux":
        pytest.skip("the cluster's teardown reads /proc")
    root = Path(tempfile.mkdtemp(prefix="ray2n-", dir="/tmp"))  # short socket paths
    port = _free_port()
    address = f"127.0.0.1:{port}"
    env = {k: v for k, v in os.environ.items() if not k.startswith("RAY_")}
    env.update(
        RAY_ADDRESS=address,
        RAY_AUTH_MODE="token",
        RAY_AUTH_TOKEN=secrets.token_hex(32),  # this cluster's own token
        RAY_USAGE_STATS_ENABLED="0",
        RAY_GRACEFUL_SHUTDOWN_DRAIN_TIMEOUT_S="0",  # no drain wait on SIGTERM
    )
    cluster = Cluster(root, address, env)
    common = [
        "--num-cpus=1",
        "--object-store-memory=100000000",
        "--disable-usage-stats",
    ]
    try:
        _start_node(
            cluster,
            "head",
            "--head",
            f"--port={port}",
            "--include-dashboard=false",
            f"--dashboard-port={_free_port()}",
            f"--dashboard-agent-listen-port={_free_port()}",
            "--resources=" + json.dumps({"head_node": 1}),
            *common,
        )
        _start_node(
            cluster,
            "second",
            f"--address={address}",
            f"--dashboard-agent-listen-port={_free_port()}",
            "--resources=" + json.dumps({"second_node": 1}),
            *common,
        )
        alive = subprocess.run(
            [sys.executable, "-c", NODES_ALIVE, str(HANG_GUARD)],
            env=env,
            capture_output=True,
            text=True,
            timeout=2 * HANG_GUARD,
        )
        if alive.stdout.strip() != "2":
            pytest.fail(f"not two alive nodes: {alive}\n{cluster.logs()}")
        yield cluster
    finally:
        try:
            _stop(cluster)
        finally:
            shutil.rmtree(root, ignore_errors=True)


def _run(out: Path, rrd_dir: Path, env: dict | None, *backend: str):
    done = subprocess.run(
        [sys.executable, "-m", "repro", "run", *GRID, "--episodes", str(EPISODES)]
        + ["--rrd", "all", "--rrd-dir", str(rrd_dir), "--out", str(out), *backend],
        env=env,
        capture_output=True,
        text=True,
        timeout=RUN_TIMEOUT,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    return pq.read_table(out / "episodes.parquet")


@pytest.fixture(scope="module")
def runs(cluster, tmp_path_factory):
    """The grid on the cluster (`auto` is the cluster: `RAY_ADDRESS` in its env)
    and on the local pool; the cluster run's rrd directory."""
    tmp = tmp_path_factory.mktemp("runs")
    cluster_run = ["--backend", "ray", "--address", "auto"]
    ray = _run(tmp / "ray", tmp / "rrd", cluster.env, *cluster_run)
    local = _run(
        tmp / "local", tmp / "rrd", None, "--backend", "local", "--workers", "2"
    )
    return SimpleNamespace(ray=ray, local=local, rrd=tmp / "rrd" / "ray")


def test_the_cluster_gives_the_local_pools_table(runs, same_table):
    assert runs.ray.num_rows == 2 * EPISODES
    assert same_table(runs.ray, runs.local)


def test_every_episodes_recording_reached_the_driver(runs):
    """Whatever the layout of the .rrd files: the recordings in them (but the
    run-level `run.rrd`) are exactly the episodes of the table, once each."""
    from rerun.chunk import RrdReader

    files = [p for p in runs.rrd.rglob("*.rrd") if p != runs.rrd / "run.rrd"]
    found = [store.recording_id for p in files for store in RrdReader(p).recordings()]
    keys = runs.ray.select(["scenario", "method", "iv_policy", "episode", "seed"])
    episodes = {recording.recording_id(SimpleNamespace(**k)) for k in keys.to_pylist()}
    assert len(found) == len(set(found)) == runs.ray.num_rows
    assert set(found) == episodes


def test_chunks_ran_on_both_nodes(cluster, runs):
    """Each node's worker logs (under its own temp dir) name the tasks its
    workers ran: Ray writes a `:task_name:` line there as a task starts. With
    one CPU per node and four chunks submitted at once, both nodes run one."""
    for node in ("head", "second"):
        logs = (cluster.root / node).glob("session_*/logs/worker-*.out")
        ran = [p for p in logs if ":task_name:run_chunk" in p.read_text()]
        assert ran, f"no chunk ran on the {node} node"
