//! Ctrl-C on a long sweep (issue 7): `kirchhoff sweep` stops dispatching
//! points, writes the finished points (every mode row of each, never half a
//! point) as a well-formed CSV, says on standard error how many of how many
//! points were done and exits 130 (128 + SIGINT).
//!
//! The model is the two-degree-of-freedom Hoffmann friction oscillator
//! (models/friction/hoffmann_2dof.json): two modes per point, and at mu = 0
//! their frequencies follow from the 2 × 2 stiffness matrix by hand.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const MODEL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/models/friction/hoffmann_2dof.json"
);

fn spawn(dir: &Path, args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_kirchhoff"))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cannot run the kirchhoff binary")
}

struct Interrupted {
    code: Option<i32>,
    stdout: String,
    stderr: String,
    /// From SIGINT to exit.
    after_signal: Duration,
}

/// Let the sweep run for `run_for`, send SIGINT, collect what it prints.
fn interrupt(dir: &Path, args: &[&str], run_for: Duration) -> Interrupted {
    let child = spawn(dir, args);
    std::thread::sleep(run_for);
    let pid = child.id().to_string();
    let sent = Instant::now();
    let kill = Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .expect("cannot run kill");
    assert!(kill.success(), "kill -INT {pid} failed");
    let out = child.wait_with_output().expect("waiting for kirchhoff");
    Interrupted {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        after_signal: sent.elapsed(),
    }
}

fn scratch(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kirchhoff-interrupt-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `done` and `total` from "interrupted: DONE of TOTAL sweep points done".
fn counts(stderr: &str) -> (usize, usize) {
    let i = stderr
        .find("interrupted: ")
        .unwrap_or_else(|| panic!("no interruption report on stderr:\n{stderr}"))
        + "interrupted: ".len();
    let words: Vec<&str> = stderr[i..].split_whitespace().take(5).collect();
    assert!(
        words.len() == 5 && words[1] == "of" && words[3..] == ["sweep", "points"],
        "the report reads `DONE of TOTAL sweep points`: {stderr}"
    );
    let n = |w: &str| {
        w.parse::<usize>()
            .unwrap_or_else(|_| panic!("`{w}` is not a count in: {stderr}"))
    };
    (n(words[0]), n(words[2]))
}

/// Parse a sweep CSV with `n_params` leading parameter columns. Every row
/// must have all its fields; returns (params, mode, freq_hz, stable) rows.
fn rows(csv: &str, header: &str, n_params: usize) -> Vec<(Vec<f64>, usize, f64, bool)> {
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some(header), "the CSV starts with its header");
    let width = header.split(',').count();
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), width, "a complete row has {width} fields: `{l}`");
            let num = |s: &str| {
                let v: f64 = s
                    .parse()
                    .unwrap_or_else(|_| panic!("`{s}` is not a number in `{l}`"));
                assert!(v.is_finite(), "no non-finite value in `{l}`");
                v
            };
            for s in &f[n_params + 2..width - 1] {
                num(s);
            }
            let stable = match f[width - 1] {
                "true" => true,
                "false" => false,
                s => panic!("`{s}` is not a stability flag in `{l}`"),
            };
            let mode = f[n_params]
                .parse()
                .unwrap_or_else(|_| panic!("mode index in `{l}`"));
            (
                f[..n_params].iter().map(|s| num(s)).collect(),
                mode,
                num(f[n_params + 1]),
                stable,
            )
        })
        .collect()
}

/// Group rows by parameter point (rows of one point are consecutive) and
/// check each point is complete: modes 1 and 2, in order.
fn points(rows: &[(Vec<f64>, usize, f64, bool)]) -> Vec<Vec<f64>> {
    assert_eq!(
        rows.len() % 2,
        0,
        "two mode rows per point, never half a point"
    );
    rows.chunks(2)
        .map(|pair| {
            assert_eq!(pair[0].0, pair[1].0, "a point's rows share its parameters");
            assert_eq!(
                (pair[0].1, pair[1].1),
                (1, 2),
                "each point lists modes 1 and 2"
            );
            pair[0].0.clone()
        })
        .collect()
}

