//! Regression tests of issue 18 (robustness and diagnosis, round 2): each test is named
//! after the item it guards and states the physics or the contract it checks.

use crate::common;

use std::path::{Path, PathBuf};

use common::binary::{kirchhoff_in, Run};

/// A fresh scratch folder for one test.
fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kirchhoff-issue18-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    std::fs::write(dir.join(name), text).unwrap();
    name.to_string()
}

/// Columns of a result CSV by header name.
fn csv_columns(text: &str) -> Vec<(String, Vec<f64>)> {
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<String> = lines
        .next()
        .expect("a header")
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    let mut cols: Vec<(String, Vec<f64>)> = header.into_iter().map(|h| (h, Vec::new())).collect();
    for l in lines {
        for (c, v) in cols.iter_mut().zip(l.split(',')) {
            c.1.push(v.trim().parse().expect("a number"));
        }
    }
    cols
}

fn column<'a>(cols: &'a [(String, Vec<f64>)], name: &str) -> &'a [f64] {
    &cols
        .iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("no column {name}"))
        .1
}

fn ok(run: &Run, what: &str) {
    assert_eq!(run.code, 0, "{what}: exit {}\n{}", run.code, run.stderr);
}

/// A 1 kg mass on a 10 kN/m spring (ω = 100 rad/s) pushed by the force `force` (a signal
/// component writing `y`), from rest at x = 0.
fn forced_oscillator(force: &str) -> String {
    format!(
        r#"{{
  "format": "kirchhoff/1",
  "components": {{
    "wall": {{ "type": "translational.Fixed" }},
    "spring": {{ "type": "translational.Spring", "params": {{ "k": "10 kN/m" }} }},
    "mass": {{ "type": "translational.Mass", "params": {{ "m": "1 kg" }}, "init": {{ "x": 0, "v": 0 }} }},
    "push": {{ "type": "translational.Force" }},
    "source": {force}
  }},
  "connections": [["wall.flange", "spring.a"], ["spring.b", "mass.a"], ["mass.b", "push.flange"],
                  ["source.y", "push.f"]],
  "outputs": ["mass.x", "source.y"],
  "experiment": {{ "t_end": "0.1 s", "output_interval": "1 ms", "rtol": 1e-9, "atol": 1e-12 }}
}}"#
    )
}

/// Undamped step response: a force F applied at t = 0⁺ gives x(t) = F/k·(1 − cos ωt).
fn assert_step_response(dir: &Path, model: &str, what: &str) {
    let run = kirchhoff_in(dir, &["simulate", model, "--out", "out.csv"]);
    ok(&run, what);
    let cols = csv_columns(&std::fs::read_to_string(dir.join("out.csv")).unwrap());
    let (t, x, f) = (
        column(&cols, "time"),
        column(&cols, "mass.x"),
        column(&cols, "source.y"),
    );
    let (k, w, force) = (1e4, 100.0, 100.0);
    let last = f.len() - 1;
    assert!(
        (f[last] - force).abs() < 1e-9,
        "{what}: the force settles at {force} N once the table's last point (or the step) is passed, got {} N",
        f[last]
    );
    for i in 0..t.len() {
        let exact = force / k * (1.0 - (w * t[i]).cos());
        assert!(
            (x[i] - exact).abs() < 1e-6 * force / k,
            "{what}: at t = {} the mass is at {} m, the step response gives {exact} m",
            t[i],
            x[i]
        );
    }
}

#[test]
fn issue18_time_events_in_the_first_picosecond_fire() {
    let dir = scratch("early-events");
    // a table that ramps to 100 N within 1e-13 s, then holds: without its event at
    // 1e-13 s the first segment's slope (1e15 N/s) would be extrapolated for the whole run
    let table = r#"{ "type": "signal.Table", "params": { "time": [0, 1e-13, 1], "values": [0, 100, 100] } }"#;
    let m = write(&dir, "table.json", &forced_oscillator(table));
    assert_step_response(&dir, &m, "a table ramping within 1e-13 s");
    // a step at 1 ps (below the old 1e-12 s event filter)
    let step = r#"{ "type": "signal.Step", "params": { "height": 100, "start_time": "1 ps" } }"#;
    let m = write(&dir, "step.json", &forced_oscillator(step));
    assert_step_response(&dir, &m, "a step at 1 ps");
    // a step exactly at the start, written `t > 0` in a table of two points
    let at_zero =
        r#"{ "type": "signal.Table", "params": { "time": [0, 1e-300], "values": [0, 100] } }"#;
    let m = write(&dir, "zero.json", &forced_oscillator(at_zero));
    assert_step_response(&dir, &m, "a table jumping at t = 1e-300 s");
}

