//! The sinou2006 aircraft-brake whirl model (models/brakes/sinou_whirl.json):
//! static equilibrium under pressure against a hand solution, whirl from mode
//! coupling at constant μ near 25 Hz, its Hopf point, the μ–pressure
//! stability map (the paper's Fig. 27), the effect of torque-plate damping
//! (its Figs. 35–42), of the offset angle (Figs. 31–34) and of the torque-plate
//! stiffness (Figs. 43–46), with the mechanism behind the trends that differ
//! from the paper. The paper publishes normalised parameters only; the
//! model's values and the comparison with the paper are in
//! docs/models/sinou_whirl.md.

use crate::common;

use std::f64::consts::PI;

use common::brake::{equilibrium_of, load_dae, modes_of, param, value};
use kirchhoff::analysis::{
    equilibrium, linearize, modes, params_with, refine_hopf, sweep_line, EquilibriumOptions, Mode,
};
use kirchhoff::flatten::Dae;

const MODEL: &str = "models/brakes/sinou_whirl.json";
/// The whirl band of the paper (instability observed at 24–28 Hz, predicted near 25 Hz).
const WHIRL: std::ops::RangeInclusive<f64> = 20.0..=30.0;

fn load(overrides: &[(&str, f64)]) -> Dae {
    load_dae(MODEL, overrides)
}

fn unstable_in(ms: &[Mode], band: std::ops::RangeInclusive<f64>) -> Vec<&Mode> {
    ms.iter()
        .filter(|m| !m.stable && band.contains(&m.freq_hz))
        .collect()
}

/// Modes at the equilibrium for the parameter values `over` (names of `dae`'s parameters).
fn modes_with(dae: &Dae, over: &[(&str, f64)]) -> Vec<Mode> {
    let names: Vec<String> = over.iter().map(|(n, _)| n.to_string()).collect();
    let vals: Vec<f64> = over.iter().map(|(_, v)| *v).collect();
    let pv = params_with(dae, &names, &vals).expect("the parameters exist");
    let eq = equilibrium(dae, &pv, &dae.y0(), &EquilibriumOptions::default())
        .expect("the brake has a static equilibrium under pressure");
    modes(&linearize(dae, 0.0, &eq.y, &pv, None).expect("linearises")).expect("eigenvalues")
}

