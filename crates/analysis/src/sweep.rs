//! Parameter sweeps: equilibrium and modes over a grid of one or two
//! parameters, modes tracked from point to point by the modal assurance
//! criterion (MAC) so each keeps its identity, and Hopf points (crossings
//! of the imaginary axis) located by bisection.

use std::sync::atomic::{AtomicBool, Ordering};

use kirchhoff_flatten::Dae;
use rayon::prelude::*;

use crate::{equilibrium, linearize, modes, AnalysisError, EquilibriumOptions, Mode};

/// The modes at one parameter point, in tracked order.
///
/// A sweep keeps the eigenvalues of every point (index, frequency, damping,
/// λ, stability) but not the mode shapes and participations: a 100 × 100 map
/// of a 15-DOF model would hold ≈ 0.5 GB of them. Shapes are used while the
/// sweep runs, to track each mode from one point to the next, and dropped
/// after; [`point`] gives them at any chosen parameter values.
#[derive(Clone, Debug)]
pub struct SweepPoint {
    pub values: Vec<f64>,
    /// The modes, with empty `shape` and `participation`.
    pub modes: Vec<Mode>,
    /// Complex state-space eigenvectors of the modes, for tracking; kept only
    /// for the last point of a line while the sweep runs.
    shapes: Vec<Vec<(f64, f64)>>,
}

impl SweepPoint {
    /// This point as a sweep reports it: eigenvalues only.
    fn without_shapes(&self) -> SweepPoint {
        SweepPoint {
            values: self.values.clone(),
            modes: self
                .modes
                .iter()
                .map(|m| Mode {
                    index: m.index,
                    freq_hz: m.freq_hz,
                    damping_ratio: m.damping_ratio,
                    re: m.re,
                    im: m.im,
                    stable: m.stable,
                    shape: Vec::new(),
                    participation: Vec::new(),
                })
                .collect(),
            shapes: Vec::new(),
        }
    }
}

/// Parameter vector with named parameters replaced (dependent expressions re-evaluated).
pub fn params_with(
    dae: &Dae,
    names: &[String],
    values: &[f64],
) -> Result<Vec<f64>, kirchhoff_flatten::FlattenError> {
    let mut table = dae.params.clone();
    for (n, v) in names.iter().zip(values) {
        table.set_from(n, *v, &format!("--param {n} = {v}"))?;
    }
    let mut p = table.evaluate()?;
    // discrete values keep their current state
    for (i, d) in dae.params.discrete.iter().enumerate() {
        if *d {
            p[i] = dae.p[i];
        }
    }
    Ok(p)
}

/// Equilibrium (from `y_start`) and modes at one point, sources at t = 0.
pub fn point(
    dae: &Dae,
    p: &[f64],
    y_start: &[f64],
) -> Result<(Vec<f64>, Vec<Mode>), AnalysisError> {
    point_at(dae, 0.0, p, y_start)
}

/// Equilibrium (from `y_start`) and modes at one point, sources evaluated and
/// the system linearised at time `t`.
pub fn point_at(
    dae: &Dae,
    t: f64,
    p: &[f64],
    y_start: &[f64],
) -> Result<(Vec<f64>, Vec<Mode>), AnalysisError> {
    let opts = EquilibriumOptions {
        t,
        ..Default::default()
    };
    let eq = equilibrium(dae, p, y_start, &opts)?;
    let lin = linearize(dae, t, &eq.y, p, None)?;
    Ok((eq.y, modes(&lin)?))
}

/// From a point's parameter vector, the solver vector Newton starts from and
/// the parameter vector to use there, discrete part (friction, seal modes)
/// included; an error is reported as that point's failure.
pub type StartState<'a> = dyn Fn(&[f64]) -> Result<(Vec<f64>, Vec<f64>), String> + Sync + 'a;

/// Where the equilibrium search of each sweep point starts.
#[derive(Clone, Copy)]
pub enum SweepStart<'a> {
    /// Sources at t = 0, Newton from the previous point's equilibrium (from
    /// this vector at the first point, and again from it when that fails).
    Continue(&'a [f64]),
    /// Sources at `t`, Newton at every point from `state(p)`: e.g. the state
    /// a transient with that point's parameters reaches at `t`, for a model
    /// whose contacts and seals must first close (`sweep --from-time`).
    State { t: f64, state: &'a StartState<'a> },
}

