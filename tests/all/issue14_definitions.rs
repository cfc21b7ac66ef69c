//! Issue 14: components written as equations (definition files), through the
//! whole pipeline, against closed forms: the free vibration of a
//! mass–spring–damper, the steady flow of an orifice and the static
//! deflection of a hardening spring (a Cardano root) — every part of those
//! models defined only in definition files or inline `definitions`.

use std::path::{Path, PathBuf};

use kirchhoff::analysis::{equilibrium, EquilibriumOptions};
use kirchhoff::flatten::Dae;
use kirchhoff::sim::{simulate as run_simulation, SimOptions as SimulationSetup};
use kirchhoff::solve::Method;

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/definitions")
}

fn flatten_at(json: &str, dir: &Path) -> Dae {
    let m = kirchhoff::netlist::load_str(json, &dir.join("model.json")).expect("netlist loads");
    kirchhoff::flatten::flatten(&m).unwrap_or_else(|e| panic!("flattens: {e}"))
}

/// The value of a named variable at the state `y`.
fn value(dae: &Dae, name: &str, y: &[f64]) -> f64 {
    let e = dae.variables[name];
    dae.eval_expr(&dae.pool, e, 0.0, y, &dae.p)
}

#[test]
fn issue14_user_mass_spring_damper_vibrates_freely_as_the_closed_form() {
    let path = fixtures().join("free_vibration.json");
    let m = kirchhoff::netlist::load_file(&path).expect("loads");
    assert_eq!(
        m.definitions.keys().collect::<Vec<_>>(),
        ["user.Wall", "user.SpringDamper", "user.Mass"],
        "two from `library`, one named by its file in a `type`"
    );
    let dae = kirchhoff::flatten::flatten(&m).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        dae.info.states, 2,
        "x and v of the user mass are the states"
    );

    let (mass, k, d, x0) = (2.0_f64, 800.0_f64, 4.0_f64, 0.01_f64);
    let wn = (k / mass).sqrt();
    let zeta = d / (2.0 * (k * mass).sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    // x'' + 2ζω x' + ω² x = 0, x(0) = x0, x'(0) = 0
    let exact =
        |t: f64| x0 * (-zeta * wn * t).exp() * ((wd * t).cos() + zeta * wn / wd * (wd * t).sin());
    let setup = SimulationSetup {
        t_end: 0.5,
        output_interval: 0.005,
        rtol: 1e-12,
        atol: 1e-14,
        solver: Method::Esdirk34,
        outputs: vec!["mass.x".into()],
        ..SimulationSetup::new(1.0)
    };
    let r = run_simulation(&dae, &setup).expect("runs");
    let x = r.column("mass.x").expect("column");
    let worst = r
        .time
        .iter()
        .zip(x)
        .map(|(&t, &x)| (x - exact(t)).abs() / x0)
        .fold(0.0_f64, f64::max);
    assert!(
        worst < 1e-9,
        "free vibration off the closed form by {worst:e} of the amplitude"
    );

    // the linearisation's eigenvalues are the closed form's −ζω ± iω_d, to round-off
    let y = dae.y0();
    let lin = kirchhoff::analysis::linearize(&dae, 0.0, &y, &dae.p, None).expect("linearises");
    let modes = kirchhoff::analysis::modes(&lin).expect("modes");
    let m0 = modes
        .iter()
        .find(|m| m.im > 0.0)
        .expect("an oscillating mode");
    assert!((m0.re + zeta * wn).abs() < 1e-9 * wn, "{m0:?}");
    assert!((m0.im - wd).abs() < 1e-9 * wn, "{m0:?}");
}

#[test]
fn issue14_user_orifice_passes_the_steady_square_root_flow() {
    // the orifice named by its file; the sources are library parts
    let json = r#"{
      "format": "kirchhoff/1",
      "components": {
        "src": {"type": "hydraulic.PressureSource", "params": {"p": "40 bar"}},
        "orifice": {"type": "orifice.json", "params": {"A": "2 mm^2", "Cd": 0.62}},
        "tank": {"type": "hydraulic.Tank", "params": {"p": "5 bar"}}
      },
      "connections": [["src.port", "orifice.a"], ["orifice.b", "tank.port"]]
    }"#;
    let dae = flatten_at(json, &fixtures());
    let y = dae.y0();
    let q = value(&dae, "orifice.q", &y);
    let exact = 0.62 * 2e-6 * (2.0 * 35e5_f64 / 850.0).sqrt();
    assert!(
        ((q - exact) / exact).abs() < 1e-9,
        "orifice flow {q:e} m³/s, closed form {exact:e}"
    );
    // reversed pressure difference: the same flow, backwards
    let mut dae = dae;
    dae.set_params(&[("src.p".into(), -30e5)]).expect("sets");
    let q = value(&dae, "orifice.q", &dae.y0());
    assert!(((q + exact) / exact).abs() < 1e-9, "reverse flow {q:e}");
}

