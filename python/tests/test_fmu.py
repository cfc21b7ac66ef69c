"""Issue 16: Kirchhoff models exported as FMUs (`kirchhoff fmu`), checked by FMPy.

The reference is always `kirchhoff simulate` of the same model: an FMU run in FMPy, either
Co-Simulation (Kirchhoff's own solver stepping between communication points) or Model
Exchange (FMPy's CVode integrating the FMU's derivatives), must give the same trajectories
within the model's tolerance. The FMU library is the release cdylib that tools/test-all.sh
builds (target/release/libkirchhoff_fmu.so, or $KIRCHHOFF_FMU_LIB).
"""

import csv
import os
import shutil
from ctypes import byref
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import extract, read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import (  # noqa: E402
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.validation import validate_fmu  # noqa: E402

from conftest import ROOT  # noqa: E402

OSCILLATOR = "models/msl/Translational_Oscillator.json"
LINE = "models/hydraulic/brake_line_rcr.json"
CALIPER = "models/brakes/liette_caliper.json"
WHIRL = "models/brakes/sinou_whirl.json"


@pytest.fixture(scope="session")
def fmu_library() -> Path:
    env = os.environ.get("KIRCHHOFF_FMU_LIB")
    lib = Path(env) if env else ROOT / "target" / "release" / "libkirchhoff_fmu.so"
    if not lib.exists():
        pytest.fail(f"no FMU library at {lib}: cargo build --release -p kirchhoff-fmu")
    return lib


@pytest.fixture()
def export(cli, fmu_library, tmp_path):
    """`kirchhoff fmu MODEL --out X.fmu [flags]`; returns the FMU's path."""

    def run(model, *flags, name="model.fmu"):
        out = tmp_path / name
        cli("fmu", model, "--out", out, "--library", fmu_library, *flags)
        return out

    return run


@pytest.fixture()
def reference(cli, tmp_path):
    """`kirchhoff simulate MODEL [flags]` read back: {column: array}, 'time' included."""

    def run(model, *flags):
        out = tmp_path / "reference.csv"
        cli("simulate", model, "--out", out, *flags)
        with open(out, newline="") as f:
            rows = list(csv.reader(f))
        header = [h.split(" ")[0].split("[")[0] for h in rows[0]]
        data = np.array([[float(v) for v in r] for r in rows[1:]])
        return {h: data[:, k] for k, h in enumerate(header)}

    return run


def on_grid(columns, dt):
    """The rows at multiples of the output interval, without the event rows: an event
    instant is recorded twice (left and right limits) and only where the run met it, so
    `simulate` and an FMU run have different event rows but the same grid rows."""
    t = columns["time"]
    grid = np.abs(t / dt - np.round(t / dt)) < 1e-6
    values, counts = np.unique(t, return_counts=True)
    keep = grid & ~np.isin(t, values[counts > 1])
    return {n: np.asarray(columns[n])[keep] for n in columns}


def worst(fmu_result, ref, name, dt):
    """Largest difference of a column at the common output times (no interpolation, whose
    own error would swamp the solvers' differences)."""
    a = on_grid({n: fmu_result[n] for n in fmu_result.dtype.names}, dt)
    b = on_grid(ref, dt)
    ka, kb = (np.round(x["time"] / dt).astype(int) for x in (a, b))
    common, ia, ib = np.intersect1d(ka, kb, return_indices=True)
    assert len(common) >= 0.99 * len(kb), "the output grids differ"
    return float(np.max(np.abs(a[name][ia] - b[name][ib])))


def test_issue16_fmus_validate_clean(export):
    """FMPy's validator (schema, variable names, model structure, start values, causality and
    variability, units) reports no problem for the oscillator and the hydraulic line."""
    for model in (OSCILLATOR, LINE, CALIPER, WHIRL):
        fmu = export(model, name=Path(model).stem + ".fmu")
        assert validate_fmu(str(fmu)) == [], model
        md = read_model_description(str(fmu))
        assert md.modelExchange is not None and md.coSimulation is not None
        assert md.numberOfEventIndicators >= 0


def test_issue16_oscillator_co_simulation_matches_simulate(export, reference):
    """Co-Simulation runs Kirchhoff's own solver between communication points, so the
    trajectory is `kirchhoff simulate`'s up to the solver restarting at each point (every
    0.5 ms): measured 1.6e-8 m in x (|x| ~ 0.5 m, the resonant swing ~5 mm) and 1.5e-6 m/s
    in v (swing ~0.5 m/s), a few times the model's rtol 1e-8."""
    fmu = export(OSCILLATOR)
    ref = reference(OSCILLATOR)
    r = simulate_fmu(str(fmu), fmi_type="CoSimulation", output_interval=5e-4,
                     output=["mass1.x", "mass1.v", "damper1.s_rel"])
    assert r["time"][-1] == pytest.approx(1.0)
    dx = worst(r, ref, "mass1.x", 5e-4)
    dv = worst(r, ref, "mass1.v", 5e-4)
    print(f"oscillator CS: |dx| <= {dx:.3e} m, |dv| <= {dv:.3e} m/s")
    assert dx < 1e-7 and dv < 1e-5


def test_issue16_oscillator_model_exchange_matches_simulate(export, reference):
    """Model Exchange: FMPy's CVode integrates the FMU's derivatives; at rtol 1e-8 the
    positions agree with Kirchhoff's ESDIRK34 within 2.4e-7 m measured (5e-5 of the ~5 mm
    swing: two different integrators, each within its own error estimate)."""
    fmu = export(OSCILLATOR, "--kind", "me")
    ref = reference(OSCILLATOR)
    r = simulate_fmu(str(fmu), fmi_type="ModelExchange", solver="CVode",
                     relative_tolerance=1e-8, output_interval=5e-4,
                     output=["mass1.x", "mass1.v"])
    dx = worst(r, ref, "mass1.x", 5e-4)
    print(f"oscillator ME: |dx| <= {dx:.3e} m")
    assert dx < 2e-6


def test_issue16_line_matches_simulate(export, reference):
    """The R-C-R brake line (Liette 2009): the caliper pressure rises to p_max = 100 bar;
    both interfaces follow `kirchhoff simulate` within a few times its rtol 1e-6 of 100 bar:
    measured 12 Pa (Co-Simulation) and 31 Pa (Model Exchange, CVode)."""
    fmu = export(LINE)
    ref = reference(LINE)
    for kind in ("CoSimulation", "ModelExchange"):
        r = simulate_fmu(str(fmu), fmi_type=kind, relative_tolerance=1e-6,
                         output_interval=2.5e-4, output=["caliper.p"])
        dp = worst(r, ref, "caliper.p", 2.5e-4)
        print(f"line {kind}: |dp| <= {dp:.3e} Pa of {ref['caliper.p'].max():.4e} Pa")
        assert r["caliper.p"][-1] == pytest.approx(1e7, rel=1e-3)
        assert dp < 2e2, kind


def test_issue16_caliper_events_match_simulate(export, reference):
    """The liette caliper (stick-slip of the pads on the disc, the seal's hysteresis: 8
    relations, events from the first instant): Co-Simulation handles the events inside its
    steps with Kirchhoff's runtime, Model Exchange in FMPy's event loop. Measured against
    `simulate` at the 1 ms grid: CS 1.0e-8 rad/s in the disc speed (range 29 rad/s) and
    8 Pa in the chamber pressure (range 5.3 MPa); ME (CVode, rtol 1e-6) 2.9e-6 rad/s and
    526 Pa (1e-4 of the range, where an event is located by a different integrator)."""
    fmu = export(CALIPER)
    ref = reference(CALIPER)
    limits = {"CoSimulation": (1e-6, 1e2), "ModelExchange": (3e-5, 5e3)}
    for kind, (dw, dp) in limits.items():
        r = simulate_fmu(str(fmu), fmi_type=kind, relative_tolerance=1e-6,
                         output_interval=1e-3, output=["rotor.w", "chamber.p"])
        w, p = worst(r, ref, "rotor.w", 1e-3), worst(r, ref, "chamber.p", 1e-3)
        print(f"caliper {kind}: |dw| <= {w:.3e} rad/s, |dp| <= {p:.3e} Pa")
        assert w < dw and p < dp, kind


def test_issue16_whirl_runs_in_both_interfaces(export, reference):
    """The sinou whirl model (30 states, a rotating disc) starts at its steady sliding
    state and stays there; both interfaces reproduce `simulate`'s (numerically zero)
    displacements."""
    fmu = export(WHIRL)
    ref = reference(WHIRL)
    for kind in ("CoSimulation", "ModelExchange"):
        r = simulate_fmu(str(fmu), fmi_type=kind, output_interval=5e-4, output=["xs.x", "xr.x"])
        assert r["time"][-1] == pytest.approx(0.05)
        assert worst(r, ref, "xs.x", 5e-4) < 1e-12, kind


def test_issue16_start_values_act_as_set(export, reference):
    """Two parameters changed through FMPy's start values change the trajectory exactly as
    `--set` does: a stiffer spring and a heavier mass (ω = 115 rad/s) move the oscillator
    off the 100 rad/s drive, 4.8 mm away from the base run; the FMU follows the `--set` run
    within 3e-9 m measured."""
    fmu = export(OSCILLATOR)
    flags = ["--set", "spring1.k=20000", "--set", "mass1.m=1.5"]
    ref = reference(OSCILLATOR, *flags)
    base = reference(OSCILLATOR)
    r = simulate_fmu(str(fmu), fmi_type="CoSimulation", output_interval=5e-4,
                     start_values={"spring1.k": 2e4, "mass1.m": 1.5}, output=["mass1.x"])
    moved = float(np.max(np.abs(base["mass1.x"] - ref["mass1.x"])))
    same = worst(r, ref, "mass1.x", 5e-4)
    print(f"start values: |dx| <= {same:.3e} m vs the overrides, {moved:.3e} m off the base run")
    assert moved > 1e-3, "the overrides change the physics"
    assert same < 1e-7


def test_issue16_export_set_becomes_the_start_value(export):
    """`kirchhoff fmu --set` writes the override as the parameter's start value."""
    fmu = export(OSCILLATOR, "--set", "spring1.k=20 kN/m")
    md = read_model_description(str(fmu))
    k = next(v for v in md.modelVariables if v.name == "spring1.k")
    assert float(k.start) == 2e4 and k.causality == "parameter" and k.unit == "N/m"


class Log:
    """An FMI logger that keeps the messages (formatted by FMPy's printf proxy)."""

    def __init__(self):
        self.messages = []
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
        from fmpy.logging import addLoggerProxy

        addLoggerProxy(byref(self.callbacks))

    def _log(self, env, name, status, category, message):
        self.messages.append((status, message.decode()))

    def text(self):
        return "\n".join(m for _, m in self.messages)


def slave(fmu, tmp_path, log):
    md = read_model_description(str(fmu))
    d = extract(str(fmu), unzipdir=str(tmp_path / "unzipped"))
    s = FMU2Slave(guid=md.guid, unzipDirectory=d,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="x")
    return s, d


def test_issue16_bad_use_is_an_error_with_a_message(export, tmp_path):
    """Stepping before initialisation, an unknown value reference and a missing resources
    folder each return an error status and log why; nothing crashes the importer."""
    fmu = export(OSCILLATOR)
    log = Log()
    s, d = slave(fmu, tmp_path, log)
    s.instantiate(callbacks=log.callbacks)
    with pytest.raises(FMICallException):
        s.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
    assert "fmi2DoStep is not allowed before fmi2EnterInitializationMode" in log.text()
    with pytest.raises(FMICallException):
        s.getReal([99999])
    assert "value reference 99999 is not one of this FMU's" in log.text()
    assert all(status == 3 for status, _ in log.messages)
    s.freeInstance()

    shutil.rmtree(Path(d) / "resources")
    log2 = Log()
    s2 = FMU2Slave(guid=read_model_description(str(fmu)).guid, unzipDirectory=d,
                   modelIdentifier="Translational_Oscillator", instanceName="y")
    with pytest.raises(Exception, match="Failed to instantiate"):
        s2.instantiate(callbacks=log2.callbacks)
    assert "resources folder" in log2.text() and "model.json" in log2.text()


def test_issue16_instances_are_independent(export, tmp_path):
    """Two instances in one process: a parameter set on one does not reach the other. The
    mass on its spring (models/examples/mass_spring.json) released from 5 mm: with
    k = 10 kN/m (ω = 100 rad/s) it passes 0 at t = π/200 s, with k = 40 kN/m (ω = 200 rad/s)
    it is at −5 mm then, stepping both alternately."""
    fmu = export("models/examples/mass_spring.json")
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    d = extract(str(fmu), unzipdir=str(tmp_path / "u"))
    slaves = []
    for k in (1e4, 4e4):
        s = FMU2Slave(guid=md.guid, unzipDirectory=d,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=f"k{k}")
        s.instantiate()
        s.setReal([vr["k"]], [k])
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        slaves.append(s)
    t, h = 0.0, np.pi / 200 / 10
    for _ in range(10):
        for s in slaves:
            s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
    x = [s.getReal([vr["mass.x"]])[0] for s in slaves]
    for s in slaves:
        s.terminate()
        s.freeInstance()
    # the model's rtol 1e-8 on 5 mm, over ten solver restarts
    assert abs(x[0]) < 1e-8 and abs(x[1] + 5e-3) < 1e-8, x
