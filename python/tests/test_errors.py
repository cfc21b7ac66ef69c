"""Bad input from Python raises the documented exception, with its location as
attributes, and nothing panics across the FFI boundary.

Every malformed fixture under tests/fixtures (errors/, catalogue/, failures/) goes through
`Model.load` and, when it loads, `simulate`. Each call either succeeds or raises one of the
package's exceptions; pyo3's PanicException (a Rust panic caught at the boundary) is a
BaseException and not a KirchhoffError, so it fails the test as the bug it would be."""

import json
from pathlib import Path

import pytest

import kirchhoff as kh

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = sorted(
    p
    for folder in ("errors", "catalogue", "failures")
    for p in (ROOT / "tests" / "fixtures" / folder).glob("*.json")
)


def ours(exc: BaseException) -> bool:
    return isinstance(exc, kh.KirchhoffError) and type(exc).__module__.startswith("kirchhoff")


@pytest.mark.parametrize("path", FIXTURES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_issue15_malformed_fixtures_raise_our_exceptions(path):
    try:
        m = kh.Model.load(path)
    except BaseException as e:  # noqa: BLE001 - a panic must be seen, not let through
        assert ours(e), f"{path.name}: {type(e).__module__}.{type(e).__name__}: {e}"
        assert isinstance(e, (kh.NetlistError, kh.ModelError)), f"{path.name}: {type(e).__name__}"
        assert e.path is not None or isinstance(e, kh.ModelError), f"{path.name}: no path: {e}"
        return
    try:
        # a bounded run: the fixtures that load are meant to fail in the solve, or pass
        m.simulate(t_end=None if "t_end" in json.dumps(json.loads(path.read_text()).get("experiment", {})) else 0.01)
    except BaseException as e:  # noqa: BLE001
        assert ours(e), f"{path.name}: {type(e).__module__}.{type(e).__name__}: {e}"


def test_issue15_netlist_error_has_the_json_path(root):
    with pytest.raises(kh.NetlistError) as e:
        kh.Model.load(root / "tests/fixtures/errors/unparsable_unit.json")
    assert e.value.path and e.value.path.startswith("components.")
    assert e.value.component is not None
    assert e.value.path in str(e.value)


def test_issue15_invalid_json_text():
    with pytest.raises(kh.NetlistError) as e:
        kh.Model.from_json('{"format": "kirchhoff/1", "name": "x",}', path="inline.json")
    assert "invalid JSON" in str(e.value) and e.value.path == "inline.json"


def test_issue15_unknown_type_is_a_netlist_or_model_error(root):
    with pytest.raises((kh.NetlistError, kh.ModelError)) as e:
        kh.Model.load(root / "tests/fixtures/errors/unknown_type.json")
    assert "unknown component type" in str(e.value)
    assert e.value.path


def test_issue15_bad_keywords_raise_setting_errors(root):
    m = kh.Model.load(root / "models/examples/mass_spring.json")
    with pytest.raises(kh.SettingError) as e:
        m.simulate(t_end=-1.0)
    assert e.value.path == "t_end" and "positive time" in str(e.value)
    with pytest.raises(kh.SettingError) as e:
        m.simulate(solver="rk4")
    assert e.value.path == "solver"
    with pytest.raises(kh.SettingError) as e:
        m.simulate(set={"k": "2 kg"})
    assert e.value.path == 'set["k"]' and "dimension" in str(e.value)
    with pytest.raises(kh.SettingError):
        m.simulate(initial="steady")
    with pytest.raises(kh.ModelError) as e:
        m.simulate(set={"spring.kk": 1.0})
    assert e.value.component == "spring"
    with pytest.raises(kh.ModelError) as e:
        m.simulate(outputs=["mass.q"])
    assert e.value.path == "outputs"


def test_issue15_numerical_failure_has_the_time_and_the_rows_so_far(root):
    """tests/fixtures/catalogue/nan_output.json: an output becomes NaN at t = 6 ms (the
    first row past 5 ms); the rows before it come with the error."""
    m = kh.Model.load(root / "tests/fixtures/catalogue/nan_output.json")
    with pytest.raises(kh.NumericalError) as e:
        m.simulate()
    assert e.value.time == pytest.approx(0.006, abs=1e-9)
    partial = e.value.partial
    assert list(partial["time"]) == pytest.approx([0.0, 0.001, 0.002, 0.003, 0.004, 0.005])
    assert len(partial["columns"][1]) == len(partial["time"])


def test_issue15_step_failure_has_the_time(root):
    m = kh.Model.load(root / "tests/fixtures/catalogue/blow_up.json")
    with pytest.raises(kh.NumericalError) as e:
        m.simulate()
    assert e.value.time is not None and 0.0 < e.value.time < 0.001
    assert "integration step failed" in str(e.value)
