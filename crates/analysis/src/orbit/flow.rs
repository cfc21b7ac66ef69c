//! The autonomous flow of a model's differential states and its variational equations.
//!
//! The DAE `ẋ = f(x, z)`, `0 = g(x, z)` is reduced to the ODE `ξ̇ = f̃(ξ)` over the scaled
//! differential states `ξ_i = x_i / nominal_i` (cyclic coordinates left out, sources frozen
//! at the time `t0` the orbit is sought at): each evaluation solves `g = 0` for `z` by
//! Newton from the last `z`, and the state matrix is the Schur complement
//! `Ã = D⁻¹ (f_x − f_z g_z⁻¹ g_x) D` of the exact Jacobian (`D` = diag(nominal)).
//!
//! The flow and its sensitivity `Φ = ∂ξ(t)/∂ξ(0)` are integrated together by the
//! Dormand–Prince 5(4) pair (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.5) with
//! `Φ̇ = Ã(ξ)·Φ`, `Φ(0) = I`: the monodromy matrix is Φ(T), exact up to the integration
//! tolerance (no finite differences). The step size is controlled on ξ alone and Φ takes the
//! same steps (Bock's internal differentiation: Φ is then the exact derivative of the
//! discrete flow the shooting Newton iterates on, which is what its convergence needs).

use kirchhoff_flatten::Dae;
use nalgebra::{DMatrix, DVector};

use crate::{ignorable_states, AnalysisError};

/// The reduced, scaled, autonomous system with its work buffers.
pub struct Flow<'a> {
    dae: &'a Dae,
    p: &'a [f64],
    t0: f64,
    /// Solver-vector indices of the integrated differential states.
    pub active: Vec<usize>,
    /// Their nominal magnitudes (the scaling D).
    pub scale: Vec<f64>,
    /// Indices of the algebraic unknowns.
    alg: Vec<usize>,
    /// The full solver vector at the last evaluation (cyclic states and the last z).
    pub y: Vec<f64>,
    regs: Vec<f64>,
    rows: Vec<f64>,
    pattern: Vec<(usize, usize)>,
    jac_vals: Vec<f64>,
    jac: DMatrix<f64>,
    /// Evaluations of f̃ so far.
    pub evaluations: usize,
}

impl<'a> Flow<'a> {
    /// The flow of `dae` with parameters `p`, sources at `t0`, around the solver vector `y`.
    pub fn new(dae: &'a Dae, p: &'a [f64], t0: f64, y: &[f64]) -> Self {
        let ign = ignorable_states(dae);
        let active: Vec<usize> = (0..dae.n_diff).filter(|&i| !ign[i]).collect();
        let scale = active.iter().map(|&i| dae.states[i].nominal).collect();
        let pattern = dae.jacobian_pattern();
        let n = dae.size();
        Self {
            dae,
            p,
            t0,
            scale,
            active,
            alg: (dae.n_diff..n).collect(),
            y: y.to_vec(),
            regs: vec![0.0; dae.scratch_len().max(1)],
            rows: vec![0.0; n],
            jac_vals: vec![0.0; pattern.len()],
            pattern,
            jac: DMatrix::zeros(n, n),
            evaluations: 0,
        }
    }

    pub fn dim(&self) -> usize {
        self.active.len()
    }

    /// Names of the integrated states.
    pub fn names(&self) -> Vec<String> {
        self.active
            .iter()
            .map(|&i| self.dae.states[i].name.clone())
            .collect()
    }

    /// The scaled state ξ of a solver vector.
    pub fn scaled(&self, y: &[f64]) -> DVector<f64> {
        DVector::from_iterator(
            self.dim(),
            self.active.iter().zip(&self.scale).map(|(&i, s)| y[i] / s),
        )
    }

    fn set_state(&mut self, xi: &DVector<f64>) {
        for (k, &i) in self.active.iter().enumerate() {
            self.y[i] = xi[k] * self.scale[k];
        }
    }

    /// The rows F at the current solver vector into `rows`.
    fn eval_rows(&mut self) {
        self.dae.rhs(
            self.t0,
            &self.y,
            self.p,
            None,
            &mut self.regs,
            &mut self.rows,
        );
    }

    fn assemble_jacobian(&mut self) {
        self.dae.jacobian(
            self.t0,
            &self.y,
            self.p,
            None,
            &mut self.regs,
            &mut self.jac_vals,
        );
        self.jac.fill(0.0);
        for (&(r, c), v) in self.pattern.iter().zip(&self.jac_vals) {
            self.jac[(r, c)] += v;
        }
    }

