//! Snapshots of what `kirchhoff equations` prints (the flattened and the
//! simplified system) and of the `kirchhoff check --json` report, for a few
//! shipped models. A change in flattening, alias elimination, ordering or
//! printing shows up here as a reviewable diff.
//!
//! Review and accept changes with `cargo insta review` (if cargo-insta is
//! installed) or `INSTA_UPDATE=always cargo test --test all equations_snapshots::`
//! followed by `git diff tests/all/snapshots`.

use std::path::{Path, PathBuf};
use std::process::Command;

fn model(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn equations(rel: &str) -> String {
    let (_, dae) = kirchhoff::sim::load(&model(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"));
    kirchhoff::cli::equations_text(&dae, false)
}

/// `kirchhoff check --json MODEL`, pretty-printed (keys in the order written), and its exit status.
fn check_json(rel: &str) -> (String, Option<i32>) {
    let out = Command::new(env!("CARGO_BIN_EXE_kirchhoff"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["check", "--json", rel])
        .output()
        .expect("run the kirchhoff binary");
    let text = String::from_utf8(out.stdout).expect("UTF-8 report");
    let value: serde_json::Value = serde_json::from_str(text.trim())
        .unwrap_or_else(|e| panic!("check --json {rel}: not one JSON object ({e}): {text}"));
    (
        serde_json::to_string_pretty(&value).expect("serialisable"),
        out.status.code(),
    )
}

#[test]
fn equations_mass_spring() {
    insta::assert_snapshot!(equations("models/examples/mass_spring.json"));
}

#[test]
fn equations_translational_oscillator() {
    insta::assert_snapshot!(equations("models/msl/Translational_Oscillator.json"));
}

#[test]
fn equations_rotational_coupled_clutches() {
    insta::assert_snapshot!(equations("models/msl/Rotational_CoupledClutches.json"));
}

#[test]
fn raw_only_is_the_first_part_of_the_full_text() {
    let (_, dae) = kirchhoff::sim::load(&model("models/examples/mass_spring.json")).unwrap();
    let raw = kirchhoff::cli::equations_text(&dae, true);
    let full = kirchhoff::cli::equations_text(&dae, false);
    assert!(raw.starts_with("# flattened system ("), "{raw}");
    assert!(!raw.contains("# simplified system"), "{raw}");
    assert!(
        full.starts_with(&raw),
        "--raw prints the first section of the full text"
    );
}

#[test]
fn check_json_reports() {
    for rel in [
        "models/examples/mass_spring.json",
        "models/msl/Translational_Oscillator.json",
        "models/msl/Rotational_CoupledClutches.json",
    ] {
        let (report, status) = check_json(rel);
        assert_eq!(status, Some(0), "check --json {rel}: {report}");
        let name = Path::new(rel)
            .file_stem()
            .unwrap()
            .to_string_lossy()
            .to_lowercase();
        insta::assert_snapshot!(format!("check_json_{name}"), report);
    }
}

#[test]
fn check_json_error_report() {
    let (report, status) = check_json("tests/fixtures/errors/unknown_type.json");
    assert_eq!(
        status,
        Some(1),
        "an invalid model exits with status 1: {report}"
    );
    insta::assert_snapshot!(report);
}
