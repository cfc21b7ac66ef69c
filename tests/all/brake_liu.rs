//! The aircraft-brake squeal model of Liu, Ozbek & Gordon
//! (models/brakes/liu_squeal*.json, derivation in docs/models/liu_squeal.md)
//! through the real pipeline: load → equilibrium under the brake pressure →
//! linearisation → modes; the torque-pulse transient; the fore-aft pair.
//!
//! The companion paper with the equations is not available, so the model is a
//! derivation from the degrees of freedom and couplings the paper describes.
//! What the tests hold it to: the statics the paper states (heat-stack
//! compression at 28 psi, steady rod load 28.2 kips at 360 psi), and the
//! paper's *trends* (squeal at low pressure, stability at high pressure,
//! stability falling with μ and rising with pressure, a pressure-stiffened
//! mode rising from 25 to 500 psi and levelling off, the pair less stable than
//! the single wheel, the pulse response ringing at the least-damped mode).
//! Two damping sets of the appendix are tested: the Figs. 1–3 set (liu_squeal.json),
//! with which the derivation squeals only weakly (a 134 Hz yaw mode below 49 psi), and
//! the Fig. 4 set (liu_squeal_fig4.json), with which the pressure-stiffened 240–290 Hz
//! mode squeals and Figs. 1, 2, 4 and 5 come out close to the paper's numbers. Each
//! assertion states the paper's value and, where the derivation departs, what it gives.
//! The fitted variant liu_squeal_backing.json (rotor held laterally by a rigid backing plate,
//! the one parameter the paper does not give at its limit) squeals by mode coupling with
//! the paper's own Figs. 1–3 damping set; its tests are at the end of the file.

use std::f64::consts::PI;
use std::path::Path;

use kirchhoff::analysis::{equilibrium, linearize, modes, EquilibriumOptions, Mode};
use kirchhoff::flatten::Dae;
use kirchhoff::sim::{SimRequest, SimResult};

const SINGLE: &str = "models/brakes/liu_squeal.json";
const PAIR: &str = "models/brakes/liu_squeal_pair.json";
const PULSE: &str = "models/brakes/liu_squeal_pulse.json";
/// The same wheel with the damping set of the paper's Fig. 4.
const FIG4: &str = "models/brakes/liu_squeal_fig4.json";
const PAIR_FIG4: &str = "models/brakes/liu_squeal_pair_fig4.json";

const PSI: f64 = 6894.757293168361;
const LBF: f64 = 4.4482216152605;
const INCH: f64 = 0.0254;
/// The appendix geometry: friction annulus radii, rod arm, piston area, stages.
const R_I: f64 = 5.5 * INCH;
const R_O: f64 = 8.47 * INCH;
const R_E: f64 = 9.4 * INCH;
const A_P: f64 = 20.7 * INCH * INCH;
const N_STAGES: f64 = 5.0;
/// Oscillatory modes below this are not squeal candidates (the wheel-node real root).
const F_MIN: f64 = 50.0;

