//! The flattened model as the solver sees it: [`kirchhoff_solve::DaeSystem`]
//! over a [`Dae`], with the hybrid part — relations frozen between events
//! (toggled when their zero-crossing function changes sign) and discrete
//! variables updated by event iteration (Modelica semantics: at an event the
//! update rules are applied with the algebraic part re-solved until no
//! discrete value changes).

use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};

use kirchhoff_flatten::Dae;
use kirchhoff_solve::{consistent_initial, DaeSystem, EventError};

/// The hybrid state in force from an event on.
#[derive(Clone, Debug)]
pub struct Snapshot {
    pub t: f64,
    pub modes: Vec<bool>,
    pub p: Vec<f64>,
}

pub struct ModelSystem<'a> {
    pub dae: &'a Dae,
    modes: RefCell<Vec<bool>>,
    p: RefCell<Vec<f64>>,
    regs: RefCell<Vec<f64>>,
    /// Each hot tape's own registers, its parameter-only prelude evaluated once.
    rhs_regs: RefCell<Vec<f64>>,
    jac_regs: RefCell<Vec<f64>>,
    root_regs: RefCell<Vec<f64>>,
    last_fired: RefCell<Vec<f64>>,
    /// [`Dae::root_scale`] of each root function.
    root_scale: Vec<f64>,
    tol: f64,
    /// The hybrid state after every handled event, to evaluate outputs with
    /// what was in force at each output row.
    pub history: RefCell<Vec<Snapshot>>,
    /// The hybrid state after initialisation.
    pub initial_snapshot: RefCell<Option<Snapshot>>,
    /// Set by the caller (a Ctrl-C handler, a Python signal check) to stop the run.
    interrupt: Option<&'a AtomicBool>,
}

/// Event iterations before the discrete part is declared chattering.
const MAX_EVENT_ITERATIONS: usize = 50;

/// Relative width of the zero-crossing hysteresis (see [`ModelSystem::roots`]), in units
/// of each root function's scale ([`Dae::root_scale`]).
const HYSTERESIS: f64 = 1e-12;

impl<'a> ModelSystem<'a> {
    pub fn new(dae: &'a Dae, tol: f64) -> Self {
        let regs = vec![0.0; dae.scratch_len().max(1)];
        let (mut rr, mut jr, mut or) = (regs.clone(), regs.clone(), regs.clone());
        dae.prepare_rhs(&dae.p, &mut rr);
        dae.prepare_jacobian(&dae.p, &mut jr);
        dae.prepare_roots(&dae.p, &mut or);
        Self {
            dae,
            modes: RefCell::new(vec![false; dae.relations.len()]),
            p: RefCell::new(dae.p.clone()),
            regs: RefCell::new(regs),
            rhs_regs: RefCell::new(rr),
            jac_regs: RefCell::new(jr),
            root_regs: RefCell::new(or),
            last_fired: RefCell::new(vec![f64::NEG_INFINITY; dae.relations.len()]),
            root_scale: (0..dae.relations.len())
                .map(|k| dae.root_scale(k))
                .collect(),
            tol,
            history: RefCell::new(Vec::new()),
            initial_snapshot: RefCell::new(None),
            interrupt: None,
        }
    }

    /// Stop the run soon after `flag` is set (polled after every accepted step).
    pub fn with_interrupt(mut self, flag: Option<&'a AtomicBool>) -> Self {
        self.interrupt = flag;
        self
    }

    /// The error a failed run reports: [`SimError::Interrupted`](crate::SimError) when the
    /// interrupt flag stopped it, else `other`.
    pub(crate) fn interrupted_or(&self, other: crate::SimError) -> crate::SimError {
        match other {
            crate::SimError::Solve {
                source: kirchhoff_solve::SolveError::Interrupted { t },
                partial,
                ..
            } => crate::SimError::Interrupted { t, partial },
            e => e,
        }
    }

    pub fn snapshot(&self, t: f64) -> Snapshot {
        Snapshot {
            t,
            modes: self.modes.borrow().clone(),
            p: self.p.borrow().clone(),
        }
    }

    /// Consistent start: algebraic part solved, relations set from the
    /// start state, discrete variables resolved with `initial()` true, then
    /// once more with it false (as after Modelica's initialisation).
    pub fn initialize(&self, t0: f64, y: &mut [f64]) -> Result<(), kirchhoff_solve::SolveError> {
        let dae = self.dae;
        let ip = dae.initial_param as usize;
        self.p.borrow_mut()[ip] = 1.0;
        if dae.size() > dae.n_diff {
            consistent_initial(self, t0, y, self.tol)?;
        }
        let live = dae.relations_now(t0, y, &self.p.borrow(), &mut self.regs.borrow_mut());
        *self.modes.borrow_mut() = live;
        // `when` clauses do not fire during initialisation
        self.iterate(t0, y, &[], false)
            .map_err(kirchhoff_solve::SolveError::Event)?;
        self.p.borrow_mut()[ip] = 0.0;
        self.iterate(t0, y, &[], false)
            .map_err(kirchhoff_solve::SolveError::Event)?;
        *self.initial_snapshot.borrow_mut() = Some(self.snapshot(t0));
        Ok(())
    }