    /// Solve the algebraic rows for z at the current differential states.
    fn solve_algebraic(&mut self) -> Result<(), AnalysisError> {
        if self.alg.is_empty() {
            return Ok(());
        }
        let na = self.alg.len();
        let nd = self.dae.n_diff;
        for _ in 0..50 {
            self.eval_rows();
            let g = DVector::from_iterator(na, self.rows[nd..].iter().copied());
            let converged = g
                .iter()
                .zip(&self.alg)
                .all(|(r, &i)| r.abs() <= 1e-12 * (1.0 + self.dae.states[i].nominal));
            if converged {
                return Ok(());
            }
            self.assemble_jacobian();
            let gz = self.jac.view((nd, nd), (na, na)).into_owned();
            let dz = gz.lu().solve(&g).ok_or_else(|| self.singular())?;
            let mut small = true;
            for (k, &i) in self.alg.iter().enumerate() {
                self.y[i] -= dz[k];
                small &= dz[k].abs() <= 1e-13 * (self.y[i].abs() + self.dae.states[i].nominal);
            }
            if small {
                return Ok(());
            }
        }
        Err(AnalysisError::OrbitAlgebraic {
            unknowns: self.alg_names(),
        })
    }

    fn alg_names(&self) -> String {
        self.alg
            .iter()
            .take(5)
            .map(|&i| self.dae.states[i].name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    }

    fn singular(&self) -> AnalysisError {
        AnalysisError::SingularAlgebraic {
            unknowns: self.alg_names(),
        }
    }

    /// ξ̇ = f̃(ξ) into `out`.
    pub fn rhs(&mut self, xi: &DVector<f64>, out: &mut DVector<f64>) -> Result<(), AnalysisError> {
        self.evaluations += 1;
        self.set_state(xi);
        self.solve_algebraic()?;
        self.eval_rows();
        for (k, &i) in self.active.iter().enumerate() {
            out[k] = self.rows[i] / self.scale[k];
        }
        if out.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(AnalysisError::OrbitNonFinite {
                states: self.names().join(", "),
            })
        }
    }

    /// The scaled state matrix Ã at ξ (after [`Flow::rhs`] at the same ξ has solved z).
    pub fn state_matrix(&mut self, xi: &DVector<f64>) -> Result<DMatrix<f64>, AnalysisError> {
        self.set_state(xi);
        self.solve_algebraic()?;
        self.assemble_jacobian();
        let n = self.dim();
        let fx = DMatrix::from_fn(n, n, |r, c| {
            self.jac[(self.active[r], self.active[c])] * self.scale[c] / self.scale[r]
        });
        if self.alg.is_empty() {
            return Ok(fx);
        }
        let (nd, na) = (self.dae.n_diff, self.alg.len());
        let fz = DMatrix::from_fn(n, na, |r, c| {
            self.jac[(self.active[r], nd + c)] / self.scale[r]
        });
        let gx = DMatrix::from_fn(na, n, |r, c| {
            self.jac[(nd + r, self.active[c])] * self.scale[c]
        });
        let gz = self.jac.view((nd, nd), (na, na)).into_owned();
        let dz = gz.lu().solve(&(-gx)).ok_or_else(|| self.singular())?;
        Ok(fx + fz * dz)
    }
}

/// Dormand–Prince 5(4) tableau (the system is autonomous: the nodes c are not needed).
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// b − b̂ (fifth- minus fourth-order weights): the local error estimate.
const E: [f64; 7] = [
    35.0 / 384.0 - 5179.0 / 57600.0,
    0.0,
    500.0 / 1113.0 - 7571.0 / 16695.0,
    125.0 / 192.0 - 393.0 / 640.0,
    -2187.0 / 6784.0 + 92097.0 / 339200.0,
    11.0 / 84.0 - 187.0 / 2100.0,
    -1.0 / 40.0,
];

/// Integration settings.
#[derive(Clone, Copy, Debug)]
pub struct FlowTolerances {
    /// Relative tolerance; the absolute one on the scaled states is `rtol` too (ξ ~ 1).
    pub rtol: f64,
    pub max_steps: usize,
}

/// One accepted step: its end time, state and derivative (for cubic Hermite output).
#[derive(Clone, Debug)]
pub struct Sample {
    pub t: f64,
    pub xi: DVector<f64>,
    pub dxi: DVector<f64>,
}

/// What an integration over `[0, t_end]` returns.
pub struct Trajectory {
    /// ξ(t_end).
    pub end: DVector<f64>,
    /// Φ(t_end) when the variational equations were integrated.
    pub monodromy: Option<DMatrix<f64>>,
    /// Accepted steps, the start included.
    pub samples: Vec<Sample>,
    pub steps: usize,
}

