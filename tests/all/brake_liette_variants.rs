//! The variants of the liette2009 caliper (models/brakes/liette_*.json, all
//! built with `extends` from liette_caliper.json) and the thesis's findings
//! about them: the hydraulic line models of its Table 1/2, the moving seal
//! against the diaphragm seal (§5.5, Fig. 22), the gas-bag accumulators
//! (§6.8, Table 9), the abutment with saturated Coulomb friction and
//! stick-slip at low speed (§5.9, Figs. 25–27), and the three-tier
//! sensitivity tables (Tables 4, 6, 7, 8).

use crate::common;

use common::brake::{column_sum, load_with, mean_and_p2p, modes_at, simulate_to};

const BASE: &str = "models/brakes/liette_caliper.json";
/// After the 50 ms delay and the 200 ms ramp: the vibratory part of T(t).
const T_SETTLED: f64 = 0.4;

/// The oscillatory modes (complex eigenvalues) and the real ones below 25 Hz.
fn split(modes: &[(f64, f64, bool)]) -> (Vec<f64>, Vec<f64>) {
    let osc = modes.iter().filter(|m| !m.2).map(|m| m.0).collect();
    let real = modes.iter().filter(|m| m.2).map(|m| m.0).collect();
    (osc, real)
}

/// Mean and peak-to-peak of T = tau_in + tau_out over `from..to` s.
fn torque(model: &str, overrides: &[(&str, f64)], from: f64, to: f64) -> (f64, f64) {
    let (m, dae) = load_with(model, overrides);
    let r = simulate_to(model, &m, &dae, to, &["contact_in.tau", "contact_out.tau"]);
    let t = column_sum(&r, "contact_in.tau", "contact_out.tau");
    mean_and_p2p(&r, &t, from, to)
}

#[test]
fn without_fluid_inertia_only_the_4_hz_mode_is_left() {
    // thesis §5.2: the 'Compressibility + Friction' line gives one resonance, ~4 Hz
    let (osc, real) = split(&modes_at(
        "models/brakes/liette_line_rcr.json",
        &[],
        T_SETTLED,
        0.5..25.0,
    ));
    assert!(
        osc.is_empty(),
        "no oscillatory mode below 25 Hz without fluid inertia: {osc:?}"
    );
    assert!(
        real.iter().any(|f| (3.0..5.0).contains(f)),
        "the caliper-creep mode near 4 Hz remains: {real:?}"
    );
}

#[test]
fn every_line_model_with_fluid_inertia_has_both_modes_near_the_most_complex_one() {
    // thesis §5.3–5.4 / Table 2: all inertia models have similar modes; the
    // simple f.d.f. model is nearly identical to the most complex one. The f.d.f.
    // kernels add real eigenvalues (their weighting-function time constants,
    // 14–16 Hz here), so the 2nd mode is the oscillatory one.
    let second = |model: &str| -> (f64, f64) {
        let m = modes_at(model, &[], T_SETTLED, 0.5..25.0);
        let (osc, real) = split(&m);
        assert_eq!(
            osc.len(),
            1,
            "{model}: one oscillatory mode below 25 Hz: {m:?}"
        );
        let creep = real
            .iter()
            .cloned()
            .filter(|f| (3.0..5.0).contains(f))
            .fold(f64::NAN, f64::max);
        (creep, osc[0])
    };
    let complex = second("models/brakes/liette_line_complex.json");
    for model in [
        BASE,
        "models/brakes/liette_line_ircir_fdf.json",
        "models/brakes/liette_line_distributed.json",
    ] {
        let (f1, f2) = second(model);
        assert!(
            (f1 - complex.0).abs() < 0.05 * complex.0,
            "{model}: 1st mode {f1} Hz within 5 % of the most complex line model's {} Hz",
            complex.0
        );
        assert!(
            (f2 - complex.1).abs() < 0.15 * complex.1,
            "{model}: 2nd mode {f2} Hz within 15 % of the most complex line model's {} Hz",
            complex.1
        );
    }
    let (_, fdf2) = second("models/brakes/liette_line_ircir_fdf.json");
    assert!(
        (fdf2 - complex.1).abs() < 0.01 * complex.1,
        "the thesis's pick, simple f.d.f., matches the most complex model's 2nd mode: {fdf2} vs {} Hz",
        complex.1
    );
}

