//! `kirchhoff._native`: the Python extension over the simulation and analysis crates.
//!
//! A thin shell: keyword arguments become the library's typed requests, results become
//! numpy arrays and plain dicts (the `kirchhoff` package turns those into classes and pandas
//! frames), errors become the exceptions of [`errors`]. Every solve runs with the GIL
//! released, on a worker thread, while the calling thread checks for Ctrl-C every 100 ms and
//! sets the solve's interrupt flag when one arrives; the run then stops within a step and the
//! `KeyboardInterrupt` is raised. Nothing in here panics on bad input; a panic would be
//! turned into Python's `PanicException` by pyo3, which the tests count as a bug.

// The library's errors carry their location in the user's terms; they are built once, on
// the way out, so their size does not matter.
#![allow(clippy::result_large_err)]

mod convert;
mod errors;
mod model;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// The component library: one dict per type (`type`, `summary`, `ports`, `params`,
/// `variables`), as `kirchhoff library --json` lists it.
#[pyfunction]
fn library(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let out = PyList::empty(py);
    for c in kirchhoff_components::registry() {
        let s = c.spec();
        let d = PyDict::new(py);
        d.set_item("type", s.type_name)?;
        d.set_item("summary", s.summary)?;
        let ports = PyList::empty(py);
        for p in s.ports {
            let e = PyDict::new(py);
            e.set_item("name", p.name)?;
            e.set_item("domain", p.domain.name())?;
            e.set_item("optional", p.optional)?;
            ports.append(e)?;
        }
        d.set_item("ports", ports)?;
        let params = PyList::empty(py);
        for p in s.params {
            let e = PyDict::new(py);
            e.set_item("name", p.name)?;
            e.set_item("unit", p.dim.to_string())?;
            e.set_item("default", format!("{:?}", p.default))?;
            e.set_item("doc", p.doc)?;
            params.append(e)?;
        }
        d.set_item("params", params)?;
        let vars = PyList::empty(py);
        for v in s.vars {
            let e = PyDict::new(py);
            e.set_item("name", v.name)?;
            e.set_item("unit", v.dim.to_string())?;
            e.set_item("state", v.state)?;
            vars.append(e)?;
        }
        d.set_item("variables", vars)?;
        out.append(d)?;
    }
    Ok(out)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<model::Model>()?;
    m.add_function(wrap_pyfunction!(library, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