    /// Apply the update rules until the discrete values settle. Relations
    /// that just fired keep their toggled value (at the root their function
    /// is ~0, its sign is noise); the others take their value as it stands.
    fn iterate(
        &self,
        t: f64,
        y: &mut [f64],
        fired: &[usize],
        reinit: bool,
    ) -> Result<bool, EventError> {
        let dae = self.dae;
        let nd = dae.discrete.len();
        let mut new = vec![0.0; nd];
        let mut changed = false;
        for _ in 0..MAX_EVENT_ITERATIONS {
            {
                let p = self.p.borrow();
                let live = dae.relations_now(t, y, &p, &mut self.regs.borrow_mut());
                let mut modes = self.modes.borrow_mut();
                for (i, v) in live.into_iter().enumerate() {
                    if !fired.contains(&i) {
                        modes[i] = v;
                    }
                }
                if nd == 0 {
                    return Ok(changed);
                }
                dae.updates(t, y, &p, &modes, &mut self.regs.borrow_mut(), &mut new);
            }
            let same = {
                let p = self.p.borrow();
                dae.discrete
                    .iter()
                    .zip(&new)
                    .all(|(&k, &v)| p[k as usize] == v)
            };
            if same {
                return Ok(changed);
            }
            let p_before = self.p.borrow().clone();
            {
                let mut p = self.p.borrow_mut();
                for (&k, &v) in dae.discrete.iter().zip(&new) {
                    p[k as usize] = v;
                }
            }
            changed = true;
            // `when c then reinit(x, v)`: on a rising edge of c the state jumps
            if reinit && !dae.reinits.is_empty() {
                let p = self.p.borrow();
                let modes = self.modes.borrow();
                let mut values = vec![0.0; dae.reinits.len()];
                dae.reinit_values(t, y, &p, &modes, &mut self.regs.borrow_mut(), &mut values);
                for (&(pre, k), &v) in dae.reinits.iter().zip(&values) {
                    let j = dae
                        .discrete
                        .iter()
                        .position(|&d| d == pre)
                        .expect("reinit conditions are discrete");
                    let was = p_before[pre as usize] != 0.0;
                    if new[j] != 0.0 && !was {
                        y[k] = v;
                    }
                }
            }
            if dae.size() > dae.n_diff {
                consistent_initial(self, t, y, self.tol).map_err(|e| {
                    EventError::new(
                        t,
                        "event iteration",
                        format!("re-solving the algebraic part failed: {e}"),
                    )
                })?;
            }
        }
        Err(EventError::new(
            t,
            "event iteration",
            format!("the discrete variables did not settle after {MAX_EVENT_ITERATIONS} iterations (chattering mode logic)"),
        ))
    }
}

impl ModelSystem<'_> {
    /// The time relations that have not switched yet, each with the instant its function
    /// g = k·t + c crosses zero. A relation linear in time crosses once: it is pending while
    /// its mode differs from the value it takes after the crossing, however close that
    /// crossing is to `t` (an event at 1e-13 s after the start is an event like any other).
    fn pending_time_events(&self, t: f64) -> Vec<(usize, f64)> {
        let n = self.dae.relations.len();
        if !self.dae.time_slope.iter().any(|s| s.is_some()) {
            return Vec::new();
        }
        let mut g = vec![0.0; n];
        let y = vec![0.0; self.dae.size()];
        let modes = self.modes.borrow();
        self.dae.roots(
            t,
            &y,
            &self.p.borrow(),
            Some(&modes),
            &mut self.regs.borrow_mut(),
            &mut g,
        );
        (0..n)
            .filter_map(|k| {
                let slope = self.dae.time_slope[k]?;
                let after = match self.dae.relation_sense[k] {
                    // `>`/`>=` are true once g > 0, `<`/`<=` once g < 0
                    1 => slope > 0.0,
                    -1 => slope < 0.0,
                    // `==`/`!=` have no crossing to wait for
                    _ => return None,
                };
                (modes[k] != after).then(|| (k, t - g[k] / slope))
            })
            .collect()
    }
}

