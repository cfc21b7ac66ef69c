//! Periodic orbits of an autonomous model: single shooting with Newton on the
//! boundary condition and a phase condition, the monodromy matrix from the variational
//! equations, Floquet multipliers, and the first Lyapunov coefficient at a Hopf point.
//!
//! Unknowns: the scaled start state ξ₀ and the period T. Equations:
//!
//! * `φ(ξ₀, T) − ξ₀ = 0` (n rows: the orbit closes);
//! * `f̃(ξ_ref)·(ξ₀ − ξ_ref) = 0` (the phase condition: ξ₀ stays on the hyperplane through
//!   the previous iterate normal to the flow there, which removes the freedom of sliding
//!   along the orbit).
//!
//! Newton's matrix is `[[M − I, f̃(φ(ξ₀,T))], [f̃(ξ_ref)ᵀ, 0]]` with M = Φ(T) the monodromy
//! matrix; at the solution the eigenvalues of M are the Floquet multipliers, one of them
//! exactly 1 (the direction of the flow).

mod flow;
mod hopf;

use kirchhoff_flatten::Dae;
use nalgebra::{Complex, DMatrix, DVector};

pub use flow::FlowTolerances;
use flow::{hermite, integrate, Flow, Sample};
pub use hopf::{lyapunov_coefficient, HopfNormalForm};

use crate::AnalysisError;

/// Settings of an orbit search.
#[derive(Clone, Debug)]
pub struct OrbitOptions {
    /// Time at which sources are evaluated (and held: the orbit is of the autonomous system).
    pub t0: f64,
    /// Relative tolerance of the integrator.
    pub rtol: f64,
    /// Newton convergence: the correction of ξ₀ (scaled by the nominals) and of T/T below it.
    pub tol: f64,
    pub max_iterations: usize,
    pub max_steps: usize,
    /// Points of the output period (uniform in time, both ends).
    pub samples: usize,
}

impl Default for OrbitOptions {
    fn default() -> Self {
        Self {
            t0: 0.0,
            rtol: 1e-10,
            tol: 1e-9,
            max_iterations: 40,
            max_steps: 1_000_000,
            samples: 1001,
        }
    }
}

/// One Floquet multiplier.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Multiplier {
    pub re: f64,
    pub im: f64,
    /// The one that belongs to the direction of the flow (closest to 1).
    pub trivial: bool,
}

impl Multiplier {
    pub fn modulus(&self) -> f64 {
        self.re.hypot(self.im)
    }
}

/// A periodic orbit.
#[derive(Clone, Debug)]
pub struct Orbit {
    pub period: f64,
    /// Solver vector at the start of the period (algebraic unknowns solved).
    pub y0: Vec<f64>,
    /// Names of the states of the periodicity condition and of the monodromy matrix.
    pub states: Vec<String>,
    /// The monodromy matrix in physical units: ∂x(T)/∂x(0).
    pub monodromy: DMatrix<f64>,
    /// Sorted by decreasing modulus.
    pub multipliers: Vec<Multiplier>,
    /// Every non-trivial multiplier has modulus below 1.
    pub stable: bool,
    pub iterations: usize,
    /// Largest |x(T) − x(0)| / nominal at the solution.
    pub residual: f64,
    /// Integration steps over one period (the last, sampling pass).
    pub steps: usize,
    /// Times and solver vectors over one period, uniform, `t` from 0 to T.
    pub time: Vec<f64>,
    pub ys: Vec<Vec<f64>>,
}

/// Statistics of one variable over the period (trapezoid rule, time-weighted).
#[derive(Clone, Debug, PartialEq)]
pub struct VariableStats {
    pub name: String,
    pub min: f64,
    pub max: f64,
    pub mean: f64,
    pub rms: f64,
    /// Half the peak-to-peak value.
    pub amplitude: f64,
}

/// The statistics of sampled values over [t₀, t_end] by the trapezoid rule.
pub fn stats(name: &str, t: &[f64], v: &[f64]) -> VariableStats {
    let span = t.last().copied().unwrap_or(0.0) - t.first().copied().unwrap_or(0.0);
    let (mut s1, mut s2) = (0.0, 0.0);
    for i in 1..t.len() {
        let h = t[i] - t[i - 1];
        s1 += 0.5 * h * (v[i] + v[i - 1]);
        s2 += 0.5 * h * (v[i] * v[i] + v[i - 1] * v[i - 1]);
    }
    let min = v.iter().copied().fold(f64::INFINITY, f64::min);
    let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    VariableStats {
        name: name.to_string(),
        min,
        max,
        mean: s1 / span,
        rms: (s2 / span).sqrt(),
        amplitude: 0.5 * (max - min),
    }
}

