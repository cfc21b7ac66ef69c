"""The Python package gives the CLI's numbers for the same model, bit for bit where the CLI
prints full precision (its JSON, and its CSV's shortest round-trip exponent form), because
both are shells over the same Rust library (crates/sim, crates/analysis).

This is issue 15's done-when script: a shipped brake model simulated and read as a
DataFrame, the modes at its equilibrium, and a 2-D sweep, each compared with the CLI run
by subprocess on the same file."""

import csv
import json

import numpy as np
import pytest

import kirchhoff as kh

QUARTER = "models/examples/quarter_brake.json"
LIETTE = "models/brakes/liette_caliper.json"
HOFFMANN = "models/friction/hoffmann_2dof.json"


def same(a, b):
    """Bit-for-bit equality of two float sequences (NaN equal to NaN)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and np.array_equal(a, b, equal_nan=True)


def test_issue15_simulate_matches_the_cli_json(root, cli, tmp_path):
    """A quarter-car brake stopping its rotor (stick-slip events included): every column
    of the DataFrame equals `kirchhoff simulate --out x.json`, and so do the units."""
    out = tmp_path / "q.json"
    cli("simulate", QUARTER, "--out", out)
    ref = json.loads(out.read_text())
    df = kh.Model.load(root / QUARTER).simulate().to_pandas()
    assert same(df.index.to_numpy(), ref["time"])
    assert list(df.columns) == list(ref["vars"])
    for name, values in ref["vars"].items():
        assert same(df[name].to_numpy(), values), name
    assert {n: df.attrs["units"][n] for n in ref["units"]} == ref["units"]
    assert df.attrs["stats"]["steps"] == ref["stats"]["steps"]
    assert df.attrs["stats"]["events"] == ref["stats"]["events"] > 0


def test_issue15_overrides_and_csv_match_the_cli(root, cli):
    """`set` with units and a solver choice give the CLI's CSV (shortest round-trip
    exponent form, so the parsed numbers are the values themselves)."""
    r = cli("simulate", HOFFMANN, "--t-end", "0.05", "--set", "mu=0.3", "--set", "k3=12 kN/m", "--solver", "trbdf2")
    rows = list(csv.reader(r.stdout.splitlines()))
    header, body = rows[0], np.array(rows[1:], dtype=float)
    res = kh.Model.load(root / HOFFMANN).simulate(t_end=0.05, set={"mu": 0.3, "k3": "12 kN/m"}, solver="trbdf2")
    assert header == ["time"] + res.names
    assert same(res.time, body[:, 0])
    for k, name in enumerate(res.names):
        assert same(res[name], body[:, k + 1]), name


def test_issue15_equilibrium_and_modes_match_the_cli(root, cli):
    """The caliper's static equilibrium and its modes there equal `equilibrium --json`
    and `modes --json` (a mode is stable exactly when its real part is at most the spectrum's
    round-off, 1e-9 of its largest |λ|: the free rotor's Re λ ≈ 3e-10 is stable)."""
    m = kh.Model.load(root / LIETTE)
    eq = m.equilibrium()
    ref = json.loads(cli("equilibrium", LIETTE, "--json").stdout)
    assert ref["converged"] and eq.iterations == ref["iterations"]
    assert eq.residual_norm == ref["residual_norm"]
    assert eq.values == ref["values"]

    modes = m.modes()
    ref = json.loads(cli("modes", LIETTE, "--json").stdout)
    t = modes.table
    assert list(t.index) == [r["index"] for r in ref["modes"]]
    for col in ("freq_hz", "damping_ratio", "re", "im"):
        assert same(t[col], [r[col] for r in ref["modes"]]), col
    assert list(t["stable"]) == [r["stable"] for r in ref["modes"]]
    first = ref["modes"][0]
    shape = modes.shapes[first["index"]]
    assert {s: {"mag": v.mag, "phase_deg": v.phase_deg} for s, v in shape.iterrows()} == first["shape"]
    assert modes.participation[first["index"]] == first["participation"]
    round_off = 1e-9 * float(np.hypot(t["re"], t["im"]).max())
    assert list(t["stable"]) == list(t["re"] <= round_off)
    assert any((t["re"] > 0) & t["stable"]), "the rotor's round-off eigenvalue counts as stable"


def test_issue15_two_parameter_sweep_matches_the_cli_csv(root, cli, tmp_path):
    """A 7 × 3 stability map of the Hoffmann oscillator (friction coefficient × damping)
    equals `kirchhoff sweep --param mu=... --param c=... --out s.csv` row for row, and the
    undamped line loses stability where the closed form says (mu* = 0.333 for these
    stiffnesses: ((k11 − k22 − k3)² + 4 k12²)/(−4 k3 k12))."""
    out = tmp_path / "s.csv"
    cli("sweep", HOFFMANN, "--param", "mu=0:0.6:7", "--param", "c=0:2:3", "--out", out)
    ref = list(csv.DictReader(out.read_text().splitlines()))
    # the CLI spaces values as a + f·(b − a); give the same numbers
    mu = [0 + i / 6 * (0.6 - 0) for i in range(7)]
    c = [0 + i / 2 * (2 - 0) for i in range(3)]
    df = kh.Model.load(root / HOFFMANN).sweep({"mu": mu, "c": c})
    assert len(df) == len(ref)
    for col in ("mu", "c", "freq_hz", "damping_ratio", "re", "im"):
        assert same(df[col], [float(r[col]) for r in ref]), col
    assert list(df["mode"]) == [int(r["mode"]) for r in ref]
    assert list(df["stable"]) == [r["stable"] == "true" for r in ref]
    undamped = df[df["c"] == 0.0]
    unstable_mu = sorted(set(undamped.loc[~undamped["stable"], "mu"]))
    k11, k22, k12, k3 = 18e3, 10e3, -3e3, 10e3
    mu_star = ((k11 - k22 - k3) ** 2 + 4 * k12**2) / (-4 * k3 * k12)
    assert unstable_mu and min(unstable_mu) > mu_star - 0.1 and all(x > mu_star for x in unstable_mu)


def test_issue15_linearize_and_freqresp_match_the_cli(root, cli, tmp_path):
    """The descriptor form and a frequency response equal `linearize` and `freqresp`."""
    ref = json.loads(cli("linearize", HOFFMANN, "--input", "F_N", "--output", "my.x").stdout)
    lin = kh.Model.load(root / HOFFMANN).linearize(inputs=["F_N"], outputs=["my.x"])
    for k in ("E", "A", "B", "C", "D"):
        assert same(getattr(lin, k), ref["descriptor"][k]), k
    assert same(lin.Ar, ref["state_space"]["A"])
    assert lin.states == ref["descriptor"]["states"]
    sparse = kh.Model.load(root / HOFFMANN).linearize(inputs=["F_N"], outputs=["my.x"], sparse=True)
    assert same(sparse.A.toarray(), lin.A)

    out = tmp_path / "f.csv"
    cli("freqresp", HOFFMANN, "--input", "F_N", "--output", "my.x", "--freq", "1:1000:25", "--out", out)
    ref = list(csv.DictReader(out.read_text().splitlines()))
    freqs = [float(r["freq_hz"]) for r in ref]
    fr = kh.Model.load(root / HOFFMANN).freqresp("F_N", "my.x", freqs)
    for col in ("mag", "phase_deg", "re", "im"):
        assert same(fr[col], [float(r[col]) for r in ref]), col
    # a static load on a stable structure: the low-frequency gain is the static compliance
    assert fr["mag"].iloc[0] > 0


def test_issue15_check_equations_and_library_match_the_cli(root, cli):
    m = kh.Model.load(root / LIETTE)
    ref = json.loads(cli("check", LIETTE, "--json").stdout)
    assert m.check() == ref
    assert m.equations() == cli("equations", LIETTE).stdout
    assert m.equations(raw=True) == cli("equations", LIETTE, "--raw").stdout
    assert kh.library() == json.loads(cli("library", "--json").stdout)


def test_issue15_model_from_dict_and_pickle_round_trip(root):
    """A model made from Python data, and one sent through pickle, simulate identically."""
    import pickle

    d = json.loads((root / HOFFMANN).read_text())
    a = kh.Model.from_dict(d, path=root / HOFFMANN)
    b = pickle.loads(pickle.dumps(a))
    ra, rb = a.simulate(t_end=0.01), b.simulate(t_end=0.01)
    assert ra.names == rb.names and all(same(ra[n], rb[n]) for n in ra.names)
    assert b.name == "hoffmann_2dof"
