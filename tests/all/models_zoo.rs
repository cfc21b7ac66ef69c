//! Every model shipped under models/ loads, flattens and simulates.
//!
//! Each `*.json` under models/ (recursively) that is a model, not a part (files
//! that declare `ports` are super-components), is loaded and flattened, then
//! simulated for its experiment (0.1 s when it has none); every written value
//! must be finite. All failures are reported together.

use crate::common;

use std::path::Path;
use std::time::Instant;

use common::{simulate_loaded, workspace_path};

/// Default run length of a model without `experiment.t_end`.
const DEFAULT_T_END: f64 = 0.1;

/// `None` when the model runs; else what went wrong.
fn run(path: &Path, rel: &str) -> Option<String> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) => return Some(format!("cannot read: {e}")),
    };
    // a file that is not JSON is a load error below; only parts are skipped here
    if let Ok(serde_json::Value::Object(o)) = serde_json::from_str::<serde_json::Value>(&text) {
        if o.contains_key("ports") {
            println!("  {rel}: part (declares `ports`), skipped");
            return None;
        }
        if o.contains_key("component") {
            println!("  {rel}: component definition, skipped (the models that use it run)");
            return None;
        }
    }
    let start = Instant::now();
    let (model, dae) = match kirchhoff::sim::load(path) {
        Ok(md) => md,
        Err(e) => return Some(format!("check failed: {e}")),
    };
    let t_end = model.experiment.t_end.is_none().then_some(DEFAULT_T_END);
    let result = match simulate_loaded(&model, &dae, t_end, None, None) {
        Ok(r) => r,
        Err(e) => return Some(format!("simulate failed: {e}")),
    };
    if result.time.len() < 2 {
        return Some(format!("only {} output rows", result.time.len()));
    }
    if let Some(k) = result.time.iter().position(|t| !t.is_finite()) {
        return Some(format!("time[{k}] is {}", result.time[k]));
    }
    for (name, column) in result.names.iter().zip(&result.columns) {
        if let Some(k) = column.iter().position(|v| !v.is_finite()) {
            return Some(format!(
                "`{name}` is {} at t = {}",
                column[k], result.time[k]
            ));
        }
    }
    println!(
        "  {rel}: ok, {} variables to t = {} s in {:.3} s ({} steps)",
        result.names.len(),
        result.time[result.time.len() - 1],
        start.elapsed().as_secs_f64(),
        result.stats.steps
    );
    None
}

#[test]
fn every_model_loads_checks_and_simulates() {
    let root = workspace_path("models");
    let files = common::files_below(&root, Some("json"));
    assert!(!files.is_empty(), "no models under {}", root.display());
    let failures: Vec<String> = files
        .iter()
        .filter_map(|p| {
            let rel = p
                .strip_prefix(workspace_path(""))
                .unwrap_or(p)
                .display()
                .to_string();
            run(p, &rel).map(|why| format!("{rel}: {why}"))
        })
        .collect();
    assert!(
        failures.is_empty(),
        "{} of {} model files fail:\n{}",
        failures.len(),
        files.len(),
        failures.join("\n")
    );
}
