//! The floating-caliper brake of liette2009 (models/brakes/liette_caliper.json)
//! through the real pipeline: load → simulate → linearise at the state the
//! transient reaches after the pressure ramp → modes; brake-torque variation
//! from the simulated T(t) = tau_in + tau_out.

use crate::common;

use common::brake::{column_sum, load_with, mean_and_p2p, modes_at, simulate_to};

const MODEL: &str = "models/brakes/liette_caliper.json";
/// After the 50 ms delay and the 200 ms ramp: the vibratory part of T(t).
const T_SETTLED: f64 = 0.4;

/// The modes below 40 Hz (the next one, the hard line's, is at ~120 Hz) of the
/// model linearised at t = T_SETTLED, as (natural frequency |λ|/2π in Hz,
/// damping ratio), ascending; the rotor's zero eigenvalue and its 0.06 Hz
/// DTV-reaction mode (< 0.5 Hz) are left out. |λ|/2π is the undamped natural
/// frequency that eigenvalue tables (AMESim's, MATLAB's `damp`) list for every
/// eigenvalue, real ones included: the thesis's 1st mode is such a real
/// (overdamped) eigenvalue here.
fn low_modes(overrides: &[(&str, f64)]) -> Vec<(f64, f64)> {
    modes_at(MODEL, overrides, T_SETTLED, 0.5..40.0)
        .into_iter()
        .map(|(f, zeta, _)| (f, zeta))
        .collect()
}

/// Natural frequencies (Hz) of the 1st (~4 Hz) and 2nd (~20 Hz) modes.
fn mode_pair(overrides: &[(&str, f64)]) -> (f64, f64) {
    let f = low_modes(overrides);
    assert_eq!(
        f.len(),
        2,
        "two modes below 40 Hz with {overrides:?}: {f:?}"
    );
    (f[0].0, f[1].0)
}

/// Peak-to-peak and mean of the brake torque T = tau_in + tau_out after the ramp.
fn torque_variation(overrides: &[(&str, f64)]) -> (f64, f64) {
    let (m, dae) = load_with(MODEL, overrides);
    let r = simulate_to(MODEL, &m, &dae, 1.0, &["contact_in.tau", "contact_out.tau"]);
    let t = column_sum(&r, "contact_in.tau", "contact_out.tau");
    let (mean, pp) = mean_and_p2p(&r, &t, T_SETTLED, 1.0);
    (pp, mean)
}

#[test]
fn two_modes_lie_below_25_hz_a_caliper_creep_near_4_hz_and_a_coupled_one_near_20_hz() {
    let f = low_modes(&[]);
    assert_eq!(f.len(), 2, "two modes below 25 Hz, as in the thesis: {f:?}");
    let ((f1, z1), (f2, z2)) = (f[0], f[1]);
    assert!(
        (3.0..5.5).contains(&f1) && z1 > 0.99,
        "the 1st mode is the overdamped creep of the caliper on its pin drag, near the thesis's 4 Hz: {f1} Hz, zeta {z1}"
    );
    assert!(
        (15.0..25.0).contains(&f2) && z2 < 0.5,
        "the 2nd mode is an oscillation near the thesis's 20 Hz: {f2} Hz, zeta {z2}"
    );
}

#[test]
fn the_second_mode_moves_with_hose_length_and_piston_stiffness() {
    let (_, base) = mode_pair(&[]);
    let (_, hose_long) = mode_pair(&[("L_hose", 0.9)]);
    let (_, hose_short) = mode_pair(&[("L_hose", 0.25)]);
    let (_, pist_soft) = mode_pair(&[("k_pist", 1e8)]);
    let (_, pist_stiff) = mode_pair(&[("k_pist", 2e9)]);
    assert!(
        hose_short > base + 1.0 && hose_long < base - 1.0,
        "a longer (more compliant, heavier) hose lowers the coupled mode: {hose_short} > {base} > {hose_long}"
    );
    assert!(
        pist_stiff > base + 0.3 && pist_soft < base - 1.0,
        "a stiffer piston raises the coupled mode (mechanical–hydraulic coupling): {pist_soft} < {base} < {pist_stiff}"
    );
}

