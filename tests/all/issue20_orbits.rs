//! Issue 20: periodic orbits by shooting, Floquet multipliers and the first Lyapunov
//! coefficient, against analytic answers (models/orbits/).

use std::f64::consts::PI;

use kirchhoff::analysis::orbit::{
    estimate_period, lyapunov_coefficient, periodic_orbit, stats, Orbit, OrbitOptions,
};
use kirchhoff::analysis::{equilibrium, EquilibriumOptions};
use kirchhoff::flatten::Dae;

use crate::common::brake::load_with;

const VDP: &str = "models/orbits/van_der_pol.json";
const SL: &str = "models/orbits/stuart_landau.json";

fn state_index(dae: &Dae, name: &str) -> usize {
    dae.states
        .iter()
        .position(|s| s.name == name)
        .unwrap_or_else(|| panic!("{name} is a state"))
}

/// The orbit reached from the transient's state at `t_settle`, its period first estimated
/// from the first return.
fn orbit_from_transient(rel: &str, set: &[(&str, f64)], t_settle: f64) -> (Dae, Orbit) {
    let (model, dae) = load_with(rel, set);
    let (y, p) = kirchhoff::sim::state_at(&model, &dae, t_settle).expect("the transient runs");
    let opts = OrbitOptions::default();
    let t0 = estimate_period(&dae, &p, &y, 100.0, &opts).expect("the flow returns");
    let orbit = periodic_orbit(&dae, &p, &y, t0, &opts).expect("the orbit converges");
    (dae, orbit)
}

fn column(dae: &Dae, orbit: &Orbit, name: &str) -> Vec<f64> {
    let i = state_index(dae, name);
    orbit.ys.iter().map(|y| y[i]).collect()
}

fn trivial_and_other(orbit: &Orbit) -> (f64, Vec<f64>) {
    let t = orbit.multipliers.iter().find(|m| m.trivial).unwrap();
    assert!(t.im.abs() < 1e-8, "{:?}", orbit.multipliers);
    let others = orbit
        .multipliers
        .iter()
        .filter(|m| !m.trivial)
        .map(|m| m.re)
        .collect();
    (t.re, others)
}

/// Van der Pol at μ = 1: the period of its limit cycle is 6.663287 (Strogatz, Nonlinear
/// Dynamics and Chaos, §7.5; Andersen & Geer 1982), the amplitude 2.00862; one multiplier
/// is 1 (the flow direction) and, by Liouville's formula, the other is
/// exp(∮ div f dt) = exp(∮ μ(1 − x²) dt) — computed here from the orbit independently of
/// the variational equations.
#[test]
fn issue20_van_der_pol_period_and_multipliers() {
    let (dae, orbit) = orbit_from_transient(VDP, &[], 40.0);
    assert!(
        (orbit.period - 6.663287).abs() < 2e-6,
        "period {}",
        orbit.period
    );
    let x = column(&dae, &orbit, "osc.x");
    let s = stats("osc.x", &orbit.time, &x);
    assert!((s.max - 2.008620).abs() < 1e-5, "{s:?}");
    assert!(s.mean.abs() < 1e-9, "the cycle is odd-symmetric: {s:?}");
    let (one, others) = trivial_and_other(&orbit);
    assert!((one - 1.0).abs() < 1e-8, "trivial multiplier {one}");
    let div: Vec<f64> = x.iter().map(|x| 1.0 - x * x).collect();
    let integral = stats("div", &orbit.time, &div).mean * orbit.period;
    let expected = integral.exp();
    assert!(
        (others[0] - expected).abs() < 1e-6 * expected.max(1e-3),
        "multiplier {} against exp(∮div f) = {expected}",
        others[0]
    );
    assert!(orbit.stable && others[0] < 1e-3);
}

/// Van der Pol at small μ: period 2π(1 + μ²/16 − 5μ⁴/3072 + O(μ⁶)) (Lindstedt–Poincaré,
/// Nayfeh, Perturbation Methods §4.1) and amplitude 2 + O(μ²).
#[test]
fn issue20_van_der_pol_small_mu_period() {
    let mu = 0.1f64;
    let (dae, orbit) = orbit_from_transient(VDP, &[("mu", mu)], 200.0);
    let t = 2.0 * PI * (1.0 + mu * mu / 16.0 - 5.0 * mu.powi(4) / 3072.0);
    assert!(
        (orbit.period - t).abs() < 1e-5 * t,
        "period {} against {t}",
        orbit.period
    );
    let x = column(&dae, &orbit, "osc.x");
    let s = stats("osc.x", &orbit.time, &x);
    assert!((s.amplitude - 2.0).abs() < 2e-3, "{s:?}");
}

