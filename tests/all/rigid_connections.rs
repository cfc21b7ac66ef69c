//! Rigid connections between inertial parts raise the structural index; the
//! flattening absorbs them (aliases carried to derivatives, dummy
//! derivatives). These tests check the physics against closed forms.

use std::path::Path;

use kirchhoff::sim::{InitialMode, SimOptions, SimResult};
use kirchhoff::solve::Method;

fn run(json: &str, t_end: f64, vars: &[&str]) -> SimResult {
    let model = kirchhoff::netlist::load_str(json, Path::new("test.json")).expect("netlist loads");
    let dae = kirchhoff::flatten::flatten(&model).expect("model flattens");
    let setup = SimOptions {
        t_end,
        output_interval: t_end / 200.0,
        rtol: 1e-9,
        atol: 1e-11,
        solver: Method::Esdirk34,
        outputs: vars.iter().map(|s| s.to_string()).collect(),
        initial: InitialMode::Given,
    };
    kirchhoff::sim::simulate(&dae, &setup).expect("simulation runs")
}

#[test]
fn two_masses_joined_at_a_flange_move_as_one_mass() {
    // 3 N on m1 = 1 kg joined rigidly to m2 = 2 kg: a = F/(m1 + m2) = 1 m/s², and the
    // joint carries the force that accelerates m2 alone, m2·a = 2 N
    let json = r#"{
      "format": "kirchhoff/1", "name": "joined",
      "components": {
        "f": { "type": "signal.Constant", "params": { "k": 3 } },
        "force": { "type": "translational.Force" },
        "m1": { "type": "translational.Mass", "params": { "m": "1 kg", "L": "0.2 m" } },
        "m2": { "type": "translational.Mass", "params": { "m": "2 kg", "L": "0.4 m" } }
      },
      "connections": [["f.y", "force.f"], ["force.flange", "m1.a"], ["m1.b", "m2.a"]]
    }"#;
    let r = run(json, 2.0, &["m1.x", "m2.x", "m2.v", "m2.a.f"]);
    for (k, &t) in r.time.iter().enumerate() {
        let x = 0.5 * t * t;
        assert!(
            (r.column("m1.x").unwrap()[k] - x).abs() < 1e-8,
            "m1 follows x = a t²/2 at t = {t}"
        );
        assert!(
            (r.column("m2.x").unwrap()[k] - (x + 0.3)).abs() < 1e-8,
            "m2 stays 0.1 + 0.2 m ahead of m1's centre"
        );
        assert!(
            (r.column("m2.v").unwrap()[k] - t).abs() < 1e-8,
            "both share v = a t"
        );
        assert!(
            (r.column("m2.a.f").unwrap()[k] - 2.0).abs() < 1e-8,
            "the joint force is m2·a"
        );
    }
}

#[test]
fn a_mass_driven_by_a_prescribed_sine_position_feels_m_times_a() {
    // x(t) = A sin(ωt) imposed on a 3 kg mass: the source must push with m·x'' = −m A ω² sin(ωt)
    let json = r#"{
      "format": "kirchhoff/1", "name": "shaker",
      "components": {
        "motion": { "type": "signal.Sine", "params": { "amplitude": 0.01, "freq": "5 Hz" } },
        "position": { "type": "translational.Position" },
        "mass": { "type": "translational.Mass", "params": { "m": "3 kg" } }
      },
      "connections": [["motion.y", "position.x"], ["position.flange", "mass.a"]]
    }"#;
    let r = run(json, 0.5, &["mass.x", "mass.v", "mass.a.f"]);
    let w = 2.0 * std::f64::consts::PI * 5.0;
    for (k, &t) in r.time.iter().enumerate() {
        let f = -3.0 * 0.01 * w * w * (w * t).sin();
        assert!(
            (r.column("mass.a.f").unwrap()[k] - f).abs() < 1e-9 * (1.0 + f.abs()),
            "reaction m·a at t = {t}"
        );
        assert!(
            (r.column("mass.v").unwrap()[k] - 0.01 * w * (w * t).cos()).abs() < 1e-12,
            "v is the derivative of the imposed x"
        );
    }
}

#[test]
fn a_clutch_locks_two_inertias_into_one() {
    // two inertias (1 and 3 kg·m²) joined by an engaged clutch that never slips under 2 N·m:
    // they accelerate together at τ/(J1 + J2) = 0.5 rad/s² — the clutch's relative speed is a
    // constraint among states, reduced by a dummy derivative
    let json = r#"{
      "format": "kirchhoff/1", "name": "locked",
      "components": {
        "tau": { "type": "signal.Constant", "params": { "k": 2 } },
        "torque": { "type": "rotational.Torque" },
        "J1": { "type": "rotational.Inertia", "params": { "J": 1 } },
        "clutch": { "type": "rotational.Clutch", "params": { "fn_max": "100 N" } },
        "press": { "type": "signal.Constant", "params": { "k": 1 } },
        "J2": { "type": "rotational.Inertia", "params": { "J": 3 } }
      },
      "connections": [["tau.y", "torque.tau"], ["torque.flange", "J1.a"], ["J1.b", "clutch.a"],
                      ["clutch.b", "J2.a"], ["press.y", "clutch.f_normalized"]]
    }"#;
    let r = run(json, 1.0, &["J1.w", "J2.w", "clutch.tau", "clutch.mode"]);
    for (k, &t) in r.time.iter().enumerate() {
        assert!(
            (r.column("J1.w").unwrap()[k] - 0.5 * t).abs() < 1e-8,
            "J1 accelerates at τ/(J1+J2)"
        );
        assert!(
            (r.column("J2.w").unwrap()[k] - 0.5 * t).abs() < 1e-8,
            "J2 moves with J1"
        );
        // b.tau = tau is the torque on the clutch at b; J2 receives −tau = J2·α
        assert!(
            (r.column("clutch.tau").unwrap()[k] + 1.5).abs() < 1e-8,
            "the clutch transmits J2·α = 1.5 N·m to J2"
        );
        assert_eq!(
            r.column("clutch.mode").unwrap()[k],
            0.0,
            "the clutch stays stuck (1.5 < 50 N·m)"
        );
    }
}
