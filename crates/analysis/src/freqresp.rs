//! Frequency response between a parameter (the input, e.g. a source's
//! amplitude) and a named variable (the output) at an operating point, from
//! the descriptor form `E·ẏ = J·y + B·u`, `v = C·y + D·u` with
//! `E = diag(1…1, 0…0)`: `G(jω) = C·(jωE − J)⁻¹·B + D`. B, C and D are
//! symbolic derivatives of the compiled rows and of the output expression.

use kirchhoff_flatten::Dae;
use kirchhoff_symbolic::Leaf;
use nalgebra::{Complex, DMatrix, DVector};

use crate::{dense_jacobian, AnalysisError};

/// One frequency point.
#[derive(Clone, Copy, Debug)]
pub struct ResponsePoint {
    pub freq_hz: f64,
    pub re: f64,
    pub im: f64,
}

impl ResponsePoint {
    pub fn mag(&self) -> f64 {
        self.re.hypot(self.im)
    }
    pub fn phase_deg(&self) -> f64 {
        self.im.atan2(self.re).to_degrees()
    }
}

pub fn frequency_response(
    dae: &Dae,
    t: f64,
    y: &[f64],
    p: &[f64],
    input_param: u32,
    output: &str,
    freqs_hz: &[f64],
) -> Result<Vec<ResponsePoint>, AnalysisError> {
    let n = dae.size();
    let mut pool = dae.pool.clone();
    // the input may drive other parameters through their expressions (a model
    // parameter used by a source): dp/du by perturbing the parameter table —
    // exact for the affine dependencies such expressions usually are
    let name = dae.params.names[input_param as usize].clone();
    let u0 = p[input_param as usize];
    let h = 1e-6 * (1.0 + u0.abs());
    let plus = crate::params_with(dae, std::slice::from_ref(&name), &[u0 + h]).map_err(|e| {
        AnalysisError::Eigen {
            message: e.to_string(),
        }
    })?;
    let minus = crate::params_with(dae, std::slice::from_ref(&name), &[u0 - h]).map_err(|e| {
        AnalysisError::Eigen {
            message: e.to_string(),
        }
    })?;
    let dp: Vec<(usize, f64)> = (0..p.len())
        .map(|i| (i, (plus[i] - minus[i]) / (2.0 * h)))
        .filter(|&(i, d)| d != 0.0 && !dae.params.discrete[i])
        .collect();
    let mut b = vec![0.0; n];
    for &(i, dpi) in &dp {
        let leaf = Leaf::Param(i as u32);
        for (k, &r) in dae.rows.iter().enumerate() {
            let d = pool.diff(r, leaf);
            b[k] += dae.eval_expr(&pool, d, t, y, p) * dpi;
        }
    }
    let out = *dae
        .variables
        .get(output)
        .ok_or_else(|| AnalysisError::Eigen {
            message: format!("no variable `{output}`"),
        })?;
    let c: Vec<f64> = (0..n)
        .map(|i| {
            let d = pool.diff(out, dae.state_leaf(i));
            dae.eval_expr(&pool, d, t, y, p)
        })
        .collect();
    let mut d = 0.0;
    for &(i, dpi) in &dp {
        let dd = pool.diff(out, Leaf::Param(i as u32));
        d += dae.eval_expr(&pool, dd, t, y, p) * dpi;
    }
    let j = dense_jacobian(dae, t, y, p, None);
    let bv = DVector::from_iterator(n, b.iter().map(|&x| Complex::new(x, 0.0)));
    let mut result = Vec::with_capacity(freqs_hz.len());
    for &f in freqs_hz {
        let w = 2.0 * std::f64::consts::PI * f;
        let mut m =
            DMatrix::<Complex<f64>>::from_fn(n, n, |r, col| Complex::new(-j[(r, col)], 0.0));
        for i in 0..dae.n_diff {
            m[(i, i)] += Complex::new(0.0, w);
        }
        // no unknowns (a model of springs between walls): the response is the feedthrough
        let x = if n == 0 {
            DVector::zeros(0)
        } else {
            m.lu()
                .solve(&bv)
                .ok_or_else(|| AnalysisError::SingularAlgebraic {
                    unknowns: format!("(jωE − J) is singular at {f} Hz"),
                })?
        };
        let mut g = Complex::new(d, 0.0);
        for i in 0..n {
            g += x[i] * c[i];
        }
        result.push(ResponsePoint {
            freq_hz: f,
            re: g.re,
            im: g.im,
        });
    }
    Ok(result)
}

