//! # kirchhoff-analysis — operating points and linear analysis
//!
//! Pipeline position: after flattening, beside the transient solver. It
//! takes a [`kirchhoff_flatten::Dae`] and finds static equilibria (Newton
//! with line search on the exact Jacobian, Newton-homotopy continuation when
//! a direct solve fails), linearises at an operating point (the algebraic
//! part eliminated by a Schur complement), and computes modes: eigenvalues
//! and eigenvectors of the balanced state matrix (raw physical Jacobians
//! span twenty orders of magnitude; unbalanced, eigen-solvers return
//! spurious modes — DESIGN.md).
//!
//! It must not depend on the netlist, component library, solver or CLI
//! crates.
// Flattening errors pass through unchanged (cold path; their size does not matter).
#![allow(clippy::result_large_err)]

mod balance;
mod equilibrium;
mod freqresp;
mod linear;
mod modes;
pub mod orbit;
mod sweep;

pub use balance::balance;
pub use equilibrium::{equilibrium, Equilibrium, EquilibriumOptions};
pub use freqresp::{descriptor, frequency_response, Descriptor, ResponsePoint};
pub use linear::{dense_jacobian, ignorable_states, linearize, Linearization};
pub use modes::{modes, round_off, Mode, ShapeEntry};
pub use sweep::{
    params_with, point, point_at, refine_hopf, refine_hopf_with, sweep_grid, sweep_grid_until,
    sweep_grid_with, sweep_line, sweep_line_until, sweep_line_with, Hopf, StartState, SweepPoint,
    SweepStart,
};

/// Failures of the analyses, in the user's terms.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    #[error(
        "no static equilibrium found: after {iterations} Newton iterations the largest scaled residual is {residual:.3e}; worst equations: {}",
        worst.iter().map(|(n, r)| format!("{n} ({r:.3e})")).collect::<Vec<_>>().join(", ")
    )]
    NoEquilibrium {
        iterations: usize,
        residual: f64,
        worst: Vec<(String, f64)>,
    },
    #[error("the algebraic part is singular at the operating point (unknowns {unknowns}); the model has no unique linearisation there")]
    SingularAlgebraic { unknowns: String },
    #[error("the eigenvalue computation failed: {message}")]
    Eigen { message: String },
    #[error("{what} is not finite at the operating point (in {equations}): a parameter makes the model singular there (a zero or vanishingly small mass, volume or stiffness?)")]
    NonFinite { what: String, equations: String },
    #[error("the algebraic unknowns ({unknowns}) could not be solved for along the orbit (Newton did not converge in 50 iterations)")]
    OrbitAlgebraic { unknowns: String },
    #[error("the derivatives of the states are not finite along the orbit (states {states})")]
    OrbitNonFinite { states: String },
    #[error(
        "the orbit integration failed at t = {t:.6e} s after the start of the period: {cause}"
    )]
    OrbitIntegration { t: f64, cause: String },
    #[error("the flow did not return to its start's hyperplane within {horizon} s: no period estimate (give the period, or a longer horizon)")]
    NoReturn { horizon: f64 },
    #[error("the shooting Newton matrix is singular at iteration {iteration} (a second multiplier 1: a conserved quantity, or not an isolated orbit)")]
    OrbitSingular { iteration: usize },
    #[error("no periodic orbit found: after {iterations} Newton iterations the largest scaled mismatch |x(T) - x(0)|/nominal is {residual:.3e}")]
    NoOrbit { iterations: usize, residual: f64 },
    #[error("the state matrix has no oscillatory eigenvalue pair: not a Hopf point")]
    NoOscillatoryPair,
}
