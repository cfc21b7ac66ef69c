//! Semi-explicit index-1 DAEs: consistent initialisation and integration against closed forms.

use kirchhoff_solve::{
    consistent_initial, simulate, DaeSystem, LinearAlgebra, Method, NewtonFailure, SolveError,
    SolverOptions,
};

/// `y1' = -y2`, `0 = k y1 - y2`: the algebraic unknown follows y1, and y1 decays as exp(-k t).
struct Decay {
    k: f64,
}

impl DaeSystem for Decay {
    fn size(&self) -> usize {
        2
    }
    fn n_differential(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, y: &[f64], out: &mut [f64]) {
        out[0] = -y[1];
        out[1] = self.k * y[0] - y[1];
    }
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        vec![(0, 1), (1, 0), (1, 1)]
    }
    fn jacobian(&self, _t: f64, _y: &[f64], v: &mut [f64]) {
        v.copy_from_slice(&[-1.0, self.k, -1.0]);
    }
    fn state_name(&self, i: usize) -> String {
        ["y1", "y2"][i].to_string()
    }
}

#[test]
fn algebraic_unknown_is_made_consistent_and_decay_matches_exp() {
    // y2(0) = 0 is inconsistent with y2 = k y1 = 2; the first output row must already satisfy it
    let sys = Decay { k: 2.0 };
    for method in [Method::Esdirk34, Method::TrBdf2, Method::Bdf] {
        for la in [LinearAlgebra::Dense, LinearAlgebra::Sparse] {
            let opts = SolverOptions {
                method,
                linear_algebra: la,
                rtol: 1e-8,
                atol: 1e-10,
                t_end: 2.0,
                output_interval: 0.05,
                ..Default::default()
            };
            let sol = simulate(&sys, vec![1.0, 0.0], &opts).unwrap();
            assert!((sol.states[0][1] - 2.0).abs() < 1e-12, "initial y2 = k y1");
            let err = sol
                .time
                .iter()
                .zip(&sol.states)
                .map(|(&t, y)| {
                    let y1 = (-2.0 * t).exp();
                    (y[0] - y1).abs().max((y[1] - 2.0 * y1).abs())
                })
                .fold(0.0, f64::max);
            println!("DAE {method} {la}: max error {err:.2e}; {}", sol.stats);
            assert!(err < 1e-6, "{method}/{la}: DAE error {err:e} exceeds 1e-6");
        }
    }
}

/// `0 = z^3 + z - c y1` with y1 = 1, c = 10: the only real root is z = 2.
struct Cubic;

impl DaeSystem for Cubic {
    fn size(&self) -> usize {
        2
    }
    fn n_differential(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, y: &[f64], out: &mut [f64]) {
        out[0] = 0.0;
        out[1] = y[1].powi(3) + y[1] - 10.0 * y[0];
    }
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        vec![(1, 0), (1, 1)]
    }
    fn jacobian(&self, _t: f64, y: &[f64], v: &mut [f64]) {
        v[0] = -10.0;
        v[1] = 3.0 * y[1] * y[1] + 1.0;
    }
}

#[test]
fn newton_finds_the_real_root_of_a_cubic_constraint_from_far_away() {
    // z^3 + z = 10 has the single real root z = 2; y1 (differential) must not move
    for z0 in [0.0, 50.0, -30.0] {
        let mut y = [1.0, z0];
        let info = consistent_initial(&Cubic, 0.0, &mut y, 1e-12).unwrap();
        println!("z0 = {z0}: {info:?}");
        assert_eq!(y[0], 1.0, "differential state held fixed");
        assert!((y[1] - 2.0).abs() < 1e-10, "z = {} from z0 = {z0}", y[1]);
        assert!(info.residual < 1e-9);
    }
}

/// `0 = y1 - 1` written on the algebraic row: z appears nowhere, so no z can satisfy it.
struct Orphan;

impl DaeSystem for Orphan {
    fn size(&self) -> usize {
        2
    }
    fn n_differential(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, y: &[f64], out: &mut [f64]) {
        out[0] = -y[0];
        out[1] = y[0] - 1.0;
    }
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (1, 0)]
    }
    fn jacobian(&self, _t: f64, _y: &[f64], v: &mut [f64]) {
        v.copy_from_slice(&[-1.0, 1.0]);
    }
    fn state_name(&self, i: usize) -> String {
        ["x", "z"][i].to_string()
    }
}

