//! Hydraulic elements through the whole pipeline (netlist → flatten →
//! simulate), each against an independent closed form: volume conservation
//! of a closed circuit, RC charging, the entrained-air mixture law, the
//! accumulator's polytropic p(V) and capacitance, the piston chamber's force
//! balance, the seal's rollback and the orifice's square-root law.
//! Derivations: docs/theory/hydraulic_elements.md.

use std::path::Path;

use kirchhoff::sim::{InitialMode, SimOptions, SimResult};
use kirchhoff::solve::Method;

const RHO: f64 = 1050.0;
const K: f64 = 1.5e9;
const P_ATM: f64 = 101_325.0;
const FLUID: &str = r#""fluids": { "dot4": { "density": "1050 kg/m^3", "bulk_modulus": "1.5 GPa", "viscosity": "10 mPa*s" } }"#;

fn flatten(json: &str) -> kirchhoff::flatten::Dae {
    let model = kirchhoff::netlist::load_str(json, Path::new("x.json")).expect("netlist loads");
    kirchhoff::flatten::flatten(&model).expect("model flattens")
}

fn run_with(json: &str, t_end: f64, n_out: usize, tol: (f64, f64), vars: &[&str]) -> SimResult {
    let dae = flatten(json);
    let setup = SimOptions {
        t_end,
        output_interval: t_end / n_out as f64,
        rtol: tol.0,
        atol: tol.1,
        solver: Method::Esdirk34,
        outputs: vars.iter().map(|s| s.to_string()).collect(),
        initial: InitialMode::Given,
    };
    kirchhoff::sim::simulate(&dae, &setup).expect("simulation runs")
}

fn run(json: &str, t_end: f64, vars: &[&str]) -> SimResult {
    run_with(json, t_end, 400, (1e-10, 1e-12), vars)
}

/// The value of `name` at the output row nearest to `t`.
fn at(r: &SimResult, name: &str, t: f64) -> f64 {
    let k = r
        .time
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1 - t).abs().total_cmp(&(b.1 - t).abs()))
        .unwrap()
        .0;
    r.column(name).unwrap_or_else(|| panic!("no column {name}"))[k]
}

fn last(r: &SimResult, name: &str) -> f64 {
    *r.column(name)
        .unwrap_or_else(|| panic!("no column {name}"))
        .last()
        .unwrap()
}

