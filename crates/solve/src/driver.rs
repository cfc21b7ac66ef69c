//! The transient driver: segments of diffsol integration between events.

use std::time::Instant;

use diffsol::error::OdeSolverError;
use diffsol::matrix::MatrixRef;
use diffsol::ode_solver::OdeSolverStatistics;
use diffsol::{
    BdfState, DefaultDenseMatrix, DiffsolError, FaerSparseMat, NalgebraMat, OdeBuilder,
    OdeSolverMethod, OdeSolverProblem, OdeSolverState, OdeSolverStopReason, RkState, Tableau,
    Vector, VectorRef,
};

use crate::backend::Backend;
use crate::equations::SystemEquations;
use crate::initial::{check_nominal, solve_algebraic};
use crate::structure::{unmatched_rows, validate_pattern};
use crate::{DaeSystem, EventRecord, Method, Solution, SolveError, SolverOptions, SolverStats};

/// Events allowed at one instant before the run is declared chattering.
const MAX_EVENTS_PER_INSTANT: usize = 8;
/// States listed in a [`SolveError::StepFailed`].
const WORST: usize = 5;
/// Consistent re-initialisation is converged to this fraction of the integration tolerances.
const NEWTON_TOL_FACTOR: f64 = 1e-2;
/// Largest step growth per accepted step of the explicit method (diffsol's
/// default: 2). Where an explicit step is bounded by stability rather than
/// accuracy (a stiff structural mode: the 70-DOF brake's 27–38 kHz tube
/// bending), an uncapped controller grows the step past the bound, the error
/// test rejects it, and the cycle repeats: a third of the attempts on that
/// model were rejected. Growing by at most 5 % a step keeps the step just
/// under the bound (rejections 4206 → 715 and −21 % right-hand sides over
/// 0.1 s of it, the accepted steps unchanged) and costs a model that needs
/// to grow its step a thousandfold about 140 steps. The PI controller the
/// literature prefers for this (Hairer & Wanner, *Solving ODEs II*, §IV.2;
/// Gustafsson 1991) is diffsol's `pi_control_proportional`, which gives NaN
/// when two successive error norms are zero (a system at rest).
const EXPLICIT_MAX_GROWTH: f64 = 1.05;

/// Subnormal numbers take a slow path in every floating-point unit; implicit
/// solves spread exponentially small values into parts of a large model the
/// disturbance has not reached, and a 1000-mass chain then spent 88 % of its
/// time on them (benches/chain.rs). Flushing them to zero for the duration of
/// a run (x86-64 FTZ/DAZ, restored afterwards; the flag is per thread) changes
/// no result above 1e-308.
struct FlushDenormals {
    #[cfg(target_arch = "x86_64")]
    saved: u32,
}

impl FlushDenormals {
    #[allow(deprecated)]
    fn new() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: reading and writing MXCSR only changes this thread's float rounding modes
            let saved = unsafe { std::arch::x86_64::_mm_getcsr() };
            unsafe { std::arch::x86_64::_mm_setcsr(saved | 0x8040) };
            Self { saved }
        }
        #[cfg(not(target_arch = "x86_64"))]
        Self {}
    }
}

impl Drop for FlushDenormals {
    #[allow(deprecated)]
    fn drop(&mut self) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: restores the thread's previous MXCSR
        unsafe {
            std::arch::x86_64::_mm_setcsr(self.saved)
        };
    }
}

/// Integrates `sys` from `opts.t_start` to `opts.t_end`, starting from `y0`.
///
/// The system is borrowed: it stays with the caller (who may inspect its discrete modes
/// afterwards), and a `Box<S>`, `Rc<S>` or `&dyn DaeSystem` is passed as `&*x`.
///
/// The algebraic entries of `y0` are a guess: they are made consistent by
/// [`consistent_initial`](crate::consistent_initial) before the first step, and again after
/// every event that changes the system. Output rows are produced at `t_start + k *
/// output_interval` by the solver's interpolant, and exactly at `t_end`.
pub fn simulate<S: DaeSystem + ?Sized>(
    sys: &S,
    y0: Vec<f64>,
    opts: &SolverOptions,
) -> Result<Solution, SolveError> {
    simulate_keeping(sys, y0, opts).map_err(|failed| failed.error)
}

