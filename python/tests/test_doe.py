"""The design-of-experiments helpers make the point sets they promise, and design points
evaluate as single sweep points do."""

import numpy as np
import pytest

import kirchhoff as kh
from kirchhoff import doe


def test_issue15_full_factorial_is_every_combination():
    d = doe.full_factorial({"a": [1, 2, 3], "b": [10, 20]})
    assert list(d.columns) == ["a", "b"]
    assert d.values.tolist() == [[1, 10], [1, 20], [2, 10], [2, 20], [3, 10], [3, 20]]


def test_issue15_three_tier_one_at_a_time():
    d = doe.one_at_a_time({"k": (1.0, 2.0, 3.0), "m": (0.5, 1.0, 2.0)})
    assert list(d["tier"]) == ["nominal", "k:low", "k:high", "m:low", "m:high"]
    assert d[["k", "m"]].values.tolist() == [[2, 1], [1, 1], [3, 1], [2, 0.5], [2, 2]]


def test_issue15_latin_hypercube_uses_each_stratum_once_and_is_reproducible():
    ranges = {"mu": (0.1, 0.5), "k": (1e3, 5e3)}
    a = doe.latin_hypercube(ranges, n=20, seed=3)
    b = doe.latin_hypercube(ranges, n=20, seed=3)
    c = doe.latin_hypercube(ranges, n=20, seed=4)
    assert a.equals(b) and not a.equals(c)
    for name, (lo, hi) in ranges.items():
        strata = np.floor((a[name].to_numpy() - lo) / (hi - lo) * 20).astype(int)
        assert sorted(strata) == list(range(20)), name
    with pytest.raises(ValueError):
        doe.latin_hypercube({"mu": (0.5, 0.1)}, n=3, seed=0)


def test_issue15_design_points_are_the_modes_at_each_point(root):
    """A design point's modes are the modes of the model with those parameters: the
    undamped Hoffmann oscillator at mu = 0 has the eigenfrequencies of its 2 × 2 stiffness
    matrix K = [[k11, k12], [k12, k22 + k3]] (m = 1 kg)."""
    m = kh.Model.load(root / "models/friction/hoffmann_2dof.json")
    design = doe.full_factorial({"mu": [0.0, 0.2], "c": [0.0]})
    df = m.points(design)
    at0 = df[df["point"] == 0].sort_values("freq_hz")
    k = np.array([[18e3, -3e3], [-3e3, 20e3]])
    f = np.sqrt(np.linalg.eigvalsh(k)) / (2 * np.pi)
    assert at0["freq_hz"].to_numpy() == pytest.approx(f, rel=1e-9)
    modes = m.modes(set={"mu": 0.2, "c": 0.0}).table
    at1 = df[df["point"] == 1]
    assert at1["freq_hz"].to_numpy() == pytest.approx(modes["freq_hz"].to_numpy(), rel=1e-6)