/// First μ in [0.1, μ_max] at which a whirl-band mode (20–30 Hz) is unstable, whatever the other
/// modes do (the system-level `refine_hopf` would stop at an earlier instability of another
/// mode): a scan in steps of 0.05, then bisection to 1e-4. `None` if the whirl stays stable.
fn whirl_onset(dae: &Dae, over: &[(&str, f64)], mu_max: f64) -> Option<f64> {
    let whirls = |mu: f64| {
        let mut o = over.to_vec();
        o.push(("mu", mu));
        !unstable_in(&modes_with(dae, &o), WHIRL).is_empty()
    };
    let mut lo = 0.1;
    assert!(!whirls(lo), "no whirl at μ = 0.1 ({over:?})");
    let mut hi = lo;
    while !whirls(hi) {
        lo = hi;
        hi += 0.05;
        if hi > mu_max + 1e-12 {
            return None;
        }
    }
    while hi - lo > 1e-4 {
        let mid = 0.5 * (lo + hi);
        if whirls(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

#[test]
fn static_equilibrium_under_pressure_matches_the_hand_solution() {
    // α = 0 and d_e = 0: the rod takes the brake torque as a pure tangential spring, the faces
    // stay parallel, and the normal direction is one scalar equation in the compression d:
    // P·A_p = K_hyd·x_s + F_N(d), F_N(d) = K_rr·x_r, d = x_s − x_r,
    // F_N(d) = A2·(K1·d + K2·d² + K3·d³)  ⇒  F_N(d)·(1 + K_hyd/K_rr) + K_hyd·d = P·A_p.
    let dae = load(&[("alpha", 0.0), ("d_e", 0.0), ("P", 6e6), ("mu", 0.6)]);
    let p = |n| param(&dae, n);
    let (ri, re) = (p("Ri"), p("Re"));
    let area = |k: i32| PI * (re.powi(k) - ri.powi(k));
    let (k1, k2, k3) = (p("K1"), p("K2"), p("K3"));
    let stress = |d: f64| k1 * d + k2 * d * d + k3 * d * d * d;
    let dstress = |d: f64| k1 + 2.0 * k2 * d + 3.0 * k3 * d * d;
    let (k_hyd, k_rr, f_hyd) = (p("K_hyd"), p("K_rr"), p("P") * p("A_p"));
    let g = |d: f64| area(2) * stress(d) * (1.0 + k_hyd / k_rr) + k_hyd * d - f_hyd;
    let dg = |d: f64| area(2) * dstress(d) * (1.0 + k_hyd / k_rr) + k_hyd;
    let mut d = 0.0;
    for _ in 0..50 {
        d -= g(d) / dg(d);
    }
    assert!(g(d).abs() < 1e-6 * f_hyd, "scalar Newton converged");
    let f_n = area(2) * stress(d);
    let (x_r, x_s) = (f_n / k_rr, f_n / k_rr + d);
    // the brake torque μ·∫N·r dA = μ·(2A3/3)·σ(d) with uniform stress, taken by the rod K·R_e²
    let torque = p("mu") * 2.0 * area(3) / 3.0 * stress(d);
    let phi_s = torque / (p("K_rod") * p("R_e").powi(2));

    let y = equilibrium_of(&dae);
    for (name, expect, why) in [
        (
            "xs.x",
            x_s,
            "stator position: hydraulic force balanced by the cubic stack and K_hyd",
        ),
        (
            "xr.x",
            x_r,
            "rotor position: the stack force carried by the torque plate K_rr",
        ),
        ("contact.F_N", f_n, "normal force A2·σ(d)"),
        ("contact.T_brake", torque, "brake torque μ·(2A3/3)·σ(d)"),
        (
            "phis.phi",
            phi_s,
            "housing torsion: the brake torque on the rod's K_rod·R_e²",
        ),
    ] {
        let got = value(&dae, name, &y);
        assert!(
            (got - expect).abs() <= 1e-7 * expect.abs(),
            "{name} = {got}, hand solution {expect}: {why}"
        );
    }
    for name in ["ths.phi", "pss.phi", "thr.phi", "psr.phi", "ya.x", "za.x"] {
        let got = value(&dae, name, &y);
        assert!(
            got.abs() < 1e-12,
            "{name} = {got}: with α = 0 and d_e = 0 nothing tilts or bends the brake"
        );
    }
    // at the nominal point (α ≠ 0, rod moments tilt the brake) the faces stay in full contact,
    // the closed forms' assumption: d > Re·√(a² + b²) with a, b the relative tilts
    let nominal = load(&[]);
    let yn = equilibrium_of(&nominal);
    let v = |n| value(&nominal, n, &yn);
    let (a, b) = (v("ths.phi") - v("thr.phi"), v("pss.phi") - v("psr.phi"));
    assert!(
        v("contact.d") > 5.0 * re * a.hypot(b),
        "full contact at the nominal equilibrium: d = {}, Re·ρ = {}",
        v("contact.d"),
        re * a.hypot(b)
    );
    // the stack is in the stiffening range of the cubic law at the nominal pressure
    assert!(
        3.0 * k3 * d * d > k1,
        "at 6 MPa the cubic term dominates the tangent stack stiffness (d = {d})"
    );
}

#[test]
fn whirl_appears_near_25_hz_from_the_coalescence_of_two_modes() {
    let dae = load(&[]);
    let names = vec!["mu".to_string()];
    let mus: Vec<f64> = (0..=20).map(|i| i as f64 * 0.05).collect();
    let line = sweep_line(&dae, &names, &[], &mus, &dae.y0());
    let pts: Vec<_> = line
        .iter()
        .map(|p| p.as_ref().expect("every sweep point has an equilibrium"))
        .collect();
    // the two whirl-band modes at each μ (mode identity kept by the sweep's MAC tracking)
    let pair = |k: usize| -> Vec<&Mode> {
        let mut v: Vec<&Mode> = pts[k]
            .modes
            .iter()
            .filter(|m| WHIRL.contains(&m.freq_hz))
            .collect();
        v.sort_by(|a, b| a.freq_hz.total_cmp(&b.freq_hz));
        v
    };
    let p0 = pair(0);
    assert_eq!(p0.len(), 2, "two modes in the whirl band without friction");
    assert!(
        p0.iter().all(|m| m.stable) && p0[1].freq_hz - p0[0].freq_hz > 2.0,
        "without friction both are stable and apart: {:.2} and {:.2} Hz",
        p0[0].freq_hz,
        p0[1].freq_hz
    );
    let hopf = refine_hopf(&dae, "mu", &line, &dae.y0(), 1e-4);
    let first = hopf.first().expect("a Hopf point for 0 ≤ μ ≤ 1");
    assert!(
        first.to_unstable,
        "stable at low μ, unstable above: the first crossing destabilises"
    );
    assert!(
        WHIRL.contains(&first.freq_hz),
        "the Hopf point is the whirl mode near 25 Hz, got {:.2} Hz at μ = {:.4}",
        first.freq_hz,
        first.value
    );
    assert!(
        (0.2..0.8).contains(&first.value),
        "onset inside the swept μ range: {}",
        first.value
    );
    // approach and coalescence: the frequency gap of the pair closes monotonically with μ, and
    // at μ = 1 the two share one frequency (within the split left by unequal modal damping),
    // one growing, its partner more damped
    let gaps: Vec<f64> = (0..mus.len())
        .map(|k| {
            let p = pair(k);
            assert_eq!(p.len(), 2, "two whirl-band modes at μ = {}", mus[k]);
            p[1].freq_hz - p[0].freq_hz
        })
        .collect();
    assert!(
        gaps.windows(2).all(|w| w[1] <= w[0] + 1e-9),
        "the two whirl modes approach as μ grows: gaps {gaps:?}"
    );
    let last = pair(mus.len() - 1);
    assert!(
        gaps[mus.len() - 1] < 0.1 * gaps[0] && gaps[mus.len() - 1] < 0.02 * last[0].freq_hz,
        "merged frequencies at μ = 1: {:.3} and {:.3} Hz (gap {:.2} Hz at μ = 0)",
        last[0].freq_hz,
        last[1].freq_hz,
        gaps[0]
    );
    assert!(
        last.iter().any(|m| m.re > 0.0) && last.iter().any(|m| m.re < 0.0),
        "a flutter pair: one damping goes negative, its partner more positive"
    );
    // the growing mode is a wobble of the stack with the axle in both perpendicular planes
    // (the paper's whirl shape, its Figs. 8 and 20); a sweep keeps eigenvalues only, so the
    // shape comes from the modes at the last point
    let at_last = modes_with(&dae, &[("mu", mus[mus.len() - 1])]);
    let growing = at_last
        .iter()
        .find(|m| m.re > 0.0 && WHIRL.contains(&m.freq_hz))
        .expect("the whirl grows at the last μ");
    let share = |names: &[&str]| -> f64 {
        growing
            .participation
            .iter()
            .filter(|(n, _)| names.contains(&n.as_str()))
            .map(|(_, v)| v)
            .sum()
    };
    let (xy, xz) = (
        share(&["tha", "ths", "thr", "thb"]),
        share(&["psa", "pss", "psr", "psb"]),
    );
    assert!(
        xy > 0.25 && xz > 0.25,
        "whirl involves tilts in both planes: X–Y {xy:.2}, X–Z {xz:.2}"
    );
}

#[test]
fn mu_pressure_stability_map() {
    // coarse version of the paper's Fig. 27 (μ × P)
    let dae = load(&[]);
    let names = vec!["mu".to_string(), "P".to_string()];
    let at = |mu: f64, p: f64| {
        let pv = params_with(&dae, &names, &[mu, p]).unwrap();
        let eq = equilibrium(&dae, &pv, &dae.y0(), &EquilibriumOptions::default())
            .expect("equilibrium on the map");
        modes(&linearize(&dae, 0.0, &eq.y, &pv, None).unwrap()).unwrap()
    };
    for p in [0.5e6, 3e6, 6e6, 12e6] {
        let low = at(0.1, p);
        assert!(
            low.iter().all(|m| m.stable),
            "stable at low friction (μ = 0.1, P = {p} Pa)"
        );
        let w = at(0.8, p);
        assert!(
            !unstable_in(&w, WHIRL).is_empty(),
            "whirl unstable at μ = 0.8 for every pressure (P = {p} Pa)"
        );
    }
    // the whirl onset in μ at several pressures (Hopf points refined along μ)
    let onset = |p: f64| {
        let d = load(&[("P", p)]);
        let mus: Vec<f64> = (0..=8).map(|i| 0.3 + i as f64 * 0.05).collect();
        let line = sweep_line(&d, &["mu".to_string()], &[], &mus, &d.y0());
        let h = refine_hopf(&d, "mu", &line, &d.y0(), 1e-3);
        h.iter()
            .find(|h| h.to_unstable && WHIRL.contains(&h.freq_hz))
            .map(|h| h.value)
            .unwrap_or_else(|| panic!("a whirl Hopf point at P = {p}: {h:?}"))
    };
    let (lo, hi) = (onset(3e6), onset(12e6));
    // the paper finds the Hopf μ rising with pressure; here the ratio G/B of the friction
    // resultant to the tilt stiffness of the stack does not depend on the compression, so the
    // onset moves little, and slightly down (docs/models/sinou_whirl.md discusses the difference)
    assert!(
        hi < lo && lo - hi < 0.2 * lo,
        "whirl onset weakly dependent on pressure: μ_H = {lo:.4} at 3 MPa, {hi:.4} at 12 MPa"
    );
    // at low pressure another, higher-frequency instability appears before whirl (the paper's
    // low-pressure instability, its Figs. 29–30)
    let m = at(0.4, 0.5e6);
    assert!(
        unstable_in(&m, WHIRL).is_empty() && !unstable_in(&m, 100.0..=400.0).is_empty(),
        "at P = 0.5 MPa, μ = 0.4: no whirl but a higher-frequency instability"
    );
    let m = at(0.4, 6e6);
    assert!(
        m.iter().all(|m| m.stable),
        "that instability is gone at the nominal 6 MPa (μ = 0.4)"
    );
}

#[test]
fn torque_plate_damping_removes_whirl_and_destabilises_another_mode() {
    let whirl_undamped = modes_of(&load(&[("mu", 1.0), ("eta_tp", 0.0)]));
    let w = unstable_in(&whirl_undamped, WHIRL);
    assert!(
        !w.is_empty() && unstable_in(&whirl_undamped, 10.0..=20.0).is_empty(),
        "μ = 1, no torque-plate damping: whirl near 24 Hz and nothing unstable at 10–20 Hz"
    );
    let damped = modes_of(&load(&[("mu", 1.0), ("eta_tp", 1e5)]));
    assert!(
        unstable_in(&damped, WHIRL).is_empty(),
        "torque-plate damping removes the whirl instability (paper Figs. 35, 37)"
    );
    let other = unstable_in(&damped, 10.0..=20.0);
    assert!(
        !other.is_empty(),
        "…but the same damping destabilises a lower wobble mode (damping-induced instability, \
         paper Figs. 39–42)"
    );
    // stronger damping at high friction: an instability near 60 Hz absent without damping
    let high = modes_of(&load(&[("mu", 2.0), ("eta_tp", 4e5)]));
    let undamped_high = modes_of(&load(&[("mu", 2.0), ("eta_tp", 0.0)]));
    assert!(
        !unstable_in(&high, 40.0..=70.0).is_empty()
            && unstable_in(&undamped_high, 40.0..=70.0).is_empty(),
        "heavy torque-plate damping creates a 40–70 Hz instability that the undamped brake lacks"
    );
}

#[test]
fn annular_contact_without_rotor_port_needs_the_wheel_speed() {
    // rotor_phi unconnected and no w_rotor: the slip direction is unknown, an error naming it
    let netlist = r#"{
      "format": "kirchhoff/1",
      "components": {
        "s": { "type": "translational.Mass", "params": { "m": 1.0 } },
        "ts": { "type": "rotational.Inertia", "params": { "J": 1.0 } },
        "ps": { "type": "rotational.Inertia", "params": { "J": 1.0 } },
        "g": { "type": "translational.Fixed" },
        "gr": { "type": "rotational.Fixed" },
        "c": { "type": "brake.AnnularContact",
               "params": { "Ri": "0.1 m", "Re": "0.2 m", "K1": "1e9 N/m^3", "mu": 0.3 } }
      },
      "connections": [
        ["s.a", "c.stator_x"], ["ts.a", "c.stator_theta"], ["ps.a", "c.stator_psi"],
        ["g.flange", "c.rotor_x"], ["gr.flange", "c.rotor_theta", "c.rotor_psi"]
      ]
    }"#;
    let path = std::env::temp_dir().join(format!("annular_no_wrotor_{}.json", std::process::id()));
    std::fs::write(&path, netlist).unwrap();
    let err = kirchhoff::sim::load(&path).err().map(|e| e.to_string());
    std::fs::remove_file(&path).ok();
    let err = err.expect("a contact with no rotor spin and no w_rotor is refused");
    assert!(
        err.contains("w_rotor"),
        "the error names the missing parameter: {err}"
    );
}

#[test]
fn whirl_coupling_to_tilt_stiffness_ratio_does_not_depend_on_pressure() {
    // Why the whirl onset hardly moves with pressure (docs/models/sinou_whirl.md, "Mechanism"):
    // the friction resultant on the shafts and the tilt moment are both moments of the same
    // stress over the annulus, F_y = −μ·b·G, M_psi = b·B, and for parallel faces
    // G = (A3/3)·σ'(d), B = (A4/4)·σ'(d) with σ' the tangent of the cubic law, so
    // F_y/M_psi = −μ·4A3/(3A4) whatever the compression d (up to the ρ² terms of the tilted faces).
    for p in [1e6, 6e6, 20e6] {
        let dae = load(&[("P", p)]);
        let y = equilibrium_of(&dae);
        let par = |n| param(&dae, n);
        let (ri, re, mu) = (par("Ri"), par("Re"), par("mu"));
        let area = |k: i32| PI * (re.powi(k) - ri.powi(k));
        let expect = -mu * 4.0 * area(3) / (3.0 * area(4));
        let got = value(&dae, "contact.F_y", &y) / value(&dae, "contact.M_psi", &y);
        assert!(
            (got / expect - 1.0).abs() < 0.01,
            "P = {p} Pa: F_y/M_psi = {got}, −μ·4A3/(3A4) = {expect} (d = {} m)",
            value(&dae, "contact.d", &y)
        );
    }
    // consequence: the softer the stack relative to its supports, the more the onset depends on
    // pressure (the coupling μ·G grows with σ'), and it always falls; a stiff stack tends to the
    // rigid limit where the coupling is μ·(G/B)·(moment through the stack), pressure-free
    let dae = load(&[]);
    let falls: Vec<f64> = [0.1, 1.0, 10.0]
        .iter()
        .map(|&c| {
            let k = [
                ("K1", c * param(&dae, "K1")),
                ("K2", c * param(&dae, "K2")),
                ("K3", c * param(&dae, "K3")),
            ];
            let at = |p: f64| {
                let mut o = k.to_vec();
                o.push(("P", p));
                whirl_onset(&dae, &o, 1.5).unwrap_or_else(|| panic!("whirl at P = {p}, c = {c}"))
            };
            let (lo, hi) = (at(6e6), at(20e6));
            assert!(
                hi < lo,
                "stack ×{c}: the whirl onset falls with pressure, μ_H = {lo:.4} at 6 MPa, \
                 {hi:.4} at 20 MPa (paper Fig. 27: it rises — not reproduced, see the page)"
            );
            (lo - hi) / lo
        })
        .collect();
    assert!(
        falls[0] > falls[1] && falls[1] > falls[2] && falls[2] < 0.03,
        "the pressure effect fades as the stack stiffens towards the rigid limit: relative falls \
         of μ_H from 6 to 20 MPa {falls:?} for stack stiffness ×0.1, ×1, ×10"
    );
}

#[test]
fn whirl_does_not_restabilise_at_high_friction() {
    // paper Fig. 27: at low pressure the brake is stable, unstable, then stable again as μ grows;
    // here the contact adds μ·σ'(d) times a fixed circulatory matrix to a μ-independent
    // symmetric stiffness, so once the whirl pair has coalesced more friction only pushes the
    // pair further apart in damping (documented difference)
    let dae = load(&[]);
    for p in [1e6, 2e6] {
        let line: Vec<bool> = (1..=20)
            .map(|i| {
                let m = modes_with(&dae, &[("P", p), ("mu", 0.1 * i as f64)]);
                !unstable_in(&m, WHIRL).is_empty()
            })
            .collect();
        let first = line
            .iter()
            .position(|&u| u)
            .unwrap_or_else(|| panic!("whirl below μ = 2 at P = {p}"));
        assert!(
            line[first..].iter().all(|&u| u),
            "P = {p} Pa: once unstable (μ = {:.1}) the whirl stays unstable up to μ = 2: {line:?}",
            0.1 * (first + 1) as f64
        );
    }
}

#[test]
fn offset_angle_acts_through_the_housing_torsion_damper() {
    // The rod's housing torsion phi_s is held by the rod alone, so at whirl frequencies (far
    // below the 250 Hz torsion mode) it follows the rod's kinematics,
    // phi_s = (d_e·psi_s − tanα·(x_s + R_e·theta_s))/R_e, and the condensed rod stiffness (rank
    // one) vanishes: the rod acts on the whirl only by driving the housing damper c_phi, which
    // couples the two tilt planes through d_e·tanα (non-proportional damping, which lowers the
    // coalescence onset). Paper Figs. 31–34: larger α is worse. Here only a very small α (of the
    // sign of d_e) lowers μ_H, larger |α| delays whirl.
    let dae = load(&[]);
    let onset = |a: f64, c_phi: f64| {
        whirl_onset(&dae, &[("alpha", a), ("c_phi", c_phi)], 1.5)
            .unwrap_or_else(|| panic!("whirl below μ = 1.5 at α = {a}, c_phi = {c_phi}"))
    };
    let c0 = param(&dae, "c_phi");
    let h: Vec<f64> = [-0.1, 0.0, 0.05, 0.1, 0.2, 0.3]
        .iter()
        .map(|&a| onset(a, c0))
        .collect();
    assert!(
        h[2] < h[1],
        "a small offset angle α = 0.05 lowers the whirl onset ({:.4} < {:.4} at α = 0), as the \
         paper finds",
        h[2],
        h[1]
    );
    assert!(
        h[2] < h[3] && h[3] < h[4] && h[4] < h[5] && h[0] > h[1],
        "larger |α| delays whirl (unlike the paper): μ_H at α = −0.1, 0, 0.05, 0.1, 0.2, 0.3: {h:?}"
    );
    // without the housing damper the offset angle no longer matters to the whirl, and the
    // onset is much later: the α trend and the low onset both come from c_phi
    let free: Vec<f64> = [0.0, 0.1, 0.3].iter().map(|&a| onset(a, 0.0)).collect();
    let (min, max) = free
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, u), &v| (l.min(v), u.max(v)));
    assert!(
        (max - min) / min < 0.1 && min > 1.5 * h[2],
        "c_phi = 0: whirl onset {free:?} for α = 0, 0.1, 0.3 (nominal c_phi: {h:?})"
    );
}

