//! Static equilibrium `F(t, y) = 0` (all derivatives zero): Newton on the
//! exact Jacobian with a backtracking line search; when it fails, Newton
//! homotopy `H(y, λ) = F(y) − (1 − λ)·F(y₀)` continued from λ = 0 (the start
//! point solves it) to λ = 1 in adaptive steps — a load continuation that
//! needs no knowledge of which inputs are loads.

use kirchhoff_flatten::Dae;
use nalgebra::DVector;

use crate::{dense_jacobian, AnalysisError};

#[derive(Clone, Debug)]
pub struct EquilibriumOptions {
    pub t: f64,
    /// Convergence: every Newton correction below tol·(|y_i| + nominal_i).
    pub tol: f64,
    pub max_iterations: usize,
}

impl Default for EquilibriumOptions {
    fn default() -> Self {
        Self {
            t: 0.0,
            tol: 1e-10,
            max_iterations: 60,
        }
    }
}

#[derive(Clone, Debug)]
pub struct Equilibrium {
    /// The solver vector at equilibrium.
    pub y: Vec<f64>,
    pub iterations: usize,
    /// Largest residual scaled by the state nominals.
    pub residual_norm: f64,
    /// Continuation steps taken (0 when the direct Newton solve converged).
    pub continuation_steps: usize,
}

struct Problem<'a> {
    dae: &'a Dae,
    /// Cyclic coordinates: held at their start values, their rows ignored.
    ignorable: Vec<bool>,
    p: &'a [f64],
    t: f64,
    offset: Vec<f64>,
    regs: Vec<f64>,
}

impl Problem<'_> {
    fn residual(&mut self, y: &[f64]) -> Vec<f64> {
        let mut r = vec![0.0; y.len()];
        self.dae
            .rhs(self.t, y, self.p, None, &mut self.regs, &mut r);
        for (ri, oi) in r.iter_mut().zip(&self.offset) {
            *ri -= oi;
        }
        for (ri, &ig) in r.iter_mut().zip(&self.ignorable) {
            if ig {
                *ri = 0.0;
            }
        }
        r
    }
    fn scaled_norm(&self, r: &[f64]) -> f64 {
        r.iter()
            .zip(&self.dae.states)
            .map(|(v, s)| (v / s.nominal).abs())
            .fold(0.0, f64::max)
    }
}

/// Why a Newton solve stopped without converging.
enum NewtonFailure {
    /// Not converged after this many iterations (a continuation may still get there).
    NotConverged(usize),
    /// The residual or the Jacobian is not finite at the iterate: no step can be made, and
    /// no continuation helps (a parameter makes the model singular: a zero mass or volume).
    NonFinite(AnalysisError),
}

/// The rows of `what` (residual or Jacobian) with a non-finite entry, named by the state
/// whose equation they are, or `None` when every entry is finite.
fn non_finite_rows(
    dae: &Dae,
    rows: impl Iterator<Item = (usize, f64)>,
    what: &str,
) -> Option<AnalysisError> {
    let mut bad: Vec<usize> = rows
        .filter(|(_, v)| !v.is_finite())
        .map(|(i, _)| i)
        .collect();
    if bad.is_empty() {
        return None;
    }
    bad.sort_unstable();
    bad.dedup();
    Some(AnalysisError::NonFinite {
        what: what.to_string(),
        equations: bad
            .iter()
            .take(5)
            .map(|&i| equation_name(&dae.states[i]))
            .collect::<Vec<_>>()
            .join(", "),
    })
}