/// Mean and peak-to-peak of the piston-side and caliper-side pad forces.
fn pad_forces(model: &str) -> ((f64, f64), (f64, f64)) {
    let (m, dae) = load_with(model, &[]);
    let r = simulate_to(model, &m, &dae, 1.0, &["contact_in.N", "contact_out.N"]);
    let n_pist = r.column("contact_in.N").unwrap().to_vec();
    let n_calp = r.column("contact_out.N").unwrap().to_vec();
    (
        mean_and_p2p(&r, &n_pist, T_SETTLED, 1.0),
        mean_and_p2p(&r, &n_calp, T_SETTLED, 1.0),
    )
}

#[test]
fn issue19_both_seals_give_equal_mean_pad_forces_and_the_piston_side_varies_more() {
    // thesis §5.5 / Fig. 22 (its higher mean N_pist with the diaphragm seal: see below)
    let ((pist_mean, pist_pp), (calp_mean, calp_pp)) =
        pad_forces("models/brakes/liette_moving_seal.json");
    println!("pad forces, moving seal: mean {pist_mean:.1} vs {calp_mean:.1} N, pp {pist_pp:.1} vs {calp_pp:.1} N");
    assert!(
        (pist_mean - calp_mean).abs() < 0.005 * calp_mean,
        "moving seal: the mean N_pist and N_calp are nearly identical (friction is internal to piston and caliper): {pist_mean} vs {calp_mean} N"
    );
    assert!(
        pist_pp > calp_pp,
        "moving seal: the vibratory part of N_pist is the larger: {pist_pp} vs {calp_pp} N"
    );
    let ((pist_mean, pist_pp), (calp_mean, calp_pp)) = pad_forces(BASE);
    println!("pad forces, diaphragm seal: mean {pist_mean:.1} vs {calp_mean:.1} N, pp {pist_pp:.1} vs {calp_pp:.1} N");
    // issue 19: time-weighted, the means are equal here too. The caliper's force balance
    // makes N_pist − N_calp its inertia plus the pin force k_pin·x + d_pin·v; over a window
    // its mean velocity and acceleration vanish and k_pin·x is a few newtons, so the mean
    // pad forces cannot differ by the 3 % a row average showed (event rows crowd where
    // the contact forces peak). The thesis's higher mean N_pist is not reproduced.
    assert!(
        (pist_mean - calp_mean).abs() < 0.005 * calp_mean && pist_pp > calp_pp,
        "diaphragm seal: equal mean pad forces (caliper force balance), the vibratory part of N_pist the larger: mean {pist_mean} vs {calp_mean}, pp {pist_pp} vs {calp_pp} N"
    );
}

/// The first time the chamber pressure reaches 90 % of p_max (40 bar).
fn rise_time(model: &str, t_end: f64) -> Option<f64> {
    let (m, dae) = load_with(model, &[]);
    let r = simulate_to(model, &m, &dae, t_end, &["chamber.p"]);
    let p = r.column("chamber.p").unwrap();
    r.time
        .iter()
        .zip(p)
        .find(|(_, p)| **p >= 0.9 * 40e5)
        .map(|(t, _)| *t)
}

#[test]
fn an_accumulator_at_the_chamber_kills_the_coupled_mode_halves_the_torque_variation_and_slows_the_apply(
) {
    // thesis §6.8 / Table 9: mode 2 drastically reduced, BTV down ~50 %, a time lag
    let (_, pp_base) = torque(BASE, &[], T_SETTLED, 1.0);
    let mut previous_pp = pp_base;
    for (model, size) in [
        ("models/brakes/liette_accumulator_025L.json", 0.25),
        ("models/brakes/liette_accumulator_050L.json", 0.5),
    ] {
        let m = modes_at(model, &[], 1.0, 0.5..25.0);
        let (osc, _) = split(&m);
        assert!(
            osc.iter().all(|f| *f < 10.0),
            "{size} L: the ~20 Hz coupled mode is gone (the gas bag's compliance is ~500x the chamber's): {m:?}"
        );
        let (_, pp) = torque(model, &[], T_SETTLED, 1.0);
        println!("{size} L accumulator: BTV pp {pp:.1} N·m vs {pp_base:.1} without");
        assert!(
            (0.3 * pp_base..0.65 * pp_base).contains(&pp) && pp < previous_pp,
            "{size} L: the torque variation after the ramp drops to about half, more with the larger bag: {pp} vs {pp_base} N·m without"
        );
        previous_pp = pp;
    }
    let base_rise = rise_time(BASE, 1.0).expect("the base model reaches 90 % of p_max");
    let acc_rise = rise_time("models/brakes/liette_accumulator_025L.json", 3.0);
    assert!(
        base_rise < 0.3 && acc_rise.is_some_and(|t| t > 3.0 * base_rise),
        "the accumulator slows the pressure build-up (pedal feel): 90 % of p_max at {base_rise} s without, {acc_rise:?} with 0.25 L"
    );
}

