"""Kirchhoff from Python in a dozen lines: a brake model's transient as a DataFrame, the
modes at its equilibrium, and a stability map. Run from the repository root:

    python python/examples/quickstart.py

(python/tests/test_example.py runs it.)"""

from pathlib import Path

import numpy as np

import kirchhoff as kh

ROOT = Path(__file__).resolve().parents[2]

# a quarter-car brake: the rotor is braked to a stop and the caliper rings on its bracket
brake = kh.Model.load(ROOT / "models/examples/quarter_brake.json")
print(brake.check())
df = brake.simulate().to_pandas()
print(df[["rotor.w", "brake.tau"]].describe())
print("units:", {c: df.attrs["units"][c] for c in ("rotor.w", "brake.tau")})

# the floating caliper of liette2009: modes at the static equilibrium under line pressure
caliper = kh.Model.load(ROOT / "models/brakes/liette_caliper.json")
modes = caliper.modes(max_freq=1000.0)
print(modes.table)

# the two-degree-of-freedom friction oscillator: where does mode coupling set in?
osc = kh.Model.load(ROOT / "models/friction/hoffmann_2dof.json")
grid = osc.sweep({"mu": np.linspace(0.0, 0.6, 13), "c": [0.0, 2.0, 5.0]})
unstable = grid[~grid["stable"]]
print(unstable.groupby("c")["mu"].min().rename("first unstable mu"))