#[test]
fn a_closed_circuit_conserves_fluid_volume() {
    // three nodes in a loop: node 1 holds two volumes (one with a compliant wall), node 2 a volume
    // and a switched-off flow source, node 3 a volume; the branches are a laminar resistance, an
    // inertance, and a resistance with two inertances in series. Initial pressures differ and one
    // inertance starts with a flow. Nothing leaves the circuit, so Σ (V_i/K + C_wall,i)·p_i is
    // constant; the pressures end equal at Σ C_i p_i(0) / Σ C_i.
    let json = format!(
        r#"{{ "format": "kirchhoff/1", "name": "closed", {FLUID},
      "components": {{
        "v1":  {{ "type": "hydraulic.Volume", "params": {{ "V": "10 cm^3", "wall_compliance": "1e-14 m^3/Pa" }}, "init": {{ "p": "100 bar" }} }},
        "v1b": {{ "type": "hydraulic.Volume", "params": {{ "V": "4 cm^3" }}, "init": {{ "p": "100 bar" }} }},
        "v2":  {{ "type": "hydraulic.Volume", "params": {{ "V": "20 cm^3" }} }},
        "v3":  {{ "type": "hydraulic.Volume", "params": {{ "V": "5 cm^3" }}, "init": {{ "p": "50 bar" }} }},
        "off": {{ "type": "hydraulic.FlowSource", "params": {{ "q": 0 }} }},
        "r12": {{ "type": "hydraulic.LaminarResistance", "params": {{ "R": 1e11 }} }},
        "i23": {{ "type": "hydraulic.Inertance", "params": {{ "length": "1 m", "area": "8 mm^2" }}, "init": {{ "q": "10 cm^3/s" }} }},
        "r31": {{ "type": "hydraulic.LaminarResistance", "params": {{ "R": 2e11 }} }},
        "i31a": {{ "type": "hydraulic.Inertance", "params": {{ "I": 1e8 }} }},
        "i31b": {{ "type": "hydraulic.Inertance", "params": {{ "I": 3e8 }} }},
        "flow": {{ "type": "hydraulic.FlowSensor" }},
        "gauge": {{ "type": "hydraulic.PressureSensor" }}
      }},
      "connections": [
        ["v1.port", "v1b.port", "r12.a", "i31b.b"],
        ["r12.b", "v2.port", "off.port", "i23.a"],
        ["i23.b", "flow.a"], ["flow.b", "v3.port", "r31.a", "gauge.port"],
        ["r31.b", "i31a.a"], ["i31a.b", "i31b.a"]
      ]
    }}"#
    );
    let r = run(
        &json,
        0.2,
        &["v1.p", "v2.p", "v3.p", "i23.q", "flow.y", "gauge.y"],
    );
    let c = [1e-5 / K + 1e-14 + 4e-6 / K, 2e-5 / K, 5e-6 / K];
    let p0 = [100e5, 0.0, 50e5];
    let scale: f64 = c.iter().zip(&p0).map(|(c, p)| (c * p).abs()).sum();
    let stored0: f64 = c.iter().zip(&p0).map(|(c, p)| c * p).sum();
    let mut worst: f64 = 0.0;
    for k in 0..r.time.len() {
        let p = [
            r.column("v1.p").unwrap()[k],
            r.column("v2.p").unwrap()[k],
            r.column("v3.p").unwrap()[k],
        ];
        let stored: f64 = c.iter().zip(&p).map(|(c, p)| c * p).sum();
        worst = worst.max((stored - stored0).abs() / scale);
        assert_eq!(
            r.column("flow.y").unwrap()[k],
            r.column("i23.q").unwrap()[k],
            "the flow sensor reads the branch flow"
        );
        assert_eq!(
            r.column("gauge.y").unwrap()[k],
            p[2],
            "the pressure sensor reads node 3"
        );
    }
    println!("closed circuit: worst relative volume drift {worst:.3e}");
    assert!(
        worst < 1e-9,
        "the stored fluid volume Σ C_i p_i is conserved to 1e-9 (drift {worst:.3e})"
    );
    let p_inf = stored0 / c.iter().sum::<f64>();
    for v in ["v1.p", "v2.p", "v3.p"] {
        assert!(
            (last(&r, v) - p_inf).abs() < 1e-6 * p_inf,
            "{v} settles at the common pressure Σ C p0 / Σ C = {p_inf}: {}",
            last(&r, v)
        );
    }
}

#[test]
fn rc_charging_of_a_volume_is_exponential_with_tau_r_v_over_k() {
    // a 20 cm³ volume charged from 100 bar through R = 1e11 Pa·s/m³: p = P (1 − e^(−t/τ)), τ = R V/K
    let json = format!(
        r#"{{ "format": "kirchhoff/1", "name": "rc", {FLUID},
      "components": {{
        "src": {{ "type": "hydraulic.PressureSource", "params": {{ "p": "100 bar" }} }},
        "r":   {{ "type": "hydraulic.LaminarResistance", "params": {{ "R": 1e11 }} }},
        "v":   {{ "type": "hydraulic.Volume", "params": {{ "V": "20 cm^3" }} }}
      }},
      "connections": [["src.port", "r.a"], ["r.b", "v.port"]]
    }}"#
    );
    let tau = 1e11 * 2e-5 / K;
    let r = run(&json, 6.0 * tau, &["v.p", "r.q"]);
    let mut worst: f64 = 0.0;
    for (k, &t) in r.time.iter().enumerate() {
        let p = 100e5 * (1.0 - (-t / tau).exp());
        worst = worst.max((r.column("v.p").unwrap()[k] - p).abs() / 100e5);
        let q = (100e5 - r.column("v.p").unwrap()[k]) / 1e11;
        assert!(
            (r.column("r.q").unwrap()[k] - q).abs() <= 1e-9 * 1e-4,
            "the charging flow is (P − p)/R"
        );
    }
    println!("RC charging: worst deviation {worst:.3e} of P");
    assert!(
        worst < 1e-6,
        "p(t) = P (1 − exp(−t/τ)) with τ = R·V/K = {tau:.4e} s: deviation {worst:.3e} of P"
    );
}

/// Mixture specific volume per unit reference volume (docs/theory/hydraulic_elements.md §Volume).
fn mixture_v(p_gauge: f64, x0: f64, n: f64) -> f64 {
    let p_abs = p_gauge + P_ATM;
    (1.0 - x0) * (-(p_abs - P_ATM) / K).exp() + x0 * (P_ATM / p_abs).powf(1.0 / n)
}