/// [`simulate`], keeping on failure the rows computed before it: the output rows up to the
/// last accepted step, the statistics and the events handled ([`Failed::partial`]).
pub fn simulate_keeping<S: DaeSystem + ?Sized>(
    sys: &S,
    y0: Vec<f64>,
    opts: &SolverOptions,
) -> Result<Solution, Failed> {
    let start = Instant::now();
    validate(sys, &y0, opts).map_err(Failed::from)?;
    let _ftz = (std::env::var_os("KIRCHHOFF_KEEP_SUBNORMALS").is_none()).then(FlushDenormals::new);
    // a panic inside the integrator library is reported as a numerical failure, never passed on
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let pattern = sys.jacobian_pattern();
        validate_pattern(sys.size(), &pattern)?;
        if opts
            .linear_algebra
            .is_dense_for(sys.size(), newton_nonzeros(sys.n_differential(), &pattern))
        {
            run::<S, NalgebraMat<f64>>(sys, y0, pattern, opts)
        } else {
            run::<S, FaerSparseMat<f64>>(sys, y0, pattern, opts)
        }
    }));
    let mut solution = match outcome {
        Ok(Ok(solution)) => solution,
        Ok(Err(mut failed)) => {
            failed.partial.stats.wall_time = start.elapsed();
            return Err(failed);
        }
        Err(payload) => {
            let cause = payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown".into());
            // the rows of a run whose integrator panicked are not recoverable
            return Err(SolveError::SolverPanic { cause }.into());
        }
    };
    solution.stats.wall_time = start.elapsed();
    Ok(solution)
}

/// A failed run: why, and what was computed before it.
#[derive(Debug, Clone)]
pub struct Failed {
    pub error: SolveError,
    /// The output rows up to the failure (empty when it failed before the first step).
    pub partial: Box<Solution>,
}

impl From<SolveError> for Failed {
    fn from(error: SolveError) -> Self {
        Failed {
            error,
            partial: Box::default(),
        }
    }
}

fn validate<S: DaeSystem + ?Sized>(
    sys: &S,
    y0: &[f64],
    opts: &SolverOptions,
) -> Result<(), SolveError> {
    let invalid = |name, value: f64, expected| SolveError::InvalidOption {
        name,
        value: value.to_string(),
        expected,
    };
    let (n, nd) = (sys.size(), sys.n_differential());
    if n == 0 || nd > n {
        return Err(SolveError::InvalidSystem {
            size: n,
            n_differential: nd,
        });
    }
    if opts.method == Method::Tsit45 && nd < n {
        return Err(SolveError::InvalidOption {
            name: "method",
            value: "tsit45".to_string(),
            expected: "an implicit method (esdirk34, trbdf2, bdf): tsit45 is explicit and the system has algebraic states",
        });
    }
    if y0.len() != n {
        return Err(SolveError::InitialStateSize {
            expected: n,
            found: y0.len(),
        });
    }
    if !(opts.rtol > 0.0 && opts.rtol < 1.0) {
        return Err(invalid("rtol", opts.rtol, "0 < rtol < 1"));
    }
    if !(opts.atol > 0.0 && opts.atol.is_finite()) {
        return Err(invalid("atol", opts.atol, "a positive finite value"));
    }
    if !opts.t_start.is_finite() {
        return Err(invalid("t_start", opts.t_start, "a finite time"));
    }
    if !(opts.t_end.is_finite() && opts.t_end > opts.t_start) {
        return Err(invalid("t_end", opts.t_end, "a finite time after t_start"));
    }
    if !(opts.output_interval >= 0.0 && opts.output_interval.is_finite()) {
        return Err(invalid(
            "output_interval",
            opts.output_interval,
            "a non-negative finite interval (0 = every step)",
        ));
    }
    if opts.output_interval > 0.0 && (opts.t_end - opts.t_start) / opts.output_interval > 1e8 {
        return Err(invalid(
            "output_interval",
            opts.output_interval,
            "at most 1e8 output rows",
        ));
    }
    if opts.max_steps == 0 {
        return Err(SolveError::InvalidOption {
            name: "max_steps",
            value: "0".to_string(),
            expected: "at least one step",
        });
    }
    if let Some(h0) = opts.h0 {
        if !(h0 > 0.0 && h0.is_finite()) {
            return Err(invalid("h0", h0, "a positive finite step"));
        }
    }
    let bad: Vec<String> = non_finite(y0).map(|i| sys.state_name(i)).collect();
    if !bad.is_empty() {
        return Err(SolveError::NonFinite {
            t: opts.t_start,
            states: bad,
        });
    }
    Ok(())
}

fn non_finite(v: &[f64]) -> impl Iterator<Item = usize> + '_ {
    v.iter()
        .enumerate()
        .filter(|(_, x)| !x.is_finite())
        .map(|(i, _)| i)
}

fn setup_error(e: DiffsolError) -> SolveError {
    SolveError::SolverSetup {
        cause: e.to_string(),
    }
}

/// How a segment of integration ended.
enum Outcome {
    /// `t_end` reached.
    Finished,
    /// An event changed the system (or a zero-length interval follows): restart from `y` at `t`.
    /// `fired` holds the roots that fired, each with its value before the crossing.
    Restart {
        t: f64,
        y: Vec<f64>,
        fired: Vec<(usize, f64)>,
        crossing: Crossing,
    },
}

/// How the state arrived at a state event, for telling a bounce from a sliding mode.
#[derive(Clone, Copy, Default)]
struct Crossing {
    /// The event re-initialised a differential state.
    states_jumped: bool,
    /// Length of the step in which the roots crossed (the roots' `before` values are from its
    /// start); 0 for time events.
    step: f64,
}

