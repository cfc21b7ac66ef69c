//! The first Lyapunov coefficient at a Hopf point.
//!
//! With `Ã q = iω q`, `Ãᵀ p = −iω p`, `⟨p, q⟩ = p̄ᵀq = 1` and B, C the second and third
//! derivatives of the (scaled, reduced) vector field at the equilibrium (Kuznetsov,
//! *Elements of Applied Bifurcation Theory*, 3rd ed., eq. 3.20 and §10.2):
//!
//! `l₁ = (1/2ω) Re[ ⟨p, C(q,q,q̄)⟩ − 2⟨p, B(q, Ã⁻¹B(q,q̄))⟩ + ⟨p, B(q̄, (2iω − Ã)⁻¹B(q,q))⟩ ]`.
//!
//! B and C are directional derivatives of the **exact** Jacobian: `B(u,v) = DÃ[v]·u` by a
//! central difference of Ã along v, `C(u,v,w) = D²Ã[v,w]·u` by a second central difference
//! (both exact for polynomial models up to rounding; O(h²) otherwise).
//!
//! l₁ depends on how q is normalised; here `q̄ᵀq = ½` (scaled states), so that for the
//! normal form `ż = (μ + iω) z + c₁ z|z|²` in the coordinate z of `x − x* ≈ 2 Re(z q)`,
//! `l₁ = Re c₁ / ω` and a cycle of radius `|z| = √(−μ / (ω l₁))` exists (Stuart–Landau:
//! `ẇ = (μ + iω) w + (a + ib) w|w|²` has `l₁ = a/ω` and radius `√(−μ/a)`).

use kirchhoff_flatten::Dae;
use nalgebra::{Complex, DMatrix, DVector};

use super::flow::Flow;
use crate::AnalysisError;

type CVec = DVector<Complex<f64>>;

/// The local picture at a Hopf point.
#[derive(Clone, Debug)]
pub struct HopfNormalForm {
    /// Angular frequency of the critical pair (rad/s).
    pub omega: f64,
    /// First Lyapunov coefficient (normalisation in the module doc): negative is supercritical.
    pub l1: f64,
    /// The real part of the critical eigenvalue at the point (≈ 0 at a Hopf point).
    pub re: f64,
    /// Names of the differential states and the critical eigenvector on them, physical
    /// units, with `x − x* ≈ 2 Re(z q)`.
    pub states: Vec<String>,
    pub q: Vec<Complex<f64>>,
}

impl HopfNormalForm {
    /// Negative l₁: the cycle is born stable on the unstable side of the equilibrium.
    pub fn supercritical(&self) -> bool {
        self.l1 < 0.0
    }
    /// The radius |z| of the predicted cycle where the critical pair has real part `mu`
    /// (None where no small cycle exists: `mu·l₁ > 0` is required negative).
    pub fn radius(&self, mu: f64) -> Option<f64> {
        let r2 = -mu / (self.omega * self.l1);
        (r2 > 0.0).then(|| r2.sqrt())
    }
}

struct Derivs<'f, 'a> {
    flow: &'f mut Flow<'a>,
    xi: DVector<f64>,
}

impl Derivs<'_, '_> {
    fn a_at(&mut self, shift: &DVector<f64>) -> Result<DMatrix<f64>, AnalysisError> {
        let x = &self.xi + shift;
        self.flow.state_matrix(&x)
    }
    /// B(u, v) for real u, v.
    fn b(&mut self, u: &DVector<f64>, v: &DVector<f64>) -> Result<DVector<f64>, AnalysisError> {
        let nv = v.norm();
        if nv == 0.0 {
            return Ok(DVector::zeros(u.len()));
        }
        let h = 1e-4 * (1.0 + self.xi.amax());
        let d = v * (h / nv);
        let ap = self.a_at(&d)?;
        let am = self.a_at(&(-&d))?;
        Ok((ap - am) * u * (nv / (2.0 * h)))
    }
    /// C(u, v, w) for real u, v, w.
    fn c(
        &mut self,
        u: &DVector<f64>,
        v: &DVector<f64>,
        w: &DVector<f64>,
    ) -> Result<DVector<f64>, AnalysisError> {
        let (nv, nw) = (v.norm(), w.norm());
        if nv == 0.0 || nw == 0.0 {
            return Ok(DVector::zeros(u.len()));
        }
        let h = 1e-3 * (1.0 + self.xi.amax());
        let (dv, dw) = (v * (h / nv), w * (h / nw));
        let app = self.a_at(&(&dv + &dw))?;
        let apm = self.a_at(&(&dv - &dw))?;
        let amp = self.a_at(&(-&dv + &dw))?;
        let amm = self.a_at(&(-&dv - &dw))?;
        Ok((app - apm - amp + amm) * u * (nv * nw / (4.0 * h * h)))
    }
    /// B over complex vectors, by bilinearity.
    fn bc(&mut self, u: &CVec, v: &CVec) -> Result<CVec, AnalysisError> {
        let (ur, ui) = parts(u);
        let (vr, vi) = parts(v);
        let rr = self.b(&ur, &vr)?;
        let ii = self.b(&ui, &vi)?;
        let ri = self.b(&ur, &vi)?;
        let ir = self.b(&ui, &vr)?;
        Ok(join(&(rr - ii), &(ri + ir)))
    }
    /// C over complex vectors, by trilinearity (eight real terms).
    fn cc(&mut self, u: &CVec, v: &CVec, w: &CVec) -> Result<CVec, AnalysisError> {
        let args = [parts(u), parts(v), parts(w)];
        let mut out = CVec::zeros(u.len());
        for mask in 0..8u32 {
            let pick = |k: usize| {
                if mask & (1 << k) == 0 {
                    &args[k].0
                } else {
                    &args[k].1
                }
            };
            let term = self.c(pick(0), pick(1), pick(2))?;
            // i^(number of imaginary parts picked)
            let coef = match mask.count_ones() % 4 {
                0 => Complex::new(1.0, 0.0),
                1 => Complex::new(0.0, 1.0),
                2 => Complex::new(-1.0, 0.0),
                _ => Complex::new(0.0, -1.0),
            };
            out += term.map(|x| coef * x);
        }
        Ok(out)
    }
}

