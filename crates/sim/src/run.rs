//! The simulation driver: start state, integration through the hybrid runtime, and the
//! output columns evaluated with the hybrid state in force at each row.

use std::sync::atomic::AtomicBool;

use kirchhoff_flatten::Dae;
use kirchhoff_solve::{EventRecord, SolverOptions, SolverStats};

use crate::error::{solve_error_time, SimError};
use crate::options::{InitialMode, SimOptions};
use crate::system::ModelSystem;

/// Time histories of the requested variables.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SimResult {
    /// Output times, non-decreasing; an event instant appears twice (left, then right limit).
    pub time: Vec<f64>,
    pub names: Vec<String>,
    /// The SI unit of each column (`"m"`, `"Pa"`; empty for a dimensionless signal).
    pub units: Vec<String>,
    /// One column per name, aligned with `time`.
    pub columns: Vec<Vec<f64>>,
    pub stats: SolverStats,
    /// The events handled, in order.
    pub events: Vec<EventRecord>,
    /// The solver vector and the parameter vector (with discrete values) at the last row.
    pub final_state: Vec<f64>,
    pub final_p: Vec<f64>,
}

impl SimResult {
    /// The column of a recorded variable.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }
}

/// Where a transient starts: the static equilibrium at t = 0 for
/// [`InitialMode::Equilibrium`] (the start values serving as Newton's start), else `None`,
/// the model's start values.
pub fn start_state(dae: &Dae, initial: InitialMode) -> Result<Option<Vec<f64>>, SimError> {
    if initial != InitialMode::Equilibrium {
        return Ok(None);
    }
    let eq = kirchhoff_analysis::equilibrium(
        dae,
        &dae.p,
        &dae.y0(),
        &kirchhoff_analysis::EquilibriumOptions::default(),
    )
    .map_err(|source| SimError::InitialEquilibrium { source })?;
    Ok(Some(eq.y))
}

/// Run a transient of a flattened model with its current parameters, from where
/// `opts.initial` says.
pub fn simulate(dae: &Dae, opts: &SimOptions) -> Result<SimResult, SimError> {
    let start = start_state(dae, opts.initial)?;
    simulate_from(dae, opts, start, None)
}

fn solve_error(source: kirchhoff_solve::SolveError, names: &[String], dae: &Dae) -> SimError {
    SimError::Solve {
        t: solve_error_time(&source),
        source,
        partial: Box::new(empty_result(names, dae)),
    }
}

fn empty_result(names: &[String], dae: &Dae) -> SimResult {
    SimResult {
        names: names.to_vec(),
        units: units_of(dae, names),
        columns: vec![Vec::new(); names.len()],
        ..SimResult::default()
    }
}

pub(crate) fn units_of(dae: &Dae, names: &[String]) -> Vec<String> {
    names
        .iter()
        .map(|n| dae.units.get(n).map(|d| d.to_string()).unwrap_or_default())
        .collect()
}

