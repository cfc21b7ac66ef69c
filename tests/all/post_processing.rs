//! `kirchhoff spectrum` and `kirchhoff metrics` (crates/cli/src/post.rs) on
//! synthetic results written here — sines of known amplitude and frequency on
//! non-uniform time grids, two tones, a chirp, an exponentially growing sine —
//! checked against their analytic answers; one end-to-end run on
//! models/examples/mass_spring.json; and the error cases (exit status and
//! message, docs/spec/cli.md "Exit status").

use crate::common;

use common::binary::{expect_status, kirchhoff, Run};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// Run and require success.
fn ok(args: &[&str]) -> Run {
    let r = kirchhoff(args);
    assert_eq!(
        r.code, 0,
        "kirchhoff {args:?} failed (exit {}):\n{}",
        r.code, r.stderr
    );
    r
}

/// A fresh scratch folder per test.
fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("post_processing")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("cannot create the scratch folder");
    d
}

fn s(p: &Path) -> &str {
    p.to_str().expect("non-UTF-8 scratch path")
}

/// A simulate-style CSV: `time,<name>,…` in `{:e}`.
fn write_csv(path: &Path, time: &[f64], cols: &[(&str, Vec<f64>)]) {
    let mut t = String::from("time");
    for (n, _) in cols {
        t.push(',');
        t.push_str(n);
    }
    t.push('\n');
    for (k, tk) in time.iter().enumerate() {
        t.push_str(&format!("{tk:e}"));
        for (_, c) in cols {
            t.push_str(&format!(",{:e}", c[k]));
        }
        t.push('\n');
    }
    std::fs::write(path, t).expect("cannot write the CSV");
}

/// Read a CSV written by the command: header and columns; no NaN or inf anywhere.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).expect("the command wrote no CSV");
    let lower = text.to_ascii_lowercase();
    assert!(
        !lower.contains("nan") && !lower.contains("inf"),
        "{}: the output must never hold NaN or inf",
        path.display()
    );
    let csv = common::Csv::parse(&text)
        .unwrap_or_else(|e| panic!("{}: not a CSV of numbers: {e}", path.display()));
    (csv.names, csv.columns)
}

/// A non-uniform grid on [0, t_end]: spacing h with a deterministic ±30 % jitter.
fn jittered_grid(t_end: f64, h: f64) -> Vec<f64> {
    let n = (t_end / h).round() as usize;
    let mut t: Vec<f64> = (0..=n)
        .map(|k| {
            let jitter = if k == 0 || k == n {
                0.0
            } else {
                0.3 * (1.7 * k as f64).sin()
            };
            (k as f64 + jitter) * h
        })
        .collect();
    t[n] = t_end;
    t
}

/// (freq, amp, phase) of the largest bin above 0 Hz of a spectrum CSV column pair.
fn peak(cols: &[Vec<f64>], amp_col: usize) -> (usize, f64, f64) {
    let (m, a) = cols[amp_col]
        .iter()
        .enumerate()
        .skip(1)
        .max_by(|a, b| a.1.total_cmp(b.1))
        .expect("an empty spectrum");
    (m, cols[0][m], *a)
}

#[test]
fn fft_of_a_sine_on_a_non_uniform_grid_shows_its_amplitude_and_phase() {
    let d = scratch("fft_sine");
    let (a, f, c) = (2.5, 40.0, 0.7);
    let t = jittered_grid(1.2, 5e-4);
    let x: Vec<f64> = t.iter().map(|t| a * (2.0 * PI * f * t).sin() + c).collect();
    let csv = d.join("sine.csv");
    write_csv(&csv, &t, &[("x", x)]);
    // 1000 samples at 1 ms over [0, 0.999]: N dt = 1 s, so 40 Hz falls on bin 40
    for taper in ["hann", "none"] {
        let out = d.join(format!("fft_{taper}.csv"));
        let r = ok(&[
            "spectrum",
            s(&csv),
            "--var",
            "x",
            "--window",
            "0:0.999",
            "--resample",
            "1 ms",
            "--taper",
            taper,
            "--out",
            s(&out),
        ]);
        assert!(
            r.stderr.contains("1000 samples") && r.stderr.contains("dt = 1e-3"),
            "the resampling must be stated on stderr: {}",
            r.stderr
        );
        let (head, cols) = read_csv(&out);
        assert_eq!(head, ["freq_hz", "x_amp", "x_phase_deg"], "the CSV header");
        let (m, fp, ap) = peak(&cols, 1);
        assert_eq!(m, 40, "{taper}: 40 Hz over 1 s is bin 40");
        assert!((fp - f).abs() < 1e-9, "{taper}: bin 40 is 40 Hz, got {fp}");
        // linear interpolation from h = 0.5 ms attenuates by at most (ωh)²/8 ≈ 0.2 %
        assert!(
            (ap - a).abs() < 0.01 * a,
            "{taper}: coherent-gain-corrected amplitude {ap} should be A = {a} within 1 %"
        );
        // A sin(ωt) = A cos(ωt − 90°), phase referred to the window's first sample (t = 0)
        let ph = cols[2][m];
        assert!(
            (ph + 90.0).abs() < 1.0,
            "{taper}: phase of a sine at t = 0 is −90°, got {ph}"
        );
        // the mean c shows at 0 Hz (no factor two there)
        assert!(
            (cols[1][0] - c).abs() < 0.01 * c,
            "{taper}: 0 Hz bin {} should be the mean {c}",
            cols[1][0]
        );
    }
}