/// A mass released from `=x0` on a 10 kN/m spring: its start value is an expression.
const RELEASED_FROM_X0: &str = r#"{
  "format": "kirchhoff/1",
  "parameters": { "x0": "5 mm" },
  "components": {
    "wall": { "type": "translational.Fixed" },
    "spring": { "type": "translational.Spring", "params": { "k": "10 kN/m" } },
    "mass": { "type": "translational.Mass", "params": { "m": "1 kg" }, "init": { "x": "=x0", "v": 0 } }
  },
  "connections": [["wall.flange", "spring.a"], ["spring.b", "mass.a"]],
  "outputs": ["mass.x"],
  "experiment": { "t_end": "10 ms", "output_interval": "1 ms" }
}"#;

#[test]
fn issue18_set_reaches_start_values_given_as_expressions() {
    let dir = scratch("set-start");
    let m = write(&dir, "released.json", RELEASED_FROM_X0);
    let run = kirchhoff_in(
        &dir,
        &["simulate", &m, "--set", "x0=20mm", "--out", "out.csv"],
    );
    ok(&run, "--set x0=20mm");
    let cols = csv_columns(&std::fs::read_to_string(dir.join("out.csv")).unwrap());
    let x = column(&cols, "mass.x");
    assert!(
        (x[0] - 0.020).abs() < 1e-12,
        "released from x0 = 20 mm (--set), the first row is at {} m",
        x[0]
    );
    // the free vibration keeps the amplitude it was released with: x(t) = x0·cos(100 t)
    let t = column(&cols, "time");
    for (ti, xi) in t.iter().zip(x) {
        assert!(
            (xi - 0.020 * (100.0 * ti).cos()).abs() < 1e-4 * 0.020,
            "free vibration from 20 mm: x({ti}) = {xi} m"
        );
    }
}

/// Two springs in series between two walls: every position is fixed, no unknowns remain.
const SPRINGS_BETWEEN_WALLS: &str = r#"{
  "format": "kirchhoff/1",
  "components": {
    "w1": { "type": "translational.Fixed" },
    "w2": { "type": "translational.Fixed", "params": { "x0": "1 m" } },
    "s1": { "type": "translational.Spring", "params": { "k": "1 kN/m" } },
    "s2": { "type": "translational.Spring", "params": { "k": "1 kN/m" } }
  },
  "connections": [["w1.flange", "s1.a"], ["s1.b", "s2.a"], ["s2.b", "w2.flange"]],
  "experiment": { "t_end": "10 ms" }
}"#;

#[test]
fn issue18_a_model_without_unknowns_is_analysed_not_a_panic() {
    let dir = scratch("no-unknowns");
    let m = write(&dir, "walls.json", SPRINGS_BETWEEN_WALLS);
    let empty = write(
        &dir,
        "empty.json",
        r#"{"format": "kirchhoff/1", "components": {}}"#,
    );
    for args in [
        vec!["equilibrium", &m],
        vec!["modes", &m],
        vec!["linearize", &m],
        vec!["sweep", &m, "--param", "s1.k=1:2:3"],
        vec![
            "simulate",
            &m,
            "--initial",
            "equilibrium",
            "--out",
            "eq.csv",
        ],
        vec!["equilibrium", &empty],
        vec!["modes", &empty],
    ] {
        ok(&kirchhoff_in(&dir, &args), &format!("{args:?}"));
    }
    // the springs share the 1 m gap in series: f = k1·k2/(k1 + k2)·L, and the response of
    // s1.f to k1 is the static derivative ∂f/∂k1 = k2²/(k1 + k2)²·L = 0.25 m at any frequency
    let run = kirchhoff_in(
        &dir,
        &[
            "freqresp", &m, "--input", "s1.k", "--output", "s1.f", "--freq", "1:10:3",
        ],
    );
    ok(&run, "freqresp of a model without unknowns");
    let cols = csv_columns(&run.stdout);
    for mag in column(&cols, "mag") {
        assert!((mag - 0.25).abs() < 1e-9, "|∂f/∂k1| = 0.25 m, got {mag}");
    }
}