#[test]
fn the_first_mode_ignores_hose_length_and_piston_stiffness() {
    let (base, _) = mode_pair(&[]);
    for o in [
        ("L_hose", 0.25),
        ("L_hose", 0.9),
        ("k_pist", 1e8),
        ("k_pist", 2e9),
    ] {
        let (f1, _) = mode_pair(&[o]);
        assert!(
            (f1 - base).abs() < 0.01 * base,
            "the caliper creep does not see the hydraulics or the piston ({o:?}): {f1} vs {base} Hz"
        );
    }
}

#[test]
fn the_first_mode_moves_with_caliper_stiffness_and_the_second_hardly() {
    let (f1_soft, f2_soft) = mode_pair(&[("k_calp", 7.5e7)]);
    let (f1_stiff, f2_stiff) = mode_pair(&[("k_calp", 3e8)]);
    assert!(
        f1_stiff > 1.5 * f1_soft,
        "a stiffer caliper raises the 1st mode strongly: {f1_soft} -> {f1_stiff} Hz"
    );
    assert!(
        (f2_stiff - f2_soft).abs() < 0.02 * f2_soft,
        "the 2nd mode hardly sees the caliper stiffness (the pin drag holds the caliper at 20 Hz): {f2_soft} -> {f2_stiff} Hz"
    );
}

#[test]
fn more_guide_pin_drag_slows_the_caliper_creep() {
    let (base, _) = mode_pair(&[]);
    let (f1, _) = mode_pair(&[("d_pin", 4.8e6)]);
    assert!(
        f1 < 0.6 * base,
        "doubling the pin drag roughly halves the creep rate of the 1st mode: {base} -> {f1} Hz"
    );
}

#[test]
fn larger_dtv_gives_larger_brake_torque_variation() {
    let (pp10, mean10) = torque_variation(&[("dtv", 10e-6)]);
    let (pp20, mean20) = torque_variation(&[("dtv", 20e-6)]);
    let (pp40, mean40) = torque_variation(&[("dtv", 40e-6)]);
    println!("DTV 10/20/40 µm: pp {pp10:.1} / {pp20:.1} / {pp40:.1} N·m, mean {mean10:.1} / {mean20:.1} / {mean40:.1} N·m");
    assert!(
        pp20 > 1.3 * pp10 && pp40 > 1.3 * pp20,
        "BTV peak-to-peak grows with DTV: {pp10}, {pp20}, {pp40} N·m"
    );
    // issue 19: time-weighted, the mean hardly moves with DTV (790.5 / 792.7 / 797.0 N·m);
    // the row average's 796 / 803 / 818 came from event rows crowding at the torque peaks
    assert!(
        (mean40 - mean10).abs() < 0.015 * mean20,
        "the mean torque is set by the pressure, not by DTV: {mean10} / {mean20} / {mean40} N·m"
    );
    // the clamp force is p_max·A_piston − F_slip = 40 bar · π(27 mm)² − 200 N = 8960.9 N on
    // each face, μ 0.4 at R_eff 0.11 m on two faces: 2·μ·R·N = 788.6 N·m
    let by_hand = 2.0 * 0.4 * 0.11 * (40e5 * std::f64::consts::PI * 0.027f64.powi(2) - 200.0);
    assert!(
        (mean20 / by_hand - 1.0).abs() < 0.01,
        "mean brake torque 2·μ·R·(p·A − F_slip) = {by_hand:.1} N·m: {mean20}"
    );
}

#[test]
fn runout_gives_less_torque_variation_than_dtv_of_the_same_amplitude() {
    let (pp_dtv, _) = torque_variation(&[]);
    let (pp_runout, _) = torque_variation(&[("phase_in", 0.0)]);
    println!(
        "run-out {pp_runout:.1} vs DTV {pp_dtv:.1} N·m: {:.0} %",
        100.0 * pp_runout / pp_dtv
    );
    // the caliper, held back by its pin drag, cannot simply follow an in-phase wobble
    assert!(
        (0.3 * pp_dtv..0.9 * pp_dtv).contains(&pp_runout),
        "run-out (faces in phase) varies the torque, but less than DTV (thesis: ~60 %): {pp_runout} vs DTV {pp_dtv} N·m"
    );
}
