//! # kirchhoff-sim — the typed simulation library
//!
//! Pipeline position: after flattening and analysis, before the shells. The CLI, the Python
//! package and (issue 16) an FMU are thin shells over it: they turn their own input
//! (flags, keywords, FMI calls) into a [`SimRequest`] and print or convert a [`SimResult`].
//!
//! * [`system`]: the hybrid runtime — [`system::ModelSystem`], the
//!   [`kirchhoff_solve::DaeSystem`] over a flattened [`Dae`] with relations frozen between
//!   events, zero-crossing hysteresis and event iteration of the discrete variables;
//! * [`SimRequest`] → [`SimOptions`]: settings with the model's experiment as fallback, each
//!   checked, with errors naming the setting or the model's JSON path;
//! * [`simulate`] / [`simulate_from`]: a transient to [`SimResult`] (time, columns, units,
//!   solver statistics, events), or a [`SimError`] that keeps the failure time and the rows
//!   computed before it;
//! * [`resolve_overrides`]: parameter overrides given as numbers or as text with units.
//!
//! * [`sweep`]: modes over one or two swept parameters, each point's equilibrium found by
//!   continuation or from its own transient's state;
//! * [`orbit`]: periodic orbits (limit cycles) by shooting, started from a settled transient
//!   or from the cycle predicted at a Hopf point, with one period of chosen variables;
//! * [`check`]: what `simulate` would refuse, found without running, and the system's size;
//! * [`equations_text`]: the flattened and simplified equations as text;
//! * [`stats`]: time-weighted statistics of a result over a window (trapezoid rule on the
//!   actual time stamps, event rows as left/right limits), `kirchhoff metrics`' and the tests'.
//!
//! No argument parsing and no printing live here.
// Errors carry their location and what was expected in the user's terms; they are built once,
// on the way out, so their size does not matter.
#![allow(clippy::result_large_err)]

mod check;
mod error;
mod library;
mod options;
pub mod orbit;
mod point;
mod run;
pub mod stats;
mod sweep;
pub mod system;

use std::path::Path;

use kirchhoff_flatten::Dae;
use kirchhoff_netlist::Model;

pub use check::{check, CheckReport, UserComponent};
pub use error::{Origin, Setting, SimError};
pub use library::{component_json, library_json};
pub use options::{
    check_output_names, resolve_overrides, InitialMode, ParamValue, SimOptions, SimRequest, Solver,
};
pub use point::{state_at, variable_values};
pub use run::{simulate, simulate_from, start_state, SimResult};
pub use stats::{per_revolution, window_stats, Revolution, StatsError, WindowStats};
pub use sweep::{design_points, sweep, SweepLines, SweepStarts};

/// Load a netlist file and flatten it.
pub fn load(path: &Path) -> Result<(Model, Dae), SimError> {
    let model = kirchhoff_netlist::load_file(path)?;
    let dae = kirchhoff_flatten::flatten(&model)?;
    Ok((model, dae))
}