/// Two instants equal up to the round-off of computing a crossing `t − g/k` at one of
/// them (a few ulps of either).
fn same_instant(a: f64, b: f64) -> bool {
    (a - b).abs() <= 16.0 * f64::EPSILON * (a.abs() + b.abs())
}

impl DaeSystem for ModelSystem<'_> {
    fn size(&self) -> usize {
        self.dae.size()
    }
    fn n_differential(&self) -> usize {
        self.dae.n_diff
    }
    fn rhs(&self, t: f64, y: &[f64], out: &mut [f64]) {
        let modes = self.modes.borrow();
        self.dae.rhs_prepared(
            t,
            y,
            &self.p.borrow(),
            Some(&modes),
            &mut self.rhs_regs.borrow_mut(),
            out,
        );
    }
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        self.dae.jacobian_pattern()
    }
    fn jacobian(&self, t: f64, y: &[f64], values: &mut [f64]) {
        let modes = self.modes.borrow();
        self.dae.jacobian_prepared(
            t,
            y,
            &self.p.borrow(),
            Some(&modes),
            &mut self.jac_regs.borrow_mut(),
            values,
        );
    }
    fn nominal(&self) -> Vec<f64> {
        self.dae.states.iter().map(|s| s.nominal).collect()
    }
    fn n_roots(&self) -> usize {
        self.dae.relations.len()
    }
    /// The zero-crossing functions, each shifted by a tiny hysteresis beyond
    /// its threshold on the far side of its current value: a function that
    /// sits exactly on its threshold (a stuck clutch's relative speed is
    /// exactly 0) is then seen to leave it, and one just crossed is not seen
    /// to cross again at once.
    fn roots(&self, t: f64, y: &[f64], out: &mut [f64]) {
        let modes = self.modes.borrow();
        self.dae.roots_prepared(
            t,
            y,
            &self.p.borrow(),
            Some(&modes),
            &mut self.root_regs.borrow_mut(),
            out,
        );
        for (k, ((g, &sense), &m)) in out
            .iter_mut()
            .zip(&self.dae.relation_sense)
            .zip(modes.iter())
            .enumerate()
        {
            // relations of time alone switch as time events, exactly at their instant
            if self.dae.time_slope[k].is_some() {
                *g = 1.0;
                continue;
            }
            let side = match (sense, m) {
                (1, true) | (-1, false) => 1.0,
                (1, false) | (-1, true) => -1.0,
                _ => 0.0,
            };
            *g += side * HYSTERESIS * (self.root_scale[k] + g.abs());
        }
    }
    fn next_time_event(&self, t: f64) -> Option<f64> {
        self.pending_time_events(t)
            .into_iter()
            .map(|(_, tc)| tc)
            .min_by(|a, b| a.total_cmp(b))
    }

    fn handle_event(
        &self,
        t: f64,
        y: &mut [f64],
        roots: &[usize],
        time_event: bool,
    ) -> Result<bool, EventError> {
        let mut roots = roots.to_vec();
        if time_event {
            for (k, tc) in self.pending_time_events(t) {
                if tc <= t || same_instant(tc, t) {
                    roots.push(k);
                }
            }
        }
        let roots = &roots[..];
        let window = 1e-9 * (1.0 + t.abs());
        let mut g = vec![0.0; self.dae.relations.len()];
        self.roots(t, y, &mut g);
        let live = self
            .dae
            .relations_now(t, y, &self.p.borrow(), &mut self.regs.borrow_mut());
        let mut toggled = Vec::new();
        {
            let mut modes = self.modes.borrow_mut();
            let mut last = self.last_fired.borrow_mut();
            for &r in roots {
                // the completion of a crossing just handled is not a new crossing
                if (t - last[r]).abs() <= window {
                    continue;
                }
                // a function exactly 0 at the root decides by the relation itself
                // (an identically-zero function, e.g. fn ≤ 0 with fn ≡ 0, never crosses)
                let new = if g[r] == 0.0 { live[r] } else { !modes[r] };
                if new == modes[r] {
                    continue;
                }
                modes[r] = new;
                last[r] = t;
                toggled.push(r);
            }
        }
        if toggled.is_empty() {
            return Ok(false);
        }
        self.iterate(t, y, &toggled, true)?;
        self.history.borrow_mut().push(self.snapshot(t));
        Ok(true)
    }
    fn state_name(&self, i: usize) -> String {
        self.dae.states[i].name.clone()
    }
    fn root_switches_dynamics(&self, i: usize) -> bool {
        self.dae.relation_in_rhs[i]
    }
    fn root_name(&self, i: usize) -> String {
        format!("`{}`", self.dae.relation_text(i))
    }
    fn interrupted(&self) -> bool {
        self.interrupt.is_some_and(|f| f.load(Ordering::Relaxed))
    }
}