/// Stuart–Landau, supercritical (a < 0): radius √(−μ/a), period 2π/(ω + b r²), radial
/// multiplier exp(−2μT) (the linearised radial rate at the cycle is μ + 3a r² = −2μ).
#[test]
fn issue20_stuart_landau_supercritical_cycle() {
    let (mu, omega, a, b) = (0.25, 2.0, -1.0, 0.5);
    let (model, dae) = load_with(SL, &[("mu", mu), ("omega", omega), ("a", a), ("b", b)]);
    let _ = model;
    let r = (-mu / a).sqrt();
    let period = 2.0 * PI / (omega + b * r * r);
    let mut y = dae.y0();
    y[state_index(&dae, "osc.x")] = 0.8 * r;
    y[state_index(&dae, "osc.y")] = 0.1;
    let orbit = periodic_orbit(&dae, &dae.p, &y, 1.1 * period, &OrbitOptions::default())
        .expect("converges");
    assert!(
        (orbit.period - period).abs() < 1e-9 * period,
        "{}",
        orbit.period
    );
    let x = column(&dae, &orbit, "osc.x");
    let s = stats("osc.x", &orbit.time, &x);
    // the largest of 1001 samples: the peak may fall between two, r·(1 − cos(π/1000)) = 2.5e-6
    assert!((s.max - r).abs() < 3e-6, "{s:?}");
    // samples interpolated between steps (cubic Hermite, O(h⁴)): 1e-7
    assert!((s.rms - r / 2f64.sqrt()).abs() < 1e-7, "{s:?}");
    let (one, others) = trivial_and_other(&orbit);
    assert!((one - 1.0).abs() < 1e-8);
    let radial = (-2.0 * mu * period).exp();
    assert!(
        (others[0] - radial).abs() < 1e-8,
        "{others:?} against {radial}"
    );
    assert!(orbit.stable);
}

/// Stuart–Landau, subcritical (a > 0, quintic saturation c): below μ = 0 the small cycle
/// r² = (a − √(a² + 4μc))/2c is unstable, its radial multiplier
/// exp((μ + 3a r² − 5c r⁴)·2π/ω) > 1; shooting finds it all the same.
#[test]
fn issue20_stuart_landau_subcritical_unstable_cycle() {
    let (mu, omega, a, c) = (-0.1, 2.0, 1.0, 1.0);
    let dae = load_with(SL, &[("mu", mu), ("omega", omega), ("a", a), ("c", c)]).1;
    let r2: f64 = (a - (a * a + 4.0 * mu * c).sqrt()) / (2.0 * c);
    let period = 2.0 * PI / omega;
    let mut y = dae.y0();
    y[state_index(&dae, "osc.x")] = 1.03 * r2.sqrt();
    let orbit =
        periodic_orbit(&dae, &dae.p, &y, period, &OrbitOptions::default()).expect("converges");
    assert!((orbit.period - period).abs() < 1e-9);
    let x = column(&dae, &orbit, "osc.x");
    let rms = stats("x", &orbit.time, &x).rms;
    assert!(
        (rms - (r2 / 2.0).sqrt()).abs() < 1e-7,
        "RMS {rms} against {}",
        (r2 / 2.0).sqrt()
    );
    let (_, others) = trivial_and_other(&orbit);
    let radial = ((mu + 3.0 * a * r2 - 5.0 * c * r2 * r2) * period).exp();
    assert!(
        (others[0] - radial).abs() < 1e-7 * radial,
        "{others:?} against {radial}"
    );
    assert!(!orbit.stable && radial > 1.0);
}