#[test]
fn issue18_a_vanishing_mass_stops_the_equilibrium_with_the_equation_named() {
    let dir = scratch("vanishing-mass");
    let m = write(&dir, "released.json", RELEASED_FROM_X0);
    for cmd in ["equilibrium", "modes"] {
        let run = kirchhoff_in(&dir, &[cmd, &m, "--set", "mass.m=1e-320"]);
        assert_eq!(
            run.code, 3,
            "{cmd}: a 1e-320 kg mass is a numerical failure\n{}",
            run.stderr
        );
        assert!(
            run.stderr.contains("not finite") && run.stderr.contains("der(mass.v)"),
            "{cmd}: the message names the equation that overflows: {}",
            run.stderr
        );
    }
}

/// A force of 100 N from t = 1 ms on.
const STEP_100_N: &str =
    r#"{ "type": "signal.Step", "params": { "height": 100, "start_time": "1 ms" } }"#;

/// Issue 18.7: outputs are replaced atomically. A plot that cannot be written (its folder
/// does not exist) fails the command after the run, and the result file given with `--out`
/// keeps its previous content: it is renamed into place only after every output was written.
/// No temporary file is left behind.
#[test]
fn issue18_a_failing_plot_leaves_the_previous_result_in_place() {
    let dir = scratch("atomic_outputs");
    let model = write(&dir, "osc.json", &forced_oscillator(STEP_100_N));
    std::fs::write(dir.join("result.csv"), "previous result\n").unwrap();
    let run = kirchhoff_in(
        &dir,
        &[
            "simulate",
            &model,
            "--out",
            "result.csv",
            "--plot",
            "missing/plot.png",
        ],
    );
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert!(run.stderr.contains("missing/plot.png"), "{}", run.stderr);
    assert_eq!(
        std::fs::read_to_string(dir.join("result.csv")).unwrap(),
        "previous result\n",
        "a failing plot replaced the result"
    );
    let run = kirchhoff_in(
        &dir,
        &[
            "simulate",
            &model,
            "--out",
            "result.csv",
            "--plot",
            "plot.svg",
        ],
    );
    ok(&run, "simulate with a plot");
    let text = std::fs::read_to_string(dir.join("result.csv")).unwrap();
    assert!(text.starts_with("time,"), "{text}");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        ["osc.json", "plot.svg", "result.csv"],
        "no temporary files left"
    );
}

/// Issue 18.11: standard output closed by its reader (`kirchhoff simulate … | head -1`) ends
/// the command quietly with status 0, as other command-line tools do; a full device
/// (`> /dev/full`) is an error naming standard output, status 1. Neither panics.
#[test]
fn issue18_a_closed_or_full_standard_output_is_not_a_panic() {
    use std::io::{BufRead, BufReader};
    use std::process::{Command, Stdio};
    let dir = scratch("closed_stdout");
    let model = write(&dir, "osc.json", &forced_oscillator(STEP_100_N));
    // 200 000 rows, far more than a pipe holds, so the writer meets the closed pipe
    let mut child = Command::new(env!("CARGO_BIN_EXE_kirchhoff"))
        .args(["simulate", &model, "--output-interval", "5 us"])
        .current_dir(&dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.starts_with("time,"), "{first}");
    // the reader is dropped here: the pipe is closed
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "closed pipe: {stderr}");
    assert!(stderr.is_empty(), "closed pipe: {stderr}");

    if Path::new("/dev/full").exists() {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_kirchhoff"))
            .args(["simulate", &model])
            .current_dir(&dir)
            .stdout(full)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "/dev/full: {stderr}");
        assert!(
            stderr.contains("standard output: cannot write") && !stderr.contains("panicked"),
            "/dev/full: {stderr}"
        );
    }
}

