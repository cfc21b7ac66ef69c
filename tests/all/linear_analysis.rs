//! Operating points and modes against closed forms.

use std::path::Path;

use kirchhoff::analysis::{equilibrium, linearize, modes, EquilibriumOptions};

fn dae_of(json: &str) -> kirchhoff::flatten::Dae {
    let model = kirchhoff::netlist::load_str(json, Path::new("test.json")).expect("netlist loads");
    kirchhoff::flatten::flatten(&model).expect("model flattens")
}

/// Fixed–free chain: wall — k — m — k — m … — m (free end).
fn chain(n: usize, m: f64, k: f64) -> String {
    let mut comps = vec![r#""wall": {"type": "translational.Fixed"}"#.to_string()];
    let mut conns = Vec::new();
    let mut prev = "wall.flange".to_string();
    for i in 1..=n {
        comps.push(format!(
            r#""s{i}": {{"type": "translational.Spring", "params": {{"k": {k}}}}}"#
        ));
        comps.push(format!(
            r#""m{i}": {{"type": "translational.Mass", "params": {{"m": {m}}}}}"#
        ));
        conns.push(format!(r#"["{prev}", "s{i}.a"]"#));
        conns.push(format!(r#"["s{i}.b", "m{i}.a"]"#));
        prev = format!("m{i}.b");
    }
    format!(
        r#"{{"format": "kirchhoff/1", "name": "chain", "components": {{{}}}, "connections": [{}]}}"#,
        comps.join(","),
        conns.join(",")
    )
}

#[test]
fn fixed_free_chain_frequencies_match_the_closed_form() {
    // ω_j = 2·sqrt(k/m)·sin((2j − 1)π / (2(2N + 1))), j = 1…N
    for n in [1, 5, 20] {
        let (m, k) = (0.7, 3.0e4);
        let dae = dae_of(&chain(n, m, k));
        let eq = equilibrium(&dae, &dae.p, &dae.y0(), &EquilibriumOptions::default()).unwrap();
        let lin = linearize(&dae, 0.0, &eq.y, &dae.p, None).unwrap();
        let ms = modes(&lin).unwrap();
        assert_eq!(ms.len(), n, "one oscillating mode per mass");
        for (j, mode) in ms.iter().enumerate() {
            let theta = (2 * j + 1) as f64 * std::f64::consts::PI / (2.0 * (2 * n + 1) as f64);
            let w = 2.0 * (k / m).sqrt() * theta.sin();
            let f = w / (2.0 * std::f64::consts::PI);
            assert!(
                (mode.freq_hz - f).abs() <= 1e-9 * f,
                "N = {n}, mode {}: {} Hz vs {f} Hz",
                j + 1,
                mode.freq_hz
            );
            assert!(
                mode.damping_ratio.abs() < 1e-9,
                "an undamped chain has no damping"
            );
            assert!(mode.stable, "marginally stable");
        }
    }
}

#[test]
fn preloaded_cubic_contact_stack_settles_at_the_root_of_the_cubic() {
    // wall — contact1 — m1 — contact2 — m2 ← 500 N: both contacts carry the load,
    // K1·δ + K3·δ³ = F, δ the real root of the depressed cubic (Cardano)
    let (k1, k3, f): (f64, f64, f64) = (2.0e5, 4.0e11, 500.0);
    let json = format!(
        r#"{{"format": "kirchhoff/1", "name": "stack",
          "components": {{
            "wall": {{"type": "translational.Fixed"}},
            "c1": {{"type": "translational.PolynomialContact", "params": {{"K1": {k1}, "K3": {k3}, "gap": "10 mm"}}}},
            "m1": {{"type": "translational.Mass", "params": {{"m": 0.2}}, "init": {{"x": 0.009}}}},
            "c2": {{"type": "translational.PolynomialContact", "params": {{"K1": {k1}, "K3": {k3}, "gap": "5 mm"}}}},
            "m2": {{"type": "translational.Mass", "params": {{"m": 0.1}}, "init": {{"x": 0.0135}}}},
            "load": {{"type": "signal.Constant", "params": {{"k": -{f}}}}},
            "force": {{"type": "translational.Force"}}
          }},
          "connections": [["wall.flange", "c1.a"], ["c1.b", "m1.a"], ["m1.b", "c2.a"], ["c2.b", "m2.a"],
                          ["load.y", "force.f"], ["force.flange", "m2.b"]] }}"#
    );
    let dae = dae_of(&json);
    let eq = equilibrium(&dae, &dae.p, &dae.y0(), &EquilibriumOptions::default()).unwrap();
    let (p, q) = (k1 / k3, f / k3);
    let disc = (q * q / 4.0 + p * p * p / 27.0).sqrt();
    let delta = (q / 2.0 + disc).cbrt() + (q / 2.0 - disc).cbrt();
    assert!(
        (k1 * delta + k3 * delta.powi(3) - f).abs() < 1e-9 * f,
        "Cardano's root solves the cubic"
    );
    let idx = |name: &str| dae.states.iter().position(|s| s.name == name).unwrap();
    let (x1, x2) = (eq.y[idx("m1.x")], eq.y[idx("m2.x")]);
    assert!(
        ((0.010 - x1) - delta).abs() <= 1e-9 * delta,
        "contact 1 compressed by δ: {} vs {delta}",
        0.010 - x1
    );
    assert!(
        ((0.005 - (x2 - x1)) - delta).abs() <= 1e-9 * delta,
        "contact 2 compressed by δ"
    );
}

#[test]
fn mass_spring_damper_frequency_response_equals_its_transfer_function() {
    // x/F = 1/(k − m ω² + j d ω)
    let (k, d, m) = (4000.0, 12.0, 2.5);
    let json = format!(
        r#"{{"format": "kirchhoff/1", "name": "msd",
         "components": {{
           "wall": {{"type": "translational.Fixed"}},
           "sd": {{"type": "translational.SpringDamper", "params": {{"k": {k}, "d": {d}}}}},
           "mass": {{"type": "translational.Mass", "params": {{"m": {m}}}}},
           "load": {{"type": "signal.Constant", "params": {{"k": 0}}}},
           "force": {{"type": "translational.Force"}}}},
         "connections": [["wall.flange", "sd.a"], ["sd.b", "mass.a"], ["load.y", "force.f"], ["force.flange", "mass.b"]]}}"#
    );
    let dae = dae_of(&json);
    let eq = equilibrium(&dae, &dae.p, &dae.y0(), &EquilibriumOptions::default()).unwrap();
    let input = dae.params.by_name["load.k"];
    let freqs: Vec<f64> = (0..40).map(|i| 0.1 * 1.25f64.powi(i)).collect();
    let resp =
        kirchhoff::analysis::frequency_response(&dae, 0.0, &eq.y, &dae.p, input, "mass.x", &freqs)
            .unwrap();
    for r in resp {
        let w = 2.0 * std::f64::consts::PI * r.freq_hz;
        let (a, b) = (k - m * w * w, d * w);
        let den = a * a + b * b;
        let (re, im) = (a / den, -b / den);
        let mag = den.sqrt().recip();
        assert!(
            (r.re - re).hypot(r.im - im) <= 1e-9 * mag,
            "G(j·2π·{} Hz) = {} + {}j, expected {re} + {im}j",
            r.freq_hz,
            r.re,
            r.im
        );
    }
}

#[test]
fn accumulator_on_an_inertance_rings_at_the_helmholtz_frequency() {
    // a gas accumulator (0.25 L, 15 bar precharge, n = 1.4) charged to 50 bar through a fluid
    // column of inertance I: ω² = 1/(I·C) with C = V_gas/(n·p_abs) at the charged state,
    // V_gas = V_total·((p_pre + p_atm)/(p + p_atm))^(1/n)
    let (v_total, p_pre, p0, n, inertance, p_atm): (f64, f64, f64, f64, f64, f64) =
        (0.25e-3, 15e5, 50e5, 1.4, 2.0e8, 101_325.0);
    let json = format!(
        r#"{{"format": "kirchhoff/1", "name": "helmholtz",
          "fluids": {{"dot4": {{"density": "1050 kg/m^3", "bulk_modulus": "1.5 GPa", "viscosity": "10 mPa*s"}}}},
          "components": {{
            "src": {{"type": "hydraulic.PressureSource", "params": {{"p": {p0}}}}},
            "col": {{"type": "hydraulic.Inertance", "params": {{"I": {inertance}}}}},
            "acc": {{"type": "hydraulic.GasAccumulator", "params": {{"V_total": {v_total}, "p_precharge": {p_pre}, "n": {n}}},
                     "init": {{"V_liquid": 1e-4}}}}
          }},
          "connections": [["src.port", "col.a"], ["col.b", "acc.port"]] }}"#
    );
    let dae = dae_of(&json);
    let eq = equilibrium(&dae, &dae.p, &dae.y0(), &EquilibriumOptions::default()).unwrap();
    let lin = linearize(&dae, 0.0, &eq.y, &dae.p, None).unwrap();
    let ms = modes(&lin).unwrap();
    let v_gas = v_total * ((p_pre + p_atm) / (p0 + p_atm)).powf(1.0 / n);
    let c = v_gas / (n * (p0 + p_atm));
    let f = 1.0 / (2.0 * std::f64::consts::PI * (inertance * c).sqrt());
    let osc: Vec<_> = ms.iter().filter(|m| m.freq_hz > 0.0).collect();
    assert_eq!(osc.len(), 1, "one fluid-column mode: {ms:?}");
    assert!(
        (osc[0].freq_hz - f).abs() <= 1e-6 * f,
        "Helmholtz frequency {} Hz vs {f} Hz",
        osc[0].freq_hz
    );
}

