//! translational.StiffnessMatrix couples coordinates; a two-mass system on a
//! stiffness matrix vibrates as the superposition of its normal modes.

use std::path::Path;

use kirchhoff::sim::{InitialMode, SimOptions};
use kirchhoff::solve::Method;

#[test]
fn two_masses_on_a_stiffness_matrix_follow_their_normal_modes() {
    let json = r#"{ "format": "kirchhoff/1", "name": "two_dof",
      "components": {
        "m1": {"type": "translational.Mass", "params": {"m": 1}, "init": {"x": 0.01}},
        "m2": {"type": "translational.Mass", "params": {"m": 1}},
        "K": {"type": "translational.StiffnessMatrix", "params": {"n": 2, "K": [[2000, -1000], [-1000, 1000]]}}
      },
      "connections": [["m1.a", "K.p1"], ["m2.a", "K.p2"]] }"#;
    let model = kirchhoff::netlist::load_str(json, Path::new("two_dof.json")).unwrap();
    let dae = kirchhoff::flatten::flatten(&model).unwrap();
    let setup = SimOptions {
        t_end: 0.5,
        output_interval: 0.005,
        rtol: 1e-10,
        atol: 1e-12,
        solver: Method::Esdirk34,
        outputs: vec!["m1.x".into(), "m2.x".into()],
        initial: InitialMode::Given,
    };
    let r = kirchhoff::sim::simulate(&dae, &setup).unwrap();
    // K = 1000·[[2, −1], [−1, 1]], M = I: λ = 1000·(3 ∓ √5)/2, eigenvectors (1, φ) with φ = 2 − λ/1000
    let s5 = 5f64.sqrt();
    let modes: Vec<(f64, [f64; 2])> = [(3.0 - s5) / 2.0, (3.0 + s5) / 2.0]
        .iter()
        .map(|&l| {
            let v = [1.0, 2.0 - l];
            let n = (v[0] * v[0] + v[1] * v[1]).sqrt();
            ((1000.0 * l).sqrt(), [v[0] / n, v[1] / n])
        })
        .collect();
    for (k, &t) in r.time.iter().enumerate() {
        let mut x = [0.0; 2];
        for (w, phi) in &modes {
            let a = phi[0] * 0.01; // projection of the initial displacement (0.01, 0)
            x[0] += phi[0] * a * (w * t).cos();
            x[1] += phi[1] * a * (w * t).cos();
        }
        assert!(
            (r.column("m1.x").unwrap()[k] - x[0]).abs() < 1e-7,
            "m1 at t = {t}"
        );
        assert!(
            (r.column("m2.x").unwrap()[k] - x[1]).abs() < 1e-7,
            "m2 at t = {t}"
        );
    }
}
