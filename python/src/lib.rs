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

/// The built-in component library as the JSON text of `kirchhoff library --json` (the
/// package parses it: one dict per type, the same as the CLI's).
#[pyfunction]
fn library() -> String {
    let lib = kirchhoff_components::Library::builtin();
    serde_json::Value::Array(kirchhoff_sim::library_json(lib)).to_string()
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<model::Model>()?;
    m.add_function(wrap_pyfunction!(library, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
