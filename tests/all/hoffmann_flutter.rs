//! The minimal mode-coupling friction oscillator (Hoffmann et al., Mech. Res.
//! Commun. 29, 2002), built from library parts in models/friction/hoffmann_2dof.json:
//! a sweep over μ with Hopf refinement finds the flutter onset at its closed form.

use std::path::PathBuf;

use kirchhoff::analysis::{refine_hopf, sweep_line};

const M: f64 = 1.0;
const K11: f64 = 18e3;
const K22: f64 = 10e3;
const K12: f64 = -3e3;
const K3: f64 = 10e3;

fn model(c: f64) -> kirchhoff::flatten::Dae {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/friction/hoffmann_2dof.json");
    let (_, mut dae) = kirchhoff::sim::load(&path).expect("model loads");
    dae.set_params(&[("c".to_string(), c)]).unwrap();
    dae
}

fn onset(c: f64) -> f64 {
    let dae = model(c);
    let names = vec!["mu".to_string()];
    let values: Vec<f64> = (0..=20).map(|i| i as f64 * 0.05).collect();
    let line = sweep_line(&dae, &names, &[], &values, &dae.y0());
    let hopf = refine_hopf(&dae, "mu", &line, &dae.y0(), 1e-6);
    assert_eq!(hopf.len(), 1, "one flutter onset in 0 ≤ μ ≤ 1: {hopf:?}");
    assert!(
        hopf[0].to_unstable,
        "the system loses stability with growing μ"
    );
    hopf[0].value
}

/// Closed form from the characteristic polynomial
/// det(m s² + c s + K_eff) = a4 s⁴ + a3 s³ + a2 s² + a1 s + a0, K_eff = [[k11, k12 + μ k3], [k12, k22 + k3]]:
/// undamped, the modes merge where the discriminant (K11 − K22)² + 4 k12 (k12 + μ k3) vanishes;
/// damped, the Routh–Hurwitz determinant a3·a2·a1 − a4·a1² − a3²·a0 vanishes.
fn closed_form(c: f64) -> f64 {
    let (k11, k22) = (K11, K22 + K3);
    if c == 0.0 {
        return -((k11 - k22).powi(2) + 4.0 * K12 * K12) / (4.0 * K3 * K12);
    }
    let (a4, a3, a2, a1) = (M * M, 2.0 * M * c, M * (k11 + k22) + c * c, c * (k11 + k22));
    let a0 = (a3 * a2 * a1 - a4 * a1 * a1) / (a3 * a3);
    let k12_eff = (k11 * k22 - a0) / K12;
    (k12_eff - K12) / K3
}

#[test]
fn undamped_flutter_onset_matches_the_coalescence_of_the_two_modes() {
    let (found, exact) = (onset(0.0), closed_form(0.0));
    assert!(
        (found - exact).abs() <= 1e-4 * exact,
        "μ_crit = {found}, closed form {exact}"
    );
}

#[test]
fn damped_flutter_onset_matches_the_routh_hurwitz_condition() {
    let (found, exact) = (onset(5.0), closed_form(5.0));
    assert!(
        (found - exact).abs() <= 1e-4 * exact,
        "μ_crit = {found}, closed form {exact}"
    );
    assert!(
        exact > closed_form(0.0),
        "equal damping on both coordinates delays the onset"
    );
}