#[test]
fn stick_slip_of_the_pads_on_their_abutments_appears_only_at_low_disc_speed() {
    // thesis §5.9 / Fig. 27: "the stick-slip is indeed only present at low velocities"
    const MODEL: &str = "models/brakes/liette_abutment.json";
    let (m, dae) = load_with(MODEL, &[]);
    let r = simulate_to(
        MODEL,
        &m,
        &dae,
        1.75,
        &["rotor.w", "drag_in.mode", "drag_out.mode"],
    );
    let w = r.column("rotor.w").unwrap();
    // stick <-> slip transitions of both pads while the disc turns faster / slower than 8 rad/s
    let (mut fast, mut slow) = (0, 0);
    for mode in ["drag_in.mode", "drag_out.mode"] {
        let c = r.column(mode).unwrap();
        for k in 1..c.len() {
            if r.time[k] > T_SETTLED && (c[k] == 0.0) != (c[k - 1] == 0.0) && w[k] > 0.5 {
                if w[k] > 8.0 {
                    fast += 1;
                } else {
                    slow += 1;
                }
            }
        }
    }
    assert_eq!(fast, 0, "no sticking of the pads while the disc turns fast");
    assert!(
        slow >= 6,
        "repeated stick-slip cycles below 8 rad/s (the falling friction slope outweighs the abutment damping): {slow} transitions"
    );
}

#[test]
fn three_tier_sensitivity_tables() {
    // thesis §6.1: low/medium/high of each parameter; mean and peak-to-peak BTV
    // after the ramp, and the first two modes (|λ|/2π)
    let studies: [(&str, &str, [f64; 3]); 4] = [
        ("Table 4: DTV amplitude", "dtv", [10e-6, 20e-6, 40e-6]),
        ("Table 6: caliper stiffness", "k_calp", [75e6, 150e6, 300e6]),
        (
            "Table 7: piston stiffness",
            "k_pist",
            [100e6, 500e6, 2000e6],
        ),
        ("Table 8: elastic hose length", "L_hose", [0.25, 0.45, 0.9]),
    ];
    let mut pp_of = std::collections::HashMap::new();
    for (title, name, tiers) in studies {
        println!("{title} ({name})\n  tier     value        mean T [N·m]  pp T [N·m]  mode 1 [Hz]  mode 2 [Hz]");
        for (tier, value) in ["low", "medium", "high"].iter().zip(tiers) {
            let (mean, pp) = torque(BASE, &[(name, value)], T_SETTLED, 1.0);
            let m = modes_at(BASE, &[(name, value)], T_SETTLED, 0.5..40.0);
            let (osc, real) = split(&m);
            println!(
                "  {tier:<7}  {value:<11.4e}  {mean:>12.1}  {pp:>10.1}  {:>11.2}  {:>11.2}",
                real.first().copied().unwrap_or(f64::NAN),
                osc.first().copied().unwrap_or(f64::NAN)
            );
            pp_of.insert((name, *tier), pp);
        }
    }
    let rises = |name: &str| {
        pp_of[&(name, "low")] < pp_of[&(name, "medium")]
            && pp_of[&(name, "medium")] < pp_of[&(name, "high")]
    };
    assert!(rises("dtv"), "Table 4: BTV grows with the DTV amplitude");
    assert!(
        rises("k_calp"),
        "Table 6: a higher caliper stiffness generated a higher BTV"
    );
    assert!(
        rises("k_pist"),
        "Table 7: a higher piston stiffness generated a higher BTV"
    );
}