fn parts(v: &CVec) -> (DVector<f64>, DVector<f64>) {
    (v.map(|z| z.re), v.map(|z| z.im))
}

fn join(re: &DVector<f64>, im: &DVector<f64>) -> CVec {
    re.zip_map(im, Complex::new)
}

/// Null vector of `m − λI` by inverse iteration (λ an eigenvalue of m).
fn null_vector(m: &DMatrix<f64>, lambda: Complex<f64>) -> Option<CVec> {
    let n = m.nrows();
    let shift = lambda * (1.0 + 1e-10) + Complex::new(1e-12, 0.0);
    let shifted = DMatrix::from_fn(n, n, |r, c| {
        Complex::new(m[(r, c)], 0.0)
            - if r == c {
                shift
            } else {
                Complex::new(0.0, 0.0)
            }
    });
    let lu = shifted.lu();
    let mut v = CVec::from_fn(n, |i, _| Complex::new(1.0 + 0.1 * i as f64, 0.3));
    for _ in 0..4 {
        v = lu.solve(&v)?;
        let norm = v.norm();
        if !norm.is_finite() || norm == 0.0 {
            return None;
        }
        v /= Complex::new(norm, 0.0);
    }
    Some(v)
}

/// l₁ and the critical eigenvector at the equilibrium `y_eq` of `dae` with parameters `p`
/// (sources at `t0`); the critical pair is the one with the smallest |Re λ| and Im λ > 0.
pub fn lyapunov_coefficient(
    dae: &Dae,
    p: &[f64],
    y_eq: &[f64],
    t0: f64,
) -> Result<HopfNormalForm, AnalysisError> {
    let mut flow = Flow::new(dae, p, t0, y_eq);
    let xi = flow.scaled(y_eq);
    let a = flow.state_matrix(&xi)?;
    let lambda = a
        .complex_eigenvalues()
        .iter()
        .copied()
        .filter(|z| z.im > 0.0)
        .min_by(|x, y| x.re.abs().total_cmp(&y.re.abs()))
        .ok_or(AnalysisError::NoOscillatoryPair)?;
    let omega = lambda.im;
    let crit = Complex::new(0.0, omega);
    let eig_fail = || AnalysisError::Eigen {
        message: format!("no eigenvector for the critical pair ±{omega:.6e}i"),
    };
    let mut q = null_vector(&a, lambda).ok_or_else(eig_fail)?;
    let mut w = null_vector(&a.transpose(), lambda).ok_or_else(eig_fail)?;
    // q̄ᵀq = ½, then wᵀq = 1 (w = p̄)
    q /= Complex::new(q.norm() * 2f64.sqrt(), 0.0);
    let wq: Complex<f64> = w.iter().zip(q.iter()).map(|(a, b)| a * b).sum();
    w /= wq;
    let dot = |x: &CVec| -> Complex<f64> { w.iter().zip(x.iter()).map(|(a, b)| a * b).sum() };
    let n = q.len();
    let ac = a.map(|x| Complex::new(x, 0.0));
    let qb = q.conjugate();
    let mut d = Derivs {
        flow: &mut flow,
        xi,
    };
    let c3 = d.cc(&q, &q, &qb)?;
    let b11 = d.bc(&q, &qb)?;
    let b20 = d.bc(&q, &q)?;
    let singular = || AnalysisError::Eigen {
        message: "the state matrix is singular at the Hopf point (a zero eigenvalue too)".into(),
    };
    let h11 = ac.clone().lu().solve(&b11).ok_or_else(singular)?;
    let m20 = DMatrix::from_fn(n, n, |r, c| {
        (if r == c {
            crit * 2.0
        } else {
            Complex::new(0.0, 0.0)
        }) - ac[(r, c)]
    });
    let h20 = m20.lu().solve(&b20).ok_or_else(singular)?;
    let t2 = d.bc(&q, &h11)?;
    let t3 = d.bc(&qb, &h20)?;
    let total = dot(&c3) - dot(&t2) * 2.0 + dot(&t3);
    let l1 = total.re / (2.0 * omega);
    if !l1.is_finite() {
        return Err(AnalysisError::NonFinite {
            what: "the first Lyapunov coefficient".into(),
            equations: flow.names().join(", "),
        });
    }
    let q_phys = q.iter().zip(&flow.scale).map(|(z, s)| z * *s).collect();
    Ok(HopfNormalForm {
        omega,
        l1,
        re: lambda.re,
        states: flow.names(),
        q: q_phys,
    })
}