/// Newton from `y`; Ok(iterations) on convergence.
fn newton(
    pr: &mut Problem,
    y: &mut [f64],
    opts: &EquilibriumOptions,
) -> Result<usize, NewtonFailure> {
    let n = y.len();
    let mut r = pr.residual(y);
    if let Some(e) = non_finite_rows(pr.dae, r.iter().copied().enumerate(), "the residual") {
        return Err(NewtonFailure::NonFinite(e));
    }
    for it in 1..=opts.max_iterations {
        let mut j = dense_jacobian(pr.dae, pr.t, y, pr.p, None);
        let entries = (0..n)
            .flat_map(|i| (0..n).map(move |k| (i, k)))
            .map(|(i, k)| (i, j[(i, k)]));
        if let Some(e) = non_finite_rows(pr.dae, entries, "the Jacobian") {
            return Err(NewtonFailure::NonFinite(e));
        }
        // a cyclic coordinate keeps its value: its row becomes dy_i = 0
        for (i, &ig) in pr.ignorable.iter().enumerate() {
            if ig {
                j.row_mut(i).fill(0.0);
                j[(i, i)] = 1.0;
            }
        }
        let rhs = -DVector::from_vec(r.clone());
        let dy = match j.clone().lu().solve(&rhs) {
            Some(d) if d.iter().all(|v| v.is_finite()) => d,
            // rank-deficient (free rigid-body coordinates): the least-norm step
            _ => match j.svd(true, true).solve(&rhs, 1e-12) {
                Ok(d) if d.iter().all(|v| v.is_finite()) => d,
                _ => return Err(NewtonFailure::NotConverged(it)),
            },
        };
        let norm0 = pr.scaled_norm(&r);
        let mut alpha = 1.0;
        let mut trial = y.to_vec();
        loop {
            for i in 0..n {
                trial[i] = y[i] + alpha * dy[i];
            }
            let rt = pr.residual(&trial);
            let nt = pr.scaled_norm(&rt);
            if nt.is_finite() && (nt <= (1.0 - 1e-4 * alpha) * norm0 || nt == 0.0) || alpha < 1e-4 {
                y.copy_from_slice(&trial);
                r = rt;
                break;
            }
            alpha *= 0.5;
        }
        let small = (0..n)
            .all(|i| (alpha * dy[i]).abs() <= opts.tol * (y[i].abs() + pr.dae.states[i].nominal));
        if small && pr.scaled_norm(&r) <= 1e-6 {
            return Ok(it);
        }
    }
    Err(NewtonFailure::NotConverged(opts.max_iterations))
}

/// Find a static equilibrium starting from `y0`.
pub fn equilibrium(
    dae: &Dae,
    p: &[f64],
    y0: &[f64],
    opts: &EquilibriumOptions,
) -> Result<Equilibrium, AnalysisError> {
    let n = dae.size();
    // nothing to solve for (two springs between two walls): the empty vector is the equilibrium
    if n == 0 {
        return Ok(Equilibrium {
            y: Vec::new(),
            iterations: 0,
            residual_norm: 0.0,
            continuation_steps: 0,
        });
    }
    let mut pr = Problem {
        dae,
        ignorable: crate::linear::ignorable_states(dae),
        p,
        t: opts.t,
        offset: vec![0.0; n],
        regs: vec![0.0; dae.scratch_len().max(1)],
    };
    let mut y = y0.to_vec();
    match newton(&mut pr, &mut y, opts) {
        Ok(iterations) => {
            let r = pr.residual(&y);
            return Ok(Equilibrium {
                residual_norm: pr.scaled_norm(&r),
                y,
                iterations,
                continuation_steps: 0,
            });
        }
        Err(NewtonFailure::NonFinite(e)) => return Err(e),
        Err(NewtonFailure::NotConverged(_)) => {}
    }
    // Newton homotopy from the start point
    let f0 = {
        pr.offset = vec![0.0; n];
        pr.residual(y0)
    };
    let mut y = y0.to_vec();
    let (mut lambda, mut step, mut steps, mut total) = (0.0_f64, 0.1_f64, 0, 0);
    while lambda < 1.0 {
        let next = (lambda + step).min(1.0);
        pr.offset = f0.iter().map(|v| (1.0 - next) * v).collect();
        let mut trial = y.clone();
        match newton(&mut pr, &mut trial, opts) {
            Ok(it) => {
                total += it;
                steps += 1;
                y = trial;
                lambda = next;
                step = (step * 1.5).min(0.25);
            }
            Err(NewtonFailure::NonFinite(e)) => return Err(e),
            Err(NewtonFailure::NotConverged(it)) => {
                total += it;
                step *= 0.5;
                if step < 1e-4 {
                    pr.offset = vec![0.0; n];
                    let r = pr.residual(&y);
                    return Err(no_equilibrium(dae, &r, total));
                }
            }
        }
    }
    pr.offset = vec![0.0; n];
    let r = pr.residual(&y);
    Ok(Equilibrium {
        residual_norm: pr.scaled_norm(&r),
        y,
        iterations: total,
        continuation_steps: steps,
    })
}

fn no_equilibrium(dae: &Dae, r: &[f64], iterations: usize) -> AnalysisError {
    let mut worst: Vec<(String, f64)> = r
        .iter()
        .zip(&dae.states)
        .map(|(v, s)| (equation_name(s), (v / s.nominal).abs()))
        .collect();
    worst.sort_by(|a, b| b.1.total_cmp(&a.1));
    worst.truncate(5);
    let residual = worst.first().map(|w| w.1).unwrap_or(0.0);
    AnalysisError::NoEquilibrium {
        iterations,
        residual,
        worst,
    }
}

/// The equation of solver row `s`, as messages name it.
fn equation_name(s: &kirchhoff_flatten::StateInfo) -> String {
    if s.differential {
        format!("der({})", s.name)
    } else {
        format!("the equation solved for {}", s.name)
    }
}