/// Undamped natural frequencies at mu = 0 from the stiffness matrix
/// K = [[k11, k12], [k12, k22 + k3]] of the model (m = 1 kg):
/// λ = (K11 + K22)/2 ± √(((K11 − K22)/2)² + k12²), f = √λ / 2π.
fn frequencies_at_mu_0() -> (f64, f64) {
    let (k11, k22, k12): (f64, f64, f64) = (18e3, 10e3 + 10e3, -3e3);
    let mean = 0.5 * (k11 + k22);
    let r = (0.25 * (k11 - k22) * (k11 - k22) + k12 * k12).sqrt();
    let f = |l: f64| l.sqrt() / (2.0 * std::f64::consts::PI);
    (f(mean - r), f(mean + r))
}

#[test]
fn ctrl_c_on_a_line_sweep_writes_the_finished_points_and_exits_130() {
    let dir = scratch("line");
    let out = dir.join("partial.csv");
    let total = 400_000;
    let range = format!("mu=0:1:{total}");
    let run = interrupt(
        &dir,
        &[
            "sweep",
            MODEL,
            "--param",
            &range,
            "--out",
            out.to_str().unwrap(),
        ],
        Duration::from_millis(1500),
    );
    assert_eq!(
        run.code,
        Some(130),
        "exit status 130 after SIGINT:\n{}",
        run.stderr
    );
    assert!(
        run.after_signal < Duration::from_secs(20),
        "the sweep stops soon after SIGINT, not after all {total} points ({:?})",
        run.after_signal
    );
    let (done, of) = counts(&run.stderr);
    assert_eq!(of, total, "the report names the planned number of points");
    assert!(
        done > 0 && done < total,
        "some but not all points were done: {done}"
    );
    assert!(
        run.stderr.contains(out.to_str().unwrap()),
        "the report names the file written: {}",
        run.stderr
    );
    assert!(
        run.stdout.is_empty(),
        "with --out nothing goes to standard output"
    );
    let csv = std::fs::read_to_string(&out).expect("the finished points are written to --out");
    let r = rows(&csv, "mu,mode,freq_hz,damping_ratio,re,im,stable", 1);
    let pts = points(&r);
    assert_eq!(
        pts.len(),
        done,
        "the CSV holds exactly the points reported done"
    );
    // the finished points are the first `done` of the grid, in order
    for (i, p) in pts.iter().enumerate() {
        let expect = i as f64 / (total - 1) as f64;
        assert!(
            (p[0] - expect).abs() <= 1e-12,
            "point {i} is mu = {expect}, found {}",
            p[0]
        );
    }
    // and they are real results: at mu = 0 the frequencies of the stiffness matrix
    let (f1, f2) = frequencies_at_mu_0();
    assert!(
        (r[0].2 - f1).abs() < 1e-6 * f1 && (r[1].2 - f2).abs() < 1e-6 * f2,
        "mu = 0: modes at {f1} and {f2} Hz (hand eigenvalues), found {} and {}",
        r[0].2,
        r[1].2
    );
    assert!(r[0].3 && r[1].3, "without friction both modes are stable");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ctrl_c_on_a_grid_sweep_prints_the_finished_points_and_exits_130() {
    let dir = scratch("grid");
    let n = 600;
    let (a, b) = (format!("mu=0:1:{n}"), format!("c=0:1:{n}"));
    let run = interrupt(
        &dir,
        &["sweep", MODEL, "--param", &a, "--param", &b],
        Duration::from_millis(1500),
    );
    assert_eq!(
        run.code,
        Some(130),
        "exit status 130 after SIGINT:\n{}",
        run.stderr
    );
    let (done, of) = counts(&run.stderr);
    assert_eq!(of, n * n, "the report names the planned number of points");
    assert!(
        done > 0 && done < n * n,
        "some but not all points were done: {done}"
    );
    let r = rows(
        &run.stdout,
        "mu,c,mode,freq_hz,damping_ratio,re,im,stable",
        2,
    );
    let pts = points(&r);
    assert_eq!(
        pts.len(),
        done,
        "standard output holds exactly the points reported done"
    );
    let grid = |x: f64| (x * (n - 1) as f64).round() as usize;
    let mut seen = std::collections::HashSet::new();
    for p in &pts {
        assert!(
            p.iter().all(|&x| (0.0..=1.0).contains(&x)),
            "grid values lie in the ranges: {p:?}"
        );
        assert!(
            seen.insert((grid(p[0]), grid(p[1]))),
            "no point is written twice: {p:?}"
        );
    }
    assert!(
        files_in(&dir).is_empty(),
        "without --out no file is written in the working folder"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn files_in(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}
