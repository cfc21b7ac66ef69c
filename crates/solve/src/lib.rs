//! Transient analysis for Kirchhoff.
//!
//! This crate is the transient-analysis stage of the pipeline. It takes a flattened,
//! semi-explicit index-1 DAE through the [`DaeSystem`] trait
//!
//! ```text
//! rows 0..n_diff :  y_i' = f_i(t, y)     (mass 1, differential)
//! rows n_diff..n :  0    = g_i(t, y)     (mass 0, algebraic)
//! ```
//!
//! and integrates it in time with [diffsol](https://github.com/martinjrobins/diffsol)'s implicit
//! solvers (ESDIRK34 by default, TR-BDF2, or BDF). The system is handed to diffsol through its
//! equation traits, implemented here, so diffsol gets the exact Jacobian values and the exact
//! structural sparsity pattern the system declares (no sparsity detection by NaN propagation).
//! Small systems use dense `nalgebra` LU, larger ones `faer`'s sparse LU
//! (see [`LinearAlgebra`]).
//!
//! On top of the integrator the crate provides what a lumped-parameter simulator needs:
//! consistent initialisation of the algebraic unknowns ([`consistent_initial`]), output at a
//! fixed interval by interpolation, time events and state events (zero crossings) with
//! re-initialisation and restart, protection against chattering, and structured errors that
//! name the offending states.
//!
//! It deliberately knows nothing about netlists, components or flattening: those crates depend
//! on this one and implement [`DaeSystem`] for their flattened systems.
//!
//! # Entry points
//!
//! - [`simulate`]: integrate from `opts.t_start` to `opts.t_end`.
//! - [`consistent_initial`]: Newton solve of the algebraic rows for the algebraic unknowns.
//!
//! # Events and restarts
//!
//! A segment of integration runs one diffsol solver up to the next stop: the next time event
//! ([`DaeSystem::next_time_event`]) or `t_end`. At a time event the solver state is exactly at
//! the event time; at a state event (a root of [`DaeSystem::roots`] changing sign) the state is
//! moved back to the located root. Then [`DaeSystem::handle_event`] is called. If it reports a
//! change, the algebraic part is made consistent again and a fresh solver is started from the
//! right-limit state (order one, new step size, new Jacobian); if not, the same solver simply
//! continues. A root that just fired and that the new dynamics carry back to the side it came
//! from (a bounce) reports that side at the restart instant, so its return from zero is not
//! mistaken for a new crossing; every later evaluation is the true value. A root that switches
//! the continuous equations ([`DaeSystem::root_switches_dynamics`]) and turns back although no
//! state jumped and the old equations carried it across is a sliding mode
//! ([`SolveError::SlidingMode`]). More than a few events at the same instant are reported as
//! [`SolveError::Chattering`].

mod backend;
mod driver;
mod equations;
mod error;
mod initial;
mod options;
mod solution;
mod structure;
mod system;

pub use driver::{simulate, simulate_keeping, Failed};
pub use error::{EventError, NewtonFailure, SolveError};
pub use initial::{consistent_initial, NewtonInfo};
pub use options::{LinearAlgebra, Method, ParseOptionError, SolverOptions, DENSE_MAX_STATES};
pub use solution::{EventRecord, Solution, SolverStats};
pub use system::DaeSystem;
