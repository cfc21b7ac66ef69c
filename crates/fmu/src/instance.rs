//! One FMU instance: the model flattened from the resources folder, and the hybrid runtime
//! of kirchhoff-sim ([`ModelSystem`]) over it, driven either by the importer's integrator
//! (Model Exchange) or by Kirchhoff's own solver between communication points
//! (Co-Simulation). FMI-version independent: the C entry points in [`crate::fmi2`] are a
//! thin layer over it.

use std::path::Path;
use std::ptr::NonNull;

use kirchhoff_flatten::Dae;
use kirchhoff_netlist::Model;
use kirchhoff_sim::system::ModelSystem;
use kirchhoff_sim::{SimOptions, SimRequest};
use kirchhoff_solve::{DaeSystem, SolveError, SolverOptions};
use kirchhoff_symbolic::Tape;

use crate::bundle;
use crate::variables::{Exposed, Ref};
use crate::FmuError;

/// Where the instance is in the FMI state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    Initialization,
    /// Co-Simulation stepping, or Model Exchange's event / continuous-time modes.
    Running,
    Terminated,
    /// An error left the instance unusable until `fmi2Reset`.
    Failed,
}

impl Phase {
    fn text(self) -> &'static str {
        match self {
            Phase::Instantiated => "before fmi2EnterInitializationMode",
            Phase::Initialization => "in initialization mode",
            Phase::Running => "after initialization",
            Phase::Terminated => "after fmi2Terminate",
            Phase::Failed => "after an error (call fmi2Reset or fmi2FreeInstance)",
        }
    }
}

/// The flattened model, owned on the heap at a fixed address so that the hybrid runtime can
/// borrow it for the instance's lifetime.
struct OwnedDae(NonNull<Dae>);

impl OwnedDae {
    fn new(dae: Dae) -> Self {
        Self(NonNull::from(Box::leak(Box::new(dae))))
    }
    fn get(&self) -> &Dae {
        // SAFETY: the pointer comes from `Box::leak` and is freed only in `drop`.
        unsafe { self.0.as_ref() }
    }
    /// Only while no [`ModelSystem`] borrows the model (checked by the callers).
    fn get_mut(&mut self) -> &mut Dae {
        // SAFETY: as `get`; exclusive because `Instance::sys` is `None` (see its callers).
        unsafe { self.0.as_mut() }
    }
    /// A borrow for the runtime. SAFETY: the caller keeps it no longer than `self` and takes
    /// no `get_mut` while it lives (`Instance` declares `sys` before `dae`, so it is dropped
    /// first, and mutates the model only while `sys` is `None`).
    unsafe fn forever(&self) -> &'static Dae {
        unsafe { &*self.0.as_ptr() }
    }
}

impl Drop for OwnedDae {
    fn drop(&mut self) {
        // SAFETY: from `Box::leak` in `new`, dropped once.
        drop(unsafe { Box::from_raw(self.0.as_ptr()) });
    }
}

/// The outcome of an event iteration (Model Exchange's `fmi2NewDiscreteStates`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventInfo {
    pub states_changed: bool,
    pub next_event_time: Option<f64>,
}

pub struct Instance {
    // declared before `dae`: dropped first, as it borrows it
    sys: Option<ModelSystem<'static>>,
    dae: OwnedDae,
    model: Model,
    pub exposed: Exposed,
    /// Every exposed variable, in value-reference order.
    tape: Tape,
    regs: Vec<f64>,
    values: Vec<f64>,
    /// The full right-hand side (derivatives, then algebraic residuals).
    rhs: Vec<f64>,
    /// The solver vector: differential states, then algebraic unknowns.
    y: Vec<f64>,
    t: f64,
    phase: Phase,
    stop_time: Option<f64>,
    tolerance: Option<f64>,
    opts: Option<SimOptions>,
    /// The algebraic unknowns and `values` belong to the current (t, states).
    algebraic_fresh: bool,
    values_fresh: bool,
    /// Event indicators right after the last event iteration: a sign change since is a
    /// crossing (the relations are frozen in between, so each indicator's hysteresis side is
    /// fixed).
    indicators_ref: Vec<f64>,
}

