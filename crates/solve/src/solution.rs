//! Results of a transient run.

use std::fmt;
use std::time::Duration;

/// One event that was handled.
#[derive(Debug, Clone, PartialEq)]
pub struct EventRecord {
    pub time: f64,
    /// Roots that fired (empty for a time event).
    pub roots: Vec<usize>,
    pub time_event: bool,
}

/// Counters of a run, summed over all solver restarts.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SolverStats {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected step attempts: error-test failures plus nonlinear-solver failures.
    pub rejected_steps: usize,
    /// Error-test failures (part of `rejected_steps`).
    pub error_test_failures: usize,
    /// Newton convergence failures (part of `rejected_steps`).
    pub nonlinear_failures: usize,
    /// Newton iterations inside the integrator.
    pub newton_iterations: usize,
    /// Right-hand-side evaluations (integrator and consistent initialisation).
    pub rhs_evals: usize,
    /// Jacobian evaluations (integrator and consistent initialisation).
    pub jacobian_evals: usize,
    /// LU factorisations of the integrator's Newton matrix.
    pub lu_factorisations: usize,
    /// Root-function evaluations.
    pub root_evals: usize,
    /// Events handled (time and state events).
    pub events: usize,
    /// Solver restarts after events that changed the system.
    pub restarts: usize,
    /// Output rows between steps of a model with algebraic unknowns whose
    /// algebraic part was solved from the equations at the row's time
    /// (their rhs and Jacobian evaluations are in the counts above).
    pub output_rows_solved: usize,
    /// Such rows where that solve did not converge: they keep the
    /// integrator's interpolant.
    pub output_rows_interpolated: usize,
    pub wall_time: Duration,
}

impl fmt::Display for SolverStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} steps ({} rejected), {} rhs, {} Jacobians, {} LU, {} events, {} restarts, {:.3} s",
            self.steps,
            self.rejected_steps,
            self.rhs_evals,
            self.jacobian_evals,
            self.lu_factorisations,
            self.events,
            self.restarts,
            self.wall_time.as_secs_f64()
        )
    }
}

/// The result of [`simulate`](crate::simulate).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Solution {
    /// Output times, non-decreasing (an event instant appears twice when `record_events` is set).
    pub time: Vec<f64>,
    /// One state vector per output row, aligned with `time`.
    pub states: Vec<Vec<f64>>,
    pub stats: SolverStats,
    /// Events in the order they were handled.
    pub events: Vec<EventRecord>,
}

impl Solution {
    /// The time history of state `i`.
    pub fn column(&self, i: usize) -> Vec<f64> {
        self.states.iter().map(|row| row[i]).collect()
    }

    /// The last output row.
    pub fn last(&self) -> Option<(f64, &[f64])> {
        Some((*self.time.last()?, self.states.last()?.as_slice()))
    }
}