impl SweepStart<'_> {
    /// Equilibrium and modes at parameters `p`; `prev` is the previous
    /// point's equilibrium (used by `Continue` only).
    fn solve(&self, dae: &Dae, p: &[f64], prev: &[f64]) -> Result<(Vec<f64>, Vec<Mode>), String> {
        match *self {
            // a retry from the start vector only when it is not where Newton just started
            SweepStart::Continue(y0) => point(dae, p, prev)
                .or_else(|e| {
                    if prev == y0 {
                        Err(e)
                    } else {
                        point(dae, p, y0)
                    }
                })
                .map_err(|e| e.to_string()),
            SweepStart::State { t, state } => {
                let (y_start, p_start) = state(p)?;
                point_at(dae, t, &p_start, &y_start).map_err(|e| e.to_string())
            }
        }
    }
    fn first(&self, dae: &Dae) -> Vec<f64> {
        match *self {
            SweepStart::Continue(y0) => y0.to_vec(),
            SweepStart::State { .. } => dae.y0(),
        }
    }
}

fn shape_vector(m: &Mode) -> Vec<(f64, f64)> {
    m.shape
        .iter()
        .map(|e| {
            (
                e.mag * e.phase_deg.to_radians().cos(),
                e.mag * e.phase_deg.to_radians().sin(),
            )
        })
        .collect()
}

/// MAC of two complex vectors: |aᴴb|² / (|a|²·|b|²).
fn mac(a: &[(f64, f64)], b: &[(f64, f64)]) -> f64 {
    let (mut re, mut im, mut na, mut nb) = (0.0, 0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        re += x.0 * y.0 + x.1 * y.1;
        im += x.0 * y.1 - x.1 * y.0;
        na += x.0 * x.0 + x.1 * x.1;
        nb += y.0 * y.0 + y.1 * y.1;
    }
    if na == 0.0 || nb == 0.0 {
        0.0
    } else {
        (re * re + im * im) / (na * nb)
    }
}

/// Reorder `next` so that mode k continues mode k of `prev` (greedy MAC assignment,
/// frequency proximity as a tie-break).
fn track(prev: &SweepPoint, mut next: SweepPoint) -> SweepPoint {
    let n = next.modes.len().min(prev.modes.len());
    let mut taken = vec![false; next.modes.len()];
    let mut order = Vec::with_capacity(next.modes.len());
    for k in 0..n {
        let best = (0..next.modes.len())
            .filter(|&j| !taken[j])
            .max_by(|&a, &b| {
                let score = |j: usize| {
                    let df = (next.modes[j].freq_hz - prev.modes[k].freq_hz).abs()
                        / (1.0 + prev.modes[k].freq_hz.abs());
                    mac(&prev.shapes[k], &next.shapes[j]) - 1e-3 * df
                };
                score(a).total_cmp(&score(b))
            });
        if let Some(j) = best {
            taken[j] = true;
            order.push(j);
        }
    }
    order.extend((0..next.modes.len()).filter(|&j| !taken[j]));
    let modes: Vec<Mode> = order.iter().map(|&j| next.modes[j].clone()).collect();
    let shapes: Vec<Vec<(f64, f64)>> = order.iter().map(|&j| next.shapes[j].clone()).collect();
    next.modes = modes;
    next.shapes = shapes;
    for (i, m) in next.modes.iter_mut().enumerate() {
        m.index = i + 1;
    }
    next
}

/// Sweep along `values` of one parameter from `y0`, continuing the
/// equilibrium from point to point; points that fail are reported as errors.
pub fn sweep_line(
    dae: &Dae,
    names: &[String],
    fixed: &[f64],
    values: &[f64],
    y0: &[f64],
) -> Vec<Result<SweepPoint, String>> {
    sweep_line_until(dae, names, fixed, values, y0, &AtomicBool::new(false))
}

/// [`sweep_line`] that stops dispatching points once `stop` is set (Ctrl-C):
/// the result then holds only the points finished before, in order, so it
/// may be shorter than `values`.
pub fn sweep_line_until(
    dae: &Dae,
    names: &[String],
    fixed: &[f64],
    values: &[f64],
    y0: &[f64],
    stop: &AtomicBool,
) -> Vec<Result<SweepPoint, String>> {
    sweep_line_with(dae, names, fixed, values, SweepStart::Continue(y0), stop)
}

/// [`sweep_line_until`] with each point's equilibrium search started as
/// `start` says.
pub fn sweep_line_with(
    dae: &Dae,
    names: &[String],
    fixed: &[f64],
    values: &[f64],
    start: SweepStart,
    stop: &AtomicBool,
) -> Vec<Result<SweepPoint, String>> {
    let mut out: Vec<Result<SweepPoint, String>> = Vec::with_capacity(values.len());
    let mut y = start.first(dae);
    let mut last: Option<SweepPoint> = None;
    for &v in values {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        let mut all = fixed.to_vec();
        all.insert(0, v);
        let p = match params_with(dae, names, &all) {
            Ok(p) => p,
            Err(e) => {
                out.push(Err(e.to_string()));
                continue;
            }
        };
        match start.solve(dae, &p, &y) {
            Ok((y_eq, ms)) => {
                y = y_eq;
                let shapes = ms.iter().map(shape_vector).collect();
                let mut sp = SweepPoint {
                    values: all.clone(),
                    modes: ms,
                    shapes,
                };
                if let Some(prev) = &last {
                    sp = track(prev, sp);
                }
                out.push(Ok(sp.without_shapes()));
                last = Some(sp);
            }
            Err(e) => out.push(Err(e)),
        }
    }
    out
}

