//! The pin-on-disk friction oscillator of Emira (J. Sound Vib. 300, 2007,
//! 916–931), models/friction/emira_pin_disk.json, against the paper's §4 and
//! against independent answers derived here from its eqs. (3)–(4):
//!
//! * steady sliding (all derivatives zero): `Y₀ = N/k1`, `X₀ = μ(V)·N/k2`,
//!   `φ₀ = μ(V)·N·L / K_φ` with `K_φ = k3 + k2·C·X₀ + k1·H·Y₀ − N·L`;
//! * linearised about it, the normal DOF is decoupled (`m s² + c1 s + k1`) and
//!   (X, φ) obey `M q̈ + (C_s + N μ'(V) b bᵀ) q̇ + K q = 0`, b = (1, L) the tip's
//!   lever, `K = [[k2, 0], [k2·C·φ₀, K_φ]]`: a quartic
//!   `a4 s⁴ + a3 s³ + a2 s² + a1 s + a0` whose roots (companion matrix) are the
//!   modes and whose Routh–Hurwitz determinant `a3·a2·a1 − a4·a1² − a3²·a0`
//!   vanishes at the Hopf point;
//! * uncoupled estimate of the torsional (tip) mode: friction adds the damping
//!   `N μ'(V) L²` to `c3`, so steady sliding is unstable while
//!   `−N μ'(V) L² > c3`, i.e. below `V_H = √((−c3/(N L²) − a1)/(3 a3))`.
//!
//! "Response" is the paper's §4 "steady-state response", "the response at the
//! end time domain used": here the largest |X|, |Y|, |φ| over the last 0.1 s
//! of a 0.5 s run (the self-excited cycle is established after ~0.1 s).

use crate::common;

use std::f64::consts::PI;
use std::path::PathBuf;

use kirchhoff::analysis::{equilibrium, params_with, point, refine_hopf, sweep_line};
use kirchhoff::analysis::{EquilibriumOptions, Mode};
use kirchhoff::flatten::Dae;
use kirchhoff::netlist::Model;
use nalgebra::DMatrix;

// The paper's §2 parameters (SI), entered here independently of the JSON.
const M: f64 = 0.625;
const I: f64 = 6.69e-4;
const K1: f64 = 15.44e3;
const K2: f64 = 2.465e5;
const K3: f64 = 67.275;
const C: f64 = 0.01;
const L: f64 = 0.09;
const H: f64 = 0.0836;
const A0: f64 = 0.649;
const A1: f64 = -0.623;
const A3: f64 = 0.297;
// This model's choices (the paper gives neither): track radius and damping ratios.
const R: f64 = 0.05;
const ZETA: f64 = 0.02;

fn rpm(n: f64) -> f64 {
    n * 2.0 * PI / 60.0
}

/// μ(v) of eq. (4) for v > 0 and its slope.
fn mu(v: f64) -> f64 {
    A0 + A1 * v + A3 * v.powi(3)
}
fn dmu(v: f64) -> f64 {
    A1 + 3.0 * A3 * v * v
}

/// One operating point: normal force N [N], speed n [rev/min], stiffnesses.
#[derive(Clone, Copy, Debug)]
struct Op {
    n_force: f64,
    n_rpm: f64,
    k1: f64,
    k2: f64,
    k3: f64,
}

const BASE: Op = Op {
    n_force: 35.0,
    n_rpm: 100.0,
    k1: K1,
    k2: K2,
    k3: K3,
};

