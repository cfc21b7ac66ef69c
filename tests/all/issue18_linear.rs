//! Issue 18, item 16: linear analysis at real operating points (`--at-time`
//! for `linearize` and `freqresp`), `modes --oscillatory`, and `stable` judged
//! with a round-off tolerance relative to the spectrum.

use crate::common;

use std::f64::consts::PI;

use common::binary::{kirchhoff, Run};

fn json(run: &Run, what: &str) -> serde_json::Value {
    assert_eq!(run.code, 0, "{what}: exit {}: {}", run.code, run.stderr);
    serde_json::from_str(&run.stdout).unwrap_or_else(|e| panic!("{what}: {e}: {}", run.stdout))
}

/// models/examples/mass_spring.json: m = 1 kg, k = 10 kN/m, released from
/// x₀ = 5 mm: x(t) = x₀·cos(ω₀t), ω₀ = 100 rad/s. Half a period in, the mass
/// is at −x₀ and at rest.
const MODEL: &str = "models/examples/mass_spring.json";
const HALF_PERIOD: f64 = PI / 100.0;
const X0: f64 = 0.005;

/// `linearize --at-time T/2` linearises at the transient's state there: the
/// operating point is the analytic x = −x₀, v = 0, and the state matrix of
/// the linear oscillator is [[0, 1], [−k/m, 0]] whatever the state.
#[test]
fn issue18_16_linearize_at_a_time_of_the_transient() {
    let t = format!("{HALF_PERIOD}");
    let v = json(
        &kirchhoff(&["linearize", MODEL, "--at-time", &t]),
        "linearize --at-time",
    );
    let op = &v["operating_point"];
    assert_eq!(op["kind"], "time");
    assert!((op["time"].as_f64().unwrap() - HALF_PERIOD).abs() < 1e-12);
    let x = op["values"]["mass.x"].as_f64().unwrap();
    let vel = op["values"]["mass.v"].as_f64().unwrap();
    assert!(
        (x + X0).abs() < 1e-6 * X0 && vel.abs() < 1e-5,
        "half a period in: x = {x} (expected {}), v = {vel} (expected 0)",
        -X0
    );
    let states: Vec<&str> = v["state_space"]["states"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    let (ix, iv) = (
        states.iter().position(|s| *s == "mass.x").unwrap(),
        states.iter().position(|s| *s == "mass.v").unwrap(),
    );
    let a = &v["state_space"]["A"];
    let at = |i: usize, j: usize| a[i][j].as_f64().unwrap();
    assert!(
        (at(ix, iv) - 1.0).abs() < 1e-12
            && (at(iv, ix) + 1e4).abs() < 1e-6
            && at(iv, iv).abs() < 1e-9,
        "A = {a}"
    );
    // --at-time and --from-time are two different operating points
    let both = kirchhoff(&["linearize", MODEL, "--at-time", &t, "--from-time", &t]);
    assert_eq!(both.code, 1, "{}", both.stderr);
    assert!(both.stderr.contains("--from-time"), "{}", both.stderr);
}

/// The response of x to the stiffness k depends on where the mass is:
/// ∂ẍ/∂k = −x/m, so at the equilibrium (x = 0) it is zero, and at the
/// transient's state half a period in (x = −x₀) it is
/// |x/δk| = (x₀/m)/(ω₀² − ω²) — 5.0198e-7 m per N/m at 1 Hz.
#[test]
fn issue18_16_freqresp_at_a_time_of_the_transient() {
    let t = format!("{HALF_PERIOD}");
    let run = kirchhoff(&[
        "freqresp",
        MODEL,
        "--input",
        "k",
        "--output",
        "mass.x",
        "--freq",
        "1:2:2",
        "--at-time",
        &t,
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let rows: Vec<Vec<f64>> = run
        .stdout
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 2, "{}", run.stdout);
    for r in &rows {
        let w = 2.0 * PI * r[0];
        let exact = X0 / (1e4 - w * w);
        assert!(
            (r[1] - exact).abs() < 1e-4 * exact,
            "|H({} Hz)| = {}, expected {exact}",
            r[0],
            r[1]
        );
    }
    let at_eq = kirchhoff(&[
        "freqresp", MODEL, "--input", "k", "--output", "mass.x", "--freq", "1:2:2",
    ]);
    assert_eq!(at_eq.code, 0, "{}", at_eq.stderr);
    for l in at_eq.stdout.lines().skip(1) {
        let mag: f64 = l.split(',').nth(1).unwrap().parse().unwrap();
        assert!(
            mag < 1e-12,
            "at the equilibrium x = 0, so k does not move it: {l}"
        );
    }
}

/// models/brakes/liette_caliper.json 0.3 s into its transient: the disc's
/// angle has no restoring force, so one eigenvalue is 0; it is computed as
/// 8.8e-10 s⁻¹ next to a 6.9e5 s⁻¹ chamber mode, round-off of the spectrum,
/// and is stable. A real growth rate of the same rotor (0.45 s⁻¹, the
/// friction law's falling branch) is far above round-off and stays unstable.
/// `--oscillatory` lists exactly the complex pairs.
#[test]
fn issue18_16_stable_uses_a_round_off_tolerance_of_the_spectrum() {
    let model = "models/brakes/liette_caliper.json";
    let all = json(
        &kirchhoff(&["modes", model, "--at-time", "0.3", "--json"]),
        "modes --at-time 0.3",
    );
    let modes = all["modes"].as_array().unwrap();
    let mut zero = 0;
    for m in modes {
        let re = m["re"].as_f64().unwrap();
        let stable = m["stable"].as_bool().unwrap();
        // below 1e-6 s⁻¹ (a time constant of 12 days) is no dynamics of a brake
        if re.abs() < 1e-6 {
            zero += 1;
            assert!(stable, "an eigenvalue at round-off size is stable: {m}");
        } else if re > 1e-3 {
            assert!(!stable, "a growth rate of {re} s⁻¹ is unstable: {m}");
        }
    }
    assert!(
        zero >= 1,
        "the disc's free angle gives an eigenvalue 0: {all}"
    );
    let osc = json(
        &kirchhoff(&[
            "modes",
            model,
            "--at-time",
            "0.3",
            "--json",
            "--oscillatory",
        ]),
        "modes --oscillatory",
    );
    let listed: Vec<u64> = osc["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["index"].as_u64().unwrap())
        .collect();
    let complex: Vec<u64> = modes
        .iter()
        .filter(|m| m["im"].as_f64().unwrap() != 0.0)
        .map(|m| m["index"].as_u64().unwrap())
        .collect();
    assert!(
        !complex.is_empty() && listed == complex,
        "{listed:?} vs {complex:?}"
    );
}