fn path(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn load(rel: &str, overrides: &[(&str, f64)]) -> (kirchhoff::netlist::Model, Dae) {
    let (m, mut dae) = kirchhoff::sim::load(&path(rel)).expect("model loads");
    set(&mut dae, overrides);
    (m, dae)
}

fn set(dae: &mut Dae, overrides: &[(&str, f64)]) {
    let o: Vec<(String, f64)> = overrides.iter().map(|(n, v)| (n.to_string(), *v)).collect();
    dae.set_params(&o).expect("parameters exist");
}

/// Static equilibrium from `y0` (the model's start values are the Newton start).
fn equilibrium_from(dae: &Dae, y0: &[f64]) -> Vec<f64> {
    equilibrium(dae, &dae.p, y0, &EquilibriumOptions::default())
        .expect("equilibrium converges")
        .y
}

/// Oscillatory modes (f > F_MIN) of the Jacobian at `y` with the parameters `p`.
/// `y` need not be an equilibrium of `p`: that is the paper's root locus, the
/// operating point frozen at μ = 0.5 while μ varies in the linear equations.
fn oscillatory(dae: &Dae, y: &[f64], p: &[f64]) -> Vec<Mode> {
    let lin = linearize(dae, 0.0, y, p, None).expect("linearises");
    modes(&lin)
        .expect("modes")
        .into_iter()
        .filter(|m| m.freq_hz > F_MIN)
        .collect()
}

/// The least stable oscillatory mode: (Re λ [1/s], frequency [Hz]).
fn least_stable(ms: &[Mode]) -> (f64, f64) {
    ms.iter()
        .map(|m| (m.re, m.freq_hz))
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .expect("an oscillatory mode")
}

fn values(dae: &Dae, y: &[f64], names: &[&str]) -> Vec<f64> {
    let names: Vec<String> = names.iter().map(|n| n.to_string()).collect();
    let tape = dae
        .output_tape(&names)
        .unwrap_or_else(|n| panic!("no variable {n}"));
    let mut regs = vec![0.0; tape.n_registers().max(dae.scratch_len()).max(1)];
    let mut out = vec![0.0; names.len()];
    tape.eval(0.0, y, &dae.p, None, &mut regs, &mut out);
    out
}

/// Equilibria and oscillatory modes of the single wheel along increasing
/// pressures [psi] (each equilibrium continues from the previous one, as the
/// paper's "pressure applied gradually").
fn pressure_scan(pressures: &[f64]) -> Vec<(Vec<f64>, Vec<Mode>)> {
    pressure_scan_of(SINGLE, pressures)
}

fn pressure_scan_of(rel: &str, pressures: &[f64]) -> Vec<(Vec<f64>, Vec<Mode>)> {
    let (_, mut dae) = load(rel, &[]);
    let mut y = dae.y0();
    let mut out = Vec::new();
    for &p in pressures {
        set(&mut dae, &[("P", p * PSI)]);
        y = equilibrium_from(&dae, &y);
        out.push((y.clone(), oscillatory(&dae, &y, &dae.p)));
    }
    out
}

#[test]
fn equilibrium_carries_the_piston_load_and_the_rod_reacts_the_brake_torque() {
    let (_, dae) = load(SINGLE, &[]);
    let y = equilibrium_from(&dae, &dae.y0());
    let v = values(
        &dae,
        &y,
        &[
            "stack.F_N",
            "stack.T_brake",
            "rod.p1.Q",
            "stator.x",
            "rotor.x",
        ],
    );
    // the rod's tension K_rod·e is the reaction on the matrix at the axle port
    let (f_n, torque, rod, xs, xr) = (v[0], v[1], v[2], v[3], v[4]);
    let f_hyd = 400.0 * PSI * A_P;
    assert!(
        (f_n / f_hyd - 1.0).abs() < 1e-8,
        "stator statics: the stack force equals P·A_p = {f_hyd} N, got {f_n}"
    );
    // near-uniform stress: T = 2N·μ·F·R_m with R_m = (2/3)(Ro³−Ri³)/(Ro²−Ri²)
    let r_m = 2.0 / 3.0 * (R_O.powi(3) - R_I.powi(3)) / (R_O.powi(2) - R_I.powi(2));
    let t_uniform = 2.0 * N_STAGES * 0.5 * f_hyd * r_m;
    assert!(
        (torque / t_uniform - 1.0).abs() < 0.01,
        "brake torque 2N·μ·F·R_m = {t_uniform} N·m for the near-uniform stress, got {torque}"
    );
    assert!(
        (rod * R_E / torque - 1.0).abs() < 1e-6,
        "housing torsion statics: the rod alone reacts the brake torque, F_rod·R_e = T ({rod} N)"
    );
    // K2 law with K0 = K1 = K3 = 0 over the tilted annulus, closed form:
    // F = K2·(A·d² + I₄/4·a²), A = π(Ro²−Ri²), I₄ = π(Ro⁴−Ri⁴), a = φ_s − φ_r
    let yaw = values(&dae, &y, &["yaw_s.phi", "yaw_r.phi"]);
    let a = yaw[0] - yaw[1];
    let area = PI * (R_O * R_O - R_I * R_I);
    let i4 = PI * (R_O.powi(4) - R_I.powi(4));
    let k2 = 1.0e5 * LBF / INCH.powi(4);
    let d_exact = ((f_hyd / k2 - i4 / 4.0 * a * a) / area).sqrt();
    assert!(
        ((xs - xr) / d_exact - 1.0).abs() < 1e-6,
        "heat-stack compression from the closed-form stack force: {d_exact} m, got {}",
        xs - xr
    );
    assert!(
        a.abs() * R_O < 0.5 * (xs - xr),
        "the faces stay in full contact (compression d > R_o·|a|): d = {}, R_o·a = {}",
        xs - xr,
        a * R_O
    );
}

#[test]
fn cubic_heat_stack_law_gives_the_papers_compression_at_28_psi() {
    // paper §III: with the fitted cubic the net heat-stack compression is 0.14 in at
    // 28 psi, x_s ≈ 0.015 in and x_r ≈ 0.001 in
    let (_, dae) = load(PULSE, &[]);
    let y = equilibrium_from(&dae, &dae.y0());
    let v = values(&dae, &y, &["stator.x", "rotor.x", "stack.F_N"]);
    let (xs, xr) = (v[0] / INCH, v[1] / INCH);
    let stack = 2.0 * N_STAGES * (xs - xr);
    assert!(
        (v[2] / (28.0 * PSI * A_P) - 1.0).abs() < 1e-8,
        "the pulse model starts in equilibrium at 28 psi"
    );
    assert!(
        (stack / 0.14 - 1.0).abs() < 0.05,
        "2N·(x_s − x_r) is the paper's 0.14 in net heat-stack compression at 28 psi, got {stack:.4} in"
    );
    assert!(
        xr > 0.0 && xr < 0.004 && (xs - 0.015).abs() < 0.003,
        "x_s ≈ 0.015 in, x_r ≈ 0.001 in (paper); got x_s = {xs:.4}, x_r = {xr:.4} in"
    );
}

#[test]
fn squeal_at_low_pressure_and_stability_at_high_pressure() {
    let scan = pressure_scan(&[25.0, 50.0, 100.0, 400.0, 600.0, 800.0, 1000.0]);
    for (p, (_, ms)) in [25.0, 50.0, 100.0, 400.0, 600.0, 800.0, 1000.0]
        .iter()
        .zip(&scan)
    {
        let (re, f) = least_stable(ms);
        println!("P = {p} psi: least stable root Re = {re:.2} 1/s at {f:.1} Hz");
    }
    let (re25, f25) = least_stable(&scan[0].1);
    assert!(
        re25 > 0.0,
        "paper Fig. 1: unstable (squeal) at 25 psi for μ = 0.5, K2 = 1e5 lb/in⁴; max Re = {re25}"
    );
    assert!(
        (100.0..300.0).contains(&f25),
        "the squeal mode is in the paper's frequency range (203 Hz; this derivation: ~134 Hz), got {f25} Hz"
    );
    for (k, p) in [(4, 600.0), (5, 800.0), (6, 1000.0)] {
        let (re, f) = least_stable(&scan[k].1);
        assert!(
            re < 0.0,
            "paper Fig. 1: stable above about 575 psi; at {p} psi max Re = {re} ({f} Hz)"
        );
    }
    // the growth rate of the squeal mode falls with pressure (instability is a low-pressure
    // phenomenon here: this derivation is stable from ~50 psi, the paper from 575 psi)
    let re: Vec<f64> = scan.iter().map(|(_, m)| least_stable(m).0).collect();
    assert!(
        re[0] > re[1] && re[1] > re[2] && re[2] > re[3],
        "the squeal mode's growth rate falls with pressure 25→400 psi: {re:?}"
    );
}

#[test]
fn the_pressure_stiffened_mode_rises_from_25_to_500_psi_and_levels_off() {
    let pressures = [
        25.0, 50.0, 75.0, 100.0, 150.0, 300.0, 400.0, 500.0, 700.0, 800.0, 1000.0,
    ];
    let scan = pressure_scan(&pressures);
    // start from the mode in the paper's band at 25 psi, follow it by nearest frequency
    let mut f = scan[0]
        .1
        .iter()
        .map(|m| m.freq_hz)
        .find(|f| (200.0..260.0).contains(f))
        .expect("a mode between 200 and 260 Hz at 25 psi");
    let mut track = vec![f];
    for (_, ms) in &scan[1..] {
        f = ms
            .iter()
            .map(|m| m.freq_hz)
            .min_by(|a, b| (a - f).abs().total_cmp(&(b - f).abs()))
            .expect("modes");
        track.push(f);
    }
    println!(
        "pressure-stiffened mode: {:?}",
        pressures.iter().zip(&track).collect::<Vec<_>>()
    );
    let i500 = 7;
    assert!(
        track[..=i500].windows(2).all(|w| w[1] > w[0]),
        "paper Fig. 1: the frequency rises with pressure from 25 to 500 psi: {track:?}"
    );
    assert!(
        (track[0] / 203.0 - 1.0).abs() < 0.25 && (track[i500] / 267.0 - 1.0).abs() < 0.10,
        "paper: 203 Hz at 25 psi and 267 Hz at 500 psi (within 25 % and 10 %): {track:?}"
    );
    let rise = track[i500] - track[0];
    let after = (track[10] - track[i500]).abs();
    assert!(
        after < 0.2 * rise,
        "paper: beyond 500 psi the frequency changes only slightly (converged by 1000 psi): {track:?}"
    );
}

/// The μ where Re λ crosses zero upwards, by linear interpolation on the grid.
fn onset(mus: &[f64], re: &[f64]) -> Option<f64> {
    (1..re.len())
        .find(|&k| re[k - 1] < 0.0 && re[k] >= 0.0)
        .map(|k| mus[k - 1] + (mus[k] - mus[k - 1]) * -re[k - 1] / (re[k] - re[k - 1]))
}

/// Least-stable Re λ at μ values for the operating point found at μ = 0.5
/// (the paper's root-locus construction).
fn root_locus(rel: &str, pressure_psi: f64, param: &str, mus: &[f64]) -> Vec<f64> {
    let (_, mut dae) = load(rel, &[("P", pressure_psi * PSI)]);
    let y = equilibrium_from(&dae, &dae.y0());
    mus.iter()
        .map(|&mu| {
            set(&mut dae, &[(param, mu)]);
            least_stable(&oscillatory(&dae, &y, &dae.p)).0
        })
        .collect()
}

#[test]
fn root_locus_in_mu_stability_falls_with_friction_and_rises_with_pressure() {
    let mus = [0.1, 0.3, 0.5, 0.7, 0.9, 1.1];
    let at400 = root_locus(SINGLE, 400.0, "mu", &mus);
    let at800 = root_locus(SINGLE, 800.0, "mu", &mus);
    println!("root locus, mu = {mus:?}\n  400 psi: {at400:.2?}\n  800 psi: {at800:.2?}");
    for (name, re) in [("400", &at400), ("800", &at800)] {
        assert!(
            re.windows(2).all(|w| w[1] > w[0]),
            "paper Figs. 2-3: the squeal root moves right as μ grows ({name} psi): {re:?}"
        );
    }
    assert!(
        at400.iter().zip(&at800).all(|(a, b)| b < a),
        "paper Figs. 2-3: 800 psi is more stable than 400 psi at every μ: {at400:?} vs {at800:?}"
    );
    // at 25 psi the same construction crosses the axis inside the μ range
    let at25 = root_locus(SINGLE, 25.0, "mu", &mus);
    println!("  25 psi: {at25:.2?}");
    assert!(
        at25[0] < 0.0 && at25[2] > 0.0,
        "stable at low μ and unstable at high μ (25 psi; the paper shows this at 400 psi): {at25:?}"
    );
}

#[test]
fn the_fore_aft_pair_is_less_stable_than_the_single_wheel() {
    // paper Fig. 5 varies the aft brake's μ with the forward one at 0.5 and finds the
    // pair unstable from a lower μ than the single wheel (0.20 vs 0.33 at 400 psi).
    // This derivation squeals at low pressure only, where a forward brake at μ = 0.5 is
    // unstable by itself; the comparison is therefore made with both brakes at the
    // same μ (the root-locus parameter), at 25 psi.
    let mus = [0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5];
    let single = root_locus(SINGLE, 25.0, "mu", &mus);
    let pair = root_locus(PAIR, 25.0, "mu", &mus);
    println!("mu (both brakes) = {mus:?}\n  single: {single:.2?}\n  pair:   {pair:.2?}");
    assert!(
        pair.iter().zip(&single).skip(1).all(|(p, s)| p > s),
        "the pair's least-stable root is right of the single wheel's for μ ≥ 0.15: pair {pair:?}, single {single:?}"
    );
    // the μ where Re λ crosses zero, by linear interpolation on the grid
    let onset = |re: &[f64]| {
        (1..re.len())
            .find(|&k| re[k - 1] < 0.0 && re[k] >= 0.0)
            .map(|k| mus[k - 1] + (mus[k] - mus[k - 1]) * -re[k - 1] / (re[k] - re[k - 1]))
    };
    let (os, op) = (onset(&single), onset(&pair));
    println!("onset of squeal: single mu = {os:?}, pair mu = {op:?}");
    assert!(
        matches!((os, op), (Some(s), Some(p)) if p < s),
        "the pair becomes unstable at a lower μ than the single wheel (pair {op:?}, single {os:?})"
    );
}

#[test]
fn torsional_stiffness_destabilises_the_squeal_mode_as_in_fig_4() {
    // paper Fig. 4: 200 psi, μ = 0.7, its damping set (C_φ = 100 lb·in·s/rad,
    // C_x = 100 lb·s/in, C_wk = 100 lb·in·s/rad); raising K_θ above the nominal
    // 50e6 lb·in/rad makes the squeal mode more unstable, lowering it stabilises:
    // neutral at about 20e6, marginally stable at 10e6
    let (_, mut dae) = load(FIG4, &[("P", 200.0 * PSI), ("mu", 0.7)]);
    let k_theta = [10e6, 15e6, 20e6, 30e6, 50e6, 70e6, 100e6];
    let mut y = dae.y0();
    let mut re = Vec::new();
    let mut freq = Vec::new();
    for k in k_theta {
        set(&mut dae, &[("K_theta", k * LBF * INCH)]);
        y = equilibrium_from(&dae, &y);
        let (r, f) = least_stable(&oscillatory(&dae, &y, &dae.p));
        re.push(r);
        freq.push(f);
    }
    println!("K_theta = {k_theta:?} lb*in/rad\n  Re = {re:.2?}\n  f = {freq:.1?}");
    assert!(
        re.windows(2).all(|w| w[1] > w[0]),
        "Fig. 4: the squeal root moves right as the torsional stiffness grows: {re:?}"
    );
    assert!(
        re[0] < 0.0 && re[4] > 0.0,
        "Fig. 4: stable at 10e6, unstable at the nominal 50e6 lb·in/rad: {re:?}"
    );
    let k = (1..re.len())
        .find(|&k| re[k - 1] < 0.0 && re[k] >= 0.0)
        .expect("a crossing");
    let neutral = k_theta[k - 1] + (k_theta[k] - k_theta[k - 1]) * -re[k - 1] / (re[k] - re[k - 1]);
    println!(
        "neutral K_theta = {neutral:.3e} lb*in/rad, squeal at {:.1} Hz (nominal)",
        freq[4]
    );
    assert!(
        (10e6..30e6).contains(&neutral),
        "Fig. 4: neutrally stable at about 20e6 lb·in/rad (between 10e6 and 30e6), got {neutral:.3e}"
    );
    assert!(
        (200.0..320.0).contains(&freq[4]),
        "the Fig. 4 squeal mode is the pressure-stiffened 200–300 Hz mode, got {} Hz",
        freq[4]
    );
}

fn simulate(m: &kirchhoff::netlist::Model, dae: &Dae, t_end: f64, vars: &[&str]) -> SimResult {
    let request = SimRequest {
        t_end: Some(t_end),
        output_interval: Some(1e-4),
        outputs: Some(vars.iter().map(|s| s.to_string()).collect()),
        ..SimRequest::default()
    };
    let s = request.resolve(m, dae).expect("simulation setup");
    // from the start values whatever the model's `initial` says
    kirchhoff::sim::simulate_from(dae, &s, None, None).expect("simulation runs")
}

/// Frequency [Hz] of the largest peak of the Hann-windowed, mean-removed
/// signal's discrete Fourier transform, scanned from `f_lo` to `f_hi` in 0.25 Hz steps.
fn dominant_frequency(t: &[f64], x: &[f64], f_lo: f64, f_hi: f64) -> f64 {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let w: Vec<f64> = (0..n)
        .map(|i| {
            let hann = 0.5 - 0.5 * (2.0 * PI * i as f64 / (n - 1) as f64).cos();
            (x[i] - mean) * hann
        })
        .collect();
    let mut best = (0.0, f_lo);
    let mut f = f_lo;
    while f <= f_hi {
        let (mut re, mut im) = (0.0, 0.0);
        for (ti, wi) in t.iter().zip(&w) {
            re += wi * (2.0 * PI * f * ti).cos();
            im -= wi * (2.0 * PI * f * ti).sin();
        }
        let mag = re.hypot(im);
        if mag > best.0 {
            best = (mag, f);
        }
        f += 0.25;
    }
    best.1
}

#[test]
fn torque_pulse_rings_the_rod_load_at_the_least_damped_mode() {
    let (m, dae) = load(PULSE, &[]);
    let r = simulate(&m, &dae, 0.2, &["rod.p1.Q"]);
    let t = r.time.clone();
    // rod tension K_rod·e (the reaction on the rod matrix at the axle port)
    let rod: Vec<f64> = r.column("rod.p1.Q").expect("rod load").to_vec();
    // steady rod load after the ramp (paper Fig. 7, μ = 0.5, 360 psi: 28.2 kips)
    let steady = crate::common::brake::window_stats(&r, &rod, 0.15, 0.2).mean / LBF / 1000.0;
    assert!(
        (steady / 28.2 - 1.0).abs() < 0.03,
        "paper Fig. 7: steady rod load 28.2 kips at 360 psi, μ = 0.5; got {steady:.2} kips"
    );
    // the ringing after the pulse (t ≥ 0.105 s, the pulse lasts 5 ms)
    let (ts, xs): (Vec<f64>, Vec<f64>) = t
        .iter()
        .zip(&rod)
        .filter(|(ti, _)| **ti >= 0.105)
        .map(|(a, b)| (*a, *b))
        .unzip();
    let f_peak = dominant_frequency(&ts, &xs, 60.0, 400.0);
    let peak = xs.iter().cloned().fold(f64::MIN, f64::max) / LBF / 1000.0;
    println!("rod load: steady {steady:.2} kips, peak after the pulse {peak:.2} kips, spectrum peak {f_peak} Hz");
    // the modes at the final operating point (360 psi held)
    let (_, mut dae360) = load(PULSE, &[]);
    set(&mut dae360, &[("P0", 360.0 * PSI)]);
    let y = equilibrium_from(&dae360, &r.final_state);
    let ms = oscillatory(&dae360, &y, &dae360.p);
    let least_damped = ms
        .iter()
        .min_by(|a, b| a.damping_ratio.total_cmp(&b.damping_ratio))
        .expect("modes");
    println!(
        "least-damped mode at 360 psi: {:.2} Hz, zeta = {:.2e}",
        least_damped.freq_hz, least_damped.damping_ratio
    );
    assert!(
        (f_peak / least_damped.freq_hz - 1.0).abs() < 0.03,
        "the rod load rings at the least-damped mode ({:.1} Hz, ζ = {:.1e}) after the torque pulse; spectrum peak at {f_peak} Hz",
        least_damped.freq_hz,
        least_damped.damping_ratio
    );
    // the paper finds the single wheel stable here (Figs. 6-9); this derivation puts the
    // least-damped root at the stability boundary (|ζ| ~ 1e-3, with the flexible lug
    // slightly negative): the pulse excites a near-neutral mode, neither clearly
    // unstable nor damped within the 0.1 s after it
    assert!(
        least_damped.damping_ratio.abs() < 0.01,
        "the ringing mode is near-neutral at 360 psi: ζ = {}",
        least_damped.damping_ratio
    );
}

#[test]
fn with_the_fig4_damping_set_the_pressure_curve_has_the_shape_of_fig_1() {
    // paper Fig. 1 (μ = 0.5): unstable from low pressure, most unstable near 150 psi,
    // stable above about 575 psi; 203 Hz at 25 psi rising to 267 Hz at 500 psi, then
    // nearly constant
    let pressures = [
        25.0, 50.0, 75.0, 100.0, 150.0, 300.0, 400.0, 500.0, 700.0, 1000.0,
    ];
    let scan = pressure_scan_of(FIG4, &pressures);
    let roots: Vec<(f64, f64)> = scan.iter().map(|(_, m)| least_stable(m)).collect();
    println!(
        "Fig. 1 with the Fig. 4 damping set (P, Re, f): {:?}",
        pressures.iter().zip(&roots).collect::<Vec<_>>()
    );
    let i500 = 7;
    assert!(
        roots[..=i500].iter().all(|(re, _)| *re > 0.0),
        "Fig. 1: unstable from 25 to 500 psi: {roots:?}"
    );
    assert!(roots[9].0 < 0.0, "Fig. 1: stable at 1000 psi: {roots:?}");
    let worst = (0..pressures.len())
        .max_by(|&a, &b| roots[a].0.total_cmp(&roots[b].0))
        .expect("points");
    assert!(
        (50.0..=300.0).contains(&pressures[worst]),
        "Fig. 1: the most unstable pressure is in the low range (paper: near 150 psi), got {} psi",
        pressures[worst]
    );
    assert!(
        roots[..=i500].windows(2).all(|w| w[1].1 > w[0].1),
        "Fig. 1: the squeal frequency rises from 25 to 500 psi: {roots:?}"
    );
    assert!(
        (roots[0].1 / 203.0 - 1.0).abs() < 0.20 && (roots[i500].1 / 267.0 - 1.0).abs() < 0.10,
        "paper: 203 Hz at 25 psi (±20 %) and 267 Hz at 500 psi (±10 %): {roots:?}"
    );
    // the stability boundary, interpolated between 700 and 1000 psi
    let (r7, r10) = (roots[8].0, roots[9].0);
    let boundary = if r7 > 0.0 {
        700.0 + 300.0 * r7 / (r7 - r10)
    } else {
        f64::NAN
    };
    println!("stability boundary: {boundary:.0} psi (paper: about 575 psi)");
    assert!(
        (575.0..1000.0).contains(&boundary),
        "Fig. 1: stable above a pressure of the paper's order (575 psi; this derivation ~820 psi), got {boundary}"
    );
}

#[test]
fn with_the_fig4_damping_set_the_root_loci_cross_near_the_papers_mu() {
    // paper Figs. 2-3: marginally stable at μ ≈ 0.3 (text: about 0.33) at 400 psi and
    // slightly below 0.7 at 800 psi
    let mus = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8];
    let at400 = root_locus(FIG4, 400.0, "mu", &mus);
    let at800 = root_locus(FIG4, 800.0, "mu", &mus);
    let (c400, c800) = (onset(&mus, &at400), onset(&mus, &at800));
    println!("Fig. 4 damping set, root loci: 400 psi {at400:.2?} (onset {c400:?}), 800 psi {at800:.2?} (onset {c800:?})");
    for (name, re) in [("400", &at400), ("800", &at800)] {
        assert!(
            re.windows(2).all(|w| w[1] > w[0]),
            "Figs. 2-3: the squeal root moves right as μ grows ({name} psi): {re:?}"
        );
    }
    let c400 = c400.expect("a crossing at 400 psi");
    let c800 = c800.expect("a crossing at 800 psi");
    assert!(
        (c400 - 0.33).abs() < 0.05,
        "Fig. 2: marginally stable at μ ≈ 0.33 at 400 psi, got {c400:.3}"
    );
    assert!(
        c800 > c400 + 0.1 && c800 < 0.7,
        "Fig. 3: 800 psi needs a clearly larger μ to squeal (paper: just below 0.7; this derivation ~0.5), got {c800:.3} vs {c400:.3}"
    );
}