#[test]
fn entrained_air_softens_the_volume_as_the_mixture_law_says() {
    // 1 % free air at atmospheric pressure, isothermal bubbles: a constant 2 cm³/s into a 10 cm³
    // volume. The volume taken in up to pressure p is V·ln(v(0)/v(p)), v the mixture's specific
    // volume, so q·t = V·ln(v(0)/v(p(t))) at every instant.
    let json = r#"{ "format": "kirchhoff/1", "name": "air",
      "fluids": { "aerated": { "density": "1050 kg/m^3", "bulk_modulus": "1.5 GPa", "viscosity": "10 mPa*s",
                               "air_fraction": 0.01, "air_n": 1.0 } },
      "components": {
        "pump": { "type": "hydraulic.FlowSource", "params": { "q": "2 cm^3/s" } },
        "v":    { "type": "hydraulic.Volume", "params": { "V": "10 cm^3" } }
      },
      "connections": [["pump.port", "v.port"]]
    }"#;
    let r = run(json, 0.1, &["v.p"]);
    let (q, vol, x0) = (2e-6, 1e-5, 0.01);
    let mut worst: f64 = 0.0;
    for (k, &t) in r.time.iter().enumerate().skip(1) {
        let p = r.column("v.p").unwrap()[k];
        let taken = vol * (mixture_v(0.0, x0, 1.0) / mixture_v(p, x0, 1.0)).ln();
        worst = worst.max((taken - q * t).abs() / (q * t));
    }
    let (p_early, p_end) = (at(&r, "v.p", 0.02), last(&r, "v.p"));
    println!("entrained air: worst relative deviation {worst:.3e}, p(20 ms) = {p_early:.4e} Pa, p(0.1 s) = {p_end:.4e} Pa");
    assert!(
        worst < 1e-7,
        "the volume taken in follows V·ln(v(0)/v(p)): deviation {worst:.3e}"
    );
    // 0.04 cm³ (0.4 % of V) into the pure liquid would be 60 bar; here it only squeezes the bubbles
    // from 1 % to 0.6 %: p_abs ≈ p_atm/0.6, i.e. about 0.7 bar gauge
    assert!(
        p_early < 1e5 && p_early > 0.5e5,
        "the air bubbles take the first 0.4 %: {p_early}"
    );
    // once the air is squeezed out the liquid stiffness returns: p ≈ K·(ΔV/V − x0) = 150 bar
    assert!(
        (p_end / (K * (q * 0.1 / vol - x0)) - 1.0).abs() < 0.02,
        "then the liquid's K: {p_end}"
    );
}

const ACC_V: f64 = 2.5e-4;
const ACC_P0: f64 = 15e5;
const ACC_N: f64 = 1.4;

fn accumulator_model(table_t: &[f64], table_p: &[f64], r_inlet: f64) -> String {
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:e}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        r#"{{ "format": "kirchhoff/1", "name": "acc", {FLUID},
      "components": {{
        "p_in": {{ "type": "signal.Table", "params": {{ "time": [{}], "values": [{}] }} }},
        "src":  {{ "type": "hydraulic.PressureSource" }},
        "acc":  {{ "type": "hydraulic.GasAccumulator", "params": {{ "V_total": {ACC_V:e}, "p_precharge": {ACC_P0:e},
                   "n": {ACC_N}, "R_inlet": {r_inlet:e} }} }}
      }},
      "connections": [["p_in.y", "src.p_set"], ["src.port", "acc.port"]]
    }}"#,
        list(table_t),
        list(table_p)
    )
}

/// Liquid volume of the accumulator at gauge pressure p above precharge: p_abs·V_gas^n = const.
fn polytropic_liquid(p: f64) -> f64 {
    ACC_V * (1.0 - ((ACC_P0 + P_ATM) / (p + P_ATM)).powf(1.0 / ACC_N))
}