/// The text of `kirchhoff equations`.
pub fn equations_text(dae: &Dae, raw_only: bool) -> String {
    let raw = dae.printed_raw();
    let mut s = String::new();
    s.push_str(&format!(
        "# flattened system ({} equations, as the components and connections emit them)\n",
        raw.len()
    ));
    for e in &raw {
        s.push_str(e);
        s.push('\n');
    }
    if !raw_only {
        let i = &dae.info;
        s.push_str(&format!(
            "\n# simplified system: {} states, {} algebraic unknowns ({} aliases eliminated, {} blocks, largest {})\n",
            i.states, i.algebraics, i.aliases_eliminated, i.blocks, i.largest_block
        ));
        for e in &dae.printed() {
            s.push_str(e);
            s.push('\n');
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use std::path::Path;
    use std::sync::atomic::AtomicBool;

    use super::*;

    /// models/examples/mass_spring.json: 1 kg on 10 kN/m from 5 mm, x(t) = 5 mm·cos(100 t).
    const MASS_SPRING: &str = include_str!("../../../models/examples/mass_spring.json");

    fn mass_spring() -> (Model, Dae) {
        let model = kirchhoff_netlist::load_str(MASS_SPRING, Path::new("mass_spring.json"))
            .expect("the example loads");
        let dae = kirchhoff_flatten::flatten(&model).expect("and flattens");
        (model, dae)
    }

    /// The request falls back to the model's experiment: 0.2 s, 0.5 ms rows, rtol 1e-8,
    /// the model's outputs; the result is the analytic free vibration within the tolerance.
    #[test]
    fn issue15_experiment_defaults_give_the_free_vibration() {
        let (model, dae) = mass_spring();
        let opts = SimRequest::default().resolve(&model, &dae).unwrap();
        assert_eq!(opts.t_end, 0.2);
        assert_eq!(opts.output_interval, 5e-4);
        assert_eq!(opts.rtol, 1e-8);
        assert_eq!(opts.outputs, ["mass.x", "mass.v", "spring.f"]);
        let r = simulate(&dae, &opts).unwrap();
        assert_eq!(r.time.len(), 401, "0.2 s every 0.5 ms, both ends");
        assert_eq!(r.units, ["m", "m/s", "N"]);
        let x = r.column("mass.x").unwrap();
        let worst = r
            .time
            .iter()
            .zip(x)
            .map(|(t, x)| (x - 5e-3 * (100.0 * t).cos()).abs())
            .fold(0.0, f64::max);
        // 1e-8 relative on 5 mm, accumulated over three periods
        assert!(
            worst < 5e-8,
            "largest deviation from 5 mm·cos(100 t): {worst:e} m"
        );
    }

    /// An override given as text with units takes the parameter's SI value, and the
    /// frequency follows: k = 40 kN/m doubles ω to 200 rad/s, so after π/200 s the mass
    /// has swung through half a period to −5 mm (with 10 kN/m it would be passing 0).
    #[test]
    fn issue15_override_with_units_changes_the_physics() {
        let (model, mut dae) = mass_spring();
        let set =
            resolve_overrides(&dae, &[("k".into(), ParamValue::Text("40 kN/m".into()))]).unwrap();
        assert_eq!(set, [("k".to_string(), 40e3)]);
        dae.set_params(&set).unwrap();
        let opts = SimRequest {
            t_end: Some(std::f64::consts::PI / 100.0),
            output_interval: Some(std::f64::consts::PI / 200.0),
            outputs: Some(vec!["mass.x".into()]),
            ..SimRequest::default()
        }
        .resolve(&model, &dae)
        .unwrap();
        let r = simulate(&dae, &opts).unwrap();
        let x = r.column("mass.x").unwrap();
        // rtol 1e-8 of the experiment on 5 mm
        assert!((x[1] + 5e-3).abs() < 5e-9, "x(π/200) = {} m", x[1]);
    }

    /// Bad input is refused naming the setting or the parameter, with what was expected.
    #[test]
    fn issue15_bad_settings_name_what_is_wrong() {
        let (model, dae) = mass_spring();
        let bad = |r: SimRequest| r.resolve(&model, &dae).unwrap_err().to_string();
        let e = bad(SimRequest {
            t_end: Some(-1.0),
            ..SimRequest::default()
        });
        assert_eq!(e, "t_end: must be a positive time, got -1");
        let e = bad(SimRequest {
            outputs: Some(vec!["mass.q".into()]),
            ..SimRequest::default()
        });
        assert!(e.starts_with("outputs: `mass.q` is not a variable"), "{e}");
        let e = resolve_overrides(&dae, &[("k".into(), ParamValue::Text("2 kg".into()))])
            .unwrap_err()
            .to_string();
        assert!(e.contains("has dimension kg, expected"), "{e}");
        let e = resolve_overrides(&dae, &[("kk".into(), ParamValue::Number(1.0))]).unwrap_err();
        assert!(matches!(e, SimError::UnknownParameter { .. }), "{e}");
    }

    /// A set interrupt flag stops the run after its first step, with the time it reached;
    /// an unset one changes nothing (the same rows, bit for bit).
    #[test]
    fn issue15_interrupt_flag_stops_the_run() {
        let (model, dae) = mass_spring();
        let opts = SimRequest::default().resolve(&model, &dae).unwrap();
        let idle = AtomicBool::new(false);
        let a = simulate_from(&dae, &opts, None, Some(&idle)).unwrap();
        let b = simulate(&dae, &opts).unwrap();
        assert_eq!(a.columns, b.columns);
        let stop = AtomicBool::new(true);
        let e = simulate_from(&dae, &opts, None, Some(&stop)).unwrap_err();
        let t = e.time().expect("the interruption has a time");
        assert!(
            matches!(e, SimError::Interrupted { .. }) && t > 0.0 && t < 0.2,
            "{e}"
        );
        assert_eq!(e.exit_code(), 130);
    }

    /// An output that becomes NaN ends the run as a numerical failure at its time
    /// (tests/fixtures/catalogue/nan_output.json: at t = 6 ms), and the rows before it are
    /// kept, all finite.
    #[test]
    fn issue15_non_finite_output_keeps_the_rows_before() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/fixtures/catalogue/nan_output.json");
        let (model, dae) = load(&path).unwrap();
        let opts = SimRequest::default().resolve(&model, &dae).unwrap();
        let e = simulate(&dae, &opts).unwrap_err();
        assert_eq!(e.exit_code(), 3, "{e}");
        let t = e.time().unwrap();
        assert!((t - 0.006).abs() < 1e-3, "{e}");
        let partial = e.partial().expect("the rows so far");
        assert!(!partial.time.is_empty() && partial.time.iter().all(|&s| s < t));
        for c in &partial.columns {
            assert_eq!(c.len(), partial.time.len());
            assert!(c.iter().all(|v| v.is_finite()));
        }
    }
}
