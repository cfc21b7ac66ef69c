//! Issue 14, item 7: the brake-circuit parts written as definition files
//! (components/definitions/), each against a closed form, and the example
//! circuit models/examples/brake_circuit.json (pedal → booster → master
//! cylinder → hose → caliper → pad → disc) simulated.

use std::path::Path;

use kirchhoff::analysis::{equilibrium, EquilibriumOptions};
use kirchhoff::flatten::Dae;
use kirchhoff::sim::{simulate as run_simulation, SimOptions as SimulationSetup};
use kirchhoff::solve::Method;

fn flatten(json: &str) -> Dae {
    let m = kirchhoff::netlist::load_str(json, Path::new("x.json")).expect("netlist loads");
    kirchhoff::flatten::flatten(&m).unwrap_or_else(|e| panic!("flattens: {e}"))
}

fn value(dae: &Dae, name: &str, y: &[f64]) -> f64 {
    let e = dae.variables[name];
    dae.eval_expr(&dae.pool, e, 0.0, y, &dae.p)
}

/// The static equilibrium's value of `name` (a model whose every unknown is
/// solved explicitly has no equation left to solve: its variables are the values).
fn static_value(dae: &Dae, name: &str) -> f64 {
    if dae.size() == 0 {
        return value(dae, name, &[]);
    }
    let eq = equilibrium(dae, &dae.p, &dae.y0(), &EquilibriumOptions::default())
        .unwrap_or_else(|e| panic!("equilibrium: {e}"));
    value(dae, name, &eq.y)
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

/// A force F on `part.<input>`, the part's `<output>` pushing a spring k against a wall.
fn force_into_spring(part: &str, params: &str, input: &str, output: &str, f: f64) -> String {
    format!(
        r#"{{"format": "kirchhoff/1",
        "components": {{
          "cmd": {{"type": "signal.Constant", "params": {{"k": {f}}}}},
          "foot": {{"type": "translational.Force"}},
          "part": {{"type": "{part}", "params": {params}}},
          "spring": {{"type": "translational.Spring", "params": {{"k": "10 kN/m"}}}},
          "wall": {{"type": "translational.Fixed"}}
        }},
        "connections": [["cmd.y", "foot.f"], ["foot.flange", "part.{input}"],
                        ["part.{output}", "spring.b"], ["spring.a", "wall.flange"]]}}"#
    )
}

#[test]
fn issue14_pedal_lever_multiplies_force_and_divides_travel() {
    let dae = flatten(&force_into_spring(
        "brake.PedalLever",
        r#"{"ratio": 4}"#,
        "pedal",
        "rod",
        150.0,
    ));
    // the rod pushes with 4 × 150 N on the 10 kN/m spring; the pedal travels 4 × the rod
    let rod = static_value(&dae, "spring.s_rel");
    assert!(close(rod, 4.0 * 150.0 / 1e4, 1e-12), "{rod}");
    let pedal = static_value(&dae, "part.pedal.x");
    assert!(close(pedal, 16.0 * 150.0 / 1e4, 1e-12), "{pedal}");
}

#[test]
fn issue14_vacuum_booster_boosts_then_runs_out() {
    let json = force_into_spring(
        "brake.VacuumBooster",
        r#"{"gain": 6, "F_max": "2 kN"}"#,
        "input",
        "output",
        300.0,
    );
    let mut dae = flatten(&json);
    // below run-out (300 N < 2 kN / 5): 6 × 300 N
    let s = static_value(&dae, "spring.s_rel");
    assert!(close(s * 1e4, 6.0 * 300.0, 1e-12), "{}", s * 1e4);
    // beyond it: the driver's 600 N plus the full 2 kN assist
    dae.set_params(&[("cmd.k".into(), 600.0)]).unwrap();
    let s = static_value(&dae, "spring.s_rel");
    assert!(close(s * 1e4, 600.0 + 2000.0, 1e-12), "{}", s * 1e4);
}

#[test]
fn issue14_master_cylinder_closes_its_compensation_port_then_builds_pressure() {
    // the rod driven at 10 mm/s into a blocked outlet
    let json = r#"{"format": "kirchhoff/1",
      "components": {
        "stroke": {"type": "signal.Ramp", "params": {"height": 0.004, "duration": 0.4}},
        "drive": {"type": "translational.Position"},
        "mc": {"type": "brake.MasterCylinder", "params": {"A": "4e-4 m^2", "V_dead": "1e-5 m^3",
               "s_cp": "1.5 mm", "R_cp": "1e9 Pa*s/m^3", "beta": "1.5 GPa"}}
      },
      "connections": [["stroke.y", "drive.x"], ["drive.flange", "mc.rod"]]}"#;
    let dae = flatten(json);
    let setup = SimulationSetup {
        t_end: 0.35,
        output_interval: 0.001,
        rtol: 1e-9,
        atol: 1e-9,
        solver: Method::Esdirk34,
        outputs: vec!["mc.p".into(), "mc.s".into()],
        ..SimulationSetup::new(1.0)
    };
    let r = run_simulation(&dae, &setup).expect("runs");
    let (t, p) = (&r.time, r.column("mc.p").unwrap());
    let at = |tt: f64| {
        let k = t
            .iter()
            .position(|&x| (x - tt).abs() < 1e-9)
            .expect("on the grid");
        p[k]
    };
    let (a, v0, beta, v) = (4e-4, 1e-5, 1.5e9, 0.01);
    // open: the displaced flow escapes through R_cp, p → R_cp·A·v (time constant V·R_cp/β ≈ 7 ms)
    let p_open = 1e9 * a * v;
    assert!(
        close(at(0.14), p_open, 1e-2),
        "{} against {p_open}",
        at(0.14)
    );
    // closed at t = 0.15 s: p(s) − p(s_cp) = β·ln((V_dead − A·s_cp)/(V_dead − A·s))
    let p_cp = at(0.15);
    for tt in [0.2, 0.25, 0.3, 0.35] {
        let s = v * tt;
        let exact = p_cp + beta * ((v0 - a * 0.0015) / (v0 - a * s)).ln();
        assert!(
            close(at(tt), exact, 1e-6),
            "t = {tt}: {} against {exact}",
            at(tt)
        );
    }
}

