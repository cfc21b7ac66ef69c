//! Time events and state events against closed-form solutions.

use std::cell::Cell;

use kirchhoff_solve::{
    simulate, DaeSystem, EventError, LinearAlgebra, Method, SolveError, SolverOptions,
};

const METHODS: [Method; 4] = [
    Method::Esdirk34,
    Method::TrBdf2,
    Method::Bdf,
    Method::Tsit45,
];

/// A 1 Hz spring-mass (unit mass) hit by a unit force step at t = 0.5, applied by switching a
/// discrete mode at the time event.
struct SteppedOscillator {
    omega: f64,
    force_on: Cell<bool>,
}

const T_STEP: f64 = 0.5;

impl DaeSystem for SteppedOscillator {
    fn size(&self) -> usize {
        2
    }
    fn n_differential(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, y: &[f64], out: &mut [f64]) {
        let f = if self.force_on.get() { 1.0 } else { 0.0 };
        out[0] = y[1];
        out[1] = -self.omega * self.omega * y[0] + f;
    }
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        vec![(0, 1), (1, 0)]
    }
    fn jacobian(&self, _t: f64, _y: &[f64], v: &mut [f64]) {
        v[0] = 1.0;
        v[1] = -self.omega * self.omega;
    }
    fn next_time_event(&self, t: f64) -> Option<f64> {
        (t < T_STEP).then_some(T_STEP)
    }
    fn handle_event(
        &self,
        t: f64,
        _y: &mut [f64],
        roots: &[usize],
        time_event: bool,
    ) -> Result<bool, EventError> {
        assert!(time_event && roots.is_empty());
        if (t - T_STEP).abs() > 1e-12 {
            return Err(EventError::new(t, "step", "unexpected time event"));
        }
        let was_on = self.force_on.replace(true);
        Ok(!was_on)
    }
}

/// Exact position: at rest until the step, then x = (1 - cos(omega (t - 0.5))) / omega^2.
fn stepped_exact(omega: f64, t: f64) -> f64 {
    if t <= T_STEP {
        0.0
    } else {
        (1.0 - (omega * (t - T_STEP)).cos()) / (omega * omega)
    }
}

#[test]
fn force_step_starts_the_motion_exactly_at_the_event_time() {
    // the solver must stop at t = 0.5, switch the force on and restart: no smearing of the step
    let omega = 2.0 * std::f64::consts::PI;
    for method in METHODS {
        let sys = SteppedOscillator {
            omega,
            force_on: Cell::new(false),
        };
        let opts = SolverOptions {
            method,
            rtol: 1e-8,
            atol: 1e-10,
            t_end: 2.0,
            output_interval: 0.01,
            ..Default::default()
        };
        let sol = simulate(&sys, vec![0.0, 0.0], &opts).unwrap();
        assert_eq!(sol.events.len(), 1);
        assert!(sol.events[0].time_event);
        assert_eq!(sol.events[0].time, T_STEP);
        assert_eq!(sol.stats.restarts, 1);
        // the event instant appears as a left and a right limit
        let at_event = sol.time.iter().filter(|&&t| t == T_STEP).count();
        assert!(at_event >= 2, "left and right limits recorded at the event");
        let err = sol
            .time
            .iter()
            .zip(&sol.states)
            .map(|(&t, y)| (y[0] - stepped_exact(omega, t)).abs() * omega * omega)
            .fold(0.0, f64::max);
        println!(
            "step {method}: max error {err:.2e} (relative to static deflection); {}",
            sol.stats
        );
        assert!(err < 1e-5, "{method}: step response error {err:e}");

        // the event costs no accuracy: the same motion started at t = 0.5 with the force already
        // on (no event at all) gives the same numbers
        let continuous = SteppedOscillator {
            omega,
            force_on: Cell::new(true),
        };
        let shifted = SolverOptions {
            t_start: T_STEP,
            ..opts.clone()
        };
        let reference = simulate(&continuous, vec![0.0, 0.0], &shifted).unwrap();
        let after: Vec<&Vec<f64>> = sol
            .time
            .iter()
            .zip(&sol.states)
            .filter(|(&t, _)| t >= T_STEP)
            .map(|(_, y)| y)
            .skip(2)
            .collect();
        let diff = after
            .iter()
            .zip(&reference.states[1..])
            .map(|(a, b)| (a[0] - b[0]).abs() * omega * omega)
            .fold(0.0, f64::max);
        assert!(
            diff < 1e-9,
            "{method}: restart at the event changed the motion by {diff:e}"
        );
    }
}

/// A ball dropped from `h` onto the ground: `y' = v`, `v' = -g`, root `y`, reinit `v = -e v`.
struct Ball {
    g: f64,
    e: f64,
}