/// Output times: `t_start + k dt` for `k < inner`, then `t_end`.
struct Grid {
    t_start: f64,
    dt: f64,
    inner: usize,
    next: usize,
    t_end: f64,
}

impl Grid {
    fn new(opts: &SolverOptions) -> Self {
        let dt = opts.output_interval;
        let inner = if dt > 0.0 {
            // points within 1e-9 dt of t_end are replaced by t_end itself
            (((opts.t_end - opts.t_start) / dt) - 1e-9).ceil().max(1.0) as usize
        } else {
            1
        };
        Self {
            t_start: opts.t_start,
            dt,
            inner,
            next: 0,
            t_end: opts.t_end,
        }
    }

    fn peek(&self) -> Option<f64> {
        use std::cmp::Ordering;
        match self.next.cmp(&self.inner) {
            Ordering::Less => Some(self.t_start + self.next as f64 * self.dt),
            Ordering::Equal => Some(self.t_end),
            Ordering::Greater => None,
        }
    }
}

/// Structural nonzeros of the Newton matrix M − h·J: the Jacobian pattern and the diagonal of
/// the `nd` differential rows.
fn newton_nonzeros(nd: usize, pattern: &[(usize, usize)]) -> usize {
    let mut on_diagonal = vec![false; nd];
    for &(r, c) in pattern {
        if r == c && r < nd {
            on_diagonal[r] = true;
        }
    }
    pattern.len() + on_diagonal.iter().filter(|&&d| !d).count()
}

/// Integrates with backend `M`; `pattern` is the system's validated Jacobian pattern.
fn run<S, M>(
    sys: &S,
    y: Vec<f64>,
    pattern: Vec<(usize, usize)>,
    opts: &SolverOptions,
) -> Result<Solution, Failed>
where
    S: DaeSystem + ?Sized,
    M: Backend,
    M::V: DefaultDenseMatrix<T = f64, C = M::C>,
    for<'b> &'b M::V: VectorRef<M::V>,
    for<'b> &'b M: MatrixRef<M>,
{
    let n = sys.size();
    let nd = sys.n_differential();
    // the Newton matrix M - h J: ones on the differential diagonal plus the Jacobian pattern
    let mut adj: Vec<Vec<usize>> = (0..n)
        .map(|i| if i < nd { vec![i] } else { vec![] })
        .collect();
    for &(r, c) in &pattern {
        adj[r].push(c);
    }
    let unmatched = unmatched_rows(&adj);
    if !unmatched.is_empty() {
        return Err(SolveError::StructurallySingular {
            part: "Newton matrix",
            equations: unmatched.iter().map(|&r| sys.state_name(r)).collect(),
        }
        .into());
    }
    let nominal = sys.nominal();
    check_nominal(sys, &nominal)?;
    let atol: Vec<f64> = nominal.iter().map(|v| opts.atol * v).collect();

    let eqn = SystemEquations::<S, M>::new(sys, pattern.clone())
        .map_err(|cause| SolveError::SolverSetup { cause })?;
    let mut problem = OdeBuilder::<M>::new()
        .rtol(opts.rtol)
        .atol(atol.iter().copied())
        .t0(opts.t_start)
        .h0(1.0)
        .build_from_eqn(eqn)
        .map_err(setup_error)?;
    // the step budget is enforced by the driver over all segments; diffsol's own limit (per
    // solver) only needs to be no tighter
    problem.ode_options.max_number_timesteps = opts.max_steps.saturating_add(1);
    if opts.method == Method::Tsit45 {
        problem.ode_options.max_timestep_growth = Some(EXPLICIT_MAX_GROWTH);
    }
    let problem = problem;

    let mut drv = Driver::<S, M>::new(sys, opts, pattern, atol);
    let integrated = integrate(&mut drv, &problem, y);
    let counters = &problem.eqn.counters;
    drv.stats.rhs_evals += counters.rhs.get();
    drv.stats.jacobian_evals += counters.jacobian.get();
    drv.stats.root_evals += counters.roots.get();
    let solution = Solution {
        time: drv.out_t,
        states: drv.out_y,
        stats: drv.stats,
        events: drv.events,
    };
    match integrated {
        Ok(()) => Ok(solution),
        Err(error) => Err(Failed {
            error,
            partial: Box::new(solution),
        }),
    }
}