#[test]
fn fft_separates_two_tones_with_their_amplitudes() {
    let d = scratch("fft_two_tones");
    let t = jittered_grid(2.0, 2.5e-4);
    let x: Vec<f64> = t
        .iter()
        .map(|t| 1.0 * (2.0 * PI * 50.0 * t).cos() + 0.3 * (2.0 * PI * 120.0 * t).sin())
        .collect();
    let y: Vec<f64> = t
        .iter()
        .map(|t| 0.2 * (2.0 * PI * 75.0 * t).cos())
        .collect();
    let csv = d.join("tones.csv");
    write_csv(&csv, &t, &[("x", x), ("y", y)]);
    let out = d.join("fft.csv");
    let plot = d.join("fft.png");
    ok(&[
        "spectrum",
        s(&csv),
        "--var",
        "x",
        "--var",
        "y",
        "--window",
        "0:1.9995",
        "--resample",
        "0.5 ms",
        "--out",
        s(&out),
        "--plot",
        s(&plot),
    ]);
    let (head, cols) = read_csv(&out);
    assert_eq!(
        head,
        ["freq_hz", "x_amp", "x_phase_deg", "y_amp", "y_phase_deg"],
        "one amplitude and phase pair per --var"
    );
    // N dt = 2 s: bins every 0.5 Hz, so 50, 75 and 120 Hz are on bins
    let at = |f: f64| cols[0].iter().position(|&v| (v - f).abs() < 1e-9).unwrap();
    let (i50, i120, i75) = (at(50.0), at(120.0), at(75.0));
    assert!(
        (cols[1][i50] - 1.0).abs() < 0.01,
        "50 Hz tone of amplitude 1: {}",
        cols[1][i50]
    );
    assert!(
        (cols[1][i120] - 0.3).abs() < 0.003,
        "120 Hz tone of amplitude 0.3: {}",
        cols[1][i120]
    );
    assert!(
        (cols[3][i75] - 0.2).abs() < 0.002,
        "y: 75 Hz tone of amplitude 0.2: {}",
        cols[3][i75]
    );
    // Hann leakage falls off fast: 5 Hz (10 bins) away from a tone it is far below it
    let between = at(85.0);
    assert!(
        cols[1][between] < 1e-3,
        "no tone at 85 Hz, got {}",
        cols[1][between]
    );
    let png = std::fs::read(&plot).expect("no plot written");
    assert_eq!(&png[1..4], b"PNG", "--plot .png writes a PNG file");
}

/// A linear chirp f(t) = f0 + r t sampled on a jittered grid.
fn chirp(d: &Path, a: f64, f0: f64, r: f64, t_end: f64) -> PathBuf {
    let t = jittered_grid(t_end, 2.5e-4);
    let x: Vec<f64> = t
        .iter()
        .map(|t| a * (2.0 * PI * (f0 * t + 0.5 * r * t * t)).sin())
        .collect();
    let csv = d.join("chirp.csv");
    write_csv(&csv, &t, &[("x", x)]);
    csv
}

/// Per time, the frequency of the largest amplitude in a `time,freq_hz,amp` CSV.
fn ridge(cols: &[Vec<f64>]) -> Vec<(f64, f64, f64)> {
    let mut out: Vec<(f64, f64, f64)> = Vec::new();
    for ((&t, &f), &a) in cols[0].iter().zip(&cols[1]).zip(&cols[2]) {
        match out.last_mut() {
            Some(last) if last.0 == t => {
                if a > last.2 {
                    *last = (t, f, a);
                }
            }
            _ => out.push((t, f, a)),
        }
    }
    out
}