impl DaeSystem for Ball {
    fn size(&self) -> usize {
        2
    }
    fn n_differential(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, y: &[f64], out: &mut [f64]) {
        out[0] = y[1];
        out[1] = -self.g;
    }
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        vec![(0, 1)]
    }
    fn jacobian(&self, _t: f64, _y: &[f64], v: &mut [f64]) {
        v[0] = 1.0;
    }
    fn n_roots(&self) -> usize {
        1
    }
    fn roots(&self, _t: f64, y: &[f64], out: &mut [f64]) {
        out[0] = y[0];
    }
    fn handle_event(
        &self,
        _t: f64,
        y: &mut [f64],
        roots: &[usize],
        time_event: bool,
    ) -> Result<bool, EventError> {
        assert!(!time_event);
        assert_eq!(roots, &[0]);
        y[1] *= -self.e;
        Ok(true)
    }
    fn state_name(&self, i: usize) -> String {
        ["ball.y", "ball.v"][i].to_string()
    }
}

/// Impact times from height h: t1 = sqrt(2h/g), then flights of 2 e^k v1 / g.
fn bounce_times(h: f64, g: f64, e: f64, n: usize) -> Vec<f64> {
    let t1 = (2.0 * h / g).sqrt();
    let v1 = g * t1;
    let mut times = vec![t1];
    for k in 1..n {
        times.push(times[k - 1] + 2.0 * e.powi(k as i32) * v1 / g);
    }
    times
}

#[test]
fn ball_bounces_at_the_analytic_impact_times() {
    // each impact reverses the velocity with restitution 0.8; impact times follow a geometric series
    let (h, g, e) = (1.0, 9.81, 0.8);
    let expected = bounce_times(h, g, e, 5);
    let t_end = expected[4] + 0.5 * (expected[4] - expected[3]);
    for method in METHODS {
        for la in [LinearAlgebra::Dense, LinearAlgebra::Sparse] {
            let opts = SolverOptions {
                method,
                linear_algebra: la,
                rtol: 1e-8,
                atol: 1e-10,
                t_end,
                output_interval: 0.01,
                ..Default::default()
            };
            let sol = simulate(&Ball { g, e }, vec![h, 0.0], &opts).unwrap();
            let times: Vec<f64> = sol.events.iter().map(|ev| ev.time).collect();
            assert_eq!(times.len(), 5, "{method}/{la}: five impacts, got {times:?}");
            let err = times
                .iter()
                .zip(&expected)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            println!(
                "ball {method} {la}: impact-time error {err:.2e}; {}",
                sol.stats
            );
            assert!(err < 1e-6, "{method}/{la}: impact times off by {err:e}");
            // the ball never goes measurably below the ground
            let lowest = sol
                .states
                .iter()
                .map(|y| y[0])
                .fold(f64::INFINITY, f64::min);
            assert!(lowest > -1e-9, "{method}/{la}: ball reached y = {lowest:e}");
            // right after an impact it moves up with e times the impact speed
            for (k, ev) in sol.events.iter().enumerate() {
                let i = sol.time.iter().rposition(|&t| t == ev.time).unwrap();
                let v_impact = g * expected[0] * e.powi(k as i32);
                assert!(
                    (sol.states[i][1] - e * v_impact).abs() < 1e-5,
                    "rebound speed after impact {k}"
                );
            }
        }
    }
}

/// `y' = 1` with a root at `y = 0` whose handler puts the state back just below zero: the
/// crossing repeats immediately, forever.
struct Chatter;

impl DaeSystem for Chatter {
    fn size(&self) -> usize {
        1
    }
    fn n_differential(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, _y: &[f64], out: &mut [f64]) {
        out[0] = 1.0;
    }
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        vec![]
    }
    fn jacobian(&self, _t: f64, _y: &[f64], _v: &mut [f64]) {}
    fn n_roots(&self) -> usize {
        1
    }
    fn roots(&self, _t: f64, y: &[f64], out: &mut [f64]) {
        out[0] = y[0];
    }
    fn handle_event(
        &self,
        _t: f64,
        y: &mut [f64],
        _roots: &[usize],
        _time_event: bool,
    ) -> Result<bool, EventError> {
        y[0] = -1e-15;
        Ok(true)
    }
}

#[test]
fn a_root_that_refires_at_the_same_instant_is_reported_as_chattering() {
    // the crossing at t = 1 repeats without time advancing: the run must stop, not hang
    let opts = SolverOptions {
        t_end: 2.0,
        ..Default::default()
    };
    let err = simulate(&Chatter, vec![-1.0], &opts).unwrap_err();
    println!("{err}");
    match err {
        SolveError::Chattering { t, roots, .. } => {
            assert!((t - 1.0).abs() < 1e-6, "chattering at t = {t}");
            assert_eq!(roots, vec![0]);
        }
        other => panic!("expected chattering, got {other}"),
    }
}

