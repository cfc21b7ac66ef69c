//! Physics guards and failure paths of the real `kirchhoff` binary (issue 7):
//!
//! - (a) a model built to blow up exits 3 with the time reached, the step size
//!   and the states named as the user wrote them;
//! - (b) NaN or Inf never reaches an output (no file, nothing on standard output);
//! - (c) `equilibrium` that cannot converge exits 3 listing the worst equations;
//! - (d) two runs of one model write byte-identical CSV;
//! - (e) a conservative mechanical chain conserves energy to solver tolerance;
//! - (f) the CLI refuses to overwrite its input and writes only where asked.
//!
//! Models: tests/fixtures/catalogue/{blow_up,nan_output,no_equilibrium,robust_chain}.json.

use crate::common;

use common::binary::{kirchhoff, kirchhoff_in};
use std::path::{Path, PathBuf};

fn model(name: &str) -> String {
    format!(
        "{}/tests/fixtures/catalogue/{name}",
        env!("CARGO_MANIFEST_DIR")
    )
}

/// A fresh, empty folder for one test.
fn scratch(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "kirchhoff-robustness-{}-{test}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// The number after `key` in `text` (`t = 0.00068...`).
fn number_after(text: &str, key: &str) -> f64 {
    let i = text
        .find(key)
        .unwrap_or_else(|| panic!("no `{key}` in:\n{text}"))
        + key.len();
    let s: String = text[i..]
        .chars()
        .take_while(|c| c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '-' | '+'))
        .collect();
    s.parse()
        .unwrap_or_else(|_| panic!("`{key}` is not followed by a number in:\n{text}"))
}

/// A CSV with a header row, as columns.
fn columns(csv: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let csv = common::Csv::parse(csv).unwrap_or_else(|e| panic!("not a CSV of numbers: {e}"));
    (csv.names, csv.columns)
}

fn no_non_finite(text: &str, what: &str) {
    for bad in ["NaN", "nan", "inf"] {
        assert!(
            !text.contains(bad),
            "{what} contains `{bad}`:\n{}",
            &text[..text.len().min(2000)]
        );
    }
}

// ------------------------------------------------------- (a) numerical failure

/// A mass on a spring of −10¹² N/m grows like e^(10⁶ t) and overflows at
/// t ≈ 0.69 ms: ESDIRK34 (and the other methods) stop with "step size is too
/// small", exit 3, the time reached, the step size and the states by name.
#[test]
fn a_state_that_blows_up_exits_3_with_the_time_and_the_states() {
    for solver in ["esdirk34", "trbdf2", "bdf"] {
        let run = kirchhoff(&["simulate", &model("blow_up.json"), "--solver", solver]);
        assert_eq!(
            run.code, 3,
            "{solver}: exit status {}\n{}",
            run.code, run.stderr
        );
        let e = &run.stderr;
        assert!(
            e.starts_with("error: numerical failure: integration step failed at t = "),
            "{solver}: {e}"
        );
        let t = number_after(e, "failed at t = ");
        assert!(
            t > 5e-4 && t < 1e-3,
            "{solver}: time reached {t}, expected about 0.69 ms (t_end 1 s): {e}"
        );
        let h = number_after(e, "(h = ");
        assert!(h > 0.0 && h < 1e-9, "{solver}: last step size {h}: {e}");
        assert!(e.contains("fastest-changing states: "), "{solver}: {e}");
        // named as the user wrote them, with their (huge but finite) values
        assert!(
            e.contains("mass.x = ") && e.contains("mass.v = "),
            "{solver}: {e}"
        );
        assert!(number_after(e, "mass.x = ").abs() > 1e100, "{solver}: {e}");
        // the rows before the failure are printed (issue 18.14), none after it
        let (_, cols) = columns(&run.stdout);
        assert!(
            cols[0].iter().all(|&row_t| row_t <= t),
            "{solver}: {:?}",
            cols[0]
        );
        assert!(e.contains("(a partial result)"), "{solver}: {e}");
    }
}

// ------------------------------------------------------- (b) no NaN in outputs