#[test]
fn an_algebraic_row_without_its_unknown_is_reported_structurally_singular() {
    // index > 1: the constraint does not involve the algebraic unknown at all
    let err = simulate(&Orphan, vec![1.0, 0.0], &SolverOptions::default()).unwrap_err();
    match err {
        SolveError::StructurallySingular { equations, .. } => {
            assert_eq!(equations, vec!["z".to_string()])
        }
        other => panic!("expected a structural error, got {other}"),
    }
}

/// `0 = z^2 + 1`: no real solution.
struct NoRealRoot;

impl DaeSystem for NoRealRoot {
    fn size(&self) -> usize {
        2
    }
    fn n_differential(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, y: &[f64], out: &mut [f64]) {
        out[0] = 0.0;
        out[1] = y[1] * y[1] + 1.0;
    }
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        vec![(1, 1)]
    }
    fn jacobian(&self, _t: f64, y: &[f64], v: &mut [f64]) {
        v[0] = 2.0 * y[1];
    }
    fn state_name(&self, i: usize) -> String {
        ["x", "z"][i].to_string()
    }
}

#[test]
fn an_unsolvable_constraint_fails_with_the_equation_named() {
    // z^2 + 1 > 0 everywhere: Newton cannot converge and must say which equation is violated
    let mut y = [0.0, 0.5];
    let err = consistent_initial(&NoRealRoot, 0.0, &mut y, 1e-10).unwrap_err();
    println!("{err}");
    match err {
        SolveError::InitialNewton { worst, failure, .. } => {
            assert_eq!(worst[0].0, "z");
            assert!(matches!(
                failure,
                NewtonFailure::LineSearch | NewtonFailure::NotConverged | NewtonFailure::Singular
            ));
        }
        other => panic!("expected an initialisation error, got {other}"),
    }
}

/// `y1' = -y2`, `0 = k y1 - y2` with k switching from 2 to 4 at t = 0.5 (a time event): y1 is
/// continuous, y2 = k y1 jumps and must be re-solved at the event.
struct SwitchedDecay {
    k: std::cell::Cell<f64>,
}

impl DaeSystem for SwitchedDecay {
    fn size(&self) -> usize {
        2
    }
    fn n_differential(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, y: &[f64], out: &mut [f64]) {
        out[0] = -y[1];
        out[1] = self.k.get() * y[0] - y[1];
    }
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        vec![(0, 1), (1, 0), (1, 1)]
    }
    fn jacobian(&self, _t: f64, _y: &[f64], v: &mut [f64]) {
        v.copy_from_slice(&[-1.0, self.k.get(), -1.0]);
    }
    fn next_time_event(&self, t: f64) -> Option<f64> {
        (t < 0.5).then_some(0.5)
    }
    fn handle_event(
        &self,
        _t: f64,
        _y: &mut [f64],
        _roots: &[usize],
        _time_event: bool,
    ) -> Result<bool, kirchhoff_solve::EventError> {
        self.k.set(4.0);
        Ok(true)
    }
}

#[test]
fn algebraic_unknown_jumps_consistently_when_the_constraint_switches() {
    // y1 = exp(-2t) before 0.5, exp(-1) exp(-4 (t - 0.5)) after; y2 = k y1 jumps from 2/e to 4/e
    let y1_exact = |t: f64| {
        if t <= 0.5 {
            (-2.0 * t).exp()
        } else {
            (-1.0f64).exp() * (-4.0 * (t - 0.5)).exp()
        }
    };
    for method in [Method::Esdirk34, Method::TrBdf2, Method::Bdf] {
        let sys = SwitchedDecay {
            k: std::cell::Cell::new(2.0),
        };
        let opts = SolverOptions {
            method,
            rtol: 1e-8,
            atol: 1e-10,
            t_end: 1.5,
            output_interval: 0.05,
            ..Default::default()
        };
        let sol = simulate(&sys, vec![1.0, 2.0], &opts).unwrap();
        // left and right limits at the event: y1 continuous, y2 doubles
        let rows: Vec<&Vec<f64>> = sol
            .time
            .iter()
            .zip(&sol.states)
            .filter(|(&t, _)| t == 0.5)
            .map(|(_, y)| y)
            .collect();
        let (left, right) = (rows[0], rows[rows.len() - 1]);
        assert!((left[0] - right[0]).abs() < 1e-15, "y1 is continuous");
        assert!(
            (right[1] - 2.0 * left[1]).abs() < 1e-9,
            "y2 re-solved with k = 4"
        );
        let err = sol
            .time
            .iter()
            .zip(&sol.states)
            .filter(|(&t, _)| t != 0.5)
            .map(|(&t, y)| {
                let k = if t < 0.5 { 2.0 } else { 4.0 };
                (y[0] - y1_exact(t))
                    .abs()
                    .max((y[1] - k * y1_exact(t)).abs())
            })
            .fold(0.0, f64::max);
        println!("switched DAE {method}: max error {err:.2e}; {}", sol.stats);
        assert!(err < 1e-6, "{method}: switched DAE error {err:e}");
    }
}