fn solve_err(call: &'static str, t: f64) -> impl Fn(SolveError) -> FmuError {
    move |source| FmuError::Solve { call, t, source }
}

impl Instance {
    /// Instantiate from an extracted FMU's resources folder, checking the GUID the importer
    /// read from `modelDescription.xml`.
    pub fn from_resources(dir: &Path, guid: Option<&str>) -> Result<Self, FmuError> {
        let loaded = bundle::load(dir)?;
        if let Some(g) = guid {
            if g != loaded.guid {
                return Err(FmuError::Guid {
                    given: g.to_string(),
                    expected: loaded.guid,
                });
            }
        }
        Ok(Self::new(loaded.model, loaded.dae))
    }

    pub fn new(model: Model, dae: Dae) -> Self {
        let exposed = Exposed::of(&model, &dae);
        let tape = dae
            .output_tape(&exposed.var_names())
            .expect("Exposed keeps only computable variables");
        let regs = vec![0.0; tape.n_registers().max(dae.scratch_len()).max(1)];
        let n = dae.size();
        let y = dae.y0();
        let nr = dae.relations.len();
        Self {
            sys: None,
            values: vec![0.0; exposed.vars.len()],
            exposed,
            tape,
            regs,
            rhs: vec![0.0; n],
            y,
            t: 0.0,
            phase: Phase::Instantiated,
            stop_time: None,
            tolerance: None,
            opts: None,
            algebraic_fresh: false,
            values_fresh: false,
            indicators_ref: vec![0.0; nr],
            dae: OwnedDae::new(dae),
            model,
        }
    }

