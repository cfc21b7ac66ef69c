//! Harmonic oscillators against their closed-form solutions, for every method on both linear
//! algebra back ends.

mod common;

use common::{oscillator, oscillator_exact};
use kirchhoff_solve::{simulate, LinearAlgebra, Method, SolverOptions};

const METHODS: [Method; 4] = [
    Method::Esdirk34,
    Method::TrBdf2,
    Method::Bdf,
    Method::Tsit45,
];
const BACKENDS: [LinearAlgebra; 2] = [LinearAlgebra::Dense, LinearAlgebra::Sparse];

fn options(method: Method, linear_algebra: LinearAlgebra) -> SolverOptions {
    SolverOptions {
        method,
        linear_algebra,
        rtol: 1e-8,
        atol: 1e-10,
        t_end: 2.0,
        output_interval: 0.05,
        ..Default::default()
    }
}

/// Largest error in position and velocity (velocity scaled by 1/omega) over the output grid.
fn max_error(omega: f64, zeta: f64, method: Method, la: LinearAlgebra) -> (f64, usize) {
    let sys = oscillator(omega, zeta);
    let sol = simulate(&sys, vec![1.0, 0.0], &options(method, la)).unwrap();
    let err = sol
        .time
        .iter()
        .zip(&sol.states)
        .map(|(&t, y)| {
            let (x, v) = oscillator_exact(omega, zeta, t);
            (y[0] - x).abs().max((y[1] - v).abs() / omega)
        })
        .fold(0.0, f64::max);
    (err, sol.stats.steps)
}

#[test]
fn undamped_oscillator_keeps_its_amplitude_and_phase() {
    // 1 Hz, two periods: energy-conserving motion, errors would show as drift in amplitude or phase
    let omega = 2.0 * std::f64::consts::PI;
    for la in BACKENDS {
        for method in METHODS {
            let (err, steps) = max_error(omega, 0.0, method, la);
            println!("undamped {method} {la}: max error {err:.2e} in {steps} steps");
            assert!(
                err < 1e-5,
                "{method}/{la}: position error {err:e} exceeds 1e-5 at rtol 1e-8"
            );
        }
    }
}

#[test]
fn damped_oscillator_decays_at_the_analytic_rate() {
    // zeta = 0.1: the envelope exp(-zeta omega t) falls to 28% over two periods
    let omega = 2.0 * std::f64::consts::PI;
    for la in BACKENDS {
        for method in METHODS {
            let (err, steps) = max_error(omega, 0.1, method, la);
            println!("damped {method} {la}: max error {err:.2e} in {steps} steps");
            assert!(
                err < 1e-5,
                "{method}/{la}: damped response error {err:e} exceeds 1e-5 at rtol 1e-8"
            );
        }
    }
}

#[test]
fn output_grid_hits_the_interval_and_t_end_exactly() {
    // t_end = 1.03 is not a multiple of 0.1: the last row must still be at t_end itself
    let sys = oscillator(1.0, 0.0);
    let opts = SolverOptions {
        t_end: 1.03,
        output_interval: 0.1,
        ..Default::default()
    };
    let sol = simulate(&sys, vec![1.0, 0.0], &opts).unwrap();
    assert_eq!(sol.time.len(), 12, "0.0, 0.1, ..., 1.0 and 1.03");
    assert_eq!(sol.time[0], 0.0);
    assert_eq!(*sol.time.last().unwrap(), 1.03);
    for (k, t) in sol.time[..11].iter().enumerate() {
        assert!((t - 0.1 * k as f64).abs() < 1e-12, "row {k} at {t}");
    }
    assert!(sol.stats.steps > 0 && sol.stats.lu_factorisations > 0);
    println!("{}", sol.stats);
}

#[test]
fn zero_output_interval_gives_one_row_per_step() {
    // every accepted step is a row, plus the initial state
    let sys = oscillator(1.0, 0.0);
    let opts = SolverOptions {
        output_interval: 0.0,
        ..Default::default()
    };
    let sol = simulate(&sys, vec![1.0, 0.0], &opts).unwrap();
    assert_eq!(sol.time.len(), sol.stats.steps + 1);
    assert!(sol.time.windows(2).all(|w| w[1] > w[0]), "times increase");
    assert_eq!(*sol.time.last().unwrap(), 1.0);
}

#[test]
fn trait_objects_and_shared_systems_can_be_simulated() {
    // the flattening crate may hand over `&dyn DaeSystem` or keep the system in an Rc
    use kirchhoff_solve::DaeSystem;
    let sys = std::rc::Rc::new(oscillator(1.0, 0.0));
    let as_dyn: &dyn DaeSystem = &*sys;
    let a = simulate(as_dyn, vec![1.0, 0.0], &SolverOptions::default()).unwrap();
    let b = simulate(&*sys, vec![1.0, 0.0], &SolverOptions::default()).unwrap();
    assert_eq!(a.states, b.states, "results are deterministic");
}