/// Run a transient from a given solver vector (e.g. a static equilibrium), or from the
/// model's start values (`start` is `None`; `opts.initial` is then not consulted). The run
/// stops with [`SimError::Interrupted`] soon after `interrupt` is set.
pub fn simulate_from(
    dae: &Dae,
    opts: &SimOptions,
    start: Option<Vec<f64>>,
    interrupt: Option<&AtomicBool>,
) -> Result<SimResult, SimError> {
    let names = &opts.outputs;
    let tape = dae
        .output_tape(names)
        .map_err(|n| SimError::NotComputable { name: n })?;
    let guard_tape = dae
        .guard_tape()
        .map_err(|n| SimError::NotComputable { name: n })?;
    let mut regs = vec![
        0.0;
        tape.n_registers()
            .max(guard_tape.n_registers())
            .max(dae.scratch_len())
            .max(1)
    ];
    let mut guard_values = vec![0.0; dae.guards.len()];
    let mut y0 = start.unwrap_or_else(|| dae.y0());
    let solver_opts = SolverOptions {
        method: opts.solver,
        rtol: opts.rtol,
        atol: opts.atol,
        t_start: 0.0,
        t_end: opts.t_end,
        output_interval: opts.output_interval,
        record_events: true,
        ..SolverOptions::default()
    };
    let sys = ModelSystem::new(dae, opts.rtol).with_interrupt(interrupt);
    // a failed run keeps its rows: they become the error's partial result below
    let (time, states, stats, events, failure) = if dae.size() == 0 {
        // nothing to integrate: every variable is a function of time
        sys.initialize(0.0, &mut y0)
            .map_err(|e| solve_error(e, names, dae))?;
        let n = (opts.t_end / opts.output_interval).round() as usize;
        let time: Vec<f64> = (0..=n)
            .map(|k| (k as f64 * opts.output_interval).min(opts.t_end))
            .collect();
        let states = vec![Vec::new(); time.len()];
        (time, states, SolverStats::default(), Vec::new(), None)
    } else {
        sys.initialize(0.0, &mut y0)
            .map_err(|e| solve_error(e, names, dae))?;
        let (sol, failure) = match kirchhoff_solve::simulate_keeping(&sys, y0, &solver_opts) {
            Ok(sol) => (sol, None),
            Err(kirchhoff_solve::Failed { error, partial }) => (*partial, Some(error)),
        };
        (sol.time, sol.states, sol.stats, sol.events, failure)
    };
    let history = sys.history.borrow().clone();

    // outputs, each row with the hybrid state in force at its time
    let mut columns = vec![Vec::with_capacity(time.len()); names.len()];
    let mut out = vec![0.0; names.len()];
    let mut current = sys
        .initial_snapshot
        .borrow()
        .clone()
        .unwrap_or_else(|| sys.snapshot(0.0));
    let mut next = 0;
    // the result up to (not including) row k, for a run stopped there
    let rows_before = |k: usize, columns: Vec<Vec<f64>>| SimResult {
        time: time[..k].to_vec(),
        columns,
        stats: stats.clone(),
        events: events.clone(),
        final_state: k
            .checked_sub(1)
            .map(|j| states[j].clone())
            .unwrap_or_default(),
        ..empty_result(names, dae)
    };
    for (k, (&t, y)) in time.iter().zip(&states).enumerate() {
        let same = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + a.abs());
        while next < history.len()
            // an event row comes twice (left limit, then right limit) with the same time exactly
            && (history[next].t < t && !same(history[next].t, t) || (same(history[next].t, t) && k > 0 && time[k - 1] == t))
        {
            current = history[next].clone();
            next += 1;
        }
        if dae.size() == 0 {
            // nothing integrates, so no event fires: relations of time are taken as they stand
            current.modes = dae.relations_now(t, y, &current.p, &mut regs);
        }
        tape.eval(t, y, &current.p, Some(&current.modes), &mut regs, &mut out);
        if let Some(i) = out.iter().position(|v| !v.is_finite()) {
            let partial = rows_before(k, columns);
            return Err(SimError::NonFinite {
                t,
                message: format!("`{}` became {}", names[i], out[i]),
                partial: Box::new(partial),
            });
        }
        if !dae.guards.is_empty() {
            guard_tape.eval(
                t,
                y,
                &current.p,
                Some(&current.modes),
                &mut regs,
                &mut guard_values,
            );
            if let Some(i) = guard_values.iter().position(|v| *v < 0.0) {
                let partial = rows_before(k, columns);
                let g = &dae.guards[i];
                return Err(SimError::PhysicalLimit {
                    t,
                    since: k.checked_sub(1).map(|j| time[j]),
                    component: g.component.clone(),
                    quantity: g.quantity.clone(),
                    value: guard_values[i],
                    partial: Box::new(partial),
                });
            }
        }
        for (c, &v) in columns.iter_mut().zip(&out) {
            c.push(v);
        }
    }
    let final_state = states.last().cloned().unwrap_or_default();
    let result = SimResult {
        time,
        names: names.clone(),
        units: units_of(dae, names),
        columns,
        stats,
        events,
        final_state,
        final_p: current.p,
    };
    match failure {
        None => Ok(result),
        Some(source) => Err(sys.interrupted_or(SimError::Solve {
            t: solve_error_time(&source),
            source,
            partial: Box::new(result),
        })),
    }
}
