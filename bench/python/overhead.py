"""Issue 15 benchmarks (docs/performance.md, "Python package"):

1. Python overhead on a simulate of the N = 200 line chain: `Model.load(...).simulate()`
   plus the DataFrame, in a fresh Python process, against the CLI's whole process
   (`kirchhoff simulate line_chain_200.json --out x.csv`), median of --runs each.
2. A 40 × 40 stability map of the Hoffmann oscillator on a local Dask cluster (a
   `dask scheduler` and `dask worker` processes on 127.0.0.1) with 2 workers against 1.

    .venv/bin/python bench/python/overhead.py [--runs 5] [--only overhead|dask]

The chain netlist is the one benches/suite.rs generates (`--write-model`), rebuilt here
from models/bench/line_chain_10.json's pattern."""

import argparse
import json
import os
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def chain(n: int) -> dict:
    d = json.loads((ROOT / "models/bench/line_chain_10.json").read_text())
    d["name"] = f"line_chain_{n}"
    d["description"] = d["description"].replace("10-segment", f"{n}-segment").replace("10 masses", f"{n} masses")
    comps = {k: v for k, v in d["components"].items() if k in ("source", "pump", "piston", "wall")}
    proto = d["components"]
    conns = [["source.y", "pump.p_set"], ["pump.port", "I1.a"]]
    for i in range(1, n + 1):
        for kind in ("I", "R", "V"):
            comps[f"{kind}{i}"] = proto[f"{kind}1"]
        conns.append([f"I{i}.b", f"R{i}.a"])
        nxt = f"I{i + 1}.a" if i < n else "piston.port"
        conns.append([f"R{i}.b", f"V{i}.port", nxt])
    conns.append(["piston.rod", "m1.a"])
    for i in range(1, n + 1):
        comps[f"m{i}"] = proto["m1"]
        comps[f"sd{i}"] = proto["sd1"]
        conns.append([f"m{i}.b", f"sd{i}.a"])
        conns.append([f"sd{i}.b", f"m{i + 1}.a" if i < n else "wall.flange"])
    d["components"] = comps
    d["connections"] = conns
    d["outputs"] = [f"V{n}.p", "m1.x", f"m{n}.x"]
    return d


def timed(cmd, cwd) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=cwd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def overhead(runs: int, binary: Path):
    tmp = Path(tempfile.mkdtemp())
    model = tmp / "line_chain_200.json"
    model.write_text(json.dumps(chain(200), indent=1))
    py = (
        "import kirchhoff as kh, sys; "
        "r = kh.Model.load(sys.argv[1]).simulate(); df = r.to_pandas(); "
        "assert len(df) >= 201"
    )
    cli = [str(binary), "simulate", str(model), "--out", str(tmp / "x.csv")]
    pyc = [sys.executable, "-c", py, str(model)]
    imp = [sys.executable, "-c", "import kirchhoff, pandas"]
    timed(cli, tmp), timed(pyc, tmp)  # warm the file cache
    c, p, i = [], [], []
    for _ in range(runs):
        c.append(timed(cli, tmp))
        p.append(timed(pyc, tmp))
        i.append(timed(imp, tmp))
    c, p, i = statistics.median(c), statistics.median(p), statistics.median(i)
    print(f"line chain N = 200, median of {runs}:")
    print(f"  CLI whole process          {c:.3f} s")
    print(f"  Python whole process       {p:.3f} s  (import kirchhoff + pandas alone: {i:.3f} s)")
    print(f"  Python overhead beyond the import: {(p - i - c) / c * 100:+.1f} % of the CLI's process")
    print(f"  Python overhead including the import: {(p - c) / c * 100:+.1f} %")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def dask_map(n_workers: int, grid):
    import distributed

    import kirchhoff as kh

    dask = str(Path(sys.executable).with_name("dask"))
    port = free_port()
    tmp = Path(tempfile.mkdtemp())
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--dashboard-address", f"127.0.0.1:{free_port()}", "--no-show"],
                              cwd=tmp, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    for i in range(n_workers):
        procs.append(subprocess.Popen([dask, "worker", f"tcp://127.0.0.1:{port}", "--host", "127.0.0.1",
                                       "--nthreads", "1", "--no-dashboard", "--local-directory", str(tmp / f"w{i}")],
                                      cwd=tmp, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    try:
        client = distributed.Client(f"tcp://127.0.0.1:{port}", timeout=60)
        client.wait_for_workers(n_workers, timeout=120)
        m = kh.Model.load(ROOT / "models/friction/hoffmann_2dof.json")
        m.sweep({k: v[:2] for k, v in grid.items()}, client=client)  # warm the workers
        t0 = time.perf_counter()
        df = m.sweep(grid, client=client, from_time=0.2)
        dt = time.perf_counter() - t0
        client.close()
        return dt, df
    finally:
        for p in procs:
            p.send_signal(signal.SIGTERM)
        for p in procs:
            p.wait(timeout=30)


def dask_bench():
    import numpy as np

    grid = {"mu": list(np.linspace(0.0, 0.6, 40)), "c": list(np.linspace(0.0, 5.0, 40))}
    t1, a = dask_map(1, grid)
    t2, b = dask_map(2, grid)
    assert a.equals(b)
    print("40 x 40 stability map (Hoffmann oscillator, each point from its 200 ms transient):")
    print(f"  1 worker  {t1:.2f} s")
    print(f"  2 workers {t2:.2f} s   speed-up {t1 / t2:.2f}x (2 cores)")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--only", choices=["overhead", "dask"])
    ap.add_argument("--bin", default=str(ROOT / "target/release/kirchhoff"))
    a = ap.parse_args()
    if a.only in (None, "overhead"):
        overhead(a.runs, Path(a.bin))
    if a.only in (None, "dask"):
        dask_bench()
