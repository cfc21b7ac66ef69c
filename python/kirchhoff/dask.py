"""Sweeps and designs of experiments on a Dask distributed cluster.

::

    from distributed import Client
    import kirchhoff as kh, kirchhoff.dask

    client = Client("tcp://127.0.0.1:8786")
    m = kh.Model.load("models/friction/hoffmann_2dof.json")
    df = kh.dask.sweep(m, {"mu": mu_values, "k": k_values}, client=client)
    # or: m.sweep({...}, client=client)

How the work is cut: a sweep of two parameters is a set of *lines* (the first
parameter's values, for one value of the second); each line continues its equilibrium
from point to point and tracks its modes, so a line is the unit of work, and a task is a
batch of lines. A line depends only on its own value of the second parameter, so the
batches give exactly the lines a local sweep computes; the results are gathered in order
into the same DataFrame (bit for bit). A one-parameter sweep is a single line, run as one
task. Design points (:func:`points`) are independent, and batched by rows.

The model is sent once per worker (``client.scatter(..., broadcast=True)``: its netlist
text, flattened again on each worker), not once per task. Every task is pure, so a worker
lost mid-sweep only means its tasks run again elsewhere; the result is the same and
complete. Workers need the same ``kirchhoff`` package installed.
"""

from __future__ import annotations

import math
from typing import Any, Iterable, List, Mapping, Optional, Sequence

import numpy as np

__all__ = ["sweep", "submit", "points", "Job"]

_COLUMNS = ("mode", "freq_hz", "damping_ratio", "re", "im", "stable")


def _lines(model, names, first, seconds, set, from_time, max_freq):
    """One task: the lines of a sweep for some values of the second parameter."""
    return model._m.sweep(names, first, seconds, set, from_time, max_freq)


def _points(model, names, rows, set, from_time, max_freq):
    """One task: some design points."""
    return model._m.points(names, rows, set, from_time, max_freq)


def _concat(parts: Sequence[Mapping[str, Any]], names: Sequence[str]) -> dict:
    out = {}
    for key in list(names) + list(_COLUMNS):
        out[key] = np.concatenate([np.asarray(p[key]) for p in parts]) if parts else np.array([])
    out["failures"] = [f for p in parts for f in p["failures"]]
    return out


def _batches(values: List[Any], batch_size: Optional[int], client) -> List[List[Any]]:
    if batch_size is None:
        workers = max(1, len(client.scheduler_info().get("workers", {})))
        # a few tasks per worker, so that a lost or slow worker delays little
        batch_size = max(1, math.ceil(len(values) / (4 * workers)))
    if batch_size < 1:
        raise ValueError("batch_size must be at least 1")
    return [values[i : i + batch_size] for i in range(0, len(values), batch_size)]


class Job:
    """Tasks submitted to a cluster: ``futures`` in order, ``result()`` gathers them into
    the DataFrame (waiting as long as it takes; a lost worker's tasks run again)."""

    # how many times a task whose result the cluster lost (and forgot) is submitted again
    RESUBMISSIONS = 3

    def __init__(self, client, model, tasks, finish):
        self.client = client
        self._model = model
        self._tasks = tasks  # (function, arguments after the model) per future
        self._finish = finish
        remote = client.scatter(model, broadcast=True)
        self.futures = [client.submit(f, remote, *args, pure=True) for f, args in tasks]

    def done(self) -> int:
        """How many tasks have finished."""
        return sum(f.done() for f in self.futures)

    def result(self):
        """The gathered result. The scheduler recomputes what a lost worker held, but a
        gather that meets the dead worker can see those tasks cancelled instead (Dask's
        "Couldn't gather keys ... forgotten"); such tasks are pure and are submitted again
        (with a fresh copy of the model), so a lost worker never loses part of a study."""
        from concurrent.futures import CancelledError

        from distributed import wait

        for _ in range(self.RESUBMISSIONS):
            wait(self.futures)
            try:
                return self._finish(self.client.gather(self.futures))
            except CancelledError:
                # FutureCancelledError, or FuturesCancelledError for several (distributed
                # 2026.11 raises the latter from gather): both are CancelledErrors
                pass
            self._resubmit_cancelled()
        return self._finish(self.client.gather(self.futures))

    def _resubmit_cancelled(self):
        lost = [i for i, f in enumerate(self.futures) if f.cancelled()]
        if not lost:
            return
        remote = self.client.scatter(self._model, broadcast=True, hash=False)
        for i in lost:
            f, args = self._tasks[i]
            self.futures[i] = self.client.submit(f, remote, *args, pure=False)


def submit(
    model,
    params: Mapping[str, Iterable[float]],
    client,
    set: Optional[Mapping[str, Any]] = None,
    max_freq: Optional[float] = None,
    from_time: Optional[float] = None,
    batch_size: Optional[int] = None,
) -> Job:
    """Submit a sweep's lines to ``client``'s workers and return at once (see
    :func:`sweep`)."""
    from . import SettingError, _sweep_frame

    names = [str(n) for n in params]
    if len(names) not in (1, 2):
        raise SettingError("params: one or two swept parameters expected")
    first = [float(v) for v in params[names[0]]]
    set = None if set is None else dict(set)
    if len(names) == 1:
        batches = [None]
    else:
        batches = _batches([float(v) for v in params[names[1]]], batch_size, client)
    tasks = [(_lines, (names, first, batch, set, from_time, max_freq)) for batch in batches]
    return Job(client, model, tasks, lambda parts: _frame(_concat(parts, names), names, _sweep_frame))


def sweep(
    model,
    params: Mapping[str, Iterable[float]],
    client,
    set: Optional[Mapping[str, Any]] = None,
    max_freq: Optional[float] = None,
    from_time: Optional[float] = None,
    batch_size: Optional[int] = None,
):
    """:meth:`kirchhoff.Model.sweep` with the lines computed on ``client``'s workers;
    ``batch_size`` lines per task (default: about four tasks per worker). The DataFrame
    equals the local sweep's."""
    return submit(model, params, client, set, max_freq, from_time, batch_size).result()


def points(
    model,
    design,
    client,
    set: Optional[Mapping[str, Any]] = None,
    max_freq: Optional[float] = None,
    from_time: Optional[float] = None,
    batch_size: Optional[int] = None,
):
    """:meth:`kirchhoff.Model.points` on ``client``'s workers, ``batch_size`` design rows
    per task. The DataFrame equals the local one's."""
    from . import _design_rows, _points_frame

    names, rows = _design_rows(design)
    set = None if set is None else dict(set)
    tasks = [
        (_points, (names, batch, set, from_time, max_freq))
        for batch in _batches(rows, batch_size, client)
    ]
    job = Job(client, model, tasks, lambda parts: _points_frame(_concat_points(parts), design, names))
    return job.result()


def _concat_points(parts):
    out = {"point": [], "failures": []}
    for key in _COLUMNS:
        out[key] = []
    offset = 0
    for p in parts:
        out["point"].extend(int(i) + offset for i in p["point"])
        for key in _COLUMNS:
            out[key].extend(np.asarray(p[key]).tolist())
        out["failures"].extend((int(i) + offset, msg) for i, msg in p["failures"])
        offset += int(p["count"])
    out["count"] = offset
    return out


def _frame(raw, names, make):
    import warnings

    df = make(raw, names)
    if df.attrs["failures"]:
        warnings.warn(
            f"{len(df.attrs['failures'])} sweep points failed; first: {df.attrs['failures'][0]}",
            RuntimeWarning,
            stacklevel=3,
        )
    return df
