"""The documented example script runs as it is (docs/python.md, python/examples)."""

import runpy
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_issue15_quickstart_example_runs(capsys):
    runpy.run_path(str(EXAMPLES / "quickstart.py"), run_name="__main__")
    out = capsys.readouterr().out
    # the friction oscillator's undamped line turns unstable above mu* = 1/3
    assert "first unstable mu" in out
    assert "rotor.w" in out
