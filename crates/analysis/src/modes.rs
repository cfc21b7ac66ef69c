//! Modes: eigenpairs of the balanced state matrix, reported as frequency
//! (|λ|/2π, 0 for real eigenvalues), damping ratio ζ = −Re λ/|λ|,
//! stability (Re λ > 0 is unstable) and shapes on named variables.

use crate::{balance, AnalysisError, Linearization};
use faer::Mat;

/// One component of a mode shape.
#[derive(Clone, Debug)]
pub struct ShapeEntry {
    pub name: String,
    /// Magnitude, the largest of the shape being 1.
    pub mag: f64,
    /// Phase relative to the largest component, degrees.
    pub phase_deg: f64,
}

#[derive(Clone, Debug)]
pub struct Mode {
    pub index: usize,
    pub freq_hz: f64,
    pub damping_ratio: f64,
    pub re: f64,
    pub im: f64,
    pub stable: bool,
    pub shape: Vec<ShapeEntry>,
    /// Share of the mode in each component (summing to 1): the squared shape
    /// magnitudes of the component's states, each relative to its nominal
    /// magnitude, so that states of different units weigh alike.
    pub participation: Vec<(String, f64)>,
}

/// The size below which an eigenvalue's real part (or a whole eigenvalue)
/// is round-off: 10⁻⁹·max|λ| over the spectrum.
///
/// A computed eigenvalue is exact for a matrix within about n·ε·‖A‖ of A
/// (backward stability of the QR algorithm), so its error is relative to
/// the spectrum's scale, not to its own size: a rigid or free coordinate's
/// eigenvalue 0 comes out as ±10⁻¹¹ next to hydraulic modes of 10⁵ s⁻¹ (a
/// disc speed read as unstable at 2.7·10⁻¹¹, issue 18.16). The factor 10⁻⁹
/// leaves room for the balancing and for ill-conditioned eigenvalues while
/// staying far below any physical growth rate of the same model.
pub fn round_off(modes: &[Mode]) -> f64 {
    let radius = modes
        .iter()
        .map(|m| m.re.hypot(m.im))
        .fold(0.0_f64, f64::max);
    1e-9 * radius
}

/// Eigenvalues with Im λ ≥ 0 (one of each conjugate pair), sorted by frequency then real part.
/// `stable` is Re λ ≤ [`round_off`] of the spectrum.
pub fn modes(lin: &Linearization) -> Result<Vec<Mode>, AnalysisError> {
    let n = lin.a.nrows();
    if n == 0 {
        return Ok(Vec::new());
    }
    let mut b = lin.a.clone();
    let d = balance(&mut b);
    let m = Mat::<f64>::from_fn(n, n, |i, j| b[(i, j)]);
    let eig = m.eigen().map_err(|e| AnalysisError::Eigen {
        message: format!("{e:?}"),
    })?;
    let (u, s) = (eig.U(), eig.S());
    let mut out = Vec::new();
    for k in 0..n {
        let lam = s[k];
        let (re, im) = (lam.re, lam.im);
        let mag = (re * re + im * im).sqrt();
        let real = im.abs() <= 1e-10 * mag.max(1e-300);
        if im < 0.0 && !real {
            continue;
        }
        // eigenvector of A = D·v, extended to the eliminated algebraic unknowns
        let vx: Vec<(f64, f64)> = (0..n)
            .map(|i| (d[i] * u[(i, k)].re, d[i] * u[(i, k)].im))
            .collect();
        let entries: Vec<(String, f64, f64)> = vx
            .iter()
            .enumerate()
            .map(|(i, &(r, c))| (lin.states[i].clone(), r, c))
            .collect();
        // (shapes are reported on the states; algebraic unknowns such as constraint
        // forces or dummy derivatives have other units and would swamp the normalisation)
        let shape = normalise(&entries);
        let participation = participation(&shape, &lin.nominal);
        let freq_hz = if real {
            0.0
        } else {
            mag / (2.0 * std::f64::consts::PI)
        };
        let damping_ratio = if mag > 0.0 { -re / mag } else { 0.0 };
        // judged below, against the whole spectrum
        let stable = true;
        out.push(Mode {
            index: 0,
            freq_hz,
            damping_ratio,
            re,
            im: if real { 0.0 } else { im },
            stable,
            shape,
            participation,
        });
    }
    let tol = round_off(&out);
    for m in &mut out {
        m.stable = m.re <= tol;
    }
    out.sort_by(|a, b| a.freq_hz.total_cmp(&b.freq_hz).then(a.re.total_cmp(&b.re)));
    for (i, m) in out.iter_mut().enumerate() {
        m.index = i + 1;
    }
    Ok(out)
}

/// The component a state belongs to: its name without the last segment.
fn component_of(state: &str) -> &str {
    state.rsplit_once('.').map(|(c, _)| c).unwrap_or(state)
}

fn participation(shape: &[ShapeEntry], nominal: &[f64]) -> Vec<(String, f64)> {
    let mut shares: Vec<(String, f64)> = Vec::new();
    let mut total = 0.0;
    for (e, &nom) in shape.iter().zip(nominal) {
        let w = (e.mag / nom.max(1e-300)).powi(2);
        total += w;
        let c = component_of(&e.name);
        match shares.iter_mut().find(|(n, _)| n == c) {
            Some(s) => s.1 += w,
            None => shares.push((c.to_string(), w)),
        }
    }
    for s in &mut shares {
        s.1 /= total.max(1e-300);
    }
    shares.sort_by(|a, b| b.1.total_cmp(&a.1));
    shares
}

/// Magnitudes relative to the largest state component, phases relative to it.
fn normalise(entries: &[(String, f64, f64)]) -> Vec<ShapeEntry> {
    let (kmax, _) = entries
        .iter()
        .enumerate()
        .map(|(i, e)| (i, e.1.hypot(e.2)))
        .fold((0, -1.0), |acc, x| if x.1 > acc.1 { x } else { acc });
    let (mr, mi) = (entries[kmax].1, entries[kmax].2);
    let mmax = mr.hypot(mi).max(1e-300);
    let ref_phase = mi.atan2(mr);
    entries
        .iter()
        .map(|(name, r, c)| {
            let mag = r.hypot(*c) / mmax;
            let mut ph = (c.atan2(*r) - ref_phase).to_degrees();
            while ph > 180.0 {
                ph -= 360.0;
            }
            while ph <= -180.0 {
                ph += 360.0;
            }
            ShapeEntry {
                name: name.clone(),
                mag,
                phase_deg: if mag < 1e-12 { 0.0 } else { ph },
            }
        })
        .collect()
}