#[test]
fn accumulator_follows_the_polytropic_law_quasi_statically() {
    // a pressure staircase (20, 50, 49.95, 50.05, 80 bar and back below precharge to 10 bar), each
    // level held for 20 time constants R·C of the inlet; at the end of each plateau the liquid
    // volume is that of p_abs·V_gas^n = (p0 + p_atm)·V_total^n
    let levels = [20e5, 50e5, 49.95e5, 50.05e5, 80e5, 10e5];
    let hold = 0.25;
    let (mut tt, mut pp) = (vec![0.0], vec![levels[0]]);
    for (i, &p) in levels.iter().enumerate() {
        if i > 0 {
            tt.push(i as f64 * hold + 1e-3);
            pp.push(p);
        }
        tt.push((i + 1) as f64 * hold);
        pp.push(p);
    }
    // start at the first level's equilibrium
    let r_inlet = 1e8;
    let json = accumulator_model(&tt, &pp, r_inlet).replace(
        r#""R_inlet": 1e8 } }"#,
        &format!(
            r#""R_inlet": 1e8 }}, "init": {{ "V_liquid": {:e} }} }}"#,
            polytropic_liquid(levels[0])
        ),
    );
    let r = run_with(
        &json,
        levels.len() as f64 * hold,
        1500,
        (1e-10, 1e-12),
        &["acc.V_liquid", "acc.p_gas", "acc.p_liquid", "src.port.p"],
    );
    let mut worst: f64 = 0.0;
    let mut v_end = Vec::new();
    for (i, &p) in levels.iter().enumerate() {
        let t = (i + 1) as f64 * hold - 1e-4;
        let v = at(&r, "acc.V_liquid", t);
        v_end.push(v);
        if p > ACC_P0 {
            let expect = polytropic_liquid(p);
            worst = worst.max((v - expect).abs() / expect);
            let pg = at(&r, "acc.p_gas", t);
            let law =
                (pg + P_ATM) * (ACC_V - v).powf(ACC_N) / ((ACC_P0 + P_ATM) * ACC_V.powf(ACC_N));
            assert!(
                (law - 1.0).abs() < 1e-12,
                "p_gas,abs·V_gas^n is the precharge constant: {law}"
            );
        } else {
            // below precharge the bladder rests on its stop: only the stop's compliance takes liquid
            let k_stop = 1e6 * ACC_N * (ACC_P0 + P_ATM) / ACC_V;
            assert!(
                (v - (p - ACC_P0) / k_stop).abs() < 1e-6 * ACC_V,
                "below precharge V_liquid = (p − p0)/k_stop: {v}"
            );
            assert!(
                (at(&r, "acc.p_gas", t) - ACC_P0).abs() < 1e-6,
                "the gas stays at its precharge"
            );
        }
    }
    println!(
        "accumulator: worst relative deviation of V_liquid from the polytropic law {worst:.3e}"
    );
    assert!(
        worst < 1e-6,
        "quasi-static V_liquid(p) follows p_abs·V_gas^n = const to 1e-6: {worst:.3e}"
    );
    // small-signal capacitance from the two plateaus around 50 bar: V_gas/(n·p_abs)
    let cap = (v_end[3] - v_end[2]) / (levels[3] - levels[2]);
    let v50 = polytropic_liquid(50e5);
    let expected = (ACC_V - v50) / (ACC_N * (50e5 + P_ATM));
    println!("accumulator: capacitance {cap:.6e} vs V_gas/(n p_abs) = {expected:.6e}");
    assert!(
        (cap / expected - 1.0).abs() < 1e-5,
        "dV/dp at 50 bar equals V_gas/(n·p_abs): {cap:e} vs {expected:e}"
    );
}

#[test]
fn accumulator_capacitance_from_the_jacobian() {
    // at a constant source pressure, der(V_liquid) = (p_s − p_liquid(V))/R, so the Jacobian entry
    // ∂F/∂V_liquid = −1/(R·C) with C = V_gas/(n·p_abs)
    let r_inlet = 1e8;
    let dae = flatten(&accumulator_model(&[0.0, 1.0], &[50e5, 50e5], r_inlet));
    let i = dae
        .states
        .iter()
        .position(|s| s.name == "acc.V_liquid")
        .expect("V_liquid is a state");
    let mut y = dae.y0();
    let v = polytropic_liquid(50e5);
    y[i] = v;
    let mut regs = vec![0.0; dae.scratch_len()];
    let mut jac = vec![0.0; dae.jac.len()];
    let modes = dae.relations_now(0.0, &y, &dae.p, &mut regs);
    dae.jacobian(0.0, &y, &dae.p, Some(&modes), &mut regs, &mut jac);
    assert_eq!(
        dae.size(),
        1,
        "the accumulator charged through a resistance is one ODE: {:?}",
        dae.states.iter().map(|s| &s.name).collect::<Vec<_>>()
    );
    let dfdv = jac[dae
        .jac
        .iter()
        .position(|&(r, c, _)| r == i && c == i)
        .unwrap()];
    let cap = -1.0 / (r_inlet * dfdv);
    let expected = (ACC_V - v) / (ACC_N * (50e5 + P_ATM));
    assert!(
        (cap / expected - 1.0).abs() < 1e-12,
        "Jacobian capacitance {cap:e} equals V_gas/(n·p_abs) = {expected:e}"
    );
}