#[test]
fn descriptor_form_reduces_a_rigid_pair_to_one_mass_on_its_spring() {
    // m1 = 1 kg joined rigidly to m2 = 3 kg on a 400 N/m spring, pushed by a force F:
    // the algebraic joint force is eliminated, leaving ẍ = (−k x + F)/(m1 + m2)
    let json = r#"{"format": "kirchhoff/1", "name": "pair", "parameters": {"F": "0 N"},
      "components": {
        "wall": {"type": "translational.Fixed"},
        "k": {"type": "translational.Spring", "params": {"k": 400}},
        "m1": {"type": "translational.Mass", "params": {"m": 1}},
        "m2": {"type": "translational.Mass", "params": {"m": 3}},
        "load": {"type": "signal.Constant", "params": {"k": "=F"}},
        "force": {"type": "translational.Force"}},
      "connections": [["wall.flange", "k.a"], ["k.b", "m1.a"], ["m1.b", "m2.a"], ["load.y", "force.f"], ["force.flange", "m2.b"]]}"#;
    let dae = dae_of(json);
    let eq = equilibrium(&dae, &dae.p, &dae.y0(), &EquilibriumOptions::default()).unwrap();
    let input = dae.params.by_name["F"];
    let d =
        kirchhoff::analysis::descriptor(&dae, 0.0, &eq.y, &dae.p, &[input], &["m2.x".to_string()])
            .unwrap();
    let (a, b) = (&d.ar, &d.br);
    assert_eq!(
        a.nrows(),
        2,
        "one position and one velocity remain: {:?}",
        &d.states[..d.differential]
    );
    let ix = d.states.iter().position(|s| s == "m1.x").unwrap();
    let iv = d.states.iter().position(|s| s == "m1.v").unwrap();
    assert!(
        (a[(iv, ix)] + 400.0 / 4.0).abs() < 1e-12,
        "stiffness over the total mass: {a}"
    );
    assert!(
        (b[(iv, 0)] - 0.25).abs() < 1e-12,
        "force over the total mass: {b}"
    );
    assert!((d.cr[(0, ix)] - 1.0).abs() < 1e-12, "m2 moves with m1");
}