impl Op {
    fn with(mut self, f: impl FnOnce(&mut Op)) -> Op {
        f(&mut self);
        self
    }
    fn v(&self) -> f64 {
        R * rpm(self.n_rpm)
    }
    fn overrides(&self) -> Vec<(String, f64)> {
        [
            ("N", self.n_force),
            ("n", rpm(self.n_rpm)),
            ("k1", self.k1),
            ("k2", self.k2),
            ("k3", self.k3),
        ]
        .iter()
        .map(|(k, v)| (k.to_string(), *v))
        .collect()
    }
    fn damping(&self) -> (f64, f64, f64) {
        (
            2.0 * ZETA * (self.k1 * M).sqrt(),
            2.0 * ZETA * (self.k2 * M).sqrt(),
            2.0 * ZETA * (self.k3 * I).sqrt(),
        )
    }
    /// Steady sliding (X₀, Y₀, φ₀) from eq. (3) with all derivatives zero.
    fn steady(&self) -> (f64, f64, f64) {
        let n = self.n_force;
        let (x0, y0) = (mu(self.v()) * n / self.k2, n / self.k1);
        let k_phi = self.k3 + self.k2 * C * x0 + self.k1 * H * y0 - n * L;
        (x0, y0, mu(self.v()) * n * L / k_phi)
    }
    /// Coefficients a4…a0 of the (X, φ) characteristic quartic.
    fn quartic(&self) -> [f64; 5] {
        let n = self.n_force;
        let (_, c2, c3) = self.damping();
        let (x0, y0, phi0) = self.steady();
        let k_phi = self.k3 + self.k2 * C * x0 + self.k1 * H * y0 - n * L;
        let s = n * dmu(self.v());
        let (c11, c12, c22) = (c2 + s, s * L, c3 + s * L * L);
        let k21 = self.k2 * C * phi0;
        [
            M * I,
            M * c22 + I * c11,
            M * k_phi + c11 * c22 + self.k2 * I - c12 * c12,
            c11 * k_phi + self.k2 * c22 - c12 * k21,
            self.k2 * k_phi,
        ]
    }
    /// Roots of the quartic (companion matrix), as (Re, Im) with Im > 0.
    fn roots(&self) -> Vec<(f64, f64)> {
        let a = self.quartic();
        let mut comp = DMatrix::<f64>::zeros(4, 4);
        for j in 0..4 {
            comp[(0, j)] = -a[j + 1] / a[0];
        }
        for i in 1..4 {
            comp[(i, i - 1)] = 1.0;
        }
        let mut r: Vec<(f64, f64)> = comp
            .complex_eigenvalues()
            .iter()
            .filter(|z| z.im > 0.0)
            .map(|z| (z.re, z.im))
            .collect();
        r.sort_by(|x, y| x.1.total_cmp(&y.1));
        r
    }
    /// Routh–Hurwitz determinant: > 0 stable, < 0 unstable (all aᵢ > 0 here).
    fn hurwitz(&self) -> f64 {
        let [a4, a3, a2, a1, a0] = self.quartic();
        a3 * a2 * a1 - a4 * a1 * a1 - a3 * a3 * a0
    }
}

fn path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/friction/emira_pin_disk.json")
}

fn load(op: &Op) -> (Model, Dae) {
    let (model, mut dae) = kirchhoff::sim::load(&path()).expect("model loads");
    dae.set_params(&op.overrides()).expect("parameters exist");
    (model, dae)
}

fn state(dae: &Dae, y: &[f64], name: &str) -> f64 {
    let i = dae
        .states
        .iter()
        .position(|s| s.name == name)
        .unwrap_or_else(|| panic!("state {name}"));
    y[i]
}

/// Kirchhoff's steady sliding: (X, Y, φ) recovered from the two point masses.
fn kirchhoff_steady(op: &Op) -> (f64, f64, f64) {
    let (_, dae) = load(op);
    let eq = equilibrium(&dae, &dae.p, &dae.y0(), &EquilibriumOptions::default())
        .expect("steady sliding exists");
    let (z, p) = (state(&dae, &eq.y, "tip.x"), state(&dae, &eq.y, "low.x"));
    let d = (M * L * L + I) / (M * L);
    let alpha = I / (M * L * L + I);
    (
        alpha * z + (1.0 - alpha) * p,
        state(&dae, &eq.y, "normal.x"),
        (z - p) / d,
    )
}

/// Kirchhoff's modes at the steady sliding, ascending in frequency.
fn kirchhoff_modes(op: &Op) -> Vec<Mode> {
    let (_, dae) = load(op);
    let p = params_with(&dae, &[], &[]).unwrap();
    let (_, mut ms) = point(&dae, &p, &dae.y0()).expect("equilibrium and modes");
    ms.sort_by(|a, b| a.freq_hz.total_cmp(&b.freq_hz));
    ms
}

