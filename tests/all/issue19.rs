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
