//! Helpers of the brake-model tests: load a model with parameter overrides,
//! simulate it through the library API, linearise at the state the transient
//! reaches, and the brake-torque statistics of the liette2009 tables.

use kirchhoff::analysis::{equilibrium, linearize, modes, EquilibriumOptions, Mode};
use kirchhoff::flatten::Dae;
use kirchhoff::netlist::Model;
use kirchhoff::sim::{SimResult, WindowStats};

use super::{simulate_loaded, workspace_path};

/// A model file under the workspace, flattened, with `overrides` applied to
/// its parameters (model parameters or `component.param`, SI values).
pub fn load_with(relative: &str, overrides: &[(&str, f64)]) -> (Model, Dae) {
    let path = workspace_path(relative);
    let (m, mut dae) = kirchhoff::sim::load(&path)
        .unwrap_or_else(|e| panic!("{relative} loads and flattens: {e}"));
    let o: Vec<(String, f64)> = overrides.iter().map(|(n, v)| (n.to_string(), *v)).collect();
    dae.set_params(&o)
        .unwrap_or_else(|e| panic!("{relative}: parameters {overrides:?} exist: {e}"));
    (m, dae)
}

/// The flattened model at `relative` with `overrides` (see [`load_with`]).
pub fn load_dae(relative: &str, overrides: &[(&str, f64)]) -> Dae {
    load_with(relative, overrides).1
}

/// The value of parameter `name` (SI).
pub fn param(dae: &Dae, name: &str) -> f64 {
    dae.p[dae.params.by_name[name] as usize]
}

/// The value of variable `name` at state `y` (time 0).
pub fn value(dae: &Dae, name: &str, y: &[f64]) -> f64 {
    let e = dae.variables[name];
    dae.eval_expr(&dae.pool, e, 0.0, y, &dae.p)
}

/// The static equilibrium from the start values (the brake under pressure).
pub fn equilibrium_of(dae: &Dae) -> Vec<f64> {
    equilibrium(dae, &dae.p, &dae.y0(), &EquilibriumOptions::default())
        .expect("the brake has a static equilibrium under pressure")
        .y
}

/// The modes at [`equilibrium_of`].
pub fn modes_of(dae: &Dae) -> Vec<Mode> {
    let y = equilibrium_of(dae);
    modes(&linearize(dae, 0.0, &y, &dae.p, None).expect("linearises")).expect("eigenvalues")
}

/// Simulate a loaded model to `t_end` with 1 ms output, keeping `vars`.
pub fn simulate_to(relative: &str, m: &Model, dae: &Dae, t_end: f64, vars: &[&str]) -> SimResult {
    simulate_loaded(m, dae, Some(t_end), Some(1e-3), Some(vars))
        .unwrap_or_else(|e| panic!("{relative} simulates to {t_end} s: {e}"))
}

/// Eigenvalues of the model linearised at the state its transient reaches at
/// `t_at`, as (natural frequency |λ|/2π in Hz, damping ratio, is it real),
/// those with |λ|/2π in `band`, ascending. |λ|/2π is what eigenvalue tables
/// (AMESim's, MATLAB's `damp`) list for every eigenvalue, real ones included.
pub fn modes_at(
    relative: &str,
    overrides: &[(&str, f64)],
    t_at: f64,
    band: std::ops::Range<f64>,
) -> Vec<(f64, f64, bool)> {
    let (m, dae) = load_with(relative, overrides);
    let r = simulate_to(relative, &m, &dae, t_at, &[]);
    let mut regs = vec![0.0; dae.scratch_len().max(1)];
    let live = dae.relations_now(t_at, &r.final_state, &r.final_p, &mut regs);
    let lin = linearize(&dae, t_at, &r.final_state, &r.final_p, Some(&live))
        .unwrap_or_else(|e| panic!("{relative} linearises at t = {t_at}: {e}"));
    let mut f: Vec<(f64, f64, bool)> = modes(&lin)
        .expect("eigenvalues")
        .iter()
        .map(|m| {
            (
                m.re.hypot(m.im) / (2.0 * std::f64::consts::PI),
                m.damping_ratio,
                m.im == 0.0,
            )
        })
        .filter(|(f, _, _)| band.contains(f))
        .collect();
    f.sort_by(|a, b| a.0.total_cmp(&b.0));
    f
}

/// Time-weighted statistics (mean, p2p, RMS, std) of a signal of `r` over
/// `t_from..=t_to`: `kirchhoff metrics`' implementation (trapezoid rule on the
/// actual time stamps, event rows as left/right limits), not a row average,
/// since event rows crowd into some phases of a cycle.
pub fn window_stats(r: &SimResult, values: &[f64], t_from: f64, t_to: f64) -> WindowStats {
    let s = kirchhoff::sim::window_stats(&r.time, values, t_from, t_to)
        .unwrap_or_else(|e| panic!("statistics over {t_from}..{t_to} s: {e}"));
    assert!(s.rows > 10, "window {t_from}..{t_to} s has samples");
    s
}

/// Time-weighted mean and peak-to-peak (see [`window_stats`]).
pub fn mean_and_p2p(r: &SimResult, values: &[f64], t_from: f64, t_to: f64) -> (f64, f64) {
    let s = window_stats(r, values, t_from, t_to);
    (s.mean, s.p2p)
}

/// The sum of two output columns (the brake torque of two pads).
pub fn column_sum(r: &SimResult, a: &str, b: &str) -> Vec<f64> {
    let (ca, cb) = (
        r.column(a).unwrap_or_else(|| panic!("output {a}")),
        r.column(b).unwrap_or_else(|| panic!("output {b}")),
    );
    ca.iter().zip(cb).map(|(x, y)| x + y).collect()
}