/// `x' = −1` above the switch `x = 0` and `x' = +1` below it: both sides drive the state onto
/// the surface (a Filippov sliding mode). The switch is a branch of the continuous equations.
struct Sliding {
    below: Cell<bool>,
}

impl DaeSystem for Sliding {
    fn size(&self) -> usize {
        1
    }
    fn n_differential(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, _y: &[f64], out: &mut [f64]) {
        out[0] = if self.below.get() { 1.0 } else { -1.0 };
    }
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        vec![]
    }
    fn jacobian(&self, _t: f64, _y: &[f64], _v: &mut [f64]) {}
    fn n_roots(&self) -> usize {
        1
    }
    fn roots(&self, _t: f64, y: &[f64], out: &mut [f64]) {
        out[0] = y[0];
    }
    fn handle_event(
        &self,
        _t: f64,
        _y: &mut [f64],
        _roots: &[usize],
        _time_event: bool,
    ) -> Result<bool, EventError> {
        self.below.set(!self.below.get());
        Ok(true)
    }
    fn root_switches_dynamics(&self, _i: usize) -> bool {
        true
    }
    fn root_name(&self, _i: usize) -> String {
        "x < 0".into()
    }
}

/// Regression test for issue 7: the return of a root that turns back at once after its
/// event used to be masked as a bounce, leaving the mode on the wrong side for ever.
#[test]
fn a_switch_that_both_sides_drive_onto_is_reported_as_a_sliding_mode() {
    for method in METHODS {
        let opts = SolverOptions {
            t_end: 2.0,
            method,
            ..Default::default()
        };
        let sys = Sliding {
            below: Cell::new(false),
        };
        // from x = 1 at unit speed the surface is reached at t = 1
        match simulate(&sys, vec![1.0], &opts) {
            Err(SolveError::SlidingMode { t, roots }) => {
                assert!(
                    (t - 1.0).abs() < 1e-6,
                    "{method:?}: reached x = 0 at t = {t}"
                );
                assert_eq!(roots, vec!["x < 0".to_string()]);
            }
            Err(other) => panic!("{method:?}: expected a sliding mode, got {other}"),
            Ok(sol) => panic!(
                "{method:?}: expected a sliding mode, the run finished with x = {:?}",
                sol.states.last()
            ),
        }
    }
}

/// A handler error reaches the caller as `SolveError::Event`.
struct FailingHandler;

impl DaeSystem for FailingHandler {
    fn size(&self) -> usize {
        1
    }
    fn n_differential(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, _y: &[f64], out: &mut [f64]) {
        out[0] = 0.0;
    }
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        vec![]
    }
    fn jacobian(&self, _t: f64, _y: &[f64], _v: &mut [f64]) {}
    fn next_time_event(&self, t: f64) -> Option<f64> {
        (t < 0.25).then_some(0.25)
    }
    fn handle_event(
        &self,
        t: f64,
        _y: &mut [f64],
        _roots: &[usize],
        _time_event: bool,
    ) -> Result<bool, EventError> {
        Err(EventError::new(t, "valve", "table lookup out of range"))
    }
}

#[test]
fn an_event_handler_error_is_returned_with_its_time() {
    let err = simulate(&FailingHandler, vec![0.0], &SolverOptions::default()).unwrap_err();
    match err {
        SolveError::Event(e) => {
            assert_eq!(e.t, 0.25);
            assert_eq!(e.event, "valve");
        }
        other => panic!("expected an event error, got {other}"),
    }
}

#[test]
fn bouncing_past_the_accumulation_time_is_reported_as_chattering() {
    // the impacts accumulate at t_inf = t1 (1 + 2e/(1-e)) (Zeno): the default method must stop
    // there with a chattering error instead of looping or letting the ball sink
    let (h, g, e): (f64, f64, f64) = (1.0, 9.81, 0.8);
    let t1 = (2.0 * h / g).sqrt();
    let t_inf = t1 * (1.0 + 2.0 * e / (1.0 - e));
    let opts = SolverOptions {
        rtol: 1e-8,
        atol: 1e-10,
        t_end: 6.0,
        ..Default::default()
    };
    match simulate(&Ball { g, e }, vec![h, 0.0], &opts) {
        Err(SolveError::Chattering { t, .. }) => {
            println!("Zeno: chattering at {t:.9}, analytic accumulation time {t_inf:.9}");
            assert!((t - t_inf).abs() < 1e-6, "stopped at {t}, expected {t_inf}");
        }
        other => panic!("expected chattering at t = {t_inf}, got {other:?}"),
    }
}