#[test]
fn stft_ridge_follows_a_chirp() {
    let d = scratch("stft_chirp");
    let (a, f0, r) = (1.5, 20.0, 60.0);
    let csv = chirp(&d, a, f0, r, 2.0);
    let out = d.join("stft.csv");
    let plot = d.join("stft.svg");
    ok(&[
        "spectrum",
        s(&csv),
        "--var",
        "x",
        "--method",
        "stft",
        "--resample",
        "0.5 ms",
        "--segment",
        "0.1",
        "--overlap",
        "0.75",
        "--max-freq",
        "300",
        "--out",
        s(&out),
        "--plot",
        s(&plot),
    ]);
    let (head, cols) = read_csv(&out);
    assert_eq!(head, ["time", "freq_hz", "amp"], "the STFT CSV header");
    let rows = ridge(&cols);
    assert!(
        rows.len() > 50,
        "0.1 s segments every 25 ms over 2 s: {} segments",
        rows.len()
    );
    for (t, f, amp) in &rows {
        let expect = f0 + r * t;
        // bin spacing 10 Hz; the chirp moves 6 Hz within one segment
        assert!(
            (f - expect).abs() <= 10.0,
            "STFT ridge at t = {t}: {f} Hz, the chirp is at {expect} Hz"
        );
        // off-bin Hann scalloping is at most 1.42 dB (−15 %)
        assert!(
            *amp > 0.8 * a && *amp < 1.05 * a,
            "STFT ridge amplitude at t = {t}: {amp}, chirp amplitude {a}"
        );
    }
    let svg = std::fs::read_to_string(&plot).expect("no spectrogram written");
    assert!(svg.contains("<svg"), "--plot .svg writes an SVG file");
}

#[test]
fn cwt_ridge_follows_a_chirp_with_its_amplitude() {
    let d = scratch("cwt_chirp");
    let (a, f0, r) = (0.8, 20.0, 60.0);
    let csv = chirp(&d, a, f0, r, 2.0);
    let out = d.join("cwt.csv");
    let plot = d.join("cwt.png");
    ok(&[
        "spectrum",
        s(&csv),
        "--var",
        "x",
        "--method",
        "cwt",
        "--resample",
        "0.5 ms",
        "--freq",
        "10:200:120",
        "--out",
        s(&out),
        "--plot",
        s(&plot),
    ]);
    let (head, cols) = read_csv(&out);
    assert_eq!(head, ["time", "freq_hz", "amp"], "the CWT CSV header");
    let ratio = (200.0f64 / 10.0).powf(1.0 / 119.0);
    let mut checked = 0;
    for (t, f, amp) in ridge(&cols) {
        // away from the edges (the wavelet at 20 Hz lasts ~0.07 s)
        if !(0.3..=1.7).contains(&t) {
            continue;
        }
        let expect = f0 + r * t;
        assert!(
            (f / expect).ln().abs() <= ratio.ln(),
            "CWT ridge at t = {t}: {f} Hz, the chirp is at {expect} Hz (grid ratio {ratio})"
        );
        // between log-spaced frequencies the Morlet gain drops by at most e^{-(ω0 ln ρ / 2)²/2}
        assert!(
            (amp - a).abs() < 0.02 * a,
            "CWT modulus on the ridge at t = {t}: {amp}, the chirp's amplitude is {a}"
        );
        checked += 1;
    }
    assert!(checked > 2000, "ridge points checked: {checked}");
    let png = std::fs::read(&plot).expect("no scalogram written");
    assert_eq!(&png[1..4], b"PNG", "--plot .png writes a PNG scalogram");
}