/// Issue 18.6: no output may replace a file the model reads. A variant that `extends` a base
/// and uses a super-component file: `--out` and `--plot` naming the base, the
/// super-component (directly, by another relative name, or through a symbolic link) are
/// refused with exit 1 before anything is written, and every input keeps its content.
#[test]
fn issue18_outputs_never_overwrite_a_file_the_model_reads() {
    let dir = scratch("inputs_not_overwritten");
    std::fs::create_dir_all(dir.join("parts")).unwrap();
    let oscillator = forced_oscillator(STEP_100_N);
    write(&dir, "base.json", &oscillator);
    let damper = r#"{
  "format": "kirchhoff/1",
  "ports": { "a": "d.a", "b": "d.b" },
  "components": { "d": { "type": "translational.Damper", "params": { "d": "20 N*s/m" } } }
}"#;
    write(&dir, "parts/damper.json", damper);
    let variant = r#"{
  "format": "kirchhoff/1",
  "extends": "base.json",
  "components": { "extra": { "type": "parts/damper.json" } },
  "connections": [["wall.flange", "extra.a"], ["extra.b", "mass.a"]]
}"#;
    write(&dir, "variant.json", variant);
    #[cfg(unix)]
    std::os::unix::fs::symlink(dir.join("parts/damper.json"), dir.join("link.json")).unwrap();
    let ok_run = kirchhoff_in(&dir, &["check", "variant.json"]);
    ok(&ok_run, "the variant loads");
    let attempts: Vec<Vec<&str>> = vec![
        vec!["simulate", "variant.json", "--out", "base.json"],
        vec!["simulate", "variant.json", "--out", "./parts/../base.json"],
        vec!["simulate", "variant.json", "--out", "parts/damper.json"],
        vec!["simulate", "variant.json", "--out", "link.json"],
        vec!["simulate", "variant.json", "--plot", "base.json"],
        vec![
            "linearize",
            "variant.json",
            "--input",
            "source.height",
            "--output",
            "mass.x",
            "--out",
            "base.json",
        ],
        vec!["diagram", "variant.json", "--out", "parts/damper.json"],
    ];
    for args in &attempts {
        if !cfg!(unix) && args.contains(&"link.json") {
            continue;
        }
        let run = kirchhoff_in(&dir, args);
        assert_eq!(run.code, 1, "{args:?}: {}", run.stderr);
        assert!(
            run.stderr.contains("refusing to overwrite")
                && run.stderr.contains("a file the model reads")
                || run.stderr.contains("must end in"),
            "{args:?}: {}",
            run.stderr
        );
    }
    assert_eq!(
        std::fs::read_to_string(dir.join("base.json")).unwrap(),
        oscillator
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("parts/damper.json")).unwrap(),
        damper
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("variant.json")).unwrap(),
        variant
    );
}

/// Issue 18.18: a variable is one column. `simulate --vars` naming one twice is refused
/// (exit 1, naming the flag and the variable); a result CSV with two columns of one name is
/// refused by `metrics` and `spectrum` (naming the file, line and columns) instead of
/// silently reading the first.
#[test]
fn issue18_duplicate_columns_are_refused() {
    let dir = scratch("duplicate_columns");
    let model = write(&dir, "osc.json", &forced_oscillator(STEP_100_N));
    let run = kirchhoff_in(
        &dir,
        &["simulate", &model, "--vars", "mass.x,source.y,mass.x"],
    );
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert!(
        run.stderr.contains("--vars") && run.stderr.contains("`mass.x` is listed twice"),
        "{}",
        run.stderr
    );
    write(&dir, "twice.csv", "time,a,b,a\n0,1,2,3\n1,1,2,3\n2,1,2,3\n");
    for args in [
        ["metrics", "twice.csv", "--var", "a"],
        ["spectrum", "twice.csv", "--var", "a"],
    ] {
        let run = kirchhoff_in(&dir, &args);
        assert_eq!(run.code, 1, "{args:?}: {}", run.stderr);
        assert!(
            run.stderr.contains(
                "twice.csv: line 1, column 4: column `a` appears twice (columns 2 and 4)"
            ),
            "{args:?}: {}",
            run.stderr
        );
    }
}