    pub fn dae(&self) -> &Dae {
        self.dae.get()
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    pub fn time(&self) -> f64 {
        self.t
    }

    /// Mark the instance unusable after an error in a call that changes its state.
    pub fn fail(&mut self) {
        self.phase = Phase::Failed;
    }

    fn expect(
        &self,
        call: &'static str,
        ok: &[Phase],
        expected: &'static str,
    ) -> Result<(), FmuError> {
        if ok.contains(&self.phase) {
            Ok(())
        } else {
            Err(FmuError::Phase {
                call,
                phase: self.phase.text(),
                expected,
            })
        }
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), FmuError> {
        self.expect(
            "fmi2SetupExperiment",
            &[Phase::Instantiated],
            "expected it before fmi2EnterInitializationMode",
        )?;
        self.tolerance = tolerance;
        self.t = start;
        self.stop_time = stop;
        Ok(())
    }

    pub fn enter_initialization(&mut self) -> Result<(), FmuError> {
        self.expect(
            "fmi2EnterInitializationMode",
            &[Phase::Instantiated],
            "expected it once, after fmi2Instantiate",
        )?;
        self.phase = Phase::Initialization;
        Ok(())
    }

    /// The run's settings: the model's experiment, the importer's stop time and tolerance
    /// taking precedence (as `--t-end` and `--rtol` would).
    fn sim_options(&self) -> Result<SimOptions, FmuError> {
        let dae = self.dae();
        let t_end = self.stop_time.filter(|&t| t > self.t);
        let req = SimRequest {
            rtol: self.tolerance,
            outputs: Some(Vec::new()),
            ..SimRequest::default()
        };
        let with_end = |t| SimRequest {
            t_end: Some(t),
            output_interval: Some(t),
            ..req.clone()
        };
        // without a stop time from the importer or the model, 1 s: the run's end is the
        // importer's to decide, and resolving needs one
        let t_end = match t_end {
            Some(t) => t,
            None if self.model.experiment.t_end.is_some() => {
                return Ok(req.resolve(&self.model, dae)?)
            }
            None => 1.0,
        };
        Ok(with_end(t_end).resolve(&self.model, dae)?)
    }

    /// Leave initialization: start state (the model's start values with the overrides, or
    /// its static equilibrium when the model asks for one), consistent algebraic part,
    /// relations and discrete variables settled, as `kirchhoff simulate` starts.
    pub fn exit_initialization(&mut self) -> Result<(), FmuError> {
        self.expect(
            "fmi2ExitInitializationMode",
            &[Phase::Initialization],
            "expected it after fmi2EnterInitializationMode",
        )?;
        let opts = self.sim_options()?;
        // SAFETY: `sys` is dropped before `dae` and the model is not mutated while it lives
        let dae = unsafe { self.dae.forever() };
        let start = kirchhoff_sim::start_state(dae, opts.initial)?;
        let mut y = start.unwrap_or_else(|| dae.y0());
        let sys = ModelSystem::new(dae, opts.rtol);
        sys.initialize(self.t, &mut y)
            .map_err(solve_err("fmi2ExitInitializationMode", self.t))?;
        self.y = y;
        self.sys = Some(sys);
        self.opts = Some(opts);
        self.algebraic_fresh = true;
        self.values_fresh = false;
        self.phase = Phase::Running;
        self.reference_indicators();
        Ok(())
    }

    pub fn terminate(&mut self) -> Result<(), FmuError> {
        self.expect(
            "fmi2Terminate",
            &[Phase::Running, Phase::Initialization],
            "expected it after initialization",
        )?;
        self.phase = Phase::Terminated;
        Ok(())
    }

    fn lookup(&self, vr: u32) -> Result<Ref, FmuError> {
        self.exposed
            .lookup(vr)
            .ok_or(FmuError::UnknownValueReference {
                vr,
                end: self.exposed.end_vr(),
            })
    }

    /// Set a parameter (before initialization ends), as `--set` does: by name, its
    /// dependents recomputed, bounds and structural parameters checked.
    pub fn set_real(&mut self, vr: u32, value: f64) -> Result<(), FmuError> {
        let call = "fmi2SetReal";
        match self.lookup(vr)? {
            Ref::Param(k) => {
                self.expect(
                    call,
                    &[Phase::Instantiated, Phase::Initialization],
                    "parameters are fixed once initialization ends",
                )?;
                debug_assert!(self.sys.is_none());
                let name = self.exposed.params[k].name.clone();
                self.dae
                    .get_mut()
                    .set_params(&[(name, value)])
                    .map_err(kirchhoff_sim::SimError::from)?;
                self.y = self.dae().y0();
                self.values_fresh = false;
                Ok(())
            }
            Ref::Var(k) => Err(FmuError::NotSettable {
                call,
                name: self.exposed.vars[k].name.clone(),
                reason: "it is computed by the model (only parameters can be set)",
            }),
            Ref::Derivative(k) => Err(FmuError::NotSettable {
                call,
                name: format!("der({})", self.dae().states[k].name),
                reason: "a derivative is computed by the model",
            }),
        }
    }

    /// The current value of a value reference.
    pub fn get_real(&mut self, vr: u32) -> Result<f64, FmuError> {
        let r = self.lookup(vr)?;
        self.expect(
            "fmi2GetReal",
            &[
                Phase::Instantiated,
                Phase::Initialization,
                Phase::Running,
                Phase::Terminated,
            ],
            "expected a live instance",
        )?;
        match r {
            Ref::Param(k) => Ok(self.dae().p[self.exposed.params[k].index]),
            Ref::Var(k) => {
                self.refresh_values()?;
                Ok(self.values[k])
            }
            Ref::Derivative(k) => {
                self.refresh_rhs()?;
                Ok(self.rhs[k])
            }
        }
    }

    /// Solve the algebraic unknowns for the current time and states (Model Exchange sets the
    /// differential states alone).
    fn refresh_algebraic(&mut self) -> Result<(), FmuError> {
        let dae = self.dae.get();
        if self.algebraic_fresh || dae.size() == dae.n_diff {
            self.algebraic_fresh = true;
            return Ok(());
        }
        let Some(sys) = &self.sys else {
            return Ok(());
        };
        let tol = self.opts.as_ref().map_or(1e-6, |o| o.rtol);
        kirchhoff_solve::consistent_initial(sys, self.t, &mut self.y, tol)
            .map_err(solve_err("solving the algebraic part", self.t))?;
        self.algebraic_fresh = true;
        Ok(())
    }

    fn refresh_rhs(&mut self) -> Result<(), FmuError> {
        self.refresh_algebraic()?;
        match &self.sys {
            Some(sys) => sys.rhs(self.t, &self.y, &mut self.rhs),
            None => {
                let dae = self.dae.get();
                let modes = dae.relations_now(self.t, &self.y, &dae.p, &mut self.regs);
                dae.rhs(
                    self.t,
                    &self.y,
                    &dae.p,
                    Some(&modes),
                    &mut self.regs,
                    &mut self.rhs,
                );
            }
        }
        Ok(())
    }

    fn refresh_values(&mut self) -> Result<(), FmuError> {
        if self.values_fresh {
            return Ok(());
        }
        self.refresh_algebraic()?;
        let dae = self.dae.get();
        let snap = match &self.sys {
            Some(sys) => sys.snapshot(self.t),
            None => kirchhoff_sim::system::Snapshot {
                t: self.t,
                modes: dae.relations_now(self.t, &self.y, &dae.p, &mut self.regs),
                p: dae.p.clone(),
            },
        };
        let modes = if dae.size() == 0 {
            // nothing integrates, so no event fires: relations of time are taken as they stand
            dae.relations_now(self.t, &self.y, &snap.p, &mut self.regs)
        } else {
            snap.modes
        };
        self.tape.eval(
            self.t,
            &self.y,
            &snap.p,
            Some(&modes),
            &mut self.regs,
            &mut self.values,
        );
        self.values_fresh = true;
        Ok(())
    }

    fn running(&self, call: &'static str) -> Result<&ModelSystem<'static>, FmuError> {
        self.expect(
            call,
            &[Phase::Running],
            "expected it after fmi2ExitInitializationMode",
        )?;
        Ok(self
            .sys
            .as_ref()
            .expect("a running instance has its runtime"))
    }

    // ---------------------------------------------------------------- Co-Simulation

    /// Integrate from the current communication point `t` over `h` with Kirchhoff's own
    /// solver (the model's method and tolerances), events inside the step handled as
    /// `kirchhoff simulate` handles them.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmuError> {
        let call = "fmi2DoStep";
        let sys = self.running(call)?;
        if (t - self.t).abs() > 1e-9 * (1.0 + t.abs()) {
            return Err(FmuError::CommunicationPoint {
                given: t,
                time: self.t,
            });
        }
        if !(h > 0.0 && h.is_finite()) {
            return Err(FmuError::Length {
                call,
                what: "the communication step size",
                given: 0,
                expected: 1,
            });
        }
        let opts = self.opts.as_ref().expect("set at initialization");
        if self.dae.get().size() > 0 {
            let solver = SolverOptions {
                method: opts.solver,
                rtol: opts.rtol,
                atol: opts.atol,
                t_start: self.t,
                t_end: self.t + h,
                output_interval: h,
                record_events: false,
                ..SolverOptions::default()
            };
            let sol =
                kirchhoff_solve::simulate(sys, self.y.clone(), &solver).map_err(|source| {
                    FmuError::Solve {
                        call,
                        t: self.t,
                        source,
                    }
                })?;
            if let Some(last) = sol.states.last() {
                self.y.copy_from_slice(last);
            }
        }
        self.t += h;
        self.values_fresh = false;
        self.algebraic_fresh = true;
        Ok(())
    }

    // ---------------------------------------------------------------- Model Exchange

    pub fn n_states(&self) -> usize {
        self.dae.get().n_diff
    }

    pub fn set_time(&mut self, t: f64) -> Result<(), FmuError> {
        self.running("fmi2SetTime")?;
        if t != self.t {
            self.t = t;
            self.algebraic_fresh = false;
            self.values_fresh = false;
        }
        Ok(())
    }

    pub fn set_states(&mut self, x: &[f64]) -> Result<(), FmuError> {
        let call = "fmi2SetContinuousStates";
        self.running(call)?;
        let n = self.n_states();
        if x.len() != n {
            return Err(FmuError::Length {
                call,
                what: "the state vector",
                given: x.len(),
                expected: n,
            });
        }
        self.y[..n].copy_from_slice(x);
        self.algebraic_fresh = false;
        self.values_fresh = false;
        Ok(())
    }

    pub fn get_states(&self, x: &mut [f64]) -> Result<(), FmuError> {
        let n = self.n_states();
        self.check_len("fmi2GetContinuousStates", "the state vector", x.len(), n)?;
        x.copy_from_slice(&self.y[..n]);
        Ok(())
    }

    pub fn nominals(&self, x: &mut [f64]) -> Result<(), FmuError> {
        let n = self.n_states();
        self.check_len(
            "fmi2GetNominalsOfContinuousStates",
            "the nominal vector",
            x.len(),
            n,
        )?;
        for (o, s) in x.iter_mut().zip(&self.dae.get().states) {
            *o = s.nominal;
        }
        Ok(())
    }

    fn check_len(
        &self,
        call: &'static str,
        what: &'static str,
        given: usize,
        expected: usize,
    ) -> Result<(), FmuError> {
        if given == expected {
            Ok(())
        } else {
            Err(FmuError::Length {
                call,
                what,
                given,
                expected,
            })
        }
    }

    pub fn derivatives(&mut self, dx: &mut [f64]) -> Result<(), FmuError> {
        let call = "fmi2GetDerivatives";
        let n = self.n_states();
        self.check_len(call, "the derivative vector", dx.len(), n)?;
        self.running(call)?;
        self.refresh_rhs()?;
        dx.copy_from_slice(&self.rhs[..n]);
        Ok(())
    }

    /// The zero-crossing functions of the model's relations, with the runtime's hysteresis;
    /// relations of time alone are time events (`nextEventTime`) and read as a constant 1.
    pub fn event_indicators(&mut self, g: &mut [f64]) -> Result<(), FmuError> {
        let call = "fmi2GetEventIndicators";
        let n = self.dae.get().relations.len();
        self.check_len(call, "the event indicator vector", g.len(), n)?;
        self.running(call)?;
        self.refresh_algebraic()?;
        let sys = self.sys.as_ref().expect("running");
        sys.roots(self.t, &self.y, g);
        Ok(())
    }

    fn reference_indicators(&mut self) {
        if let Some(sys) = &self.sys {
            sys.roots(self.t, &self.y, &mut self.indicators_ref);
        }
    }

    /// Event iteration at the current time: the relations whose indicator changed sign
    /// since the last event, and the time events due, handled by the runtime's event logic
    /// (toggled relations, discrete variables iterated, `reinit`, algebraic part re-solved).
    pub fn new_discrete_states(&mut self) -> Result<EventInfo, FmuError> {
        let call = "fmi2NewDiscreteStates";
        self.running(call)?;
        self.refresh_algebraic()?;
        let n = self.dae.get().relations.len();
        let mut g = vec![0.0; n];
        let sys = self.sys.as_ref().expect("running");
        sys.roots(self.t, &self.y, &mut g);
        let fired: Vec<usize> = (0..n)
            .filter(|&k| (g[k] > 0.0) != (self.indicators_ref[k] > 0.0))
            .collect();
        let t = self.t;
        let due = sys
            .next_time_event(t)
            .is_some_and(|te| te <= t + 1e-12 * (1.0 + t.abs()));
        let before = self.y.clone();
        if !fired.is_empty() || due {
            sys.handle_event(t, &mut self.y, &fired, due)
                .map_err(|e| FmuError::Solve {
                    call,
                    t,
                    source: SolveError::Event(e),
                })?;
        }
        let next = sys.next_time_event(t).filter(|&te| te > t);
        self.values_fresh = false;
        self.reference_indicators();
        Ok(EventInfo {
            states_changed: before[..self.n_states()] != self.y[..self.n_states()],
            next_event_time: next,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// models/examples/mass_spring.json: 1 kg on 10 kN/m from 5 mm, x(t) = 5 mm·cos(100 t).
    const MASS_SPRING: &str = include_str!("../../../models/examples/mass_spring.json");

    fn instance() -> Instance {
        let (model, dae) =
            bundle::build(MASS_SPRING, Path::new("mass_spring.json"), &[]).expect("loads");
        Instance::new(model, dae)
    }

    fn vr(inst: &Instance, name: &str) -> u32 {
        let np = inst.exposed.n_params();
        if let Some(k) = inst.exposed.params.iter().position(|p| p.name == name) {
            return k as u32;
        }
        (np + inst
            .exposed
            .vars
            .iter()
            .position(|v| v.name == name)
            .unwrap()) as u32
    }

    fn initialised(inst: &mut Instance) {
        inst.setup_experiment(None, 0.0, Some(0.2)).unwrap();
        inst.enter_initialization().unwrap();
        inst.exit_initialization().unwrap();
    }

    /// Co-Simulation in 1 ms communication steps follows the free vibration within the
    /// model's rtol 1e-8 (accumulated over 100 solver restarts) of the 5 mm amplitude.
    #[test]
    fn issue16_co_simulation_gives_the_free_vibration() {
        let mut inst = instance();
        initialised(&mut inst);
        let x = vr(&inst, "mass.x");
        let mut worst = 0.0f64;
        for k in 0..100 {
            inst.do_step(k as f64 * 1e-3, 1e-3).unwrap();
            let t = inst.time();
            worst = worst.max((inst.get_real(x).unwrap() - 5e-3 * (100.0 * t).cos()).abs());
        }
        assert!(
            worst < 5e-8,
            "largest deviation from 5 mm·cos(100 t): {worst:e} m"
        );
    }

    /// Model Exchange: the derivatives are the equations of motion, x' = v and
    /// v' = −(k/m)·x, at any state the importer sets.
    #[test]
    fn issue16_model_exchange_derivatives_are_the_equations_of_motion() {
        let mut inst = instance();
        initialised(&mut inst);
        let names: Vec<String> = inst.dae().states[..inst.n_states()]
            .iter()
            .map(|s| s.name.clone())
            .collect();
        let (ix, iv) = (
            names.iter().position(|n| n == "mass.x").unwrap(),
            names.iter().position(|n| n == "mass.v").unwrap(),
        );
        let mut s = vec![0.0; 2];
        s[ix] = 2e-3;
        s[iv] = 0.3;
        inst.set_states(&s).unwrap();
        let mut dx = vec![0.0; 2];
        inst.derivatives(&mut dx).unwrap();
        assert_eq!(dx[ix], 0.3);
        assert!((dx[iv] + 1e4 * 2e-3).abs() < 1e-12, "{}", dx[iv]);
    }

    /// A parameter set before initialisation acts as `--set`: k = 40 kN/m doubles ω, so
    /// after π/200 s the mass is at −5 mm; once running, parameters are fixed.
    #[test]
    fn issue16_parameters_act_as_set_and_are_fixed_after_initialisation() {
        let mut inst = instance();
        let k = vr(&inst, "k");
        inst.set_real(k, 4e4).unwrap();
        initialised(&mut inst);
        let h = std::f64::consts::PI / 200.0;
        inst.do_step(0.0, h).unwrap();
        let x = inst.get_real(vr(&inst, "mass.x")).unwrap();
        assert!((x + 5e-3).abs() < 5e-9, "x(π/200) = {x} m");
        let e = inst.set_real(k, 1e4).unwrap_err().to_string();
        assert!(
            e.contains("parameters are fixed once initialization ends"),
            "{e}"
        );
    }

    /// Bad use is an error naming the call and what was expected, not a panic.
    #[test]
    fn issue16_bad_use_names_the_call() {
        let mut inst = instance();
        let e = inst.do_step(0.0, 1e-3).unwrap_err().to_string();
        assert_eq!(
            e,
            "fmi2DoStep is not allowed before fmi2EnterInitializationMode: expected it after fmi2ExitInitializationMode"
        );
        let e = inst.get_real(9999).unwrap_err().to_string();
        assert!(
            e.starts_with("value reference 9999 is not one of this FMU's"),
            "{e}"
        );
        let e = inst
            .set_real(vr(&inst, "mass.x"), 1.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("cannot be set"), "{e}");
        let e = inst.set_real(vr(&inst, "m"), -1.0).unwrap_err();
        assert!(matches!(e, FmuError::Model(_)), "{e}");
    }
}