const A_PISTON: f64 = 2.29e-3;

#[test]
fn piston_chamber_balances_pressure_force_against_a_spring() {
    // 40 bar held in a chamber whose piston (0.2 kg) is held by a 2 MN/m spring and a damper:
    // at equilibrium x = p·A/k, the chamber volume is V_dead + A·x and the force A·p
    let json = format!(
        r#"{{ "format": "kirchhoff/1", "name": "chamber", {FLUID},
      "components": {{
        "ramp": {{ "type": "signal.Ramp", "params": {{ "height": 40e5, "duration": "20 ms" }} }},
        "src":  {{ "type": "hydraulic.PressureSource" }},
        "hose": {{ "type": "hydraulic.LaminarResistance", "params": {{ "R": 1e9 }} }},
        "ch":   {{ "type": "hydraulic.PistonChamber", "params": {{ "area": {A_PISTON}, "V_dead": "2 cm^3" }} }},
        "body": {{ "type": "translational.Fixed" }},
        "pist": {{ "type": "translational.Mass", "params": {{ "m": "0.2 kg" }} }},
        "spring": {{ "type": "translational.Spring", "params": {{ "k": "2 MN/m" }} }},
        "damp": {{ "type": "translational.Damper", "params": {{ "d": "2000 N*s/m" }} }}
      }},
      "connections": [["ramp.y", "src.p_set"], ["src.port", "hose.a"], ["hose.b", "ch.port"],
                      ["ch.housing", "body.flange", "spring.a", "damp.a"],
                      ["ch.piston", "pist.a"], ["pist.b", "spring.b", "damp.b"]]
    }}"#
    );
    let r = run(&json, 0.2, &["ch.p", "ch.V", "ch.f", "pist.x"]);
    let x = 40e5 * A_PISTON / 2e6;
    assert!(
        (last(&r, "pist.x") / x - 1.0).abs() < 1e-6,
        "x = p·A/k = {x}: {}",
        last(&r, "pist.x")
    );
    assert!(
        (last(&r, "ch.p") / 40e5 - 1.0).abs() < 1e-9,
        "the chamber holds the source pressure"
    );
    assert!(
        (last(&r, "ch.V") - (2e-6 + A_PISTON * last(&r, "pist.x"))).abs() < 1e-15,
        "V = V_dead + A·x"
    );
    assert!(
        (last(&r, "ch.f") / (40e5 * A_PISTON) - 1.0).abs() < 1e-9,
        "the fluid pushes the piston with A·p"
    );
}