#[test]
fn cwt_of_a_sine_has_modulus_a_at_its_frequency_for_several_wavenumbers() {
    let d = scratch("cwt_sine");
    let (a, f) = (1.7, 25.0);
    let t = jittered_grid(2.0, 2e-4);
    let x: Vec<f64> = t
        .iter()
        .map(|t| a * (2.0 * PI * f * t).cos() + 3.0)
        .collect();
    let csv = d.join("sine.csv");
    write_csv(&csv, &t, &[("x", x)]);
    for w0 in ["6", "12"] {
        let out = d.join(format!("cwt_{w0}.csv"));
        ok(&[
            "spectrum",
            s(&csv),
            "--var",
            "x",
            "--method",
            "cwt",
            "--resample",
            "0.4 ms",
            "--wavenumber",
            w0,
            "--freq",
            "20:30:11",
            "--freq-scale",
            "linear",
            "--out",
            s(&out),
        ]);
        let (_, cols) = read_csv(&out);
        let mut checked = 0;
        for (t, fr, amp) in ridge(&cols) {
            if !(0.5..=1.5).contains(&t) {
                continue;
            }
            assert!(
                (fr - f).abs() < 1e-9,
                "ω0 = {w0}: ridge at {fr} Hz, the sine is at {f} Hz"
            );
            assert!(
                (amp - a).abs() < 0.01 * a,
                "ω0 = {w0}: modulus {amp} at t = {t} should be the amplitude {a} (the offset 3 does not show)"
            );
            checked += 1;
        }
        assert!(checked > 1000, "ω0 = {w0}: points checked {checked}");
    }
}