/// A closed 10 cm³ volume of brake fluid (K = 1.5 GPa) emptied at 1 cm³/s.
fn drained_volume(t_end: &str) -> String {
    format!(
        r#"{{
  "format": "kirchhoff/1",
  "fluids": {{ "dot4": {{ "density": "1050 kg/m^3", "bulk_modulus": "1.5 GPa", "viscosity": "10 mPa*s" }} }},
  "components": {{
    "vol": {{ "type": "hydraulic.Volume", "params": {{ "V": "10 cm^3", "fluid": "dot4" }}, "init": {{ "p": 0 }} }},
    "drain": {{ "type": "hydraulic.FlowSource", "params": {{ "q": "-1 cm^3/s" }} }}
  }},
  "connections": [["drain.port", "vol.port"]],
  "outputs": ["vol.p"],
  "experiment": {{ "t_end": "{t_end}", "output_interval": "10 us" }}
}}"#
    )
}

/// Issue 18.4: a run that leaves a component's physical domain stops. Emptying a closed
/// volume lowers its pressure at dp/dt = K·q/V = −1.5e8 Pa/s; the absolute pressure reaches
/// zero (gauge −p_atm = −101 325 Pa) at t* = p_atm·V/(K·q) = 0.6755 ms. Beyond it a liquid
/// cavitates, which the compressibility law does not model: the run stops with exit 3 at the
/// first output row past t*, naming the component and the quantity, and keeps the rows
/// before it (all ≥ −p_atm). A shorter run that stays above the limit succeeds.
#[test]
fn issue18_a_volume_pumped_below_zero_absolute_pressure_stops_the_run() {
    let dir = scratch("physical_limits");
    let t_star = 101_325.0 * 1e-5 / (1.5e9 * 1e-6);
    let model = write(&dir, "drained.json", &drained_volume("2 ms"));
    let run = kirchhoff_in(&dir, &["simulate", &model, "--out", "r.csv"]);
    assert_eq!(run.code, 3, "{}", run.stderr);
    let e = &run.stderr;
    assert!(
        e.contains("the model left its physical domain: vol: absolute pressure"),
        "{e}"
    );
    let t = e
        .split("numerical failure at t = ")
        .nth(1)
        .and_then(|r| r.split(':').next())
        .and_then(|v| v.trim().parse::<f64>().ok())
        .unwrap_or_else(|| panic!("no time in: {e}"));
    assert!(
        t >= t_star && t <= t_star + 10e-6 + 1e-12,
        "stopped at {t}, t* = {t_star}"
    );
    let text = std::fs::read_to_string(dir.join("r.csv")).unwrap();
    let p = csv_columns(&text);
    let p = column(&p, "vol.p");
    assert!(
        p.iter().all(|&v| v >= -101_325.0),
        "rows kept are within the limit"
    );
    assert!(
        p.last().copied().unwrap() < -100_000.0,
        "rows up to the limit are kept"
    );
    let model = write(&dir, "short.json", &drained_volume("0.6 ms"));
    ok(
        &kirchhoff_in(&dir, &["simulate", &model]),
        "a run above the limit",
    );
}

/// Issue 18.15: a sweep none of whose points has an equilibrium (a constant force on a free
/// mass accelerates it for ever, whatever its mass) fails with exit 3 and the first point's
/// cause, instead of an empty table with exit 0.
#[test]
fn issue18_a_sweep_whose_points_all_fail_exits_3() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let run = kirchhoff_in(
        root,
        &[
            "sweep",
            "tests/fixtures/catalogue/no_equilibrium.json",
            "--param",
            "mass.m=1:2:3",
        ],
    );
    assert_eq!(run.code, 3, "{}", run.stderr);
    assert!(
        run.stderr.contains("all 3 sweep points failed; the first:")
            && run.stderr.contains("no static equilibrium found"),
        "{}",
        run.stderr
    );
    assert!(run.stdout.is_empty(), "{}", run.stdout);
}