/// The linear model at an operating point in descriptor form
/// `E·ẏ = A·y + B·u`, `v = C·y + D·u` over named states, inputs (parameters)
/// and outputs (variables), and reduced to state space `ẋ = Ar·x + Br·u`,
/// `v = Cr·x + Dr·u` with the algebraic unknowns eliminated.
#[derive(Clone, Debug)]
pub struct Descriptor {
    pub states: Vec<String>,
    pub differential: usize,
    pub inputs: Vec<String>,
    pub outputs: Vec<String>,
    pub e: DMatrix<f64>,
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
    pub ar: DMatrix<f64>,
    pub br: DMatrix<f64>,
    pub cr: DMatrix<f64>,
    pub dr: DMatrix<f64>,
}

pub fn descriptor(
    dae: &Dae,
    t: f64,
    y: &[f64],
    p: &[f64],
    inputs: &[u32],
    outputs: &[String],
) -> Result<Descriptor, AnalysisError> {
    let n = dae.size();
    let nd = dae.n_diff;
    let a = dense_jacobian(dae, t, y, p, None);
    let mut e = DMatrix::zeros(n, n);
    for i in 0..nd {
        e[(i, i)] = 1.0;
    }
    let mut pool = dae.pool.clone();
    let mut b = DMatrix::zeros(n, inputs.len());
    let mut d = DMatrix::zeros(outputs.len(), inputs.len());
    let outs: Vec<kirchhoff_symbolic::ExprId> = outputs
        .iter()
        .map(|o| {
            dae.variables
                .get(o)
                .copied()
                .ok_or_else(|| AnalysisError::Eigen {
                    message: format!("no variable `{o}`"),
                })
        })
        .collect::<Result<_, _>>()?;
    for (col, &ip) in inputs.iter().enumerate() {
        let name = dae.params.names[ip as usize].clone();
        let u0 = p[ip as usize];
        let h = 1e-6 * (1.0 + u0.abs());
        let plus =
            crate::params_with(dae, std::slice::from_ref(&name), &[u0 + h]).map_err(|e| {
                AnalysisError::Eigen {
                    message: e.to_string(),
                }
            })?;
        let minus =
            crate::params_with(dae, std::slice::from_ref(&name), &[u0 - h]).map_err(|e| {
                AnalysisError::Eigen {
                    message: e.to_string(),
                }
            })?;
        for i in 0..p.len() {
            let dpi = (plus[i] - minus[i]) / (2.0 * h);
            if dpi == 0.0 || dae.params.discrete[i] {
                continue;
            }
            let leaf = Leaf::Param(i as u32);
            for (k, &r) in dae.rows.iter().enumerate() {
                let dr = pool.diff(r, leaf);
                b[(k, col)] += dae.eval_expr(&pool, dr, t, y, p) * dpi;
            }
            for (k, &o) in outs.iter().enumerate() {
                let dd = pool.diff(o, leaf);
                d[(k, col)] += dae.eval_expr(&pool, dd, t, y, p) * dpi;
            }
        }
    }
    let mut c = DMatrix::zeros(outputs.len(), n);
    for (k, &o) in outs.iter().enumerate() {
        for i in 0..n {
            let dc = pool.diff(o, dae.state_leaf(i));
            c[(k, i)] = dae.eval_expr(&pool, dc, t, y, p);
        }
    }
    // eliminate the algebraic part: z = −G_z⁻¹(G_x x + B_z u)
    let (ar, br, cr, dr) = if nd == n {
        (a.clone(), b.clone(), c.clone(), d.clone())
    } else {
        let gz = a.view((nd, nd), (n - nd, n - nd)).into_owned();
        let lu = gz.lu();
        let singular = || AnalysisError::SingularAlgebraic {
            unknowns: dae.states[nd..]
                .iter()
                .map(|s| s.name.clone())
                .collect::<Vec<_>>()
                .join(", "),
        };
        let zx = lu
            .solve(&(-a.view((nd, 0), (n - nd, nd)).into_owned()))
            .ok_or_else(singular)?;
        let zu = lu
            .solve(&(-b.view((nd, 0), (n - nd, inputs.len())).into_owned()))
            .ok_or_else(singular)?;
        let fz = a.view((0, nd), (nd, n - nd)).into_owned();
        let cz = c.view((0, nd), (outputs.len(), n - nd)).into_owned();
        (
            a.view((0, 0), (nd, nd)).into_owned() + &fz * &zx,
            b.view((0, 0), (nd, inputs.len())).into_owned() + &fz * &zu,
            c.view((0, 0), (outputs.len(), nd)).into_owned() + &cz * &zx,
            &d + &cz * &zu,
        )
    };
    Ok(Descriptor {
        states: dae.states.iter().map(|s| s.name.clone()).collect(),
        differential: nd,
        inputs: inputs
            .iter()
            .map(|&i| dae.params.names[i as usize].clone())
            .collect(),
        outputs: outputs.to_vec(),
        e,
        a,
        b,
        c,
        d,
        ar,
        br,
        cr,
        dr,
    })
}