/// The first Lyapunov coefficient of the Hopf normal form is a/ω (module doc of
/// kirchhoff_analysis::orbit::hopf): −0.5 supercritical, +0.5 subcritical for ω = 2, to 1e-6;
/// and the radius it predicts just beyond the Hopf point, √(−μ/(ω l₁)) = √(μ/|a|), is the
/// shooting orbit's to 1 %.
#[test]
fn issue20_lyapunov_coefficient_of_the_normal_form() {
    for a in [-1.0, 1.0] {
        let dae = load_with(SL, &[("mu", 0.0), ("omega", 2.0), ("a", a), ("b", 0.3)]).1;
        let eq = equilibrium(&dae, &dae.p, &dae.y0(), &EquilibriumOptions::default()).unwrap();
        let h = lyapunov_coefficient(&dae, &dae.p, &eq.y, 0.0).unwrap();
        assert!((h.omega - 2.0).abs() < 1e-12, "{h:?}");
        assert!((h.l1 - a / 2.0).abs() < 1e-6, "l1 = {} for a = {a}", h.l1);
        assert_eq!(h.supercritical(), a < 0.0);
    }
    let mu = 0.01;
    let dae = load_with(SL, &[("mu", mu), ("omega", 2.0), ("a", -1.0)]).1;
    let eq = equilibrium(&dae, &dae.p, &dae.y0(), &EquilibriumOptions::default()).unwrap();
    let h = lyapunov_coefficient(&dae, &dae.p, &eq.y, 0.0).unwrap();
    let radius = h
        .radius(h.re)
        .expect("a cycle beyond a supercritical Hopf point");
    let ix = state_index(&dae, "osc.x");
    let k = h.states.iter().position(|s| s == "osc.x").unwrap();
    let predicted = 2.0 * h.q[k].norm() * radius;
    assert!((predicted - mu.sqrt()).abs() < 1e-9, "{predicted}");
    let mut y = eq.y.clone();
    y[ix] += predicted;
    let orbit = periodic_orbit(
        &dae,
        &dae.p,
        &y,
        2.0 * PI / h.omega,
        &OrbitOptions::default(),
    )
    .unwrap();
    let x: Vec<f64> = orbit.ys.iter().map(|y| y[ix]).collect();
    let amp = stats("x", &orbit.time, &x).amplitude;
    assert!(
        (amp - predicted).abs() < 0.01 * predicted,
        "{amp} against {predicted}"
    );
}