#[test]
fn seal_rolls_the_piston_back_by_slip_force_over_stiffness() {
    // a caliper piston (54 mm) against a pad 0.5 mm away, its square-cut seal k = 2 MN/m slipping at
    // 200 N. 20 bar is ramped on, held, and ramped off. Apply: the seal deflects to
    // δ_max = F_s/k = 0.1 mm, then the piston slides through it to the pad, where
    // A·P = F_s + k_pad·(x − gap). Release: the seal sticks and pulls the piston back by δ_max.
    let (k, fs, k_pad, gap, p) = (2e6, 200.0, 5e7, 0.5e-3, 20e5);
    let json = format!(
        r#"{{ "format": "kirchhoff/1", "name": "rollback", {FLUID},
      "components": {{
        "cmd":  {{ "type": "signal.Table", "params": {{ "time": [0, 0.05, 0.15, 0.2, 0.3], "values": [0, {p}, {p}, 0, 0] }} }},
        "src":  {{ "type": "hydraulic.PressureSource" }},
        "hose": {{ "type": "hydraulic.LaminarResistance", "params": {{ "R": 1e9 }} }},
        "ch":   {{ "type": "hydraulic.PistonChamber", "params": {{ "area": {A_PISTON}, "V_dead": "2 cm^3" }} }},
        "seal": {{ "type": "hydraulic.DiaphragmSeal", "params": {{ "k": {k}, "d": 0, "slip_force": {fs} }} }},
        "body": {{ "type": "translational.Fixed" }},
        "pist": {{ "type": "translational.Mass", "params": {{ "m": "0.05 kg" }} }},
        "drag": {{ "type": "translational.Damper", "params": {{ "d": "400 N*s/m" }} }},
        "pad":  {{ "type": "translational.ElastoGap", "params": {{ "k": {k_pad}, "d": 3000 }} }},
        "disc": {{ "type": "translational.Fixed", "params": {{ "x0": {gap} }} }}
      }},
      "connections": [["cmd.y", "src.p_set"], ["src.port", "hose.a"], ["hose.b", "ch.port"],
                      ["ch.housing", "seal.housing", "body.flange", "drag.a"],
                      ["ch.piston", "pist.a", "seal.piston"], ["pist.b", "drag.b", "pad.a"], ["pad.b", "disc.flange"]]
    }}"#
    );
    let r = run_with(
        &json,
        0.3,
        600,
        (1e-9, 1e-12),
        &[
            "pist.x",
            "seal.deflection",
            "seal.mode",
            "seal.f_grip",
            "ch.p",
        ],
    );
    let x_hold = at(&r, "pist.x", 0.149);
    let x_contact = gap + (A_PISTON * p - fs) / k_pad;
    // (at rest against the pad the seal is at its slip limit: whether its mode reads sliding or
    // stuck there is immaterial, the grip is the slip force either way)
    assert!(
        (at(&r, "seal.f_grip", 0.149) / fs - 1.0).abs() < 1e-6,
        "the piston has slid through the seal to the pad: the grip is the slip force"
    );
    assert!(
        (at(&r, "seal.deflection", 0.149) / (fs / k) - 1.0).abs() < 1e-6,
        "the seal is deflected by F_s/k"
    );
    assert!(
        (x_hold / x_contact - 1.0).abs() < 1e-6,
        "held against the pad: A·P = F_s + k_pad·(x − gap), x = {x_contact}: {x_hold}"
    );
    let x_end = last(&r, "pist.x");
    let rollback = x_hold - x_end;
    println!("seal: held at {x_hold:.6e} m, released to {x_end:.6e} m, rollback {rollback:.6e} m (F_s/k = {:.6e})", fs / k);
    assert_eq!(
        last(&r, "seal.mode"),
        0.0,
        "released, the seal grips the piston again"
    );
    assert!(
        x_end < gap,
        "the piston has left the pad: running clearance {:.3e} m",
        gap - x_end
    );
    assert!(
        (rollback / (fs / k) - 1.0).abs() < 1e-6,
        "rollback = slip force / seal stiffness = {:e}: {rollback:e}",
        fs / k
    );
    assert!(
        last(&r, "seal.deflection").abs() < 1e-9 * fs / k,
        "the seal has relaxed"
    );
}

#[test]
fn orifice_steady_flow_is_cd_a_sqrt_2dp_over_rho() {
    // a constant flow forced through a 0.5 mm² orifice into a tank, both ways: at steady state the
    // pressure drop satisfies q = cd·A·sqrt(2|Δp|/ρ) (Δp ≈ 7.9 bar ≫ dp_transition = 1 kPa, where the
    // regularisation changes q by (dp_t/Δp)²/4 = 4e-7). The tank is at 10 bar, so that drawing
    // the flow back out leaves the volume at 2.1 bar: sucked below zero absolute pressure the
    // liquid would cavitate, and the run stops (issue 18.4)
    for q in [1.2e-5, -1.2e-5] {
        let json = format!(
            r#"{{ "format": "kirchhoff/1", "name": "orifice", {FLUID},
          "components": {{
            "pump": {{ "type": "hydraulic.FlowSource", "params": {{ "q": {q:e} }} }},
            "v":    {{ "type": "hydraulic.Volume", "params": {{ "V": "1 cm^3" }} }},
            "o":    {{ "type": "hydraulic.Orifice", "params": {{ "area": "0.5 mm^2", "cd": 0.62 }} }},
            "tank": {{ "type": "hydraulic.Tank", "params": {{ "p": "10 bar" }} }}
          }},
          "connections": [["pump.port", "v.port", "o.a"], ["o.b", "tank.port"]]
        }}"#
        );
        let r = run(&json, 0.05, &["o.q", "o.dp"]);
        let (qo, dp) = (last(&r, "o.q"), last(&r, "o.dp"));
        let law = dp.signum() * 0.62 * 0.5e-6 * (2.0 * dp.abs() / RHO).sqrt();
        println!("orifice: q = {qo:e}, Δp = {dp:e}, law {law:e}");
        assert!(
            (qo / q - 1.0).abs() < 1e-9,
            "at steady state the orifice passes the pumped flow"
        );
        assert!(
            (qo / law - 1.0).abs() < 1e-6,
            "q = cd·A·sqrt(2Δp/ρ) with the flow's sign: {qo:e} vs {law:e}"
        );
    }
}