#[test]
fn torque_plate_stiffness_moves_whirl_little() {
    // paper Figs. 43–46: whirl only in a window of backplate stiffness K_rr; here the whirl is a
    // tilt mode with no axial motion, and K_rr acts on the rotor's axial position only, so
    // softening or stiffening it never removes the whirl (documented difference)
    let dae = load(&[]);
    let ks = [1e7, 1e8, 3e8, 1e9, 3e9];
    let h: Vec<f64> = ks
        .iter()
        .map(|&k| {
            whirl_onset(&dae, &[("K_rr", k)], 1.5)
                .unwrap_or_else(|| panic!("whirl below μ = 1.5 at K_rr = {k}"))
        })
        .collect();
    assert!(
        h.windows(2).all(|w| w[1] <= w[0] + 1e-3) && (h[0] - h[4]) / h[4] < 0.15,
        "whirl at every K_rr from 1e7 to 3e9 N/m, onset μ_H {h:?} varying little and monotonically"
    );
    let m = modes_with(&dae, &[("mu", 1.0)]);
    let growing = unstable_in(&m, WHIRL);
    let axial: f64 = growing
        .first()
        .expect("the whirl is unstable at μ = 1")
        .participation
        .iter()
        .filter(|(n, _)| n == "xs" || n == "xr")
        .map(|(_, v)| v)
        .sum();
    assert!(
        axial < 0.01,
        "the whirl mode has almost no axial (stator/rotor x) motion: share {axial:.4}"
    );
}