#[test]
fn issue14_user_cubic_spring_deflects_to_the_cardano_root() {
    // inline definitions and a library file, together
    let json = r#"{
      "format": "kirchhoff/1",
      "library": ["cubic_spring.json"],
      "definitions": {
        "user.Anchor": {
          "summary": "fixed flange",
          "ports": {"flange": {"domain": "translational"}},
          "equations": ["flange.x = 0"]
        },
        "user.Push": {
          "summary": "constant force F on the flange, in +x",
          "ports": {"flange": {"domain": "translational"}},
          "params": {"F": {"unit": "N"}},
          "equations": ["flange.f = -F"]
        }
      },
      "components": {
        "wall": {"type": "user.Anchor"},
        "spring": {"type": "user.CubicSpring", "params": {"k": "1 kN/m", "k3": "2e7 N/m^3"}},
        "push": {"type": "user.Push", "params": {"F": "150 N"}}
      },
      "connections": [["wall.flange", "spring.a"], ["spring.b", "push.flange"]]
    }"#;
    let dae = flatten_at(json, &fixtures());
    let (k, k3, f) = (1e3_f64, 2e7_f64, 150.0_f64);
    // k·s + k3·s³ = F: s³ + p·s + q = 0 with p = k/k3 > 0, one real root (Cardano)
    let (p, q) = (k / k3, -f / k3);
    let r = (q * q / 4.0 + p.powi(3) / 27.0).sqrt();
    let exact = (-q / 2.0 + r).cbrt() + (-q / 2.0 - r).cbrt();
    let eq =
        equilibrium(&dae, &dae.p, &dae.y0(), &EquilibriumOptions::default()).expect("equilibrium");
    let s = value(&dae, "spring.s_rel", &eq.y);
    assert!(
        ((s - exact) / exact).abs() < 1e-9,
        "deflection {s:e} m, Cardano root {exact:e} m"
    );
    // not the linear spring's F/k: the cubic term carries load
    assert!(s < 0.9 * f / k);
}

/// The same model built from the Rust library parts and from the
/// definition-file parts: the same states, and the same motion to round-off
/// (the equations are the same physics in the same pool; only the order of
/// the terms differs).
#[test]
fn issue14_definition_parts_run_as_the_library_parts() {
    let path = fixtures().join("free_vibration.json");
    let user = kirchhoff::netlist::load_file(&path).expect("loads");
    let mut lib = user.clone();
    for (name, ty) in [
        ("wall", "translational.Fixed"),
        ("spring", "translational.SpringDamper"),
        ("mass", "translational.Mass"),
    ] {
        lib.components[name].type_name.value = ty.into();
    }
    let (a, b) = (
        kirchhoff::flatten::flatten(&user).unwrap(),
        kirchhoff::flatten::flatten(&lib).unwrap(),
    );
    assert_eq!(
        (a.info.states, a.info.algebraics),
        (b.info.states, b.info.algebraics)
    );
    let setup = SimulationSetup {
        t_end: 0.5,
        output_interval: 0.005,
        rtol: 1e-10,
        atol: 1e-12,
        solver: Method::Esdirk34,
        outputs: vec!["mass.x".into()],
        ..SimulationSetup::new(1.0)
    };
    let (ra, rb) = (
        run_simulation(&a, &setup).unwrap(),
        run_simulation(&b, &setup).unwrap(),
    );
    let (xa, xb) = (ra.column("mass.x").unwrap(), rb.column("mass.x").unwrap());
    let worst = xa
        .iter()
        .zip(xb)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0_f64, f64::max);
    assert!(worst < 1e-9 * 0.01, "the two differ by {worst:e} m");
    assert_eq!(ra.stats.steps, rb.stats.steps, "the same step count");
}