#[test]
fn the_tutorial_variant_does_what_the_guide_says() {
    // docs/guide.md §15: a 0.9 m hose and a 0.1 L accumulator on the liette caliper
    const MODEL: &str = "models/examples/caliper_tutorial.json";
    let (_, pp_base) = torque(BASE, &[], T_SETTLED, 1.0);
    let (_, pp_long_hose) = torque(BASE, &[("L_hose", 0.9)], T_SETTLED, 1.0);
    let (_, pp) = torque(MODEL, &[], T_SETTLED, 1.0);
    println!("tutorial: BTV pp {pp:.1}, base {pp_base:.1}, 0.9 m hose {pp_long_hose:.1} N·m");
    assert!(
        pp < 0.6 * pp_base && pp < pp_long_hose,
        "the accumulator brings the torque variation well below the base's and the long hose's: {pp} vs {pp_base} and {pp_long_hose} N·m"
    );
    let m = modes_at(MODEL, &[], 1.0, 0.5..40.0);
    assert!(
        m.iter().all(|(_, _, real)| *real),
        "no oscillatory mode below 40 Hz is left with the gas bag: {m:?}"
    );
    let (base_rise, rise) = (rise_time(BASE, 1.0), rise_time(MODEL, 1.0));
    assert!(
        matches!((base_rise, rise), (Some(b), Some(r)) if r > b + 0.03 && r < 0.5),
        "the small accumulator delays the pressure build-up a little: 90 % at {base_rise:?} s without, {rise:?} s with"
    );
}

/// The caliper applied on a standing disc has the static equilibrium the rolling model
/// lacks (its disc decelerates, its DTV turns): found from the transient's state at 0.4 s,
/// where the pads have closed their gaps and the seal slips, by the CLI as a user runs it.
/// Statics by hand: the chamber at p_max = 40 bar, each pad pressed by p_max·A_piston less
/// the seal's slip force 200 N (A_piston = π·(27 mm)²: 9160.9 − 200 = 8960.9 N), the two
/// pads differing by the guide pins' spring force only. Its modes there are the two below
/// 25 Hz of the thesis: a real one near 4 Hz and the ≈ 20 Hz coupled one, the latter as the
/// rolling model has it at 0.4 s.
#[test]
fn the_standing_caliper_finds_its_static_equilibrium_and_two_modes_below_25_hz() {
    let model = "models/brakes/liette_caliper_static.json";
    let run = common::binary::kirchhoff(&["equilibrium", model, "--from-time", "0.4", "--json"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let eq: serde_json::Value = serde_json::from_str(&run.stdout).expect("JSON");
    let v = |n: &str| {
        eq["values"][n]
            .as_f64()
            .unwrap_or_else(|| panic!("{n} in {eq}"))
    };
    let a_piston = std::f64::consts::PI * 0.027f64.powi(2);
    let clamp = 40e5 * a_piston - 200.0;
    assert!(eq["converged"].as_bool() == Some(true));
    assert!(
        (v("chamber.p") - 40e5).abs() < 1e-3,
        "no flow at equilibrium: the chamber at the master's 40 bar, {} Pa",
        v("chamber.p")
    );
    assert!(
        (v("contact_in.N") - clamp).abs() < 1e-6 * clamp,
        "inner pad: p·A − F_slip = {clamp:.3} N, got {}",
        v("contact_in.N")
    );
    let pins = 2e3 * v("caliper.x").abs();
    assert!(
        ((v("contact_in.N") - v("contact_out.N")).abs() - pins).abs() < 1e-6 * clamp,
        "the pads differ by the pin spring's force {pins:.4} N: {} vs {}",
        v("contact_in.N"),
        v("contact_out.N")
    );
    let run = common::binary::kirchhoff(&["modes", model, "--from-time", "0.4", "--json"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let ms: serde_json::Value = serde_json::from_str(&run.stdout).expect("JSON");
    let below_25: Vec<(f64, bool)> = ms["modes"]
        .as_array()
        .expect("modes")
        .iter()
        .map(|m| {
            let (re, im) = (m["re"].as_f64().unwrap(), m["im"].as_f64().unwrap());
            (re.hypot(im) / (2.0 * std::f64::consts::PI), im == 0.0)
        })
        .filter(|(f, _)| (0.5..25.0).contains(f))
        .collect();
    let osc: Vec<(f64, bool)> = below_25.iter().copied().filter(|m| !m.1).collect();
    let real: Vec<(f64, bool)> = below_25.iter().copied().filter(|m| m.1).collect();
    assert!(
        real.iter().any(|m| (3.0..5.0).contains(&m.0)),
        "a real mode near 4 Hz: {below_25:?}"
    );
    assert_eq!(
        osc.len(),
        1,
        "one oscillatory mode below 25 Hz: {below_25:?}"
    );
    let rolling = split(&modes_at(BASE, &[], T_SETTLED, 0.5..25.0)).0;
    assert!(
        rolling
            .iter()
            .any(|f| (f - osc[0].0).abs() < 0.15 * osc[0].0),
        "the standing caliper's coupled mode {:.2} Hz is the rolling one's at 0.4 s ({rolling:?})",
        osc[0].0
    );
}