/// The segments between events, each with a fresh diffsol solver, until `t_end`; the rows go
/// into `drv`, which keeps them whether this ends well or not.
fn integrate<'s, S, M>(
    drv: &mut Driver<'s, S, M>,
    problem: &OdeSolverProblem<SystemEquations<'s, S, M>>,
    mut y: Vec<f64>,
) -> Result<(), SolveError>
where
    S: DaeSystem + ?Sized,
    M: Backend,
    M::V: DefaultDenseMatrix<T = f64, C = M::C>,
    for<'b> &'b M::V: VectorRef<M::V>,
    for<'b> &'b M: MatrixRef<M>,
{
    let opts = drv.opts;
    drv.initialise(&mut y)?;
    let mut t = opts.t_start;
    let mut fired: Vec<(usize, f64)> = Vec::new();
    let mut crossing = Crossing::default();
    let mut h0 = opts.h0;
    loop {
        if drv.settle(&mut t, &mut y, &mut fired)? {
            break;
        }
        let h = h0.take();
        let outcome = match opts.method {
            Method::Esdirk34 => {
                let order = Tableau::<f64>::esdirk34().order();
                let state: RkState<M::V> = drv.state(problem, &y, t, h, order, &fired, crossing)?;
                let solver = problem
                    .esdirk34_solver::<M::LS>(state)
                    .map_err(setup_error)?;
                drv.segment(solver)?
            }
            Method::TrBdf2 => {
                let order = Tableau::<f64>::tr_bdf2().order();
                let state: RkState<M::V> = drv.state(problem, &y, t, h, order, &fired, crossing)?;
                let solver = problem
                    .tr_bdf2_solver::<M::LS>(state)
                    .map_err(setup_error)?;
                drv.segment(solver)?
            }
            Method::Tsit45 => {
                let order = Tableau::<f64>::tsit45().order();
                let state: RkState<M::V> = drv.state(problem, &y, t, h, order, &fired, crossing)?;
                let solver = problem.tsit45_solver(state).map_err(setup_error)?;
                drv.segment(solver)?
            }
            Method::Bdf => {
                let state: BdfState<M::V> = drv.state(problem, &y, t, h, 1, &fired, crossing)?;
                let solver = problem.bdf_solver::<M::LS>(state).map_err(setup_error)?;
                drv.segment(solver)?
            }
        };
        match outcome {
            Outcome::Finished => break,
            Outcome::Restart {
                t: t_event,
                y: y_event,
                fired: f,
                crossing: c,
            } => {
                t = t_event;
                y = y_event;
                fired = f;
                crossing = c;
                drv.restart(t, &mut y)?;
            }
        }
    }
    Ok(())
}

/// State of a run that outlives the individual diffsol solvers.
struct Driver<'s, S: ?Sized, M: Backend> {
    sys: &'s S,
    opts: &'s SolverOptions,
    n: usize,
    nd: usize,
    span: f64,
    pattern: Vec<(usize, usize)>,
    atol: Vec<f64>,
    /// `atol` scaled for consistent re-initialisation ([`NEWTON_TOL_FACTOR`]):
    /// made once, as the solve now runs for every output row of a DAE.
    newton_atol: Vec<f64>,
    grid: Grid,
    every_step: bool,
    out_t: Vec<f64>,
    out_y: Vec<Vec<f64>>,
    events: Vec<EventRecord>,
    stats: SolverStats,
    /// Accepted steps of finished segments.
    base_steps: usize,
    /// Time of the first event of the current cluster of simultaneous events, and their count.
    cluster: (f64, usize),
    scratch: M::V,
    dy: Vec<f64>,
    y_tmp: Vec<f64>,
    g_a: Vec<f64>,
    g_b: Vec<f64>,
    /// Roots advanced along the motion from before the last event.
    g_old: Vec<f64>,
    /// The right-hand side just before the last state event, with the modes before it.
    dy_before: Vec<f64>,
}