/// The command: `kirchhoff orbit` on Van der Pol prints the period 6.663287 s and a stable
/// verdict in JSON, and its CSV holds one closed period (last row = first row).
#[test]
fn issue20_cli_orbit_json_and_csv() {
    let dir = std::env::temp_dir().join(format!("kirchhoff-issue20-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("vdp.csv");
    let csv_arg = csv.to_str().unwrap();
    let run = crate::common::binary::kirchhoff(&[
        "orbit",
        VDP,
        "--json",
        "--samples",
        "101",
        "--out",
        csv_arg,
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    let period = v["period"].as_f64().unwrap();
    assert!((period - 6.663287).abs() < 2e-6, "{period}");
    assert_eq!(v["stable"], true);
    assert_eq!(v["monodromy_exact"], true);
    let max = v["variables"][0]["max"].as_f64().unwrap();
    assert!((max - 2.00862).abs() < 1e-3, "{max}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 101);
    assert!((rows[100][0] - period).abs() < 1e-12);
    for (a, b) in rows[0][1..].iter().zip(&rows[100][1..]) {
        assert!((a - b).abs() < 1e-7, "the orbit closes: {a} and {b}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Bad requests are refused naming the flag: a negative period, an unknown variable, and a
/// Hopf start on the side of the Hopf point where no small cycle exists.
#[test]
fn issue20_cli_orbit_errors_name_the_flag() {
    use crate::common::binary::expect_status;
    expect_status(
        &["orbit", VDP, "--period", "-1"],
        1,
        &["--period", "positive"],
    );
    expect_status(&["orbit", VDP, "--vars", "osc.q"], 1, &["osc.q"]);
    expect_status(
        &["orbit", SL, "--from-hopf", "--set", "mu=-0.01"],
        1,
        &["--from-hopf", "no small cycle", "Re λ = -1.0000e-2"],
    );
}

/// sinou's whirl (models/brakes/sinou_whirl.json, 30 states): just past the Hopf point of
/// the whirl mode (μ = 0.4345 by `sweep --refine-hopf`), l₁ < 0 (supercritical) and the
/// shooting, started on the predicted cycle, finds a stable cycle at the whirl frequency.
/// The same cycle run as a transient through the hybrid runtime of `simulate` (ESDIRK34,
/// another integrator) for five periods from the orbit's start keeps its amplitude to 1 %
/// and returns to its start after each period.
#[test]
fn issue20_sinou_whirl_cycle_past_its_hopf_point() {
    use kirchhoff::sim::orbit::{orbit, OrbitRequest, OrbitStart};
    let (model, dae) = load_with("models/brakes/sinou_whirl.json", &[("mu", 0.44)]);
    let req = OrbitRequest {
        start: OrbitStart::FromHopf,
        period: None,
        vars: Some(vec!["ths.phi".into()]),
        hopf_param: Some("mu".into()),
        options: OrbitOptions::default(),
    };
    let r = orbit(&model, &dae, &req).expect("the whirl cycle");
    let h = r.hopf.as_ref().unwrap();
    assert!(h.normal_form.supercritical(), "{:?}", h.normal_form.l1);
    // the Hopf point the law extrapolates to is the one `sweep --refine-hopf` bisects to
    // (0.43455, to 1e-4 of the range [0, 1])
    let law = h.law.as_ref().expect("the amplitude law with hopf_param");
    assert!(law.dre_dparam > 0.0, "unstable above");
    assert!((law.hopf_value - 0.43455).abs() < 2e-4, "{law:?}");
    let f = 1.0 / r.orbit.period;
    assert!(
        (f - h.normal_form.omega / (2.0 * PI)).abs() < 0.01 * f,
        "{f} Hz"
    );
    assert!(r.orbit.stable && r.switching.is_empty());
    let amp = r.stats[0].amplitude;
    let t = r.orbit.period;
    let request = kirchhoff::sim::SimRequest {
        t_end: Some(5.0 * t),
        output_interval: Some(t / 400.0),
        outputs: Some(vec!["ths.phi".into()]),
        rtol: Some(1e-9),
        atol: Some(1e-9),
        ..Default::default()
    };
    let opts = request.resolve(&model, &dae).unwrap();
    let sim = kirchhoff::sim::simulate_from(&dae, &opts, Some(r.orbit.y0.clone()), None).unwrap();
    let phi = sim.column("ths.phi").unwrap();
    let last: Vec<f64> = phi[phi.len() - 401..].to_vec();
    let hi = last.iter().copied().fold(f64::MIN, f64::max);
    let lo = last.iter().copied().fold(f64::MAX, f64::min);
    let transient_amp = 0.5 * (hi - lo);
    assert!(
        (transient_amp - amp).abs() < 0.01 * amp,
        "transient amplitude {transient_amp} against the orbit's {amp}"
    );
    let back = (phi[phi.len() - 1] - phi[0]).abs();
    assert!(
        back < 0.01 * amp,
        "after five periods ths.phi is back within {back}"
    );
}

/// The amplitude law at a Hopf point: for Stuart–Landau with a = −4 the critical pair has
/// Re λ = μ, so dRe λ/dμ = 1, the Hopf point is μ = 0 and the cycle's amplitude is
/// √(μ/|a|) = 0.5·√μ on x; the command reports these from μ = 0.01 alone.
#[test]
fn issue20_cli_hopf_amplitude_law() {
    let run = crate::common::binary::kirchhoff(&[
        "orbit",
        SL,
        "--from-hopf",
        "--param",
        "mu",
        "--set",
        "mu=0.01",
        "--set",
        "a=-4",
        "--json",
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    let law = &v["hopf"]["amplitude_law"];
    assert!(
        (law["dre_dparam"].as_f64().unwrap() - 1.0).abs() < 1e-6,
        "{law}"
    );
    assert!(law["hopf_value"].as_f64().unwrap().abs() < 1e-9, "{law}");
    let slope = law["slopes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["state"] == "osc.x")
        .unwrap()["slope"]
        .as_f64()
        .unwrap();
    assert!((slope - 0.5).abs() < 1e-6, "{slope}");
    assert_eq!(v["hopf"]["kind"], "supercritical");
    // and the orbit found has that amplitude, 0.05, to the normal form's O(μ) accuracy
    let amp = v["variables"][0]["amplitude"].as_f64().unwrap();
    assert!((amp - 0.05).abs() < 1e-3 * 0.05, "{amp}");
}