#[test]
fn with_the_fig4_damping_set_the_pair_squeals_at_a_lower_aft_mu_as_in_fig_5() {
    // paper Fig. 5 (400 psi, forward μ = 0.5, aft μ the parameter): the pair is unstable
    // from an aft μ of about 0.20, the single wheel (Fig. 2) from about 0.33
    let mus = [0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5];
    let single = root_locus(FIG4, 400.0, "mu", &mus);
    let pair = root_locus(PAIR_FIG4, 400.0, "mu_aft", &mus);
    let (os, op) = (onset(&mus, &single), onset(&mus, &pair));
    println!("Fig. 5: single {single:.2?} (onset {os:?}), pair {pair:.2?} (onset {op:?})");
    let (os, op) = (os.expect("single crosses"), op.expect("pair crosses"));
    assert!(
        op < os - 0.08,
        "Fig. 5: the pair squeals at a clearly lower aft μ than the single wheel (0.20 vs 0.33): pair {op:.3}, single {os:.3}"
    );
    assert!(
        (op - 0.20).abs() < 0.06,
        "Fig. 5: the pair's onset is near aft μ = 0.20, got {op:.3}"
    );
}

/// The variant with the rotor held laterally by a rigid backing plate (x_r = 0; the paper
/// gives no lateral stiffness for the rotor), Figs. 1–3 damping set.
const BACKING: &str = "models/brakes/liu_squeal_backing.json";
const PAIR_BACKING: &str = "models/brakes/liu_squeal_pair_backing.json";
/// The damping set of the paper's Fig. 4 (Appendix), as parameter overrides [SI].
fn fig4_damping() -> Vec<(&'static str, f64)> {
    let c_rot = 100.0 * LBF * INCH; // lb·in/(rad/s) → N·m·s/rad
    let c_lin = 100.0 * LBF / INCH; // lb/(in/s) → N·s/m
    vec![
        ("C_phir", c_rot),
        ("C_phis", c_rot),
        ("C_wk", c_rot),
        ("C_xs", c_lin),
        ("C_xr", c_lin),
    ]
}
/// Every viscous damper of the single wheel set to zero, but the wheel keys' C_wk kept at
/// 1e-3 N·m·s/rad (1e-4 of nominal): the massless wheel node needs it to stay a state.
const UNDAMPED: [(&str, f64); 8] = [
    ("C_phir", 0.0),
    ("C_phis", 0.0),
    ("C_wk", 1e-3),
    ("C_xs", 0.0),
    ("C_xr", 0.0),
    ("C_theta", 0.0),
    ("C_yax", 0.0),
    ("C_phiax", 0.0),
];
/// The squeal band: the pressure-independent 135 and 182 Hz yaw/torsion modes stay below it.
const SQUEAL_BAND: std::ops::Range<f64> = 200.0..400.0;