impl<'s, S: DaeSystem + ?Sized, M: Backend> Driver<'s, S, M>
where
    M::V: DefaultDenseMatrix<T = f64, C = M::C>,
    for<'b> &'b M::V: VectorRef<M::V>,
    for<'b> &'b M: MatrixRef<M>,
{
    fn new(
        sys: &'s S,
        opts: &'s SolverOptions,
        pattern: Vec<(usize, usize)>,
        atol: Vec<f64>,
    ) -> Self {
        let n = sys.size();
        let n_roots = sys.n_roots();
        Self {
            sys,
            opts,
            n,
            nd: sys.n_differential(),
            span: opts.t_end - opts.t_start,
            pattern,
            newton_atol: atol.iter().map(|a| NEWTON_TOL_FACTOR * a).collect(),
            atol,
            grid: Grid::new(opts),
            every_step: opts.output_interval == 0.0,
            out_t: Vec::new(),
            out_y: Vec::new(),
            events: Vec::new(),
            stats: SolverStats::default(),
            base_steps: 0,
            cluster: (f64::NEG_INFINITY, 0),
            scratch: M::V::zeros(n, M::C::default()),
            dy: vec![0.0; n],
            y_tmp: vec![0.0; n],
            g_a: vec![0.0; n_roots],
            g_b: vec![0.0; n_roots],
            g_old: vec![0.0; n_roots],
            dy_before: vec![0.0; n],
        }
    }

    /// Times closer than this are the same instant.
    fn tiny(&self, t: f64) -> f64 {
        1e3 * f64::EPSILON * (t.abs() + self.span)
    }

    fn push_row(&mut self, t: f64, y: &[f64]) {
        self.out_t.push(t);
        self.out_y.push(y.to_vec());
    }

    /// Consistent algebraic unknowns for `y` at `t`.
    fn make_consistent(&mut self, t: f64, y: &mut [f64]) -> Result<(), SolveError> {
        if self.nd == self.n {
            return Ok(());
        }
        let info = solve_algebraic(
            self.sys,
            t,
            y,
            NEWTON_TOL_FACTOR * self.opts.rtol,
            &self.newton_atol,
            &self.pattern,
        )?;
        self.stats.rhs_evals += info.rhs_evals;
        self.stats.jacobian_evals += info.jacobian_evals;
        Ok(())
    }

    /// The algebraic unknowns of an output row, solved from the equations at
    /// its time with the differential states as the integrator gives them.
    ///
    /// The Runge–Kutta interpolants (diffsol's continuous extension, or a
    /// Hermite cubic through the step's ends) are accurate for the
    /// differential states but not for the algebraic ones between steps: on
    /// liette_abutment the friction force interpolated by esdirk34 was off
    /// by up to 0.7 N (3 × 10⁻⁴ of it) at output times inside steps, against
    /// 10⁻³ N at the steps themselves; and at a step the integrator's own
    /// Newton leaves the constraints satisfied only to its tolerance (trbdf2:
    /// 4 × 10⁻⁵ on a unit cubic). A DAE tool reports variables that satisfy
    /// the model's equations at every output time, so each row gets the
    /// Newton solve a restart does (the integrator's state is not touched).
    /// Where that solve does not converge the row keeps the integrator's
    /// values, counted in [`SolverStats::output_rows_interpolated`].
    ///
    /// Returns None for a system without algebraic unknowns, else whether
    /// the solve converged (for [`Driver::count_row`] once the row is kept).
    fn solve_algebraic_row(&mut self, t: f64, row: &mut [f64]) -> Option<bool> {
        if self.nd == self.n {
            return None;
        }
        self.y_tmp.copy_from_slice(row);
        let mut trial = std::mem::take(&mut self.y_tmp);
        let solved = self.make_consistent(t, &mut trial).is_ok();
        if solved {
            row.copy_from_slice(&trial);
        }
        self.y_tmp = trial;
        Some(solved)
    }

    fn count_row(&mut self, solved: Option<bool>) {
        match solved {
            Some(true) => self.stats.output_rows_solved += 1,
            Some(false) => self.stats.output_rows_interpolated += 1,
            None => {}
        }
    }

    /// A row at `t` with these differential states was the last one written
    /// (a grid time that is also an event's time: its left limit is that row).
    fn is_last_row(&self, t: f64, y: &[f64]) -> bool {
        self.out_t.last() == Some(&t)
            && self
                .out_y
                .last()
                .is_some_and(|row| row[..self.nd] == y[..self.nd])
    }

    fn check_finite(&self, t: f64, y: &[f64]) -> Result<(), SolveError> {
        let bad: Vec<String> = non_finite(y).map(|i| self.sys.state_name(i)).collect();
        if bad.is_empty() {
            Ok(())
        } else {
            Err(SolveError::NonFinite { t, states: bad })
        }
    }

    fn initialise(&mut self, y: &mut [f64]) -> Result<(), SolveError> {
        let t = self.opts.t_start;
        self.make_consistent(t, y)?;
        self.check_finite(t, y)?;
        self.push_row(t, y);
        self.grid.next = 1;
        Ok(())
    }

    /// After an event that changed the system: consistent algebraic part, right-limit row.
    fn restart(&mut self, t: f64, y: &mut [f64]) -> Result<(), SolveError> {
        self.make_consistent(t, y)?;
        self.check_finite(t, y)?;
        if self.opts.record_events {
            self.push_row(t, y);
        }
        self.stats.restarts += 1;
        Ok(())
    }

    /// Handles time events due now (zero-length intervals) and the end of the run. Returns
    /// `true` when the run is finished.
    fn settle(
        &mut self,
        t: &mut f64,
        y: &mut [f64],
        fired: &mut Vec<(usize, f64)>,
    ) -> Result<bool, SolveError> {
        let t_end = self.opts.t_end;
        loop {
            if t_end - *t <= self.tiny(t_end) {
                while let Some(tg) = self.grid.peek() {
                    self.push_row(tg, y);
                    self.grid.next += 1;
                }
                return Ok(true);
            }
            match self.sys.next_time_event(*t) {
                Some(te) if te - *t <= self.tiny(*t) && te < t_end - self.tiny(t_end) => {
                    *t = te.max(*t);
                    let y_left = y.to_vec();
                    fired.clear();
                    if self.handle(*t, y, &[], true, &y_left)? {
                        self.restart(*t, y)?;
                    }
                }
                _ => return Ok(false),
            }
        }
    }

    /// The next stop after `t`: the next time event before `t_end` (`true`), or `t_end`.
    fn next_stop(&self, t: f64) -> (f64, bool) {
        let t_end = self.opts.t_end;
        match self.sys.next_time_event(t) {
            Some(te) if te.is_finite() && te < t_end - self.tiny(t_end) => (te.max(t), true),
            _ => (t_end, false),
        }
    }

    /// Calls the system's event handler and records the event. Returns whether the system
    /// changed (the handler said so, or it modified `y`).
    fn handle(
        &mut self,
        t: f64,
        y: &mut [f64],
        fired: &[usize],
        time_event: bool,
        y_left: &[f64],
    ) -> Result<bool, SolveError> {
        // chattering guard: count events at (almost) the same instant
        if t - self.cluster.0 <= 10.0 * self.tiny(t) {
            self.cluster.1 += 1;
        } else {
            self.cluster = (t, 1);
        }
        if self.cluster.1 > MAX_EVENTS_PER_INSTANT {
            return Err(SolveError::Chattering {
                t,
                roots: fired.to_vec(),
                events: self.cluster.1,
            });
        }
        // the left limit, its algebraic part solved with the modes before the event
        let left = if self.opts.record_events && !self.is_last_row(t, y_left) {
            let mut row = y_left.to_vec();
            let solved = self.solve_algebraic_row(t, &mut row);
            Some((row, solved))
        } else {
            None
        };
        let said = self.sys.handle_event(t, y, fired, time_event)?;
        let changed = said
            || y.iter()
                .zip(y_left)
                .any(|(a, b)| a.to_bits() != b.to_bits());
        self.stats.events += 1;
        self.events.push(EventRecord {
            time: t,
            roots: fired.to_vec(),
            time_event,
        });
        if let (true, Some((row, solved))) = (changed, left) {
            self.count_row(solved);
            self.push_row(t, &row);
        }
        Ok(changed)
    }

    /// A solver state at `t` with state `y`, its derivative, and a step size; masks the roots
    /// that just fired and are moving back to the side they came from, or reports a sliding
    /// mode when such a root switches the continuous equations (see
    /// [`DaeSystem::root_switches_dynamics`]).
    #[allow(clippy::too_many_arguments)]
    fn state<St: OdeSolverState<M::V>>(
        &mut self,
        problem: &OdeSolverProblem<SystemEquations<'s, S, M>>,
        y: &[f64],
        t: f64,
        h: Option<f64>,
        order: usize,
        fired: &[(usize, f64)],
        crossing: Crossing,
    ) -> Result<St, SolveError> {
        let eqn = &problem.eqn;
        eqn.set_init(y);
        let mut state = St::new_without_initialise(problem).map_err(setup_error)?;
        self.sys.rhs(t, y, &mut self.dy);
        self.stats.rhs_evals += 1;
        // the algebraic derivatives are not solved for; the first step does that
        self.dy[self.nd..].fill(0.0);
        let mut bad: Vec<usize> = non_finite(y).chain(non_finite(&self.dy)).collect();
        bad.sort_unstable();
        bad.dedup();
        let bad: Vec<String> = bad.into_iter().map(|i| self.sys.state_name(i)).collect();
        if !bad.is_empty() {
            return Err(SolveError::NonFinite { t, states: bad });
        }
        {
            let s = state.as_mut();
            M::slice_mut(s.y).copy_from_slice(y);
            M::slice_mut(s.dy).copy_from_slice(&self.dy);
            *s.t = t;
            *s.h = h.unwrap_or(1.0);
        }
        if h.is_none() {
            state.set_step_size(1.0, &problem.atol, problem.rtol, eqn, order);
        }
        {
            let s = state.as_mut();
            let remaining = self.opts.t_end - t;
            if !(*s.h > 0.0 && *s.h <= remaining) {
                *s.h = if *s.h > 0.0 {
                    remaining
                } else {
                    1e-6 * remaining
                };
            }
        }
        // A root that just fired sits at zero, typically a hair on the far side. If the new
        // dynamics take it back to where it came from (a bounce), that return is not a crossing:
        // at the restart instant it reports the side it is heading to. Only there: every later
        // value is the true one, so a return across zero within the first step (a flight shorter
        // than the step) is still a sign change that diffsol locates. A root pushed on through in
        // the same direction is not masked, so an immediate repeat is seen (chattering).
        //
        // That holds for roots of discrete logic, for bounces (the event re-initialised a
        // state) and for a switch between branches that agree at the surface (a table
        // breakpoint, an end stop written continuously): there the motion just turns. A switch
        // of the continuous equations that left the states as they were is different when the
        // old equations carried the root across and the new ones drive it straight back: on
        // both sides the motion is onto the surface, a sliding mode. Masking its return would
        // leave the switch on the wrong side for the rest of the run, a silently wrong result
        // (issue 7); it is reported instead. Both rates must be real, not round-off of a rate
        // that is zero on one side (a friction element that has just stuck): each at least
        // 1e-6 of the rate at which the root approached over the last step.
        eqn.clear_masks();
        if !fired.is_empty() {
            let delta = 1e-3 * state.as_ref().h;
            eqn.eval_roots_raw(t, y, &mut self.g_a);
            for ((yt, yi), di) in self.y_tmp.iter_mut().zip(y).zip(&self.dy) {
                *yt = yi + delta * di;
            }
            eqn.eval_roots_raw(t + delta, &self.y_tmp, &mut self.g_b);
            let mut sliding = Vec::new();
            let mut old_rates_known = false;
            for &(i, before) in fired {
                let slope = self.g_b[i] - self.g_a[i];
                if !(slope.is_finite() && slope * before > 0.0) {
                    continue;
                }
                if crossing.states_jumped
                    || crossing.step <= 0.0
                    || !self.sys.root_switches_dynamics(i)
                {
                    eqn.set_mask(t, i, slope.signum());
                    continue;
                }
                if !old_rates_known {
                    // the roots along the motion from before the event, from the same state
                    for (k, (yt, yi)) in self.y_tmp.iter_mut().zip(y).enumerate() {
                        let rate = if k < self.nd { self.dy_before[k] } else { 0.0 };
                        *yt = yi + delta * rate;
                    }
                    eqn.eval_roots_raw(t + delta, &self.y_tmp, &mut self.g_old);
                    old_rates_known = true;
                }
                let slope_old = self.g_old[i] - self.g_a[i];
                let approach = (before * delta / crossing.step).abs();
                let real = |r: f64| r.is_finite() && r.abs() > 1e-6 * approach;
                if slope_old * before < 0.0 && real(slope) && real(slope_old) {
                    sliding.push(self.sys.root_name(i));
                } else {
                    eqn.set_mask(t, i, slope.signum());
                }
            }
            if !sliding.is_empty() {
                return Err(SolveError::SlidingMode { t, roots: sliding });
            }
        }
        Ok(state)
    }

    /// Runs one solver until `t_end` or an event that changes the system.
    fn segment<'a, Sol>(&mut self, mut solver: Sol) -> Result<Outcome, SolveError>
    where
        Sol: OdeSolverMethod<'a, SystemEquations<'s, S, M>>,
        SystemEquations<'s, S, M>: 'a,
    {
        let result = self.segment_steps(&mut solver);
        self.add_stats(solver.get_statistics());
        result
    }

    fn add_stats(&mut self, st: &OdeSolverStatistics) {
        let s = &mut self.stats;
        s.steps += st.number_of_steps;
        s.error_test_failures += st.number_of_error_test_failures;
        s.nonlinear_failures += st.number_of_nonlinear_solver_fails;
        s.rejected_steps += st.number_of_error_test_failures + st.number_of_nonlinear_solver_fails;
        s.newton_iterations += st.number_of_nonlinear_solver_iterations;
        s.lu_factorisations += st.number_of_linear_solver_setups;
        self.base_steps += st.number_of_steps;
    }

    fn segment_steps<'a, Sol>(&mut self, s: &mut Sol) -> Result<Outcome, SolveError>
    where
        Sol: OdeSolverMethod<'a, SystemEquations<'s, S, M>>,
        SystemEquations<'s, S, M>: 'a,
    {
        let eqn = &s.problem().eqn;
        let t0 = s.state().t;
        let mut t_prev = t0;
        let (mut tstop, mut stop_is_event) = self.next_stop(t0);
        if tstop - t0 <= self.tiny(t0) {
            // an event is due now: let the caller's settling handle it
            return Ok(Outcome::Restart {
                t: t0,
                y: M::slice(s.state().y).to_vec(),
                fired: Vec::new(),
                crossing: Crossing::default(),
            });
        }
        s.set_stop_time(tstop).map_err(|e| self.step_error(s, e))?;
        loop {
            let reason = s.step().map_err(|e| self.step_error(s, e))?;
            let t = s.state().t;
            let steps = self.base_steps + s.get_statistics().number_of_steps;
            if steps > self.opts.max_steps {
                return Err(SolveError::TooManySteps { t, steps });
            }
            if self.sys.interrupted() {
                return Err(SolveError::Interrupted { t });
            }
            self.check_finite(t, M::slice(s.state().y))?;
            match reason {
                OdeSolverStopReason::InternalTimestep => {
                    self.emit_until(s, t)?;
                    if self.every_step {
                        self.push_row(t, M::slice(s.state().y));
                    }
                    t_prev = t;
                }
                OdeSolverStopReason::TstopReached => {
                    self.emit_until(s, t)?;
                    if !stop_is_event {
                        return Ok(Outcome::Finished);
                    }
                    if self.every_step {
                        self.push_row(t, M::slice(s.state().y));
                    }
                    let y_left = M::slice(s.state().y).to_vec();
                    let mut y = y_left.clone();
                    if self.handle(t, &mut y, &[], true, &y_left)? {
                        return Ok(Outcome::Restart {
                            t,
                            y,
                            fired: Vec::new(),
                            crossing: Crossing::default(),
                        });
                    }
                    (tstop, stop_is_event) = self.next_stop(t);
                    if tstop - t <= self.tiny(t) {
                        return Ok(Outcome::Restart {
                            t,
                            y,
                            fired: Vec::new(),
                            crossing: Crossing::default(),
                        });
                    }
                    s.set_stop_time(tstop).map_err(|e| self.step_error(s, e))?;
                    t_prev = t;
                }
                OdeSolverStopReason::RootFound(t_root, index) => {
                    self.emit_until(s, t_root)?;
                    // the roots at the start of the step and at the located root, as the root
                    // finder saw them, tell which of them changed sign
                    s.interpolate_inplace(t_prev, &mut self.scratch)
                        .map_err(|e| SolveError::Interpolation {
                            t: t_prev,
                            cause: e.to_string(),
                        })?;
                    eqn.eval_roots(t_prev, M::slice(&self.scratch), &mut self.g_a);
                    s.state_mut_back(t_root)
                        .map_err(|e| SolveError::Interpolation {
                            t: t_root,
                            cause: e.to_string(),
                        })?;
                    let y_left = M::slice(s.state().y).to_vec();
                    self.check_finite(t_root, &y_left)?;
                    eqn.eval_roots(t_root, &y_left, &mut self.g_b);
                    let mut fired: Vec<usize> = (0..self.g_a.len())
                        .filter(|&i| {
                            let (a, b) = (self.g_a[i], self.g_b[i]);
                            a * b < 0.0 || (b == 0.0 && a != 0.0)
                        })
                        .collect();
                    if !fired.contains(&index) {
                        fired.push(index);
                        fired.sort_unstable();
                    }
                    // the motion that carried the roots across, before the event switches it
                    self.sys.rhs(t_root, &y_left, &mut self.dy_before);
                    self.stats.rhs_evals += 1;
                    let mut y = y_left.clone();
                    let changed = self.handle(t_root, &mut y, &fired, false, &y_left)?;
                    if changed || tstop - t_root <= self.tiny(t_root) {
                        let fired = fired.iter().map(|&i| (i, self.g_a[i])).collect();
                        let states_jumped = y[..self.nd]
                            .iter()
                            .zip(&y_left[..self.nd])
                            .any(|(a, b)| a.to_bits() != b.to_bits());
                        return Ok(Outcome::Restart {
                            t: t_root,
                            y,
                            fired,
                            crossing: Crossing {
                                states_jumped,
                                step: t_root - t_prev,
                            },
                        });
                    }
                    // nothing changed: carry on with this solver from the root (state_mut_back
                    // re-initialises diffsol's root finder there)
                    t_prev = t_root;
                }
            }
        }
    }

    /// Output rows for grid times up to `t_limit`, from the solver's interpolant.
    fn emit_until<'a, Sol>(&mut self, s: &Sol, t_limit: f64) -> Result<(), SolveError>
    where
        Sol: OdeSolverMethod<'a, SystemEquations<'s, S, M>>,
        SystemEquations<'s, S, M>: 'a,
    {
        let t_state = s.state().t;
        let slack = self.tiny(t_limit);
        while let Some(tg) = self.grid.peek() {
            if tg > t_limit + slack {
                break;
            }
            if (tg - t_state).abs() <= slack {
                let mut row = M::slice(s.state().y).to_vec();
                let solved = self.solve_algebraic_row(tg, &mut row);
                self.count_row(solved);
                self.out_y.push(row);
            } else {
                s.interpolate_inplace(tg, &mut self.scratch).map_err(|e| {
                    SolveError::Interpolation {
                        t: tg,
                        cause: e.to_string(),
                    }
                })?;
                let mut row = M::slice(&self.scratch).to_vec();
                let solved = self.solve_algebraic_row(tg, &mut row);
                self.count_row(solved);
                self.out_y.push(row);
            }
            self.out_t.push(tg);
            self.grid.next += 1;
            let row = self.out_y.last().map(Vec::as_slice).unwrap_or(&[]);
            self.check_finite(tg, row)?;
        }
        Ok(())
    }

    fn step_error<'a, Sol>(&self, s: &Sol, e: DiffsolError) -> SolveError
    where
        Sol: OdeSolverMethod<'a, SystemEquations<'s, S, M>>,
        SystemEquations<'s, S, M>: 'a,
    {
        let st = s.state();
        let (t, h) = (st.t, st.h);
        if let DiffsolError::OdeSolverError(OdeSolverError::TooManyTimesteps { .. }) = e {
            return SolveError::TooManySteps {
                t,
                steps: self.base_steps + s.get_statistics().number_of_steps,
            };
        }
        let (y, dy) = (M::slice(st.y), M::slice(st.dy));
        let rtol = self.opts.rtol;
        let mut rank: Vec<(usize, f64)> = (0..self.n)
            .map(|i| {
                let w = (dy[i] * h).abs() / (self.atol[i] + rtol * y[i].abs());
                (i, if w.is_finite() { w } else { f64::INFINITY })
            })
            .collect();
        rank.sort_by(|a, b| b.1.total_cmp(&a.1));
        SolveError::StepFailed {
            t,
            h,
            cause: e.to_string(),
            worst: rank
                .iter()
                .take(WORST)
                .map(|&(i, _)| (self.sys.state_name(i), y[i]))
                .collect(),
        }
    }
}
