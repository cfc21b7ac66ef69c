//! The interface between a flattened model and the integrator.

use crate::EventError;

/// A flattened semi-explicit index-1 DAE:
///
/// ```text
/// rows 0..n_diff :  y_i' = f_i(t, y)     (mass 1)
/// rows n_diff..n :  0    = g_i(t, y)     (mass 0, algebraic)
/// ```
///
/// Row `i` of [`rhs`](Self::rhs) belongs to state `i`: the first `n_differential()` states are
/// the differential states, the rest the algebraic unknowns. Index 1 means the block
/// `d g / d y[n_diff..]` is nonsingular.
///
/// All methods take `&self`; implementors use interior mutability (`Cell`/`RefCell`) for scratch
/// buffers and discrete modes. The solver never calls the methods re-entrantly.
pub trait DaeSystem {
    /// Number of states (differential plus algebraic).
    fn size(&self) -> usize;

    /// Number of differential states; they come first in the state vector.
    fn n_differential(&self) -> usize;

    /// Evaluate the right-hand side: `out[i] = f_i(t, y)` for differential rows, `g_i(t, y)`
    /// for algebraic rows. `y` and `out` have length [`size`](Self::size).
    fn rhs(&self, t: f64, y: &[f64], out: &mut [f64]);

    /// Fixed structural pattern of `d rhs / d y`: distinct `(row, col)` pairs, any order.
    /// Must include every entry that can ever be nonzero, in every discrete mode.
    fn jacobian_pattern(&self) -> Vec<(usize, usize)>;

    /// Values of the Jacobian in the order of [`jacobian_pattern`](Self::jacobian_pattern).
    fn jacobian(&self, t: f64, y: &[f64], values: &mut [f64]);

    /// Absolute tolerance scale per state (nominal magnitude); the solver uses
    /// `atol_i = atol * nominal_i`. Must be positive and finite.
    fn nominal(&self) -> Vec<f64> {
        vec![1.0; self.size()]
    }

    /// Number of zero-crossing functions (state events).
    fn n_roots(&self) -> usize {
        0
    }

    /// Zero-crossing functions. Root `i` fires when `out[i]` changes sign between two accepted
    /// steps (two crossings within one step cancel and are not seen). A root that starts exactly
    /// at zero fires only once it has taken a sign and changes it.
    fn roots(&self, _t: f64, _y: &[f64], _out: &mut [f64]) {}

    /// Whether root `i` switches the continuous equations themselves (a contact force written
    /// `if δ > 0 then k·δ else 0`), as opposed to feeding only discrete logic (a friction state
    /// machine, a `when` condition, a latch). After an event of such a root that left the
    /// differential states as they were, the new dynamics taking the root straight back across
    /// its threshold means both sides push onto the switching surface: a sliding mode, which
    /// the solver reports instead of stepping through it. Roots of discrete logic that turn
    /// back (a bounce after re-initialisation, a latched relay) are carried on. Default: no
    /// root switches the dynamics.
    fn root_switches_dynamics(&self, _i: usize) -> bool {
        false
    }

    /// Name of root `i` for error messages, e.g. `"contact.delta > 0"`.
    fn root_name(&self, i: usize) -> String {
        format!("root {i}")
    }

    /// Next time event strictly after `t` (e.g. a step input's start time), if any.
    fn next_time_event(&self, _t: f64) -> Option<f64> {
        None
    }

    /// Called at an event instant (the roots that fired, or `time_event == true`). May switch
    /// internal discrete modes and may change `y` (re-initialisation). Returns whether anything
    /// changed; the solver then restarts from the new state.
    fn handle_event(
        &self,
        _t: f64,
        _y: &mut [f64],
        _roots: &[usize],
        _time_event: bool,
    ) -> Result<bool, EventError> {
        Ok(false)
    }

    /// Name of state `i` for error messages, e.g. `"mass.v"`.
    fn state_name(&self, i: usize) -> String {
        format!("y[{i}]")
    }

    /// Polled after every accepted step: `true` stops the run with
    /// [`SolveError::Interrupted`](crate::SolveError::Interrupted) (a caller's Ctrl-C).
    fn interrupted(&self) -> bool {
        false
    }
}