#[test]
fn the_explicit_method_refuses_algebraic_states() {
    let opts = SolverOptions {
        method: Method::Tsit45,
        t_end: 1.0,
        ..Default::default()
    };
    match simulate(&Decay { k: 2.0 }, vec![1.0, 2.0], &opts) {
        Err(SolveError::InvalidOption { name, value, .. }) => {
            assert_eq!((name, value.as_str()), ("method", "tsit45"));
        }
        other => panic!("tsit45 on a DAE must be refused: {other:?}"),
    }
}

/// `x' = v`, `v' = −x`, `0 = z − x³`: an algebraic unknown that is a
/// nonlinear function of the oscillating state.
struct CubeOfOscillator;

impl DaeSystem for CubeOfOscillator {
    fn size(&self) -> usize {
        3
    }
    fn n_differential(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, y: &[f64], out: &mut [f64]) {
        out[0] = y[1];
        out[1] = -y[0];
        out[2] = y[2] - y[0].powi(3);
    }
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        vec![(0, 1), (1, 0), (2, 0), (2, 2)]
    }
    fn jacobian(&self, _t: f64, y: &[f64], v: &mut [f64]) {
        v.copy_from_slice(&[1.0, -1.0, -3.0 * y[0] * y[0], 1.0]);
    }
    fn state_name(&self, i: usize) -> String {
        ["x", "v", "z"][i].to_string()
    }
}

/// Found on liette_abutment (fifth session): output rows between steps took
/// the algebraic unknowns from the integrator's interpolant, which is
/// accurate for the differential states only (esdirk34's friction force was
/// off by 0.7 N there, against 10⁻³ N at the steps). Every output row of a
/// DAE satisfies its algebraic equations, however far it lies from a step.
#[test]
fn issue6_interpolated_output_rows_satisfy_the_algebraic_equations() {
    for method in [Method::Esdirk34, Method::TrBdf2, Method::Bdf] {
        let opts = SolverOptions {
            method,
            rtol: 1e-6,
            atol: 1e-9,
            t_end: 10.0,
            // many rows per step
            output_interval: 1e-3,
            ..Default::default()
        };
        let sol = simulate(&CubeOfOscillator, vec![1.0, 0.0, 1.0], &opts).unwrap();
        let worst = sol
            .states
            .iter()
            .map(|y| (y[2] - y[0].powi(3)).abs())
            .fold(0.0, f64::max);
        println!("{method}: worst |z − x³| {worst:.2e}; {}", sol.stats);
        // solved to 1 % of the tolerances (the restart's Newton); esdirk34's interpolant had
        // 8.3e-4 between steps, trbdf2's steps 4.4e-5
        assert!(
            worst <= 1e-2 * opts.rtol,
            "{method}: an output row has |z − x³| = {worst:e}, beyond the integration tolerance: \
             its algebraic part was not solved at its time"
        );
        assert_eq!(
            sol.stats.output_rows_solved + 1,
            sol.time.len(),
            "{method}: every row after the (consistent) first one was solved"
        );
        assert_eq!(
            sol.stats.output_rows_interpolated, 0,
            "{method}: every solve converged"
        );
        // and the differential states stay on the closed form
        let err = sol
            .time
            .iter()
            .zip(&sol.states)
            .map(|(&t, y)| (y[0] - t.cos()).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-4, "{method}: x = cos t to {err:e}");
    }
}
