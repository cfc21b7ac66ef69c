//! # kirchhoff-fmu — Kirchhoff models as FMUs
//!
//! Pipeline position: a shell over kirchhoff-sim, like the CLI and the Python package.
//! Two halves in one crate:
//!
//! * the **exporter** ([`export_fmu`], an rlib for the CLI's `kirchhoff fmu`): writes the
//!   archive — `modelDescription.xml` (FMI 2.0; parameters, variables, states and their
//!   derivatives, units, a GUID derived from the model text), the shared library under
//!   `binaries/linux64/`, and the netlist with the export's overrides under `resources/`;
//! * the **FMU library** (the cdylib, `libkirchhoff_fmu.so`): the FMI 2.0 C API
//!   ([`fmi2`]) over one [`instance::Instance`] per `fmi2Instantiate`, which reads and
//!   flattens the model from the resources folder and runs it on the hybrid runtime of
//!   kirchhoff-sim: Co-Simulation with Kirchhoff's own solver, Model Exchange with the
//!   importer's integrator.
//!
//! The user's guide is docs/fmi.md.

mod bundle;
mod description;
mod error;
mod export;
pub mod fmi2;
pub mod instance;
mod variables;

pub use error::FmuError;
pub use export::{default_library, export_fmu, ExportOptions, ExportReport, FmuKind, LIBRARY_FILE};
pub use variables::{Exposed, ParamVar, Ref, Var};