/// Integrate ξ (and Φ when `variational`) from 0 to `t_end`; `stop` may end the run early
/// at a step end (its time is then the trajectory's last sample).
pub fn integrate(
    flow: &mut Flow,
    xi0: &DVector<f64>,
    t_end: f64,
    variational: bool,
    tol: FlowTolerances,
    stop: &mut dyn FnMut(&Sample, &Sample) -> bool,
) -> Result<Trajectory, AnalysisError> {
    let n = flow.dim();
    let m = if variational { n } else { 0 };
    let mut xi = xi0.clone();
    let mut phi = DMatrix::<f64>::identity(n, m);
    let mut k = vec![DVector::zeros(n); 7];
    let mut kp: Vec<DMatrix<f64>> = vec![DMatrix::zeros(n, m); 7];
    flow.rhs(&xi, &mut k[0])?;
    if variational {
        kp[0] = flow.state_matrix(&xi)? * &phi;
    }
    let scale0 = xi.amax().max(1.0);
    let mut h = (1e-3 * t_end).min(0.01 * scale0 / k[0].amax().max(1e-300));
    let mut t = 0.0;
    let mut samples = vec![Sample {
        t: 0.0,
        xi: xi.clone(),
        dxi: k[0].clone(),
    }];
    let mut steps = 0;
    let mut stage = DVector::zeros(n);
    let mut stage_phi = DMatrix::zeros(n, m);
    while t < t_end {
        if steps >= tol.max_steps {
            return Err(AnalysisError::OrbitIntegration {
                t,
                cause: format!(
                    "{} steps without reaching t = {t_end:.6e} s (a stiff model? the orbit integrator is explicit)",
                    tol.max_steps
                ),
            });
        }
        let last = t + h >= t_end * (1.0 - 1e-14);
        if last {
            h = t_end - t;
        }
        for s in 1..7 {
            stage.copy_from(&xi);
            for (j, a) in A[s][..s].iter().enumerate() {
                if *a != 0.0 {
                    stage.axpy(h * a, &k[j], 1.0);
                }
            }
            let (done, rest) = k.split_at_mut(s);
            let _ = done;
            flow.rhs(&stage, &mut rest[0])?;
            if variational {
                stage_phi.copy_from(&phi);
                for (j, a) in A[s][..s].iter().enumerate() {
                    if *a != 0.0 {
                        stage_phi.zip_apply(&kp[j], |x, y| *x += h * a * y);
                    }
                }
                kp[s] = flow.state_matrix(&stage)? * &stage_phi;
            }
        }
        // stage 6 is the fifth-order solution (FSAL)
        let mut err = 0.0f64;
        for i in 0..n {
            let e: f64 = (0..7).map(|s| E[s] * k[s][i]).sum::<f64>() * h;
            let sc = tol.rtol * (1.0 + xi[i].abs().max(stage[i].abs()));
            err = err.max((e / sc).abs());
        }
        if !err.is_finite() {
            return Err(AnalysisError::OrbitIntegration {
                t,
                cause: "the local error is not finite".into(),
            });
        }
        if err <= 1.0 {
            t = if last { t_end } else { t + h };
            xi.copy_from(&stage);
            k.swap(0, 6);
            if variational {
                phi.copy_from(&stage_phi);
                kp.swap(0, 6);
            }
            steps += 1;
            let s = Sample {
                t,
                xi: xi.clone(),
                dxi: k[0].clone(),
            };
            let stopped = stop(samples.last().expect("the start is a sample"), &s);
            samples.push(s);
            if stopped {
                break;
            }
        }
        let factor = (0.9 * err.max(1e-10).powf(-0.2)).clamp(0.2, 5.0);
        h *= if err <= 1.0 { factor } else { factor.min(1.0) };
        if h <= 1e-14 * t_end.max(t) {
            return Err(AnalysisError::OrbitIntegration {
                t,
                cause: format!("the step size fell to {h:.3e} s"),
            });
        }
    }
    Ok(Trajectory {
        end: xi,
        monodromy: variational.then_some(phi),
        samples,
        steps,
    })
}

/// Cubic Hermite interpolation between two samples at time `t`.
pub fn hermite(a: &Sample, b: &Sample, t: f64) -> DVector<f64> {
    let h = b.t - a.t;
    if h <= 0.0 {
        return b.xi.clone();
    }
    let s = (t - a.t) / h;
    let h00 = (1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s);
    let h10 = s * (1.0 - s) * (1.0 - s);
    let h01 = s * s * (3.0 - 2.0 * s);
    let h11 = s * s * (s - 1.0);
    &a.xi * h00 + &a.dxi * (h * h10) + &b.xi * h01 + &b.dxi * (h * h11)
}
