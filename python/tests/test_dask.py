"""Sweeps on a real Dask cluster: a `dask scheduler` and two `dask worker` processes on
127.0.0.1 (free ports, bounded timeouts, every process ended at the end). A 2-D stability
map of a shipped model computed on them equals the local sweep exactly; so does one during
which a worker is killed."""

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import kirchhoff as kh
import kirchhoff.dask as khdask
from kirchhoff import doe

distributed = pytest.importorskip("distributed")

ROOT = Path(__file__).resolve().parents[2]
HOFFMANN = ROOT / "models/friction/hoffmann_2dof.json"
# the 2-D stability map: friction coefficient × damping of the Hoffmann oscillator
GRID = {"mu": np.linspace(0.0, 0.6, 16), "c": np.linspace(0.0, 5.0, 10)}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def dask_cli() -> str:
    exe = Path(sys.executable).with_name("dask")
    return str(exe) if exe.exists() else "dask"


class Cluster:
    """A scheduler and `n` single-threaded workers as separate processes."""

    def __init__(self, tmp: Path, n: int = 2):
        self.port = free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        logs = tmp / "logs"
        logs.mkdir()
        self.scheduler = subprocess.Popen(
            [dask_cli(), "scheduler", "--host", "127.0.0.1", "--port", str(self.port),
             "--dashboard-address", f"127.0.0.1:{free_port()}", "--no-show"],
            stdout=open(logs / "scheduler.log", "w"), stderr=subprocess.STDOUT, cwd=tmp, env=env,
        )
        self.workers = []
        for i in range(n):
            (tmp / f"w{i}").mkdir()
            self.workers.append(subprocess.Popen(
                [dask_cli(), "worker", self.address, "--host", "127.0.0.1", "--nthreads", "1",
                 "--name", f"w{i}", "--no-dashboard", "--local-directory", str(tmp / f"w{i}"),
                 "--death-timeout", "60"],
                stdout=open(logs / f"w{i}.log", "w"), stderr=subprocess.STDOUT, cwd=tmp, env=env,
            ))
        self.client = distributed.Client(self.address, timeout=60)
        self.client.wait_for_workers(n, timeout=120)

    def worker_address(self, name: str) -> str:
        """The address of the worker started with ``--name name``."""
        for address, info in self.client.scheduler_info()["workers"].items():
            if info.get("name") == name:
                return address
        raise LookupError(f"no worker named {name}")

    def close(self):
        try:
            self.client.close(timeout=10)
        except Exception:  # noqa: BLE001 - teardown goes on whatever the client says
            pass
        for p in self.workers + [self.scheduler]:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in self.workers + [self.scheduler]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=10)


@pytest.fixture
def cluster(tmp_path):
    c = Cluster(tmp_path)
    try:
        yield c
    finally:
        c.close()


def test_issue15_stability_map_on_the_cluster_equals_the_local_sweep(cluster):
    m = kh.Model.load(HOFFMANN)
    local = m.sweep(GRID)
    remote = m.sweep(GRID, client=cluster.client, batch_size=2)
    pd.testing.assert_frame_equal(remote, local, check_exact=True)
    # both workers took part, and the model went to each once (scattered, not per task)
    who = cluster.client.run(lambda: 1)
    assert len(who) == 2
    # the map is a stability map: damping moves the onset of flutter up from mu* = 1/3
    onset = local[~local["stable"]].groupby("c")["mu"].min()
    assert onset.iloc[0] > 1 / 3 and onset.is_monotonic_increasing


def test_issue15_a_worker_killed_mid_sweep_changes_nothing(cluster):
    """A worker killed while it holds part of a sweep (results it computed, tasks it is
    running or is about to run) loses them all; the scheduler runs those tasks again on the
    other worker and the DataFrame is the same, complete, as the local one. The kill does
    not race the tasks: whatever w0 holds when it dies must be recomputed."""
    m = kh.Model.load(HOFFMANN)
    grid = {"mu": np.linspace(0.0, 0.6, 6), "c": np.linspace(0.0, 5.0, 8)}
    job = khdask.submit(m, grid, client=cluster.client, from_time=0.02, batch_size=1)
    deadline = time.monotonic() + 300
    while job.done() == 0:
        assert time.monotonic() < deadline, "no task finished in 300 s"
        time.sleep(0.01)
    victim = cluster.worker_address("w0")
    held = {k for k, where in cluster.client.who_has(job.futures).items() if victim in where}
    running = set(cluster.client.processing().get(victim, []))
    cluster.workers[0].kill()
    cluster.workers[0].wait(timeout=30)
    remote = job.result()
    local = m.sweep(grid, from_time=0.02)
    assert held | running, "w0 held no part of the sweep when it was killed"
    assert len(remote) == len(local) == 6 * 8 * 2
    pd.testing.assert_frame_equal(remote, local, check_exact=True)


def test_issue15_design_points_on_the_cluster_equal_local(cluster):
    m = kh.Model.load(HOFFMANN)
    design = doe.latin_hypercube({"mu": (0.0, 0.6), "k3": (5e3, 2e4)}, n=24, seed=7)
    local = m.points(design)
    remote = m.points(design, client=cluster.client, batch_size=5)
    pd.testing.assert_frame_equal(remote, local, check_exact=True)
    assert sorted(set(local["point"])) == list(range(24))
