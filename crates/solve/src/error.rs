//! Errors of the transient analysis.

use std::fmt;

/// An error raised by a [`DaeSystem::handle_event`](crate::DaeSystem::handle_event)
/// implementation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("event `{event}` at t = {t}: {reason}")]
pub struct EventError {
    /// Time of the event.
    pub t: f64,
    /// Which event failed (a component or condition name).
    pub event: String,
    /// Why it failed.
    pub reason: String,
}

impl EventError {
    pub fn new(t: f64, event: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            t,
            event: event.into(),
            reason: reason.into(),
        }
    }
}

/// Why a Newton iteration on the algebraic equations stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NewtonFailure {
    /// The algebraic Jacobian block was numerically singular.
    Singular,
    /// The iteration limit was reached before the step became small enough.
    NotConverged,
    /// The line search found no step that decreases the residual.
    LineSearch,
    /// A residual or Jacobian evaluation produced NaN or infinity.
    NonFinite,
}

impl fmt::Display for NewtonFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            NewtonFailure::Singular => "singular algebraic Jacobian",
            NewtonFailure::NotConverged => "no convergence within the iteration limit",
            NewtonFailure::LineSearch => "line search found no decrease of the residual",
            NewtonFailure::NonFinite => "non-finite residual or Jacobian",
        })
    }
}

/// Errors of [`simulate`](crate::simulate) and [`consistent_initial`](crate::consistent_initial).
#[derive(Debug, Clone, thiserror::Error)]
pub enum SolveError {
    /// The integrator library failed internally (it panicked); reported, not passed on.
    #[error(
        "the integrator failed internally ({cause}); try another --solver or tighter tolerances"
    )]
    SolverPanic { cause: String },

    /// An option in [`SolverOptions`](crate::SolverOptions) is out of range.
    #[error("invalid solver option `{name}` = {value}: expected {expected}")]
    InvalidOption {
        name: &'static str,
        value: String,
        expected: &'static str,
    },

    /// The system's dimensions are inconsistent.
    #[error("invalid system: size {size}, {n_differential} differential states")]
    InvalidSystem { size: usize, n_differential: usize },

    /// The initial state vector has the wrong length.
    #[error("initial state has {found} entries, the system has {expected} states")]
    InitialStateSize { expected: usize, found: usize },

    /// A Jacobian pattern entry lies outside the system.
    #[error("Jacobian pattern entry ({row}, {col}) lies outside the {size} x {size} system")]
    PatternOutOfBounds { row: usize, col: usize, size: usize },

    /// A Jacobian pattern entry is listed twice.
    #[error("Jacobian pattern entry ({row}, {col}) is listed more than once")]
    PatternDuplicate { row: usize, col: usize },

    /// A nominal magnitude is not positive and finite.
    #[error("nominal magnitude of `{state}` is {value}; it must be positive and finite")]
    InvalidNominal { state: String, value: f64 },

    /// The sparsity structure cannot be nonsingular for any values: some equations cannot be
    /// matched to distinct unknowns.
    #[error(
        "structurally singular {part}: no unknown is left for the equations of {}",
        names(.equations)
    )]
    StructurallySingular {
        /// "Newton matrix" (the integrator's `M - h J`) or "algebraic block" (`dg/dz`).
        part: &'static str,
        /// Equations (named by the state of their row) left unmatched.
        equations: Vec<String>,
    },

    /// The Newton solve for consistent algebraic unknowns failed.
    #[error(
        "consistent initialisation at t = {t} failed after {iterations} iterations ({failure}); \
         scaled residual {residual:e}; largest residuals: {}",
        pairs(.worst)
    )]
    InitialNewton {
        t: f64,
        iterations: usize,
        failure: NewtonFailure,
        /// Largest row-scaled residual at the last iterate.
        residual: f64,
        /// Algebraic equations (named by their row's state) with the largest scaled residuals.
        worst: Vec<(String, f64)>,
    },

    /// diffsol could not complete a step.
    #[error(
        "integration step failed at t = {t} (h = {h:e}): {cause}; fastest-changing states: {}",
        pairs(.worst)
    )]
    StepFailed {
        /// Time of the last accepted step.
        t: f64,
        /// Step size being attempted.
        h: f64,
        /// diffsol's message.
        cause: String,
        /// States ranked by `|dy_i| h / (atol_i + rtol |y_i|)` at the last accepted step (non-finite
        /// derivatives first), with their values there.
        worst: Vec<(String, f64)>,
    },

    /// The step budget `max_steps` was used up.
    #[error("maximum number of steps ({steps}) reached at t = {t}")]
    TooManySteps { t: f64, steps: usize },

    /// The system asked to stop ([`DaeSystem::interrupted`](crate::DaeSystem::interrupted)).
    #[error("interrupted at t = {t}")]
    Interrupted { t: f64 },

    /// A state became NaN or infinite.
    #[error("non-finite state at t = {t}: {}", names(.states))]
    NonFinite { t: f64, states: Vec<String> },

    /// An event handler failed.
    #[error(transparent)]
    Event(#[from] EventError),

    /// Too many events at one instant: the model switches back and forth without time advancing.
    #[error(
        "chattering at t = {t}: {events} events at the same instant, last roots fired {roots:?}"
    )]
    Chattering {
        t: f64,
        roots: Vec<usize>,
        events: usize,
    },

    /// A root that switches the continuous equations turned straight back after its event
    /// with no state re-initialised: on each side of its switching surface the dynamics push
    /// the state onto it (a Filippov sliding mode), so the model would switch back and forth
    /// without end.
    #[error(
        "chattering at t = {t}: the switch {} flipped and the new equations drive the motion \
         straight back across it (a sliding mode: on both sides the motion is towards the switching surface); give the \
         switching part inertia or compliance, or write a smooth law",
        names(.roots)
    )]
    SlidingMode { t: f64, roots: Vec<String> },

    /// diffsol refused to set up the problem or the solver.
    #[error("solver setup failed: {cause}")]
    SolverSetup { cause: String },

    /// Interpolating the solution at an output time failed.
    #[error("interpolation at t = {t} failed: {cause}")]
    Interpolation { t: f64, cause: String },
}

fn names(v: &[String]) -> String {
    if v.is_empty() {
        "(none)".to_string()
    } else {
        v.join(", ")
    }
}

fn pairs(v: &[(String, f64)]) -> String {
    if v.is_empty() {
        return "(none)".to_string();
    }
    v.iter()
        .map(|(n, x)| format!("{n} = {x:e}"))
        .collect::<Vec<_>>()
        .join(", ")
}
