//! Every shipped model's exact Jacobian agrees with finite differences of its
//! own right-hand side, at the state its transient reaches.
//!
//! The components' Jacobians are checked one by one beside their code; this
//! checks what the whole pipeline makes of them (alias elimination, solved
//! blocks, index reduction, the compiled tapes), where a wrong entry would not
//! show as a wrong answer but as Newton failures and tiny steps. Each model is
//! run for a fifth of its experiment (at most 0.2 s) so that contacts are
//! closed, pressures built and friction modes set; the relations are frozen as
//! they stand there, as the integrator sees them.

use crate::common;

use std::path::Path;

use common::{shipped_models, simulate_loaded, workspace_path};

/// The largest disagreement between the exact Jacobian and central finite
/// differences, scaled by the row's largest entry (both in nominal units), with
/// the place it occurs; `None` when every entry agrees.
fn check(path: &Path) -> Result<Option<String>, String> {
    let (model, dae) = kirchhoff::sim::load(path).map_err(|e| e.to_string())?;
    // a model without an experiment runs 0.1 s in the zoo
    let t_end = kirchhoff::sim::SimRequest::default()
        .resolve(&model, &dae)
        .map(|s| s.t_end)
        .unwrap_or(0.1);
    let t = (0.2 * t_end).min(0.2);
    let r = simulate_loaded(&model, &dae, Some(t), None, Some(&[]))?;
    let (y, p) = (r.final_state.clone(), r.final_p.clone());
    let n = dae.size();
    let mut regs = vec![0.0; dae.scratch_len().max(1)];
    let modes = dae.relations_now(t, &y, &p, &mut regs);
    let pattern = dae.jacobian_pattern();
    let mut values = vec![0.0; pattern.len()];
    dae.jacobian(t, &y, &p, Some(&modes), &mut regs, &mut values);
    let mut exact = vec![vec![0.0; n]; n];
    for (&(i, j), v) in pattern.iter().zip(&values) {
        exact[i][j] += v;
    }
    let nominal: Vec<f64> = dae.states.iter().map(|s| s.nominal).collect();
    let mut fd = vec![vec![0.0; n]; n];
    let (mut plus, mut minus) = (vec![0.0; n], vec![0.0; n]);
    for j in 0..n {
        let h = 1e-6 * y[j].abs().max(nominal[j]);
        let mut yp = y.clone();
        yp[j] += h;
        dae.rhs(t, &yp, &p, Some(&modes), &mut regs, &mut plus);
        yp[j] = y[j] - h;
        dae.rhs(t, &yp, &p, Some(&modes), &mut regs, &mut minus);
        for i in 0..n {
            fd[i][j] = (plus[i] - minus[i]) / (2.0 * h);
        }
    }
    let mut worst: Option<(f64, usize, usize)> = None;
    for i in 0..n {
        // entries in nominal units: d(rhs_i)/d(y_j) * nominal_j
        let scaled = |row: &[f64], j: usize| row[j] * nominal[j];
        let scale = (0..n)
            .map(|j| scaled(&exact[i], j).abs().max(scaled(&fd[i], j).abs()))
            .fold(0.0, f64::max);
        if scale == 0.0 {
            continue;
        }
        for j in 0..n {
            let e = (scaled(&exact[i], j) - scaled(&fd[i], j)).abs() / scale;
            if e > 1e-5 && worst.is_none_or(|w| e > w.0) {
                worst = Some((e, i, j));
            }
        }
    }
    Ok(worst.map(|(e, i, j)| {
        format!(
            "d rhs[{i}] ({}) / d {}: exact {:e}, finite differences {:e} (relative to the row: {e:.1e}) at t = {t}",
            dae.states[i].name, dae.states[j].name, exact[i][j], fd[i][j]
        )
    }))
}

#[test]
fn every_models_exact_jacobian_matches_finite_differences() {
    let files = shipped_models();
    assert!(files.len() > 10, "the model library is there");
    let mut failures = Vec::new();
    for f in &files {
        let rel = f
            .strip_prefix(workspace_path(""))
            .unwrap()
            .display()
            .to_string();
        match check(f) {
            Ok(None) => println!("  {rel}: Jacobian agrees"),
            Ok(Some(m)) => failures.push(format!("{rel}: {m}")),
            Err(e) => failures.push(format!("{rel}: does not run: {e}")),
        }
    }
    assert!(
        failures.is_empty(),
        "the compiled Jacobian must equal the derivative of the compiled right-hand side:\n{}",
        failures.join("\n")
    );
}