#[test]
fn a_pressure_source_on_a_volume_delivers_c_times_dp_dt() {
    // capacitance wired straight to a prescribed pressure (no resistance): the volume's pressure is
    // the ramp, and the source delivers q = (V/K)·dp/dt = 2e-5/1.5e9 · 1e9 Pa/s = 13.3 cm³/s
    let json = format!(
        r#"{{ "format": "kirchhoff/1", "name": "c_on_source", {FLUID},
      "components": {{
        "ramp": {{ "type": "signal.Ramp", "params": {{ "height": "100 bar", "duration": "10 ms" }} }},
        "src":  {{ "type": "hydraulic.PressureSource" }},
        "v":    {{ "type": "hydraulic.Volume", "params": {{ "V": "20 cm^3" }} }}
      }},
      "connections": [["ramp.y", "src.p_set"], ["src.port", "v.port"]]
    }}"#
    );
    let r = run(&json, 0.008, &["v.p", "src.port.q"]);
    for (k, &t) in r.time.iter().enumerate() {
        assert!(
            (r.column("v.p").unwrap()[k] - 1e9 * t).abs() < 1e-6,
            "the volume follows the source"
        );
        let q = -2e-5 / K * 1e9;
        assert!(
            (r.column("src.port.q").unwrap()[k] / q - 1.0).abs() < 1e-9,
            "delivered flow C·dp/dt at t = {t}"
        );
    }
}

#[test]
fn an_accumulator_without_inlet_loss_shares_its_node_with_a_volume() {
    // capacitance–capacitance adjacency: a volume and an accumulator (no inlet resistance) on one
    // node, filled by a constant 50 cm³/s from 20 bar. The pumped volume splits into the liquid
    // compression (V/K)·Δp and the accumulator's liquid, at one common pressure p:
    // q·t = (V/K)·(p − p₀) + V_liquid(p) − V_liquid(p₀), V_liquid from the polytropic law.
    let v_l0 = polytropic_liquid(20e5);
    let json = format!(
        r#"{{ "format": "kirchhoff/1", "name": "cc", {FLUID},
      "components": {{
        "pump": {{ "type": "hydraulic.FlowSource", "params": {{ "q": "50 cm^3/s" }} }},
        "v":    {{ "type": "hydraulic.Volume", "params": {{ "V": "30 cm^3" }}, "init": {{ "p": "20 bar" }} }},
        "acc":  {{ "type": "hydraulic.GasAccumulator", "params": {{ "V_total": {ACC_V:e}, "p_precharge": {ACC_P0:e}, "n": {ACC_N} }},
                   "init": {{ "V_liquid": {v_l0:e} }} }}
      }},
      "connections": [["pump.port", "v.port", "acc.port"]]
    }}"#
    );
    let r = run(&json, 1.0, &["v.p", "acc.V_liquid", "acc.p_liquid"]);
    // rows between solver steps are interpolated, which satisfies the nonlinear node constraint
    // only to the interpolation error; the last row (t_end, a step end) is the solver's own state
    let balance = |k: usize| {
        let p = r.column("v.p").unwrap()[k];
        let v_l = r.column("acc.V_liquid").unwrap()[k];
        let node = (r.column("acc.p_liquid").unwrap()[k] - p).abs() / p;
        let taken = 3e-5 / K * (p - 20e5) + v_l - v_l0;
        let stored = (taken - 5e-5 * r.time[k]).abs() / 5e-5;
        let law = (v_l - polytropic_liquid(p)).abs() / v_l;
        (node, stored, law)
    };
    let worst = (0..r.time.len())
        .map(balance)
        .fold((0.0f64, 0.0f64, 0.0f64), |a, b| {
            (a.0.max(b.0), a.1.max(b.1), a.2.max(b.2))
        });
    let end = balance(r.time.len() - 1);
    println!("volume + accumulator on one node: worst over rows {worst:?}, at t_end {end:?}");
    // (the accumulator's liquid volume is here set by the node constraint, not integrated, so the
    // balance holds to the integration tolerance rather than to round-off)
    assert!(
        end.0 < 1e-10 && worst.0 < 1e-6,
        "one node, one pressure: {end:?} / {worst:?}"
    );
    assert!(
        end.1 < 1e-8 && worst.1 < 1e-6,
        "the pumped volume is stored in the liquid and the gas bag: {end:?} / {worst:?}"
    );
    assert!(
        end.2 < 1e-10,
        "the accumulator stays on its polytropic curve: {end:?}"
    );
    assert!(
        last(&r, "v.p") > 30e5,
        "the node has charged well above the start: {}",
        last(&r, "v.p")
    );
}

