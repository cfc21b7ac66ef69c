//! Rust results as Python objects: numpy arrays for numbers (the vectors moved into the
//! arrays, not copied), dicts and lists for the rest. The `kirchhoff` Python package wraps
//! them in its classes and pandas frames.

use kirchhoff_analysis::Mode;
use nalgebra::DMatrix;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use kirchhoff_sim::SimResult;
use kirchhoff_solve::SolverStats;

/// A vector as a 1-D float64 array (the vector's buffer becomes the array's).
pub fn array(py: Python<'_>, v: Vec<f64>) -> Bound<'_, PyAny> {
    PyArray1::from_vec(py, v).into_any()
}

/// A matrix as a 2-D C-ordered float64 array.
pub fn matrix<'py>(py: Python<'py>, m: &DMatrix<f64>) -> PyResult<Bound<'py, PyAny>> {
    let (r, c) = (m.nrows(), m.ncols());
    let mut data = Vec::with_capacity(r * c);
    for i in 0..r {
        for j in 0..c {
            data.push(m[(i, j)]);
        }
    }
    Ok(PyArray1::from_vec(py, data).reshape([r, c])?.into_any())
}

pub fn stats_dict<'py>(py: Python<'py>, s: &SolverStats) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("steps", s.steps)?;
    d.set_item("rejected_steps", s.rejected_steps)?;
    d.set_item("error_test_failures", s.error_test_failures)?;
    d.set_item("nonlinear_failures", s.nonlinear_failures)?;
    d.set_item("newton_iterations", s.newton_iterations)?;
    d.set_item("rhs_evals", s.rhs_evals)?;
    d.set_item("jacobian_evals", s.jacobian_evals)?;
    d.set_item("lu_factorisations", s.lu_factorisations)?;
    d.set_item("root_evals", s.root_evals)?;
    d.set_item("events", s.events)?;
    d.set_item("restarts", s.restarts)?;
    d.set_item("output_rows_solved", s.output_rows_solved)?;
    d.set_item("output_rows_interpolated", s.output_rows_interpolated)?;
    d.set_item("wall_time_s", s.wall_time.as_secs_f64())?;
    Ok(d)
}

/// A transient's result: `time`, `names`, `units`, `columns` (arrays), `stats`, `events`.
pub fn result_dict(py: Python<'_>, r: SimResult) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("time", array(py, r.time))?;
    d.set_item("names", r.names)?;
    d.set_item("units", r.units)?;
    let cols = PyList::empty(py);
    for c in r.columns {
        cols.append(array(py, c))?;
    }
    d.set_item("columns", cols)?;
    d.set_item("stats", stats_dict(py, &r.stats)?)?;
    let events = PyList::empty(py);
    for e in &r.events {
        let ev = PyDict::new(py);
        ev.set_item("time", e.time)?;
        ev.set_item("roots", e.roots.clone())?;
        ev.set_item("time_event", e.time_event)?;
        events.append(ev)?;
    }
    d.set_item("events", events)?;
    Ok(d)
}

/// One mode as `modes --json` writes it (shape and participation as lists of pairs, in order).
pub fn mode_dict<'py>(py: Python<'py>, m: &Mode) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("index", m.index)?;
    d.set_item("freq_hz", m.freq_hz)?;
    d.set_item("damping_ratio", m.damping_ratio)?;
    d.set_item("re", m.re)?;
    d.set_item("im", m.im)?;
    d.set_item("stable", m.stable)?;
    let shape: Vec<(String, f64, f64)> = m
        .shape
        .iter()
        .map(|e| (e.name.clone(), e.mag, e.phase_deg))
        .collect();
    d.set_item("shape", shape)?;
    d.set_item("participation", m.participation.clone())?;
    Ok(d)
}