/// Largest |X|, |Y|, |φ| over the last 0.1 s of a 0.5 s run; and the largest
/// relative velocity (≈ 0 when the tip sticks to the track).
struct Response {
    x: f64,
    y: f64,
    phi: f64,
    phi_amp: f64,
    v_rel_max: f64,
}

fn response(op: &Op) -> Response {
    let (model, dae) = load(op);
    let r = common::simulate_loaded(&model, &dae, Some(0.5), None, None).expect("transient runs");
    let last = |name: &str| -> Vec<f64> {
        let col = r.column(name).expect("output column");
        r.time
            .iter()
            .zip(col)
            .filter(|(t, _)| **t >= 0.4)
            .map(|(_, v)| *v)
            .collect()
    };
    let peak = |v: &[f64]| v.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
    let (x, y, phi, vr) = (
        last("X.y"),
        last("normal.x"),
        last("phi.y"),
        last("friction.v_rel"),
    );
    assert!(
        x.iter().chain(&y).chain(&phi).all(|v| v.is_finite()),
        "finite response at {op:?}"
    );
    let hi = phi.iter().cloned().fold(f64::MIN, f64::max);
    let lo = phi.iter().cloned().fold(f64::MAX, f64::min);
    Response {
        x: peak(&x),
        y: peak(&y),
        phi: peak(&phi),
        phi_amp: 0.5 * (hi - lo),
        v_rel_max: vr.iter().cloned().fold(f64::MIN, f64::max),
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn steady_sliding_is_the_static_solution_of_eq_3() {
    for op in [
        BASE,
        BASE.with(|o| o.n_force = 55.0),
        BASE.with(|o| o.n_rpm = 50.0),
        BASE.with(|o| o.n_rpm = 150.0),
        BASE.with(|o| o.k1 *= 1.2),
        BASE.with(|o| o.k3 *= 0.8),
    ] {
        let (x, y, phi) = kirchhoff_steady(&op);
        let (x0, y0, phi0) = op.steady();
        assert!(
            rel(x, x0) < 1e-8 && rel(y, y0) < 1e-8 && rel(phi, phi0) < 1e-8,
            "steady sliding at {op:?}: Kirchhoff ({x:e}, {y:e}, {phi:e}), eq. (3) static ({x0:e}, {y0:e}, {phi0:e})"
        );
    }
}

#[test]
fn the_normal_response_is_the_static_deflection_n_over_k1() {
    let y = |op: Op| kirchhoff_steady(&op).1;
    let base = y(BASE);
    let up_n = y(BASE.with(|o| o.n_force *= 1.2)) / base - 1.0;
    assert!(
        (up_n - 0.2).abs() < 1e-8 && (up_n - 0.21).abs() < 0.02,
        "paper §4.1: \"increasing the normal force by 20%, increases the normal amplitude by around 21%\"; Y = N/k1 gives {:.1} %",
        100.0 * up_n
    );
    let up_k1 = y(BASE.with(|o| o.k1 *= 1.1)) / base - 1.0;
    assert!(
        (up_k1 - (1.0 / 1.1 - 1.0)).abs() < 1e-8 && (up_k1 + 0.09).abs() < 0.01,
        "paper §4.2: \"as the normal stiffness increases by 10%, the steady-state amplitude of response in the normal direction decreases by around 9%\"; Y = N/k1 gives {:.2} %",
        100.0 * up_k1
    );
    for op in [BASE.with(|o| o.k2 *= 1.2), BASE.with(|o| o.k3 *= 1.2)] {
        assert!(
            rel(y(op), base) < 1e-12,
            "paper §4.3/4.4: k2 and k3 have \"no effect on the normal response\" (the normal DOF is decoupled): {op:?}"
        );
    }
}

#[test]
fn modes_of_steady_sliding_match_the_linearised_eq_3() {
    for op in [
        BASE,
        BASE.with(|o| o.n_rpm = 50.0),
        BASE.with(|o| o.n_rpm = 150.0),
        BASE.with(|o| o.n_force = 55.0),
    ] {
        let ms = kirchhoff_modes(&op);
        assert_eq!(ms.len(), 3, "three oscillating DOFs at {op:?}: {ms:?}");
        let (c1, _, _) = op.damping();
        // normal: m s² + c1 s + k1, decoupled from friction (N is prescribed)
        let normal = (-c1 / (2.0 * M), (K1 / M - (c1 / (2.0 * M)).powi(2)).sqrt());
        let mut exact = op.roots();
        exact.push(normal);
        exact.sort_by(|a, b| a.1.total_cmp(&b.1));
        for (m, (re, im)) in ms.iter().zip(&exact) {
            assert!(
                (m.re - re).abs() < 1e-6 * im && rel(m.im, *im) < 1e-8,
                "mode at {:.3} Hz, {op:?}: Kirchhoff λ = {} ± {}i, linearised eq. (3) λ = {re} ± {im}i",
                m.freq_hz,
                m.re,
                m.im
            );
        }
    }
}

#[test]
fn the_negative_friction_slope_destabilises_the_tip_mode_less_at_higher_speed() {
    // the torsional mode (≈ 50 Hz) carries the tip: its growth rate σ ≈ (−N μ'(V) L² − c3)/(2I)
    let (_, _, c3) = BASE.damping();
    let mut last = f64::INFINITY;
    for n in [50.0, 100.0, 150.0] {
        let op = BASE.with(|o| o.n_rpm = n);
        let ms = kirchhoff_modes(&op);
        let tors = ms
            .iter()
            .find(|m| (40.0..60.0).contains(&m.freq_hz))
            .expect("torsional mode near 50 Hz");
        let estimate = (-op.n_force * dmu(op.v()) * L * L - c3) / (2.0 * I);
        assert!(
            !tors.stable && rel(tors.re, estimate) < 0.1,
            "{n} rev/min: negative slope μ'(V) = {:.3} s/m makes steady sliding unstable, growth {} 1/s vs uncoupled estimate {estimate} 1/s",
            dmu(op.v()),
            tors.re
        );
        assert!(
            tors.re < last,
            "paper §4.1: \"increasing the rotational speed, decreases the system response\": the friction's negative damping (growth {} 1/s at {n} rev/min) shrinks as μ' → 0 towards the minimum of μ at 0.84 m/s",
            tors.re
        );
        last = tors.re;
    }
}

/// Root of a sign-changing function in one parameter, by bisection.
fn bisect(mut lo: f64, mut hi: f64, f: impl Fn(f64) -> f64) -> f64 {
    let s_lo = f(lo).signum();
    assert!(s_lo != f(hi).signum(), "a sign change in [{lo}, {hi}]");
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if f(mid).signum() == s_lo {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn the_hopf_speed_matches_routh_hurwitz_and_the_slope_criterion() {
    let (_, dae) = load(&BASE);
    let values: Vec<f64> = (0..=10).map(|i| rpm(100.0 + 10.0 * i as f64)).collect();
    let line = sweep_line(&dae, &["n".to_string()], &[], &values, &dae.y0());
    let hopf = refine_hopf(&dae, "n", &line, &dae.y0(), 1e-7);
    assert_eq!(
        hopf.len(),
        1,
        "one stability change in 100–200 rev/min: {hopf:?}"
    );
    assert!(!hopf[0].to_unstable, "steady sliding stabilises with speed");
    let found = hopf[0].value * 60.0 / (2.0 * PI);
    let exact = bisect(100.0, 200.0, |n| BASE.with(|o| o.n_rpm = n).hurwitz());
    assert!(
        rel(found, exact) < 1e-5,
        "Hopf speed: Kirchhoff sweep {found} rev/min, Routh–Hurwitz of eq. (3) {exact} rev/min"
    );
    // the slope criterion −N μ'(V_H) L² = c3 (tip mode alone)
    let (_, _, c3) = BASE.damping();
    let v_h = ((-c3 / (BASE.n_force * L * L) - A1) / (3.0 * A3)).sqrt();
    let slope = v_h / R * 60.0 / (2.0 * PI);
    assert!(
        rel(found, slope) < 0.02,
        "Hopf speed {found} rev/min vs −N·μ'(V)·L² = c3 at {slope} rev/min ({v_h} m/s)"
    );
    assert!(
        hopf[0].freq_hz > 45.0 && hopf[0].freq_hz < 55.0,
        "it is the ≈ 50 Hz torsional (tip) mode: {} Hz",
        hopf[0].freq_hz
    );
}

#[test]
fn more_normal_force_destabilises_first_the_tip_mode_then_the_tangential_mode() {
    let (_, dae) = load(&BASE);
    let values: Vec<f64> = (1..=10).map(|i| i as f64).collect();
    let line = sweep_line(&dae, &["N".to_string()], &[], &values, &dae.y0());
    let hopf = refine_hopf(&dae, "N", &line, &dae.y0(), 1e-7);
    assert_eq!(hopf.len(), 1, "one stability change in 1–10 N: {hopf:?}");
    let exact = bisect(1.0, 10.0, |n| BASE.with(|o| o.n_force = n).hurwitz());
    assert!(
        hopf[0].to_unstable && rel(hopf[0].value, exact) < 1e-5,
        "critical normal force at 100 rev/min: Kirchhoff {} N, Routh–Hurwitz {exact} N",
        hopf[0].value
    );
    // the ≈ 100 Hz tangential mode: its own crossing where c2 + N μ'(V) ≈ 0
    let (_, c2, _) = BASE.damping();
    let n_t = -c2 / dmu(BASE.v());
    let tangential = |n: f64| -> Mode {
        kirchhoff_modes(&BASE.with(|o| o.n_force = n))
            .into_iter()
            .find(|m| (90.0..110.0).contains(&m.freq_hz))
            .expect("tangential mode near 100 Hz")
    };
    let exact_t = bisect(25.0, 55.0, |n| BASE.with(|o| o.n_force = n).roots()[1].0);
    assert!(
        rel(exact_t, n_t) < 0.25 && exact_t > 40.0 && exact_t < 55.0,
        "the tangential mode loses stability at {exact_t} N by Routh–Hurwitz (the uncoupled c2 + N μ' = 0 gives {n_t} N: the tip's torsional compliance shares the friction's negative damping)"
    );
    let (below, above) = (tangential(0.98 * exact_t), tangential(1.02 * exact_t));
    assert!(
        below.stable && !above.stable,
        "paper §4.1: \"a dominant self-excited vibration occurs near the middle of the taken time period as a result of increasing the normal force up to 55 N\": Kirchhoff's 100 Hz mode Re = {} at {:.1} N, {} at {:.1} N",
        below.re,
        0.98 * exact_t,
        above.re,
        1.02 * exact_t
    );
}

#[test]
fn the_response_grows_with_normal_force_in_all_three_directions() {
    let r: Vec<Response> = [25.0, 40.0, 55.0]
        .iter()
        .map(|&n| response(&BASE.with(|o| o.n_force = n)))
        .collect();
    for w in r.windows(2) {
        assert!(
            w[1].x > w[0].x && w[1].y > w[0].y && w[1].phi > w[0].phi,
            "paper §4.1 (Fig. 3): \"increasing the normal force increases the system steady-state response in all directions\": X {:e} → {:e}, Y {:e} → {:e}, φ {:e} → {:e}",
            w[0].x, w[1].x, w[0].y, w[1].y, w[0].phi, w[1].phi
        );
    }
    for (x, n) in r.iter().zip([25.0, 40.0, 55.0]) {
        let phi0 = BASE.with(|o| o.n_force = n).steady().2;
        assert!(
            x.phi_amp > 0.5 * phi0 && x.v_rel_max > -1e-3,
            "at {n} N a self-excited stick-slip cycle: φ amplitude {} vs static {phi0}, tip speed reaches the track's (v_rel max {})",
            x.phi_amp,
            x.v_rel_max
        );
    }
    let (a, b) = (
        response(&BASE.with(|o| o.n_force = 40.0)),
        response(&BASE.with(|o| o.n_force = 48.0)),
    );
    let gain = b.phi / a.phi - 1.0;
    assert!(
        (gain - 0.16).abs() < 0.05,
        "paper §4.1: +20 % normal force gives \"the torsional amplitude by 16%\": Kirchhoff 40 → 48 N {:.1} %",
        100.0 * gain
    );
}

#[test]
fn above_the_hopf_speed_the_vibration_dies_out_and_below_it_the_cycle_grows_with_speed() {
    let phi = |n: f64| response(&BASE.with(|o| o.n_rpm = n));
    let (r50, r100, r150, r170) = (phi(50.0), phi(100.0), phi(150.0), phi(170.0));
    assert!(
        r170.phi_amp < 0.02 * r100.phi_amp,
        "steady sliding is stable above the Hopf speed (≈ 156 rev/min): φ amplitude {} at 170 rev/min vs {} at 100",
        r170.phi_amp,
        r100.phi_amp
    );
    assert!(
        r50.phi < r100.phi && r100.phi < r150.phi,
        "paper §5: \"increasing the rotational speed of the pin increases the amplitude of system response\" (its §4.1 says the opposite): torsional response {} / {} / {} at 50 / 100 / 150 rev/min",
        r50.phi,
        r100.phi,
        r150.phi
    );
}

#[test]
fn normal_stiffness_changes_the_normal_response_only() {
    let (lo, base, hi) = (
        response(&BASE.with(|o| o.k1 *= 0.8)),
        response(&BASE),
        response(&BASE.with(|o| o.k1 *= 1.2)),
    );
    assert!(
        lo.y > base.y && base.y > hi.y,
        "paper §4.2 (Fig. 6a): \"as the normal stiffness increases, the steady-state amplitude of response in the normal direction decreases\": {} / {} / {}",
        lo.y, base.y, hi.y
    );
    for r in [&lo, &hi] {
        assert!(
            rel(r.x, base.x) < 0.01,
            "paper §4.2 (Fig. 7b): \"The tangential amplitude of response is not affected by the change in the normal stiffness\": {} vs {}",
            r.x,
            base.x
        );
    }
}

#[test]
fn tangential_stiffness_lowers_the_tangential_response_and_leaves_the_normal_one() {
    let (lo, base, hi) = (
        response(&BASE.with(|o| o.k2 *= 0.9)),
        response(&BASE),
        response(&BASE.with(|o| o.k2 *= 1.1)),
    );
    assert!(
        lo.x > base.x && base.x > hi.x,
        "paper §4.3 (Fig. 9b): the tangential amplitude \"decreases by around 5.5% for a 10% increase of the tangential stiffness\": {} / {} / {}",
        lo.x, base.x, hi.x
    );
    assert!(
        rel(lo.y, base.y) < 1e-4 && rel(hi.y, base.y) < 1e-4,
        "paper §4.3 (Fig. 9a): \"the amplitude of response in the normal direction remains without any change\" (decoupled, to integration error): {} / {} / {}",
        lo.y,
        base.y,
        hi.y
    );
}

#[test]
fn torsional_stiffness_lowers_the_torsional_response_and_leaves_the_normal_one() {
    let (lo, base, hi) = (
        response(&BASE.with(|o| o.k3 *= 0.9)),
        response(&BASE),
        response(&BASE.with(|o| o.k3 *= 1.1)),
    );
    let drop = 1.0 - hi.phi / base.phi;
    assert!(
        lo.phi > base.phi && base.phi > hi.phi && (drop - 0.08).abs() < 0.04,
        "paper §4.4 (Fig. 11c): \"an increase of 10% of the torsional stiffness leads to a decrease of around 8% in the torsional amplitude\": {} / {} / {} ({:.1} %)",
        lo.phi, base.phi, hi.phi, 100.0 * drop
    );
    assert!(
        rel(lo.y, base.y) < 1e-4 && rel(hi.y, base.y) < 1e-4,
        "paper §4.4 (Fig. 11a): \"changing the torsional stiffness has no effect on\" the normal response (decoupled, to integration error): {} / {} / {}",
        lo.y,
        base.y,
        hi.y
    );
}