#[test]
fn issue14_table_spring_follows_its_curve() {
    let json = force_into_spring(
        "brake.TableSpring",
        r#"{"c2": "0.1 mm", "c3": "0.2 mm", "c4": "0.3 mm", "c5": "0.5 mm",
            "F2": "1 kN", "F3": "3 kN", "F4": "6 kN", "F5": "16 kN"}"#,
        "b",
        "a",
        0.0,
    );
    // the pad between the force (on b) and the spring: compressed by F
    let mut dae = flatten(&json);
    for (f, c) in [
        (500.0, 0.05e-3),
        (2000.0, 0.15e-3),
        (4500.0, 0.25e-3),
        (11000.0, 0.4e-3),
    ] {
        dae.set_params(&[("cmd.k".into(), -f)]).unwrap();
        let got = static_value(&dae, "part.c");
        assert!(close(got, c, 1e-9), "F = {f}: c = {got}, curve {c}");
    }
}

/// A pressure difference dp across a two-port valve: its steady flow.
fn valve_flow(part: &str, params: &str, dp: f64) -> f64 {
    let json = format!(
        r#"{{"format": "kirchhoff/1",
        "components": {{
          "src": {{"type": "hydraulic.PressureSource", "params": {{"p": {dp}}}}},
          "valve": {{"type": "{part}", "params": {params}}},
          "tank": {{"type": "hydraulic.Tank"}}
        }},
        "connections": [["src.port", "valve.a"], ["valve.b", "tank.port"]]}}"#
    );
    let dae = flatten(&json);
    value(&dae, "valve.q", &dae.y0())
}

#[test]
fn issue14_check_valve_opens_at_its_cracking_pressure() {
    let params =
        r#"{"dp_crack": "0.5 bar", "dp_width": "0.1 bar", "G_open": 1e-10, "G_leak": 1e-15}"#;
    let law = |dp: f64| dp * (1e-15 + (1e-10 - 1e-15) * (1.0 + ((dp - 5e4) / 1e4).tanh()) / 2.0);
    for dp in [-2e5, 1e4, 5e4, 2e5] {
        let q = valve_flow("hydraulic.CheckValve", params, dp);
        assert!(
            close(q, law(dp), 1e-12),
            "dp = {dp}: {q} against {}",
            law(dp)
        );
    }
    // half open at the cracking pressure, (almost) fully open 1 bar above it
    assert!(close(
        valve_flow("hydraulic.CheckValve", params, 5e4),
        0.5 * 1e-10 * 5e4,
        1e-4
    ));
    assert!(close(
        valve_flow("hydraulic.CheckValve", params, 1.5e5),
        1e-10 * 1.5e5,
        1e-6
    ));
}

#[test]
fn issue14_relief_valve_passes_the_flow_above_its_setting() {
    let params = r#"{"p_set": "100 bar", "G": 1e-11, "dp_width": "0.1 bar", "G_leak": 0}"#;
    // well above the setting: G·(dp − p_set); at the setting G·w·ln 2; well below: nothing
    let q = valve_flow("hydraulic.ReliefValve", params, 120e5);
    assert!(close(q, 1e-11 * 20e5, 1e-12), "{q}");
    let q = valve_flow("hydraulic.ReliefValve", params, 100e5);
    assert!(close(q, 1e-11 * 1e4 * 2f64.ln(), 1e-12), "{q}");
    let q = valve_flow("hydraulic.ReliefValve", params, 80e5);
    assert!(q.abs() < 1e-11 * 1e4 * 1e-80, "{q}");
}

#[test]
fn issue14_brake_circuit_example_clamps_with_the_boosted_pressure() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/examples/brake_circuit.json");
    let (_, dae) = kirchhoff::cli::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let setup = SimulationSetup {
        t_end: 0.4,
        output_interval: 0.001,
        rtol: 1e-8,
        atol: 1e-10,
        solver: Method::Esdirk34,
        outputs: vec![
            "mc.p".into(),
            "chamber.p".into(),
            "pad.f".into(),
            "mc.s".into(),
        ],
        ..SimulationSetup::new(1.0)
    };
    let r = run_simulation(&dae, &setup).expect("runs");
    let last = |n: &str| *r.column(n).unwrap().last().unwrap();
    let a_mc = std::f64::consts::PI * (22.2e-3_f64 / 2.0).powi(2);
    let a_piston = std::f64::consts::PI * (54e-3_f64 / 2.0).powi(2);
    // the booster has run out: 4 × 200 N + 3 kN on the master-cylinder rod
    let p = (4.0 * 200.0 + 3000.0) / a_mc;
    assert!(close(last("mc.p"), p, 1e-9), "{} against {p}", last("mc.p"));
    // settled to 0.1 % (the hose mode rings lightly): the caliper sees the master
    // cylinder's pressure, the clamp force is p·A_piston
    assert!(close(last("chamber.p"), p, 1e-3), "{}", last("chamber.p"));
    let clamp = -last("pad.f");
    assert!(
        close(clamp, p * a_piston, 1e-3),
        "{clamp} against {}",
        p * a_piston
    );
    // the stroke is what the caliper took in: a few millimetres
    assert!(
        last("mc.s") > 0.0 && last("mc.s") < 0.01,
        "{}",
        last("mc.s")
    );
}
