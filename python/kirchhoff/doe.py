"""Designs of experiments: the points a parameter study evaluates.

Each helper returns a DataFrame with one column per parameter and one row per point, which
:meth:`kirchhoff.Model.points` (or :func:`kirchhoff.dask.points` on a cluster) evaluates:

* :func:`full_factorial` — every combination of the given levels (the last parameter
  varies fastest, as ``itertools.product``);
* :func:`one_at_a_time` — the three-tier design of brake-variant studies: the nominal
  point, then each parameter alone at its low and at its high tier, the others nominal
  (1 + 2k points for k parameters);
* :func:`latin_hypercube` — n points, each parameter's range cut into n equal strata and
  every stratum used exactly once per parameter, the strata paired at random and each
  point placed uniformly within its stratum; ``seed`` makes it reproducible (numpy's
  PCG64 generator).

A two-parameter full factorial is also what :meth:`kirchhoff.Model.sweep` computes, but a
sweep continues each equilibrium along its lines and tracks the modes by shape; design
points are solved each on its own.
"""

from __future__ import annotations

import itertools
from typing import Mapping, Sequence, Tuple

import numpy as np

from . import _pandas

__all__ = ["full_factorial", "one_at_a_time", "latin_hypercube"]


def full_factorial(levels: Mapping[str, Sequence[float]]):
    """Every combination of ``levels`` (parameter → its values)."""
    names = list(levels)
    if not names:
        raise ValueError("full_factorial: no parameters")
    values = [[float(v) for v in levels[n]] for n in names]
    for n, v in zip(names, values):
        if not v:
            raise ValueError(f"full_factorial: parameter {n!r} has no levels")
    rows = list(itertools.product(*values))
    return _pandas().DataFrame(rows, columns=names)


def one_at_a_time(tiers: Mapping[str, Tuple[float, float, float]]):
    """The three-tier one-at-a-time design. ``tiers`` maps each parameter to its
    (low, nominal, high) values. Row 0 is the nominal point; then, for each parameter in
    order, the point with it low and the point with it high, the others nominal. A column
    ``tier`` names each row (``nominal``, ``NAME:low``, ``NAME:high``)."""
    names = list(tiers)
    if not names:
        raise ValueError("one_at_a_time: no parameters")
    for n in names:
        if len(tiers[n]) != 3:
            raise ValueError(f"one_at_a_time: {n!r} needs (low, nominal, high)")
    nominal = {n: float(tiers[n][1]) for n in names}
    rows = [dict(nominal)]
    labels = ["nominal"]
    for n in names:
        for tier, k in (("low", 0), ("high", 2)):
            row = dict(nominal)
            row[n] = float(tiers[n][k])
            rows.append(row)
            labels.append(f"{n}:{tier}")
    df = _pandas().DataFrame(rows, columns=names)
    df.insert(0, "tier", labels)
    return df


def latin_hypercube(ranges: Mapping[str, Tuple[float, float]], n: int, seed: int):
    """``n`` Latin-hypercube points over ``ranges`` (parameter → (low, high)), reproducible
    from ``seed``."""
    names = list(ranges)
    if not names:
        raise ValueError("latin_hypercube: no parameters")
    if int(n) < 1:
        raise ValueError("latin_hypercube: n must be at least 1")
    n = int(n)
    rng = np.random.default_rng(seed)
    cols = {}
    for name in names:
        lo, hi = (float(x) for x in ranges[name])
        if not hi > lo:
            raise ValueError(f"latin_hypercube: {name!r} needs low < high, got ({lo}, {hi})")
        strata = rng.permutation(n)
        u = (strata + rng.random(n)) / n
        cols[name] = lo + u * (hi - lo)
    return _pandas().DataFrame(cols, columns=names)