/// [`stats`] over one period sampled uniformly with both ends (`v[0] = v[n−1]`), the
/// extremes refined by the parabola through the extreme sample and its two neighbours
/// (wrapping round the period), so that a peak between samples is not cut off.
pub fn period_stats(name: &str, t: &[f64], v: &[f64]) -> VariableStats {
    let mut s = stats(name, t, v);
    let n = v.len();
    if n < 4 {
        return s;
    }
    let refine = |k: usize| {
        let prev = if k == 0 { v[n - 2] } else { v[k - 1] };
        let next = if k == n - 1 { v[1] } else { v[k + 1] };
        let curv = prev - 2.0 * v[k] + next;
        if curv == 0.0 {
            return v[k];
        }
        // vertex of the parabola through (−1, prev), (0, v_k), (1, next)
        v[k] - (next - prev).powi(2) / (8.0 * curv)
    };
    let argmax = (0..n).max_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap_or(0);
    let argmin = (0..n).min_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap_or(0);
    s.max = refine(argmax).max(s.max);
    s.min = refine(argmin).min(s.min);
    s.amplitude = 0.5 * (s.max - s.min);
    s
}

fn tolerances(opts: &OrbitOptions) -> FlowTolerances {
    FlowTolerances {
        rtol: opts.rtol,
        max_steps: opts.max_steps,
    }
}

/// A first guess of the period from `y`: the first return of the flow to the hyperplane
/// through `y` normal to the flow there, crossed in the same direction, within `horizon`.
pub fn estimate_period(
    dae: &Dae,
    p: &[f64],
    y: &[f64],
    horizon: f64,
    opts: &OrbitOptions,
) -> Result<f64, AnalysisError> {
    let mut flow = Flow::new(dae, p, opts.t0, y);
    let xi0 = flow.scaled(y);
    let mut normal = DVector::zeros(flow.dim());
    flow.rhs(&xi0, &mut normal)?;
    let side = |s: &Sample| normal.dot(&(&s.xi - &xi0));
    let mut left = false;
    let mut crossing = None;
    let mut stop = |a: &Sample, b: &Sample| {
        let (ga, gb) = (side(a), side(b));
        if gb < 0.0 {
            left = true;
        }
        if left && ga < 0.0 && gb >= 0.0 {
            // linear interpolation of the crossing within the step
            crossing = Some(a.t + (b.t - a.t) * (-ga) / (gb - ga));
            return true;
        }
        false
    };
    let tol = FlowTolerances {
        rtol: opts.rtol.max(1e-8),
        max_steps: opts.max_steps,
    };
    integrate(&mut flow, &xi0, horizon, false, tol, &mut stop)?;
    crossing.ok_or(AnalysisError::NoReturn { horizon })
}

/// Find the periodic orbit near the solver vector `y_start` with period near `t_guess`.
pub fn periodic_orbit(
    dae: &Dae,
    p: &[f64],
    y_start: &[f64],
    t_guess: f64,
    opts: &OrbitOptions,
) -> Result<Orbit, AnalysisError> {
    let mut flow = Flow::new(dae, p, opts.t0, y_start);
    let n = flow.dim();
    let tol = tolerances(opts);
    let mut xi = flow.scaled(y_start);
    let mut period = t_guess;
    let mut residual = f64::INFINITY;
    let mut converged = None;
    for it in 1..=opts.max_iterations {
        let traj = integrate(&mut flow, &xi, period, true, tol, &mut |_, _| false)?;
        let m = traj.monodromy.expect("variational equations integrated");
        let r = &traj.end - &xi;
        residual = r.amax();
        let mut f_end = DVector::zeros(n);
        flow.rhs(&traj.end, &mut f_end)?;
        let mut f_ref = DVector::zeros(n);
        flow.rhs(&xi, &mut f_ref)?;
        let mut jac = DMatrix::zeros(n + 1, n + 1);
        jac.view_mut((0, 0), (n, n))
            .copy_from(&(&m - DMatrix::identity(n, n)));
        jac.view_mut((0, n), (n, 1)).copy_from(&f_end);
        jac.view_mut((n, 0), (1, n)).copy_from(&f_ref.transpose());
        let mut rhs = DVector::zeros(n + 1);
        rhs.rows_mut(0, n).copy_from(&(-&r));
        let delta = jac
            .lu()
            .solve(&rhs)
            .ok_or(AnalysisError::OrbitSingular { iteration: it })?;
        let dxi = delta.rows(0, n).into_owned();
        let mut dt = delta[n];
        // keep the period positive: at most halve it in one step
        if period + dt < 0.5 * period {
            dt = -0.5 * period;
        }
        if dxi.amax() < opts.tol && dt.abs() < opts.tol * period && residual < 10.0 * opts.tol {
            converged = Some((it, m));
            break;
        }
        xi += dxi;
        period += dt;
    }
    let Some((iterations, m)) = converged else {
        return Err(AnalysisError::NoOrbit {
            iterations: opts.max_iterations,
            residual,
        });
    };
    finish(&mut flow, xi, period, m, iterations, residual, opts)
}