/// Issue 18.14: a failed run keeps what it computed. The rows up to the failure go to
/// `--out` like a complete result, marked partial (a `partial` object in JSON, a
/// `result.csv.partial` note beside a CSV, so the CSV itself stays readable by any tool), and
/// standard error says so; the exit status stays 3. A later complete run removes the note.
#[test]
fn issue18_14_a_failed_run_keeps_its_rows_marked_partial() {
    let dir = scratch("failed_run_keeps_rows");
    for name in ["blow_up.json", "nan_output.json"] {
        for ext in ["csv", "json"] {
            let out = dir.join(format!("result.{ext}"));
            let note = dir.join(format!("result.{ext}.partial"));
            let run = kirchhoff(&["simulate", &model(name), "--out", out.to_str().unwrap()]);
            assert_eq!(run.code, 3, "{name} --out .{ext}: {}", run.stderr);
            assert!(
                run.stderr.contains("partial result"),
                "{name}: {}",
                run.stderr
            );
            let text = std::fs::read_to_string(&out).expect("the partial result was written");
            if ext == "csv" {
                no_non_finite(&text, name);
                let note = std::fs::read_to_string(&note).expect("a CSV gets its partial note");
                assert!(note.contains("the run stopped at t ="), "{note}");
                let (_, cols) = columns(&text);
                assert!(
                    !cols[0].is_empty(),
                    "{name}: rows before the failure are kept"
                );
            } else {
                assert!(!note.exists(), "JSON carries the mark itself");
                let v: serde_json::Value = serde_json::from_str(&text).unwrap();
                let t = v["partial"]["t_reached"]
                    .as_f64()
                    .expect("partial.t_reached");
                assert!(t > 0.0 && t < 1.0, "{name}: t_reached {t}");
            }
        }
    }
    // the rows before the NaN are the analytic sqrt(0.005 − t), the last one at 5 ms
    let out = dir.join("result.csv");
    let run = kirchhoff(&[
        "simulate",
        &model("nan_output.json"),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 3);
    let (h, cols) = columns(&std::fs::read_to_string(&out).unwrap());
    let probe = h.iter().position(|n| n == "probe.y").unwrap();
    let last = *cols[0].last().unwrap();
    assert!((last - 0.005).abs() < 1e-12, "last row at 5 ms, got {last}");
    for (t, y) in cols[0].iter().zip(&cols[probe]) {
        assert!((y - (0.005 - t).sqrt()).abs() < 1e-12, "t = {t}: {y}");
    }
    // a complete run over the same file takes the note away
    let run = kirchhoff(&[
        "simulate",
        &model("nan_output.json"),
        "--t-end",
        "0.004",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(
        !dir.join("result.csv.partial").exists(),
        "the stale note was removed"
    );
    let left: Vec<String> = files_in(&dir)
        .into_iter()
        .filter(|f| f.contains(".tmp"))
        .collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
}

/// `probe.y = sqrt(0.005 − t)` becomes NaN after 5 ms while the states stay
/// finite: the run stops at the first output row with NaN, names it, and
/// prints the finite rows before it (issue 18.14), none with NaN.
#[test]
fn an_output_that_becomes_nan_stops_the_run_and_reaches_no_output() {
    let run = kirchhoff(&["simulate", &model("nan_output.json")]);
    assert_eq!(run.code, 3, "{}", run.stderr);
    assert!(
        run.stderr.contains("numerical failure at t = 0.006"),
        "{}",
        run.stderr
    );
    assert!(
        run.stderr.contains("`probe.y` became NaN"),
        "{}",
        run.stderr
    );
    let (_, cols) = columns(&run.stdout);
    assert_eq!(cols[0].len(), 6, "rows at 0..=5 ms:\n{}", run.stdout);
    no_non_finite(&run.stdout, "standard output");
}

/// Until it becomes NaN the same output is finite: a run that stops at 5 ms
/// succeeds and its CSV holds no NaN or Inf.
#[test]
fn the_same_model_before_the_nan_writes_finite_values() {
    let run = kirchhoff(&["simulate", &model("nan_output.json"), "--t-end", "0.005"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    no_non_finite(&run.stdout, "the CSV");
    let (h, cols) = columns(&run.stdout);
    assert_eq!(h, ["time", "mass.x", "probe.y"]);
    assert!(cols.iter().flatten().all(|x| x.is_finite()));
}

// ------------------------------------------------------- (c) no equilibrium

/// A constant force on a free mass has no static equilibrium: `equilibrium`
/// exits 3 and lists the worst residual equations (der(mass.v) first).
#[test]
fn equilibrium_that_cannot_converge_exits_3_with_the_worst_equations() {
    for json in [false, true] {
        let mut args = vec![
            "equilibrium",
            "tests/fixtures/catalogue/no_equilibrium.json",
        ];
        if json {
            args.push("--json");
        }
        let run = kirchhoff(&args);
        assert_eq!(run.code, 3, "{args:?}: {}", run.stderr);
        let e = &run.stderr;
        assert!(e.contains("no static equilibrium found"), "{e}");
        assert!(e.contains("Newton iterations"), "{e}");
        let worst = &e[e
            .find("worst equations: ")
            .unwrap_or_else(|| panic!("no worst equations: {e}"))..];
        assert!(
            worst.starts_with("worst equations: der(mass.v) (1.000e0)"),
            "{e}"
        );
        no_non_finite(&run.stdout, "standard output");
    }
}

// ------------------------------------------------------- (d) determinism

/// Two runs of one model write byte-identical CSV files and standard output;
/// the JSON results differ only in `stats.wall_time_s`.
#[test]
fn two_runs_write_byte_identical_results() {
    let dir = scratch("two_runs_identical");
    for ext in ["csv", "json"] {
        let mut bytes = Vec::new();
        for i in 0..2 {
            let out = dir.join(format!("run{i}.{ext}"));
            let run = kirchhoff(&[
                "simulate",
                &model("robust_chain.json"),
                "--out",
                out.to_str().unwrap(),
            ]);
            assert_eq!(run.code, 0, "{}", run.stderr);
            bytes.push(std::fs::read(&out).unwrap());
        }
        assert!(bytes[0].len() > 1000, "{ext}: suspiciously small result");
        if ext == "csv" {
            assert!(bytes[0] == bytes[1], "two runs wrote different CSV files");
        } else {
            // the JSON carries `stats.wall_time_s` (cli.md): equal once that is removed
            let strip = |b: &[u8]| {
                let mut v: serde_json::Value = serde_json::from_slice(b).unwrap();
                v["stats"]
                    .as_object_mut()
                    .expect("no stats")
                    .remove("wall_time_s");
                v
            };
            assert_eq!(
                strip(&bytes[0]),
                strip(&bytes[1]),
                "two runs wrote different JSON results"
            );
        }
    }
    let a = kirchhoff(&["simulate", &model("robust_chain.json"), "--solver", "bdf"]);
    let b = kirchhoff(&["simulate", &model("robust_chain.json"), "--solver", "bdf"]);
    assert_eq!(a.code, 0, "{}", a.stderr);
    assert!(a.stdout == b.stdout, "two bdf runs printed different CSV");
}

// ------------------------------------------------------- (e) energy

/// Total energy Σ m v²/2 + Σ k s_rel²/2 of robust_chain.json over the CSV,
/// relative to its initial value: the largest deviation.
fn energy_drift(extra: &[&str]) -> f64 {
    let mut args = vec!["simulate".to_string(), model("robust_chain.json")];
    args.extend(extra.iter().map(|s| s.to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let run = kirchhoff(&args);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let (h, cols) = columns(&run.stdout);
    let col = |n: &str| {
        &cols[h
            .iter()
            .position(|x| x == n)
            .unwrap_or_else(|| panic!("no column {n}: {h:?}"))]
    };
    let masses = [("m1.v", 1.0), ("m2.v", 2.0), ("m3.v", 0.5)];
    let springs = [("k1.s_rel", 1e4), ("k2.s_rel", 5e3), ("k3.s_rel", 2e4)];
    let n = cols[0].len();
    assert_eq!(n, 2001, "2 s at 1 ms");
    let energy: Vec<f64> = (0..n)
        .map(|i| {
            masses
                .iter()
                .map(|(v, m)| 0.5 * m * col(v)[i].powi(2))
                .sum::<f64>()
                + springs
                    .iter()
                    .map(|(s, k)| 0.5 * k * col(s)[i].powi(2))
                    .sum::<f64>()
        })
        .collect();
    // initial state: v = (0.1, 0, −0.2) m/s, s_rel = (1, −3, 5) mm
    let e0 = 0.5 * 0.01 + 0.5 * 0.5 * 0.04 + 0.5 * (1e4 * 1e-6 + 5e3 * 9e-6 + 2e4 * 25e-6);
    assert!(
        (energy[0] - e0).abs() < 1e-12,
        "initial energy {} (expected {e0})",
        energy[0]
    );
    energy
        .iter()
        .map(|e| (e - e0).abs() / e0)
        .fold(0.0, f64::max)
}

/// Three masses and three springs, no damping, 64 periods of the fastest mode:
/// the energy stays within the accumulated tolerance (steps × rtol) and the
/// drift shrinks as the tolerance is tightened. (ESDIRK34 and BDF are
/// dissipative: the energy only decreases, by 1.6e-4 at rtol 1e-8 with ESDIRK34.)
#[test]
fn a_conservative_chain_conserves_energy_to_solver_tolerance() {
    let loose = energy_drift(&[]); // the model's rtol 1e-8, atol 1e-10
    let tight = energy_drift(&["--rtol", "1e-10", "--atol", "1e-12"]);
    assert!(loose < 1e-3, "energy drift {loose:e} at rtol 1e-8");
    assert!(tight < 2e-5, "energy drift {tight:e} at rtol 1e-10");
    assert!(
        tight < loose / 10.0,
        "the drift does not shrink with the tolerance: {loose:e} -> {tight:e}"
    );
    for solver in ["trbdf2", "bdf"] {
        let d = energy_drift(&["--solver", solver]);
        assert!(d < 1e-3, "{solver}: energy drift {d:e} at rtol 1e-8");
    }
}

// ------------------------------------------------------- (f) where it writes

/// `simulate M.json --out M.json` exits 1, names --out and leaves the model
/// untouched, however the path is spelled.
#[test]
fn simulate_refuses_to_overwrite_its_input() {
    let dir = scratch("refuses_to_overwrite");
    let m = dir.join("M.json");
    std::fs::copy(model("ok.json"), &m).unwrap();
    let before = std::fs::read(&m).unwrap();
    for out in ["M.json", "./M.json", m.to_str().unwrap()] {
        let run = kirchhoff_in(&dir, &["simulate", "M.json", "--out", out]);
        assert_eq!(run.code, 1, "--out {out}: {}", run.stderr);
        assert!(
            run.stderr.contains("--out")
                && run.stderr.contains("refusing to overwrite the model file"),
            "{}",
            run.stderr
        );
        assert!(run.stdout.is_empty(), "{}", run.stdout);
        assert_eq!(
            std::fs::read(&m).unwrap(),
            before,
            "--out {out} changed the model"
        );
    }
    // a symbolic link to the model is the model
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(&m, dir.join("L.json")).unwrap();
        let run = kirchhoff_in(&dir, &["simulate", "M.json", "--out", "L.json"]);
        assert_eq!(
            run.code, 1,
            "--out L.json (a link to M.json): {}",
            run.stderr
        );
        assert_eq!(
            std::fs::read(&m).unwrap(),
            before,
            "--out through a symbolic link changed the model"
        );
    }
    assert_eq!(
        files_in(&dir).len(),
        if cfg!(unix) { 2 } else { 1 },
        "{:?}",
        files_in(&dir)
    );
}

/// Without --out, `simulate` writes its CSV on standard output and creates no
/// file; with --out, exactly that file.
#[test]
fn simulate_writes_only_where_asked() {
    let dir = scratch("writes_only_where_asked");
    std::fs::copy(model("ok.json"), dir.join("M.json")).unwrap();
    let run = kirchhoff_in(&dir, &["simulate", "M.json"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(
        run.stdout.starts_with("time,"),
        "no CSV on standard output: {}",
        run.stdout
    );
    assert_eq!(
        run.stdout.lines().count(),
        12,
        "0..10 ms at 1 ms and the header"
    );
    assert_eq!(
        files_in(&dir),
        ["M.json"],
        "simulate without --out wrote a file"
    );

    let run = kirchhoff_in(&dir, &["simulate", "M.json", "--out", "r.csv"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(
        run.stdout.is_empty(),
        "simulate --out also printed: {}",
        run.stdout
    );
    assert_eq!(files_in(&dir), ["M.json", "r.csv"]);

    // the analyses without --out print and write nothing either
    for args in [
        vec!["check", "M.json"],
        vec!["equilibrium", "M.json"],
        vec!["modes", "M.json"],
        vec!["linearize", "M.json"],
        vec!["sweep", "M.json", "--param", "k_nom=1e3:2e3:2"],
        vec![
            "freqresp", "M.json", "--input", "k_nom", "--output", "mass.x", "--freq", "1:10:3",
        ],
    ] {
        let run = kirchhoff_in(&dir, &args);
        assert_eq!(run.code, 0, "{args:?}: {}", run.stderr);
        assert_eq!(files_in(&dir), ["M.json", "r.csv"], "{args:?} wrote a file");
    }
}

// ------------------------------------- bugs these checks found, since fixed

/// `linearize M.json --out M.json` and `freqresp ... --out M.json` replace the
/// model with their results (exit 0); only `simulate` checks.
#[test]
fn bug_linearize_and_freqresp_overwrite_their_input() {
    let dir = scratch("bug_overwrite");
    let m = dir.join("M.json");
    for args in [
        vec!["linearize", "M.json", "--out", "M.json"],
        vec![
            "freqresp", "M.json", "--input", "k_nom", "--output", "mass.x", "--freq", "1:10:3",
            "--out", "M.json",
        ],
    ] {
        std::fs::copy(model("ok.json"), &m).unwrap();
        let before = std::fs::read(&m).unwrap();
        let run = kirchhoff_in(&dir, &args);
        assert_eq!(
            std::fs::read(&m).unwrap(),
            before,
            "{args:?} overwrote the model (exit {})",
            run.code
        );
        assert_eq!(run.code, 1, "{args:?}");
    }
}

/// A hard link to the model passes the check (it compares paths, not files).
#[cfg(unix)]
#[test]
fn bug_simulate_overwrites_its_input_through_a_hard_link() {
    let dir = scratch("bug_hard_link");
    let m = dir.join("M.json");
    std::fs::copy(model("ok.json"), &m).unwrap();
    std::fs::hard_link(&m, dir.join("H.json")).unwrap();
    let before = std::fs::read(&m).unwrap();
    let run = kirchhoff_in(&dir, &["simulate", "M.json", "--out", "H.json"]);
    assert_eq!(
        std::fs::read(&m).unwrap(),
        before,
        "overwrote the model (exit {})",
        run.code
    );
}

/// `equilibrium --json` and `modes --json` print nothing on standard output on
/// failure, although crates/cli/src/lib.rs says they print their own failure
/// objects (e.g. `{"converged": false, ...}`).
#[test]
fn bug_equilibrium_json_prints_a_failure_object() {
    let run = kirchhoff(&[
        "equilibrium",
        "tests/fixtures/catalogue/no_equilibrium.json",
        "--json",
    ]);
    assert_eq!(run.code, 3);
    let v: serde_json::Value =
        serde_json::from_str(run.stdout.trim()).expect("no JSON on standard output");
    assert_eq!(v["converged"], false, "{v}");
}

// ------------------------------------------------------- (g) failure paths built to fail
//
// Models: tests/fixtures/failures/{initial_newton,chattering}.json.

fn failure_model(name: &str) -> String {
    format!(
        "{}/tests/fixtures/failures/{name}",
        env!("CARGO_MANIFEST_DIR")
    )
}

/// The algebraic loop y = y² + c has no real root for c = 1: |y − y² − 1| =
/// (y − ½)² + ¾ ≥ ¾ for every real y. Consistent initialisation fails at
/// t = 0, exit 3, with the residual (never below ¾) and the loop's equation
/// named as the user wrote it; no output file is written.
#[test]
fn consistent_initialisation_that_cannot_converge_exits_3_with_the_time_and_the_equation() {
    let dir = scratch("initial_newton");
    let out = dir.join("out.csv");
    let run = kirchhoff(&[
        "simulate",
        &failure_model("initial_newton.json"),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 3, "a numerical failure exits 3: {}", run.stderr);
    let e = &run.stderr;
    assert!(
        e.contains("consistent initialisation at t = "),
        "the message says which stage failed: {e}"
    );
    assert_eq!(
        number_after(e, "at t = "),
        0.0,
        "it fails at the start time: {e}"
    );
    let residual = number_after(e, "scaled residual ");
    assert!(
        residual >= 0.75 * (1.0 - 1e-12),
        "no real y makes |y - y^2 - 1| smaller than 3/4: {residual}"
    );
    assert!(
        e.contains("largest residuals: square.y = "),
        "the loop's equation is named by its variable as the user wrote it: {e}"
    );
    assert!(files_in(&dir).is_empty(), "a failed run writes no file");
    no_non_finite(&run.stdout, "standard output");
}

/// Control: the same loop with c = −1 (y = y² − 1) has the real roots
/// (1 ± √5)/2, and initialisation finds one of them.
#[test]
fn the_same_loop_with_a_real_root_initialises_to_it() {
    let run = kirchhoff(&[
        "simulate",
        &failure_model("initial_newton.json"),
        "--set",
        "c=-1",
        "--t-end",
        "0.01",
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let (header, cols) = columns(&run.stdout);
    let j = header
        .iter()
        .position(|h| h == "loop.y")
        .expect("loop.y column");
    let roots = [(1.0 - 5f64.sqrt()) / 2.0, (1.0 + 5f64.sqrt()) / 2.0];
    for y in &cols[j] {
        assert!(
            roots.iter().any(|r| (y - r).abs() < 1e-8),
            "loop.y = {y} is a root of y^2 - y - 1 = 0 ({roots:?})"
        );
    }
}

/// A massless flange on a damper (d = 100 N·s/m) pushed by F = −10 N into a
/// contact whose force jumps to K0 = 20 N when touched (x < gap = 1 mm): at
/// x = gap both sides push back onto the surface, a sliding mode. The honest
/// outcomes are exit 3 with "chattering" and the time, or a result in which
/// the contact is on whenever the flange is inside it (force −20 N there).
///
/// Regression test for issue 7: the restart masking of a root that
/// "bounces" (crates/solve/src/driver.rs) hid the flange's return into the
/// contact, which then stayed off while the flange drifted to x = −8 mm with
/// zero contact force — exit 0 with a wrong result. A switch of the
/// continuous equations that turns straight back is now a sliding mode.
#[test]
fn a_sliding_mode_chatters_or_keeps_the_contact_consistent() {
    let run = kirchhoff(&["simulate", &failure_model("chattering.json")]);
    if run.code == 3 {
        assert!(run.stderr.contains("chattering at t = "), "{}", run.stderr);
        assert!(
            run.stderr.contains("sliding mode") && run.stderr.contains("contact.gap"),
            "the message names the switch (the contact's gap relation) and the cause: {}",
            run.stderr
        );
        let t = number_after(&run.stderr, "chattering at t = ");
        assert!(
            (t - 0.01).abs() < 1e-6,
            "the flange reaches the contact at t = gap·d/(K0 + F) = 10 ms: {t}"
        );
        return;
    }
    assert_eq!(run.code, 0, "{}", run.stderr);
    let (header, cols) = columns(&run.stdout);
    let col = |n: &str| &cols[header.iter().position(|h| h == n).expect(n)];
    for (x, f) in col("damper.b.x").iter().zip(col("contact.f")) {
        if *x < 1e-3 * (1.0 - 1e-6) {
            assert!(
                (f + 20.0).abs() < 1e-9,
                "inside the contact (x = {x} < 1 mm) its force is -K0 = -20 N, found {f}"
            );
        }
    }
}
