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
