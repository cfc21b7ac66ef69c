//! Modelica Standard Library examples against their official reference results.
//!
//! Each case simulates `models/msl/<Case>.json` to the reference's stop time on
//! its output grid and compares the gated signals with the csv-compare tube
//! (tolerance 2e-3, value floor 1e-3; tests/reference/msl/CONVENTIONS.md §6).
//! The reference results are part of the repository (tests/reference/msl, BSD-3).

use crate::common;

use std::fmt::Write as _;

use common::{
    msl_reference_dir, simulate_on_reference_grid, tube, workspace_path, Csv, FLOOR, TOL,
};

/// One compared signal: reference column, our variable, and a factor applied to
/// ours before comparing (for a sign or unit difference).
type Signal = (&'static str, &'static str, Option<f64>);

struct Case {
    /// Model file, relative to the workspace root.
    model: &'static str,
    /// Reference CSV in tests/reference/msl.
    reference: &'static str,
    signals: &'static [Signal],
}

/// The zoo: every MSL example we validate.
const ZOO: &[Case] = &[
    Case {
        model: "models/msl/Translational_Oscillator.json",
        reference: "Translational_Oscillator.csv",
        signals: &[
            ("mass1.s", "mass1.x", None),
            ("mass1.v", "mass1.v", None),
            ("damper1.s_rel", "damper1.s_rel", None),
            ("damper1.v_rel", "damper1.v_rel", None),
        ],
    },
    Case {
        model: "models/msl/Translational_Damper.json",
        reference: "Translational_Damper.csv",
        signals: &[
            ("damper1.s_rel", "damper1.s_rel", None),
            ("damper1.v_rel", "damper1.v_rel", None),
            ("damper2.s_rel", "damper2.s_rel", None),
            ("damper2.v_rel", "damper2.v_rel", None),
            ("springDamper3.s_rel", "springDamper3.s_rel", None),
            ("springDamper3.v_rel", "springDamper3.v_rel", None),
        ],
    },
    Case {
        model: "models/msl/Rotational_First.json",
        reference: "Rotational_First.csv",
        signals: &[
            ("damper.phi_rel", "damper.phi_rel", None),
            ("damper.w_rel", "damper.w_rel", None),
            ("inertia3.phi", "inertia3.phi", None),
            ("inertia3.w", "inertia3.w", None),
        ],
    },
    Case {
        model: "models/msl/Translational_ElastoGap.json",
        reference: "Translational_ElastoGap.csv",
        signals: &[
            ("elastoGap1.v_rel", "elastoGap1.v_rel", None),
            ("elastoGap2.s_rel", "elastoGap2.s_rel", None),
            ("springDamper1.v_rel", "springDamper1.v_rel", None),
            ("springDamper2.s_rel", "springDamper2.s_rel", None),
        ],
    },
    Case {
        model: "models/msl/Translational_Brake.json",
        reference: "Translational_Brake.csv",
        signals: &[
            ("mass1.s", "mass1.x", None),
            ("mass1.v", "mass1.v", None),
            ("mass2.s", "mass2.x", None),
            ("mass2.v", "mass2.v", None),
            ("brake.mode", "brake.mode", None),
            ("brake1.mode", "brake1.mode", None),
        ],
    },
    Case {
        model: "models/msl/Translational_Friction.json",
        reference: "Translational_Friction.csv",
        signals: &[
            ("mass.s", "mass.x", None),
            ("mass.v", "mass.v", None),
            ("stop1.s", "stop1.x", None),
            ("stop1.v", "stop1.v", None),
            ("stop2.s", "stop2.x", None),
            ("stop2.v", "stop2.v", None),
            ("stop1.mode", "stop1.mode", None),
            ("stop2.mode", "stop2.mode", None),
            ("supportFriction.mode", "supportFriction.mode", None),
        ],
    },
    Case {
        model: "models/msl/Rotational_CoupledClutches.json",
        reference: "Rotational_CoupledClutches.csv",
        signals: &[
            ("J1.phi", "J1.phi", None),
            ("J1.w", "J1.w", None),
            ("clutch1.phi_rel", "clutch1.phi_rel", None),
            ("clutch1.w_rel", "clutch1.w_rel", None),
            ("clutch2.phi_rel", "clutch2.phi_rel", None),
            ("clutch2.w_rel", "clutch2.w_rel", None),
            ("clutch3.phi_rel", "clutch3.phi_rel", None),
            ("clutch3.w_rel", "clutch3.w_rel", None),
            ("clutch1.mode", "clutch1.mode", None),
            ("clutch2.mode", "clutch2.mode", None),
            ("clutch3.mode", "clutch3.mode", None),
        ],
    },
    Case {
        model: "models/msl/Rotational_Friction.json",
        reference: "Rotational_Friction.csv",
        signals: &[
            ("clutch.phi_rel", "clutch.phi_rel", None),
            ("clutch.w_rel", "clutch.w_rel", None),
            ("inertia3.phi", "inertia3.phi", None),
            ("inertia3.w", "inertia3.w", None),
            ("spring.phi_rel", "spring.phi_rel", None),
            ("spring.w_rel", "spring.w_rel", None),
            ("brake.mode", "brake.mode", None),
            ("clutch.mode", "clutch.mode", None),
        ],
    },
];