#[test]
fn a_seal_with_its_pressure_face_rolls_back_further() {
    // the same caliper with the seal's face (10 mm² effective) on the chamber pressure: sliding
    // holds k·δ − A_eff·p at the slip force, so at 20 bar δ = (F_s + A_eff·P)/k = 0.11 mm, and the
    // release returns the piston by that much
    let (k, fs, a_eff, k_pad, gap, p) = (2e6, 200.0, 1e-5, 5e7, 0.5e-3, 20e5);
    let json = format!(
        r#"{{ "format": "kirchhoff/1", "name": "rollback_face", {FLUID},
      "components": {{
        "cmd":  {{ "type": "signal.Table", "params": {{ "time": [0, 0.05, 0.15, 0.2, 0.3], "values": [0, {p}, {p}, 0, 0] }} }},
        "src":  {{ "type": "hydraulic.PressureSource" }},
        "hose": {{ "type": "hydraulic.LaminarResistance", "params": {{ "R": 1e9 }} }},
        "ch":   {{ "type": "hydraulic.PistonChamber", "params": {{ "area": {A_PISTON}, "V_dead": "2 cm^3" }} }},
        "seal": {{ "type": "hydraulic.DiaphragmSeal", "params": {{ "k": {k}, "d": 0, "slip_force": {fs}, "area_eff": {a_eff} }} }},
        "body": {{ "type": "translational.Fixed" }},
        "pist": {{ "type": "translational.Mass", "params": {{ "m": "0.05 kg" }} }},
        "drag": {{ "type": "translational.Damper", "params": {{ "d": "400 N*s/m" }} }},
        "pad":  {{ "type": "translational.ElastoGap", "params": {{ "k": {k_pad}, "d": 3000 }} }},
        "disc": {{ "type": "translational.Fixed", "params": {{ "x0": {gap} }} }}
      }},
      "connections": [["cmd.y", "src.p_set"], ["src.port", "hose.a"], ["hose.b", "ch.port", "seal.port"],
                      ["ch.housing", "seal.housing", "body.flange", "drag.a"],
                      ["ch.piston", "pist.a", "seal.piston"], ["pist.b", "drag.b", "pad.a"], ["pad.b", "disc.flange"]]
    }}"#
    );
    let r = run_with(
        &json,
        0.3,
        600,
        (1e-9, 1e-12),
        &["pist.x", "seal.deflection", "seal.mode", "seal.f_grip"],
    );
    let delta = (fs + a_eff * p) / k;
    assert!(
        (at(&r, "seal.deflection", 0.149) / delta - 1.0).abs() < 1e-6,
        "the face pressure deflects the seal further: δ = (F_s + A_eff·P)/k"
    );
    assert!(
        (at(&r, "seal.f_grip", 0.149) / fs - 1.0).abs() < 1e-6,
        "the piston has slid to the pad: the lip grips at the slip force"
    );
    let rollback = at(&r, "pist.x", 0.149) - last(&r, "pist.x");
    println!("seal with face: rollback {rollback:.6e} m, (F_s + A_eff P)/k = {delta:.6e} m");
    assert_eq!(last(&r, "seal.mode"), 0.0, "stuck again after the release");
    // (while the pad still holds the piston, the first part of the pressure drop lets the lip slide
    // back by A_eff·Δp/k before the piston follows: the rollback is short by ~4e-6 of δ here)
    assert!(
        (rollback / delta - 1.0).abs() < 2e-5,
        "rollback (F_s + A_eff·P)/k = {delta:e}: {rollback:e}"
    );
}