#[test]
fn printed_rod_law_gives_the_papers_pressure_trend() {
    // models/brakes/sinou_whirl_printed_rod.json: the paper's eq. 15 as printed (BrakeRod law
    // `sinou`), whose housing torsion loads the stack axially and in tilt without the reverse
    // coupling — a pressure-independent circulatory term — with a soft stack. Against such a term
    // the contact stiffness k_c = σ'(d), which grows with pressure, is stabilising, so the
    // whirl onset passes through a minimum and then rises with pressure, as the paper's Fig. 27
    // (P/P_max > 0.2: rising Hopf point; lower pressure: smaller unstable zone)
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("models/brakes/sinou_whirl_printed_rod.json");
    let (_, dae) = kirchhoff::sim::load(&path).expect("the printed-law variant loads");
    let onset = |p: f64| {
        whirl_onset(&dae, &[("P", p)], 1.5)
            .unwrap_or_else(|| panic!("printed law: whirl below μ = 1.5 at P = {p}"))
    };
    let (low, mid, high) = (onset(3e6), onset(9e6), onset(20e6));
    assert!(
        low > mid && high > 1.3 * mid,
        "printed law: whirl onset μ_H = {low:.4}, {mid:.4}, {high:.4} at 3, 9, 20 MPa — a minimum, \
         then rising with pressure"
    );
    assert!(
        whirl_onset(&dae, &[("alpha", 0.0)], 1.5).is_none(),
        "printed law at α = 0 (where it equals the rod law): no whirl up to μ = 1.5, the whirl \
         comes from the law's sinα circulatory term"
    );
    // the same values with the conservative rod law: no whirl at all — the trend belongs to the
    // printed law, not to the parameter values
    let rod = format!(
        r#"{{ "format": "kirchhoff/1", "extends": {:?}, "name": "printed_values_rod_law",
             "components": {{ "rod": {{ "type": "brake.BrakeRod", "params": {{
               "K_rod": "=K_rod", "alpha": "=alpha", "R_e": "=R_e", "d_e": "=d_e",
               "law": "rod" }} }} }} }}"#,
        path.to_str().expect("utf-8 path")
    );
    let tmp = std::env::temp_dir().join(format!("sinou_printed_rod_{}.json", std::process::id()));
    std::fs::write(&tmp, rod).unwrap();
    let loaded = kirchhoff::sim::load(&tmp);
    std::fs::remove_file(&tmp).ok();
    let (_, conservative) = loaded.expect("the rod-law twin loads");
    for p in [3e6, 9e6] {
        assert!(
            whirl_onset(&conservative, &[("P", p)], 1.5).is_none(),
            "same values, conservative rod law: no whirl up to μ = 1.5 at P = {p}"
        );
    }
}