fn case(reference: &str) -> &'static Case {
    ZOO.iter()
        .find(|c| c.reference == reference)
        .unwrap_or_else(|| panic!("no zoo case with reference {reference}"))
}

/// Simulate one case and require every gated signal inside the tube.
fn zoo(reference: &str) {
    let case = case(reference);
    let dir = msl_reference_dir();
    let csv = Csv::read(&dir.join(case.reference)).unwrap_or_else(|e| panic!("{e}"));
    let vars: Vec<&str> = case.signals.iter().map(|s| s.1).collect();
    let result = simulate_on_reference_grid(&workspace_path(case.model), &csv, &vars)
        .unwrap_or_else(|e| panic!("{}: simulation failed: {e}", case.model));

    let mut report = String::new();
    let mut failed = Vec::new();
    for &(ref_col, ours, scale) in case.signals {
        let y_ref = csv
            .column(ref_col)
            .unwrap_or_else(|| panic!("{}: no column `{ref_col}`", case.reference));
        let y: Vec<f64> = result
            .column(ours)
            .unwrap_or_else(|| panic!("{}: no result `{ours}`", case.model))
            .iter()
            .map(|v| v * scale.unwrap_or(1.0))
            .collect();
        let t = tube(csv.time(), y_ref, &result.time, &y, TOL, FLOOR);
        writeln!(report, "  {ref_col} ~ {ours}: {t}").unwrap();
        if !t.passed() {
            failed.push(ref_col);
        }
    }
    println!("{}:\n{report}", case.reference);
    assert!(
        failed.is_empty(),
        "{}: {failed:?} leave the tube (tol {TOL}, floor {FLOOR}):\n{report}",
        case.model
    );
}

#[test]
fn translational_oscillator() {
    zoo("Translational_Oscillator.csv");
}

#[test]
fn translational_damper() {
    zoo("Translational_Damper.csv");
}

#[test]
fn rotational_first() {
    zoo("Rotational_First.csv");
}

#[test]
fn translational_elasto_gap() {
    zoo("Translational_ElastoGap.csv");
}

#[test]
fn translational_brake() {
    zoo("Translational_Brake.csv");
}

#[test]
fn translational_friction() {
    zoo("Translational_Friction.csv");
}

#[test]
fn rotational_coupled_clutches() {
    zoo("Rotational_CoupledClutches.csv");
}

#[test]
fn rotational_friction() {
    zoo("Rotational_Friction.csv");
}

/// The table itself: model files exist. Models in models/msl without a case are
/// listed (not failed: cases are added as their components land).
#[test]
fn zoo_table_is_sound() {
    for c in ZOO {
        assert!(workspace_path(c.model).is_file(), "{} is missing", c.model);
        assert!(!c.signals.is_empty(), "{} compares nothing", c.model);
    }
    let mut missing = Vec::new();
    for entry in std::fs::read_dir(workspace_path("models/msl")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "json") {
            let rel = format!("models/msl/{}", path.file_name().unwrap().to_string_lossy());
            if !ZOO.iter().any(|c| c.model == rel) {
                missing.push(rel);
            }
        }
    }
    if !missing.is_empty() {
        println!("note: models/msl files without a zoo case yet: {missing:?}");
    }
}