#[test]
fn cwt_modulus_of_a_growing_sine_grows_at_its_exponent() {
    let d = scratch("cwt_growth");
    let (sigma, f) = (3.0, 30.0);
    let t = jittered_grid(2.0, 2.5e-4);
    let x: Vec<f64> = t
        .iter()
        .map(|t| 1e-3 * (sigma * t).exp() * (2.0 * PI * f * t).sin())
        .collect();
    let csv = d.join("growth.csv");
    write_csv(&csv, &t, &[("x", x)]);
    let out = d.join("cwt.csv");
    ok(&[
        "spectrum",
        s(&csv),
        "--var",
        "x",
        "--method",
        "cwt",
        "--resample",
        "0.5 ms",
        "--freq",
        "29:31:3",
        "--freq-scale",
        "linear",
        "--out",
        s(&out),
    ]);
    let (_, cols) = read_csv(&out);
    // |W(30 Hz, t)| ∝ e^{σt} exactly for a Gaussian-windowed wavelet: fit ln|W| over the middle
    let pts: Vec<(f64, f64)> = (0..cols[0].len())
        .filter(|&k| (cols[1][k] - f).abs() < 1e-9 && (0.4..=1.6).contains(&cols[0][k]))
        .map(|k| (cols[0][k], cols[2][k].ln()))
        .collect();
    let n = pts.len() as f64;
    let (mt, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let slope = pts.iter().map(|p| (p.0 - mt) * (p.1 - my)).sum::<f64>()
        / pts.iter().map(|p| (p.0 - mt).powi(2)).sum::<f64>();
    assert!(
        (slope - sigma).abs() < 0.01 * sigma,
        "growth rate of the CWT modulus {slope} /s, the signal grows at σ = {sigma} /s"
    );
}

/// Parse `metrics --json`.
fn metrics_json(args: &[&str]) -> serde_json::Value {
    let r = ok(args);
    serde_json::from_str(&r.stdout).expect("metrics --json prints one JSON object")
}

#[test]
fn metrics_match_closed_forms_over_whole_periods() {
    let d = scratch("metrics_sine");
    let (a, c, f) = (2.0, 0.5, 5.0);
    let t = jittered_grid(1.3, 1e-3);
    let x: Vec<f64> = t.iter().map(|t| a * (2.0 * PI * f * t).sin() + c).collect();
    let csv = d.join("sine.csv");
    write_csv(&csv, &t, &[("x", x.clone())]);
    // window ends between samples; 0.1 to 1.1 s is five whole periods
    let v = metrics_json(&[
        "metrics",
        s(&csv),
        "--var",
        "x",
        "--window",
        "0.1:1.1",
        "--json",
    ]);
    assert_eq!(
        v["window"],
        serde_json::json!([0.1, 1.1]),
        "the window echoed"
    );
    let m = &v["metrics"]["x"];
    let get = |k: &str| m[k].as_f64().unwrap_or_else(|| panic!("no {k} in {m}"));
    // trapezoid error over h = 1 ms at 5 Hz: (ωh)²/12 ≈ 1e-4 relative
    let tol = 1e-3;
    assert!(
        (get("mean") - c).abs() < tol * a,
        "mean of A sin + c over periods is c: {}",
        get("mean")
    );
    let rms = (c * c + a * a / 2.0).sqrt();
    assert!(
        (get("rms") - rms).abs() < tol * rms,
        "RMS is √(c²+A²/2) = {rms}: {}",
        get("rms")
    );
    let std = a / 2f64.sqrt();
    assert!(
        (get("std") - std).abs() < tol * std,
        "std is A/√2 = {std}: {}",
        get("std")
    );
    // extremes of samples 1.3 ms apart at most: 1 − cos(ω h/2) < 1e-3
    assert!(
        (get("max") - (c + a)).abs() < tol * a,
        "max is c + A: {}",
        get("max")
    );
    assert!(
        (get("min") - (c - a)).abs() < tol * a,
        "min is c − A: {}",
        get("min")
    );
    assert!(
        (get("p2p") - 2.0 * a).abs() < 2.0 * tol * a,
        "p2p is 2A: {}",
        get("p2p")
    );
    // the JSON form of the same result gives the same numbers
    let json = d.join("sine.json");
    let doc = serde_json::json!({"time": t, "vars": {"x": x}, "units": {"x": "m"}});
    std::fs::write(&json, doc.to_string()).unwrap();
    let vj = metrics_json(&[
        "metrics",
        s(&json),
        "--var",
        "x",
        "--window",
        "0.1:1.1",
        "--json",
    ]);
    let mj = vj["metrics"]["x"]["rms"].as_f64().unwrap();
    assert!(
        (mj - get("rms")).abs() < 1e-12 * rms,
        "CSV and JSON results agree: {mj}"
    );
    // the table form names every metric
    let table = ok(&["metrics", s(&csv), "--var", "x"]).stdout;
    for k in ["mean", "min", "max", "p2p", "rms", "std", "time-weighted"] {
        assert!(table.contains(k), "the table shows {k}:\n{table}");
    }
}

#[test]
fn metrics_are_time_weighted_not_sample_averages() {
    let d = scratch("metrics_weighted");
    // 1001 samples of 0 on [0, 0.5], then 10 samples of 1 on (0.5, 1]
    let mut t: Vec<f64> = (0..=1000).map(|k| k as f64 * 5e-4).collect();
    let mut x = vec![0.0; t.len()];
    for k in 1..=10 {
        t.push(0.5 + 0.05 * k as f64);
        x.push(1.0);
    }
    let csv = d.join("step.csv");
    write_csv(&csv, &t, &[("x", x)]);
    let v = metrics_json(&["metrics", s(&csv), "--var", "x", "--json"]);
    // ∫ = ramp 0.5→0.55 (area 0.025) + 0.45; a sample average would give 10/1011
    let mean = v["metrics"]["x"]["mean"].as_f64().unwrap();
    assert!(
        (mean - 0.475).abs() < 1e-12,
        "time-weighted mean is 0.475, got {mean}"
    );
    let rms = v["metrics"]["x"]["rms"].as_f64().unwrap();
    // trapezoid on x²: same samples (0 or 1), so the same integral
    assert!(
        (rms - 0.475f64.sqrt()).abs() < 1e-12,
        "rms is √0.475, got {rms}"
    );
}

#[test]
fn spectrum_finds_the_natural_frequency_of_mass_spring() {
    let d = scratch("mass_spring");
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/examples/mass_spring.json");
    let text = std::fs::read_to_string(&model).unwrap();
    let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    let q = |name: &str| {
        let s = doc["parameters"][name].as_str().expect("a quantity string");
        kirchhoff::netlist::parse_quantity(s).expect("a quantity").0
    };
    let (k, m) = (q("k"), q("m"));
    let fn_hz = (k / m).sqrt() / (2.0 * PI);
    let csv = d.join("ms.csv");
    ok(&["simulate", s(&model), "--t-end", "2", "--out", s(&csv)]);
    let out = d.join("fft.csv");
    let r = ok(&["spectrum", s(&csv), "--var", "mass.x", "--out", s(&out)]);
    let (_, cols) = read_csv(&out);
    let (_, fp, _) = peak(&cols, 1);
    let df = cols[0][1] - cols[0][0];
    assert!(
        (fp - fn_hz).abs() <= df,
        "FFT peak {fp} Hz should be √(k/m)/2π = {fn_hz} Hz within the resolution {df} Hz"
    );
    assert!(
        r.stderr.contains("largest peak"),
        "the peak is reported: {}",
        r.stderr
    );
}

fn fails(args: &[&str], code: i32, fragments: &[&str]) {
    let r = expect_status(args, code, fragments);
    assert!(
        r.stdout.is_empty(),
        "nothing on stdout on error: {}",
        r.stdout
    );
}

#[test]
fn errors_name_the_file_the_flag_and_what_was_expected() {
    let d = scratch("errors");
    let t = jittered_grid(1.0, 1e-3);
    let x: Vec<f64> = t.iter().map(|t| (2.0 * PI * 10.0 * t).sin()).collect();
    let csv = d.join("r.csv");
    write_csv(&csv, &t, &[("mass.x", x.clone()), ("mass.v", x)]);
    let c = s(&csv);
    // unknown column: the file and the available ones
    fails(
        &["metrics", c, "--var", "mass.y"],
        1,
        &["r.csv", "mass.y", "mass.x, mass.v"],
    );
    fails(
        &["spectrum", c, "--var", "nope"],
        1,
        &["r.csv", "nope", "mass.x"],
    );
    // window outside the data
    fails(
        &["metrics", c, "--var", "mass.x", "--window", "0.5:3"],
        1,
        &["--window", "outside the data"],
    );
    fails(
        &["spectrum", c, "--var", "mass.x", "--window", "0.6:0.2"],
        1,
        &["--window", "START < END"],
    );
    // too few samples
    let tiny = d.join("tiny.csv");
    write_csv(&tiny, &[0.0, 0.1, 0.2], &[("x", vec![0.0, 1.0, 0.0])]);
    fails(
        &["spectrum", s(&tiny), "--var", "x"],
        1,
        &["3 samples", "at least 8"],
    );
    // bad flags: usage errors exit 2, bad values exit 1, each named
    fails(
        &["spectrum", c, "--var", "mass.x", "--method", "wavelet"],
        2,
        &["--method"],
    );
    fails(
        &["spectrum", c, "--var", "mass.x", "--segment", "0.1"],
        2,
        &["--segment", "fft"],
    );
    fails(
        &[
            "spectrum", c, "--var", "mass.x", "--method", "cwt", "--taper", "hann",
        ],
        2,
        &["--taper", "cwt"],
    );
    fails(
        &[
            "spectrum",
            c,
            "--var",
            "mass.x",
            "--method",
            "stft",
            "--overlap",
            "1.5",
        ],
        1,
        &["--overlap"],
    );
    fails(
        &[
            "spectrum", c, "--var", "mass.x", "--method", "cwt", "--freq", "10:900:5",
        ],
        1,
        &["--freq", "Nyquist"],
    );
    fails(
        &[
            "spectrum", c, "--var", "mass.x", "--method", "cwt", "--freq", "10:5",
        ],
        1,
        &["--freq", "START:STOP:COUNT"],
    );
    fails(
        &[
            "spectrum",
            c,
            "--var",
            "mass.x",
            "--method",
            "cwt",
            "--wavenumber",
            "1",
        ],
        1,
        &["--wavenumber"],
    );
    fails(
        &["spectrum", c, "--var", "mass.x", "--resample", "-1"],
        1,
        &["--resample"],
    );
    fails(
        &[
            "spectrum", c, "--var", "mass.x", "--method", "stft", "--var", "mass.v",
        ],
        1,
        &["--var", "one variable"],
    );
    fails(
        &[
            "spectrum",
            c,
            "--var",
            "mass.x",
            "--out",
            s(&d.join("x.txt")),
        ],
        1,
        &["--out", ".csv"],
    );
    fails(
        &["spectrum", c, "--var", "mass.x", "--out", c],
        1,
        &["--out", "overwrite"],
    );
    fails(&["metrics", c], 2, &["--var"]);
    // malformed results: the location
    let bad = d.join("bad.csv");
    std::fs::write(&bad, "time,x\n0,1\n0.1,abc\n").unwrap();
    fails(
        &["metrics", s(&bad), "--var", "x"],
        1,
        &["bad.csv", "line 3", "abc"],
    );
    let nan = d.join("nan.csv");
    std::fs::write(&nan, "time,x\n0,1\n0.1,NaN\n0.2,1\n").unwrap();
    fails(
        &["metrics", s(&nan), "--var", "x"],
        1,
        &["nan.csv", "line 3", "finite"],
    );
    let back = d.join("back.csv");
    std::fs::write(&back, "time,x\n0,1\n0.2,1\n0.1,1\n").unwrap();
    fails(
        &["metrics", s(&back), "--var", "x"],
        1,
        &["back.csv", "time decreases"],
    );
    let json = d.join("bad.json");
    std::fs::write(&json, r#"{"time": [0, 1], "vars": {"x": [0, null]}}"#).unwrap();
    fails(
        &["metrics", s(&json), "--var", "x"],
        1,
        &["bad.json", "vars.x[1]"],
    );
    fails(
        &["metrics", s(&d.join("missing.csv")), "--var", "x"],
        1,
        &["missing.csv"],
    );
}