/// Sample the converged orbit and compute its multipliers.
fn finish(
    flow: &mut Flow,
    xi: DVector<f64>,
    period: f64,
    m: DMatrix<f64>,
    iterations: usize,
    residual: f64,
    opts: &OrbitOptions,
) -> Result<Orbit, AnalysisError> {
    let traj = integrate(flow, &xi, period, false, tolerances(opts), &mut |_, _| {
        false
    })?;
    let count = opts.samples.max(2);
    let mut time = Vec::with_capacity(count);
    let mut ys = Vec::with_capacity(count);
    let mut seg = 1;
    for k in 0..count {
        let t = period * k as f64 / (count - 1) as f64;
        while seg + 1 < traj.samples.len() && traj.samples[seg].t < t {
            seg += 1;
        }
        let x = hermite(&traj.samples[seg - 1], &traj.samples[seg], t);
        let mut dummy = DVector::zeros(x.len());
        flow.rhs(&x, &mut dummy)?;
        time.push(t);
        ys.push(flow.y.clone());
    }
    let multipliers = floquet(&m);
    let stable = multipliers
        .iter()
        .filter(|m| !m.trivial)
        .all(|m| m.modulus() < 1.0);
    let n = m.nrows();
    let monodromy = DMatrix::from_fn(n, n, |r, c| m[(r, c)] * flow.scale[r] / flow.scale[c]);
    Ok(Orbit {
        period,
        y0: ys[0].clone(),
        states: flow.names(),
        monodromy,
        multipliers,
        stable,
        iterations,
        residual,
        steps: traj.steps,
        time,
        ys,
    })
}

/// The eigenvalues of the monodromy matrix, largest modulus first, the one closest to 1
/// marked trivial.
fn floquet(m: &DMatrix<f64>) -> Vec<Multiplier> {
    let ev: Vec<Complex<f64>> = m.complex_eigenvalues().iter().copied().collect();
    let trivial = ev
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1 - 1.0).norm().total_cmp(&(b.1 - 1.0).norm()))
        .map(|(i, _)| i);
    let mut out: Vec<Multiplier> = ev
        .iter()
        .enumerate()
        .map(|(i, z)| Multiplier {
            re: z.re,
            im: z.im,
            trivial: Some(i) == trivial,
        })
        .collect();
    out.sort_by(|a, b| b.modulus().total_cmp(&a.modulus()));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// sin over one period: mean 0, RMS 1/√2, amplitude 1 (the trapezoid rule is exact to
    /// spectral accuracy for a periodic function on a uniform grid).
    #[test]
    fn issue20_stats_of_a_sine_are_its_analytic_moments() {
        let n = 201;
        let t: Vec<f64> = (0..n)
            .map(|k| 2.0 * std::f64::consts::PI * k as f64 / (n - 1) as f64)
            .collect();
        let v: Vec<f64> = t.iter().map(|t| 3.0 + t.sin()).collect();
        let s = stats("v", &t, &v);
        assert!((s.mean - 3.0).abs() < 1e-12, "{s:?}");
        assert!((s.rms - (9.0f64 + 0.5).sqrt()).abs() < 1e-12, "{s:?}");
        assert!((s.amplitude - 1.0).abs() < 1e-3, "{s:?}");
    }

    /// A rotation by 2π in the plane plus a contraction of a third direction by e^(−1):
    /// multipliers 1, 1 (double) and e^(−1); one of the unit ones is marked trivial.
    /// A cosine sampled at 21 points whose peak falls between two samples: the parabola
    /// recovers the peak 1 to O(h⁴) where the samples miss it by 1 − cos(π/20) = 1.2e-2.
    #[test]
    fn issue20_period_stats_refine_a_peak_between_samples() {
        let n = 21;
        let t: Vec<f64> = (0..n).map(|k| k as f64 / (n - 1) as f64).collect();
        let v: Vec<f64> = t
            .iter()
            .map(|t| (2.0 * std::f64::consts::PI * (t - 0.025)).cos())
            .collect();
        let s = period_stats("v", &t, &v);
        assert!(
            (s.max - 1.0).abs() < 1e-3 && (s.min + 1.0).abs() < 1e-3,
            "{s:?}"
        );
        assert!(stats("v", &t, &v).max < 0.99);
    }

    #[test]
    fn issue20_floquet_marks_the_unit_multiplier() {
        let m = DMatrix::from_row_slice(3, 3, &[1.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 1.0]);
        let f = floquet(&m);
        assert_eq!(f.iter().filter(|m| m.trivial).count(), 1);
        assert!(f[0].trivial || f[1].trivial);
        assert!((f[2].modulus() - 0.5).abs() < 1e-15);
    }
}