/// A two-parameter grid: lines along the first parameter, computed in parallel over the second.
pub fn sweep_grid(
    dae: &Dae,
    names: &[String],
    first: &[f64],
    second: &[f64],
    y0: &[f64],
    progress: &(dyn Fn() + Sync),
) -> Vec<Vec<Result<SweepPoint, String>>> {
    sweep_grid_until(
        dae,
        names,
        first,
        second,
        y0,
        progress,
        &AtomicBool::new(false),
    )
}

/// [`sweep_grid`] that stops dispatching points once `stop` is set: lines
/// not started come back empty, the line in progress holds its finished
/// points.
pub fn sweep_grid_until(
    dae: &Dae,
    names: &[String],
    first: &[f64],
    second: &[f64],
    y0: &[f64],
    progress: &(dyn Fn() + Sync),
    stop: &AtomicBool,
) -> Vec<Vec<Result<SweepPoint, String>>> {
    sweep_grid_with(
        dae,
        names,
        first,
        second,
        SweepStart::Continue(y0),
        progress,
        stop,
    )
}

/// [`sweep_grid_until`] with each point's equilibrium search started as
/// `start` says.
pub fn sweep_grid_with(
    dae: &Dae,
    names: &[String],
    first: &[f64],
    second: &[f64],
    start: SweepStart,
    progress: &(dyn Fn() + Sync),
    stop: &AtomicBool,
) -> Vec<Vec<Result<SweepPoint, String>>> {
    second
        .par_iter()
        .map(|&v2| {
            let line = sweep_line_with(dae, names, &[v2], first, start, stop);
            progress();
            line
        })
        .collect()
}

/// A crossing of the imaginary axis located between two sweep values.
#[derive(Clone, Debug)]
pub struct Hopf {
    pub value: f64,
    pub freq_hz: f64,
    /// True when the system becomes unstable with increasing parameter.
    pub to_unstable: bool,
}

/// Whether any mode is unstable at a parameter value, and the frequency of the least stable mode.
fn unstable_at(dae: &Dae, name: &str, v: f64, start: SweepStart) -> Option<(bool, f64)> {
    let p = params_with(dae, &[name.to_string()], &[v]).ok()?;
    let (_, ms) = start.solve(dae, &p, &start.first(dae)).ok()?;
    let worst = ms.iter().max_by(|a, b| a.re.total_cmp(&b.re))?;
    Some((ms.iter().any(|m| !m.stable), worst.freq_hz))
}

/// Locate every stability change along a one-parameter sweep by bisection to `tol`·range.
pub fn refine_hopf(
    dae: &Dae,
    name: &str,
    points: &[Result<SweepPoint, String>],
    y0: &[f64],
    tol: f64,
) -> Vec<Hopf> {
    refine_hopf_with(dae, name, points, SweepStart::Continue(y0), tol)
}

/// [`refine_hopf`] with each bisection point's equilibrium search started as
/// `start` says (the sweep's own start).
pub fn refine_hopf_with(
    dae: &Dae,
    name: &str,
    points: &[Result<SweepPoint, String>],
    start: SweepStart,
    tol: f64,
) -> Vec<Hopf> {
    let ok: Vec<(f64, bool)> = points
        .iter()
        .filter_map(|p| p.as_ref().ok())
        .map(|p| (p.values[0], p.modes.iter().any(|m| !m.stable)))
        .collect();
    let range = ok.last().map(|l| l.0).unwrap_or(0.0) - ok.first().map(|f| f.0).unwrap_or(0.0);
    let eps = tol * range.abs().max(1e-300);
    let mut out = Vec::new();
    for w in ok.windows(2) {
        let ((a, sa), (b, sb)) = (w[0], w[1]);
        if sa == sb {
            continue;
        }
        let (mut lo, mut hi) = (a, b);
        while (hi - lo).abs() > eps {
            let mid = 0.5 * (lo + hi);
            match unstable_at(dae, name, mid, start) {
                Some((u, _)) if u == sa => lo = mid,
                Some(_) => hi = mid,
                None => break,
            }
        }
        let value = 0.5 * (lo + hi);
        let freq_hz = unstable_at(dae, name, value, start)
            .map(|x| x.1)
            .unwrap_or(f64::NAN);
        out.push(Hopf {
            value,
            freq_hz,
            to_unstable: !sa && sb,
        });
    }
    out
}
