//! Issue 19: one time-weighted statistics implementation
//! (`kirchhoff_sim::stats::window_stats`) behind `kirchhoff metrics` and the
//! model tests' `common::brake::window_stats`, checked on a deliberately
//! uneven grid where a row average is wrong.

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::Path;

use crate::common;

/// x = 1 + sin(2πt) on 0–1 s: rows every 1 ms, plus 600 rows crowded into the
/// crest (0.2–0.3 s) and pairs of equal-time rows (an event's left and right
/// limit, here equal values) at 0.25 s, as events crowd into one phase of a cycle.
fn crest_crowded_sine() -> (Vec<f64>, Vec<f64>) {
    let mut t: Vec<f64> = (0..=1000).map(|k| k as f64 * 1e-3).collect();
    t.extend((0..600).map(|k| 0.2 + 0.1 * (k as f64 + 0.5) / 600.0));
    t.extend([0.2505, 0.2505]);
    t.sort_by(f64::total_cmp);
    let x = t.iter().map(|&t| 1.0 + (2.0 * PI * t).sin()).collect();
    (t, x)
}

#[test]
fn issue19_metrics_and_the_tests_weight_an_uneven_grid_by_time() {
    let (t, x) = crest_crowded_sine();
    // the mean of 1 + sin over a whole period is 1, the std 1/√2, the p2p 2
    let rows = x.iter().sum::<f64>() / x.len() as f64;
    assert!(
        rows > 1.25,
        "the grid is uneven enough that a row average is wrong by > 25 %: {rows}"
    );
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("issue19");
    std::fs::create_dir_all(&dir).expect("scratch folder");
    let csv = dir.join("crest_crowded.csv");
    let mut text = String::from("time,x\n");
    for (tk, xk) in t.iter().zip(&x) {
        writeln!(text, "{tk:e},{xk:e}").unwrap();
    }
    std::fs::write(&csv, text).expect("CSV written");
    let run =
        common::binary::kirchhoff(&["metrics", csv.to_str().unwrap(), "--var", "x", "--json"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).expect("JSON");
    let cli = |k: &str| v["metrics"]["x"][k].as_f64().expect("a number");
    let r = kirchhoff::sim::SimResult {
        time: t.clone(),
        ..Default::default()
    };
    let tests = common::brake::window_stats(&r, &x, 0.0, 1.0);
    // trapezoid error on 1 ms steps: h²/12·|x''| ≈ 3e-6
    for (what, got, want) in [
        ("mean", cli("mean"), 1.0),
        ("std", cli("std"), 0.5f64.sqrt()),
        ("rms", cli("rms"), 1.5f64.sqrt()),
        ("p2p", cli("p2p"), 2.0),
    ] {
        assert!(
            (got - want).abs() < 1e-4,
            "`kirchhoff metrics` {what} of 1 + sin(2πt) over a period is {want}: {got}"
        );
    }
    assert!(
        (tests.mean - cli("mean")).abs() < 1e-12 && (tests.std - cli("std")).abs() < 1e-12,
        "the tests' statistics are `kirchhoff metrics`': mean {} vs {}, std {} vs {}",
        tests.mean,
        cli("mean"),
        tests.std,
        cli("std")
    );
}

// ------------------------------------------------ liette2009 over a whole stop

const LIETTE: &str = "models/brakes/liette_caliper.json";
const COULOMB_PINS: &str = "models/brakes/liette_coulomb_pins.json";
/// 25 rev/s to rest takes 7.3 s at the base's 36 kg·m² and 793 N·m.
const STOP: f64 = 7.6;

/// (rotation frequency [Hz], BTV = p2p of the brake torque [N·m]) per disc revolution
/// after the pressure ramp (t ≥ 0.3 s), over the whole stop: the bracket's reaction
/// is the brake torque of both pads.
fn btv_per_revolution(model: &str, overrides: &[(&str, f64)]) -> Vec<(f64, f64)> {
    let (m, dae) = common::brake::load_with(model, overrides);
    let r = common::brake::simulate_to(model, &m, &dae, STOP, &["rotor.phi", "bracket.flange.tau"]);
    let (phi, tau) = (
        r.column("rotor.phi").unwrap(),
        r.column("bracket.flange.tau").unwrap(),
    );
    kirchhoff::sim::per_revolution(&r.time, phi, tau, 0.3, STOP)
        .expect("revolutions")
        .iter()
        .map(|rev| (rev.freq_hz, rev.stats.p2p))
        .collect()
}

/// The BTV of the revolution whose frequency is nearest `f`.
fn btv_at(revs: &[(f64, f64)], f: f64) -> f64 {
    revs.iter()
        .min_by(|a, b| (a.0 - f).abs().total_cmp(&(b.0 - f).abs()))
        .expect("revolutions")
        .1
}

/// The revolution of largest BTV, as (frequency, BTV).
fn btv_peak(revs: &[(f64, f64)]) -> (f64, f64) {
    revs.iter()
        .copied()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .expect("revolutions")
}

/// The oscillatory modes (Hz) of `model` below 40 Hz at time `t` of its stop.
fn oscillatory_modes(model: &str, t: f64) -> Vec<f64> {
    common::brake::modes_at(model, &[], t, 0.5..40.0)
        .into_iter()
        .filter(|m| !m.2)
        .map(|m| m.0)
        .collect()
}

#[test]
fn issue19_over_a_whole_stop_the_btv_peaks_where_the_disc_order_meets_the_coupled_mode_not_at_4_hz()
{
    let revs = btv_per_revolution(LIETTE, &[]);
    let mode2 = oscillatory_modes(LIETTE, 0.4);
    assert_eq!(
        mode2.len(),
        1,
        "one oscillatory mode below 40 Hz: {mode2:?}"
    );
    let (f_peak, peak) = btv_peak(&revs);
    println!(
        "base stop: {} revolutions, BTV peak {peak:.1} N·m at {f_peak:.2} Hz (mode 2 {:.2} Hz); BTV at 20/16/12/8/4 Hz: {:.0}/{:.0}/{:.0}/{:.0}/{:.0} N·m",
        revs.len(),
        mode2[0],
        btv_at(&revs, 20.0),
        btv_at(&revs, 16.0),
        btv_at(&revs, 12.0),
        btv_at(&revs, 8.0),
        btv_at(&revs, 4.0)
    );
    // DTV excites the first disc order: the response is resonant where it meets mode 2
    assert!(
        (f_peak - mode2[0]).abs() < 1.5,
        "the BTV per revolution peaks at the coupled mode {:.2} Hz: {f_peak:.2} Hz",
        mode2[0]
    );
    // the 1st 'mode' is a real pole (caliper creep on the viscous pins): no peak at 4 Hz,
    // the BTV only falls as the disc slows below 10 Hz
    let slow: Vec<&(f64, f64)> = revs.iter().filter(|r| r.0 < 10.0).collect();
    assert!(
        slow.windows(2).all(|w| w[1].1 <= w[0].1 * 1.01),
        "below 10 Hz the BTV falls with the disc speed, no resonance near 4 Hz: {slow:?}"
    );
}

#[test]
fn issue19_coulomb_guide_pins_give_no_oscillatory_4_hz_mode() {
    // sliding pins (t = 3 s, the caliper slips on them every cycle): a constant friction
    // force has no stiffness and no damping in the linearisation, the caliper rides on
    // the pads, and the coupled mode drops to the sliding-caliper value; no mode near 4 Hz
    let sliding = oscillatory_modes(COULOMB_PINS, 3.0);
    let all = common::brake::modes_at(COULOMB_PINS, &[], 3.0, 0.5..40.0);
    assert!(
        all.iter().all(|m| !(2.0..8.0).contains(&m.0)),
        "no mode between 2 and 8 Hz with Coulomb pins: {all:?}"
    );
    assert_eq!(
        sliding.len(),
        1,
        "one oscillatory mode below 40 Hz: {all:?}"
    );
    let revs = btv_per_revolution(COULOMB_PINS, &[]);
    let (f_peak, peak) = btv_peak(&revs);
    println!(
        "Coulomb pins: mode {:.2} Hz at 3 s, BTV peak {peak:.1} N·m at {f_peak:.2} Hz; BTV at 6/5/4/3 Hz: {:.0}/{:.0}/{:.0}/{:.0} N·m",
        sliding[0],
        btv_at(&revs, 6.0),
        btv_at(&revs, 5.0),
        btv_at(&revs, 4.0),
        btv_at(&revs, 3.0)
    );
    assert!(
        (f_peak - sliding[0]).abs() < 1.5,
        "the BTV peaks at the sliding-caliper coupled mode {:.2} Hz: {f_peak:.2} Hz",
        sliding[0]
    );
    let near_4: f64 = revs
        .iter()
        .filter(|r| (3.0..5.0).contains(&r.0))
        .map(|r| r.1)
        .fold(0.0, f64::max);
    assert!(
        near_4 < 0.2 * peak && near_4 < btv_at(&revs, 6.0),
        "no BTV peak near 4 Hz: {near_4:.1} N·m at 3–5 Hz, {:.1} at 6 Hz, peak {peak:.1}",
        btv_at(&revs, 6.0)
    );
}

#[test]
fn issue19_run_out_and_accumulator_findings_hold_only_near_the_resonance() {
    let base = btv_per_revolution(LIETTE, &[]);
    let runout = btv_per_revolution(LIETTE, &[("phase_in", 0.0)]);
    let acc = btv_per_revolution("models/brakes/liette_accumulator_025L.json", &[]);
    let ratio = |a: &[(f64, f64)], f: f64| btv_at(a, f) / btv_at(&base, f);
    println!(
        "run-out/DTV at 24/22/20/16/12 Hz: {:.2}/{:.2}/{:.2}/{:.2}/{:.2}; 0.25 L accumulator/base: {:.2}/{:.2}/{:.2}/{:.2}/{:.2}",
        ratio(&runout, 24.0),
        ratio(&runout, 22.0),
        ratio(&runout, 20.0),
        ratio(&runout, 16.0),
        ratio(&runout, 12.0),
        ratio(&acc, 24.0),
        ratio(&acc, 22.0),
        ratio(&acc, 20.0),
        ratio(&acc, 16.0),
        ratio(&acc, 12.0)
    );
    // thesis: run-out gives ~60 % of DTV's BTV; here only at the resonance, where the
    // antiphase (DTV) excitation drives the chamber pressure hardest
    assert!(
        (0.4..0.8).contains(&ratio(&runout, 24.0)) && ratio(&runout, 16.0) > 1.0,
        "run-out/DTV below 1 at 24 Hz, above 1 at 16 Hz"
    );
    // thesis: the accumulator halves the BTV; here near the coupled mode, not away from it
    assert!(
        ratio(&acc, 23.0) < 0.45 && ratio(&acc, 16.0) > 0.8,
        "the accumulator removes the resonance (< 45 % left at 23 Hz) but hardly the quasi-static BTV (> 80 % left at 16 Hz)"
    );
}

#[test]
fn issue19_metrics_per_revolution_tracks_the_order_of_a_decelerating_disc() {
    // φ = 2π(10 t − 2.5 t²): 10 rev/s to rest at 2 s, 10 turns; x = 2·sin(2φ) has p2p 4;
    // the data end at 1.99 s, inside the 10th turn
    let t: Vec<f64> = (0..=19_900).map(|k| k as f64 * 1e-4).collect();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("issue19");
    std::fs::create_dir_all(&dir).expect("scratch folder");
    let csv = dir.join("stop.csv");
    let mut text = String::from("time,phi,x\n");
    for &tk in &t {
        let phi = 2.0 * PI * (10.0 * tk - 2.5 * tk * tk);
        writeln!(text, "{tk:e},{phi:e},{:e}", 2.0 * (2.0 * phi).sin()).unwrap();
    }
    std::fs::write(&csv, text).expect("CSV written");
    let png = dir.join("stop.png");
    let run = common::binary::kirchhoff(&[
        "metrics",
        csv.to_str().unwrap(),
        "--var",
        "x",
        "--per-revolution",
        "phi",
        "--json",
        "--plot",
        png.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(png.exists(), "the plot is written");
    let v: serde_json::Value = serde_json::from_str(&run.stdout).expect("JSON");
    let revs = v["revolutions"].as_array().expect("revolutions");
    assert_eq!(revs.len(), 9, "9 whole revolutions before 1.99 s");
    for (k, r) in revs.iter().enumerate() {
        // revolution k spans 10 t − 2.5 t² = k … k+1
        let t_of = |n: f64| (10.0 - (100.0 - 10.0 * n).sqrt()) / 5.0;
        let f = 1.0 / (t_of(k as f64 + 1.0) - t_of(k as f64));
        let got = r["freq"].as_f64().unwrap();
        assert!(
            (got / f - 1.0).abs() < 1e-6,
            "revolution {k}: {got} Hz, exact {f} Hz"
        );
        let p2p = r["metrics"]["x"]["p2p"].as_f64().unwrap();
        assert!(
            (p2p - 4.0).abs() < 0.01,
            "2nd-order signal of amplitude 2 in revolution {k}: p2p {p2p}"
        );
    }
    // half a turn in the window: refused, naming the flag
    let run = common::binary::kirchhoff(&[
        "metrics",
        csv.to_str().unwrap(),
        "--var",
        "x",
        "--per-revolution",
        "phi",
        "--window",
        "0:0.05",
    ]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert!(
        run.stderr.contains("--per-revolution") && run.stderr.contains("less than one revolution"),
        "{}",
        run.stderr
    );
}