/// Least stable root in the squeal band at pressure `psi` (equilibrium from the model start).
fn squeal_root(dae: &mut Dae, psi: f64) -> (f64, f64) {
    set(dae, &[("P", psi * PSI)]);
    let y = equilibrium_from(dae, &dae.y0());
    let ms: Vec<Mode> = oscillatory(dae, &y, &dae.p)
        .into_iter()
        .filter(|m| SQUEAL_BAND.contains(&m.freq_hz))
        .collect();
    least_stable(&ms)
}

#[test]
fn with_a_rigid_backing_plate_fig_1_comes_out_with_the_papers_damping_set() {
    // paper Fig. 1 (μ = 0.5, Figs. 1–3 damping): unstable from 10 psi, most unstable near
    // 150 psi, stable above about 575 psi; 203/216/226/233/242/258/264/267 Hz at
    // 25/50/75/100/150/300/400/500 psi
    let pressures = [25.0, 50.0, 75.0, 100.0, 150.0, 300.0, 400.0, 500.0];
    let paper = [203.0, 216.0, 226.0, 233.0, 242.0, 258.0, 264.0, 267.0];
    let (_, mut dae) = load(BACKING, &[]);
    let roots: Vec<(f64, f64)> = pressures
        .iter()
        .map(|&p| squeal_root(&mut dae, p))
        .collect();
    println!(
        "rigid backing, Fig. 1 (P, Re, f): {:?}",
        pressures.iter().zip(&roots).collect::<Vec<_>>()
    );
    assert!(
        roots.iter().all(|(re, _)| *re > 0.0),
        "Fig. 1: unstable from 25 to 500 psi: {roots:?}"
    );
    let worst = (0..pressures.len())
        .max_by(|&a, &b| roots[a].0.total_cmp(&roots[b].0))
        .unwrap();
    assert!(
        (100.0..=300.0).contains(&pressures[worst]),
        "Fig. 1: most unstable near 150 psi (here 200 psi: the coalescence is widest where the stack and structure stiffnesses match), got {}",
        pressures[worst]
    );
    assert!(
        roots.windows(2).all(|w| w[1].1 > w[0].1),
        "Fig. 1: the squeal frequency rises with pressure to 500 psi (stack stiffness ∝ √P): {roots:?}"
    );
    // one-sided: the derivation's coalescing modes are 10–19 % stiffer than the paper's
    for ((_, f), fp) in roots.iter().zip(paper) {
        assert!(
            (1.0..1.2).contains(&(f / fp)),
            "squeal frequency within 0 … +20 % of the paper's {fp} Hz, got {f:.1} Hz"
        );
    }
    // the stability limit by bisection on the squeal band's least stable root
    let (mut lo, mut hi) = (500.0, 800.0);
    assert!(squeal_root(&mut dae, lo).0 > 0.0 && squeal_root(&mut dae, hi).0 < 0.0);
    while hi - lo > 1.0 {
        let mid = 0.5 * (lo + hi);
        if squeal_root(&mut dae, mid).0 > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    println!("stability limit {lo:.0} psi (paper: about 575 psi)");
    assert!(
        (lo / 575.0 - 1.0).abs() < 0.10,
        "Fig. 1: stable above about 575 psi (±10 %: the coalescence ends where the √P-stiffened lateral mode passes the torsion mode, so a few % in frequency shift it by twice that), got {lo:.0} psi"
    );
    for p in [700.0, 800.0, 1000.0] {
        let (re, f) = least_stable(&pressure_scan_of(BACKING, &[p])[0].1);
        assert!(
            re < 0.0,
            "Fig. 1: stable at {p} psi, got Re = {re} at {f} Hz"
        );
    }
}

#[test]
fn the_squeal_is_mode_coupling_with_a_rigid_backing_plate_and_damping_induced_without() {
    // paper §I: "does not require the use of brake-negative damping"; damping is not among
    // its major parameters. With every damper removed, the rigid-backing model at 150 psi
    // has a coalesced pair (same frequency, ±Re): binary flutter from the friction torque's
    // stiffness coupling. The base model's soft backing (K_xr ≈ the stack stiffness) lets
    // the rotor follow the stator, and without damping its roots sit on the axis.
    let (_, mut rigid) = load(BACKING, &UNDAMPED);
    let (_, mut soft) = load(SINGLE, &UNDAMPED);
    let modes_at = |dae: &mut Dae| {
        set(dae, &[("P", 150.0 * PSI)]);
        let y = equilibrium_from(dae, &dae.y0());
        oscillatory(dae, &y, &dae.p)
    };
    let mr = modes_at(&mut rigid);
    let ms = modes_at(&mut soft);
    let (re, f) = least_stable(&mr);
    let mirror = mr
        .iter()
        .find(|m| (m.freq_hz - f).abs() < 0.5 && (m.re + re).abs() < 1e-3 * re)
        .map(|m| m.re);
    let (re_soft, f_soft) = least_stable(&ms);
    println!("undamped, 150 psi: rigid backing Re = {re:.1} at {f:.1} Hz (mirror {mirror:?}); soft backing Re = {re_soft:.2e} at {f_soft:.1} Hz");
    assert!(
        re > 100.0 && mirror.is_some(),
        "rigid backing: a coalesced pair λ = ±{re:.1} + i·2π·{f:.1} without any damping"
    );
    assert!(
        re_soft < 1.0,
        "soft backing (base model): no flutter without damping at 150 psi, got Re = {re_soft}"
    );
}

#[test]
fn with_a_rigid_backing_plate_the_root_loci_cross_near_the_papers_mu() {
    // paper Figs. 2–3 (operating point at μ = 0.5, μ varied in the linear equations):
    // marginally stable at μ ≈ 0.3 (text: 0.33) at 400 psi, slightly below 0.7 at 800 psi
    let mus: Vec<f64> = (1..=50).map(|k| 0.02 * k as f64).collect();
    let band = |rel: &str, psi: f64| {
        let (_, mut dae) = load(rel, &[("P", psi * PSI)]);
        let y = equilibrium_from(&dae, &dae.y0());
        mus.iter()
            .map(|&mu| {
                set(&mut dae, &[("mu", mu)]);
                let ms: Vec<Mode> = oscillatory(&dae, &y, &dae.p)
                    .into_iter()
                    .filter(|m| SQUEAL_BAND.contains(&m.freq_hz))
                    .collect();
                least_stable(&ms).0
            })
            .collect::<Vec<f64>>()
    };
    let (c400, c800) = (
        onset(&mus, &band(BACKING, 400.0)).expect("crossing at 400 psi"),
        onset(&mus, &band(BACKING, 800.0)).expect("crossing at 800 psi"),
    );
    println!("rigid backing, root-locus onsets: 400 psi μ = {c400:.3}, 800 psi μ = {c800:.3}");
    assert!(
        (c400 - 0.33).abs() < 0.1,
        "Fig. 2: marginally stable at μ ≈ 0.3–0.33 at 400 psi (±0.1), got {c400:.3}"
    );
    assert!(
        (0.62..0.72).contains(&c800),
        "Fig. 3: marginally stable slightly below μ = 0.7 at 800 psi, got {c800:.3}"
    );
}

#[test]
fn with_a_rigid_backing_plate_torsional_stiffness_destabilises_as_in_fig_4() {
    // paper Fig. 4 (200 psi, μ = 0.7, Fig. 4 damping set): more unstable above the nominal
    // 50e6 lb·in/rad, less below; neutral at about 20e6. The variant keeps the trend but its
    // neutral point is lower (its coalescence is wider than the paper's at 200 psi).
    let mut over = fig4_damping();
    over.push(("P", 200.0 * PSI));
    over.push(("mu", 0.7));
    let (_, mut dae) = load(BACKING, &over);
    let k_theta = [5e6, 10e6, 20e6, 50e6, 100e6];
    let re: Vec<f64> = k_theta
        .iter()
        .map(|&k| {
            set(&mut dae, &[("K_theta", k * LBF * INCH)]);
            let y = equilibrium_from(&dae, &dae.y0());
            least_stable(&oscillatory(&dae, &y, &dae.p)).0
        })
        .collect();
    println!("rigid backing, Fig. 4: K_theta = {k_theta:?}, Re = {re:.1?}");
    assert!(
        re.windows(2).all(|w| w[1] > w[0]),
        "Fig. 4: the squeal root moves right as K_θ grows: {re:?}"
    );
    assert!(
        re[0] < 0.0 && re[3] > 0.0,
        "Fig. 4: stable at a tenth of the nominal K_θ, unstable at the nominal 50e6: {re:?}"
    );
}

#[test]
fn with_rigid_backing_plates_the_fore_aft_pair_is_less_stable_than_one_wheel() {
    // paper Fig. 5 / conclusions: the pair is more unstable than the single brake. At 400 psi
    // with the forward brake at μ = 0.5 the variant's pair is unstable for every aft μ (the
    // forward brake squeals by itself there, as the paper's single wheel does per Fig. 2), so
    // the paper's onset near aft μ = 0.20 is not reproduced; its least stable root is right of
    // the single wheel's at the same μ.
    let mus = [0.1, 0.2, 0.3, 0.4];
    let single = root_locus(BACKING, 400.0, "mu", &mus);
    let pair = root_locus(PAIR_BACKING, 400.0, "mu_aft", &mus);
    println!("rigid backing, 400 psi: single {single:.1?}, pair (forward μ = 0.5) {pair:.1?}");
    assert!(
        pair.iter().zip(&single).all(|(p, s)| p > s),
        "the pair's least stable root is right of the single wheel's: pair {pair:?}, single {single:?}"
    );
}
