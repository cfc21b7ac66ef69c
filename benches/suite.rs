//! The benchmark suite of issue 6 (`cargo bench --bench suite`): Kirchhoff
//! against a hand-written diffsol program and against peer tools, as ratios
//! measured in one invocation on the same machine.
//!
//! Cases:
//!
//! - **(a) line chain**: a raised-cosine 5 MPa pressure source (0.1 s rise,
//!   then held) drives an N-segment line (per segment: inertance
//!   I = 5e5 Pa·s²/m³, laminar resistance R = 1e8 Pa·s/m³, volume 1e-7 m³ at
//!   K = 1.5 GPa) into a piston of A = 1e-4 m² that pushes N masses
//!   (0.05 kg) joined by spring-dampers (1e7 N/m, 20 N·s/m) to a wall; 0.2 s
//!   from rest, rtol 1e-6, atol 1e-9 (Kirchhoff scales atol by each state's
//!   nominal magnitude), output every 1 ms. N = 10, 200, 1000. The system is
//!   linear: its exact answer is propagated with matrix exponentials (see
//!   [`reference`]), and every solution's error is measured against it.
//! - **hand**: the same equations hand-coded on diffsol (same method,
//!   tolerances, dense/sparse choice, restart at the rise's end, exact
//!   Jacobian): the floor for Kirchhoff's overhead.
//! - **peers**: bench/peers/*.py (SciPy BDF and Radau, CasADi IDAS and CVODES,
//!   CVODES with max order 2) and Octave ode15s, each at several tolerances;
//!   their integration time is interpolated (log–log) to Kirchhoff's error, so
//!   the ratios are at equal accuracy.
//! - **(b)** models/brakes/liette_caliper.json for 3 s, **(c)**
//!   models/brakes/chevillot_70dof_separating.json for 3 s, **(d)** a 100 × 100
//!   stability map of models/brakes/sinou_whirl.json (both when they exist),
//!   **(e)** load + flatten of the largest chain.
//!
//! Every case runs in a child process (this binary re-invoked with
//! `--child …`) so that its peak memory (VmHWM) is its own.
//!
//! Arguments after `--`: `--n 10,200` (chain sizes), `--no-peers`,
//! `--peer-timeout SECONDS` (default 300; also the limit for (b)–(d)), `--skip-peer LABEL` (a label as
//! printed, e.g. "SciPy BDF"; repeatable), `--runs K` (Kirchhoff and hand repetitions,
//! median; default 3), `--only a,b,c,c-rhs,d,e,peers` (`c-rhs`: only the
//! cost of one right-hand side of (c), which `c` also prints),
//! `--write-model PATH N` (write the chain netlist and exit).
//! This is a benchmark, not a test: nothing here asserts on time.

use std::cell::{Cell, RefCell};
use std::collections::BTreeMap;
use std::hint::black_box;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use diffsol::matrix::sparsity::MatrixSparsity;
use diffsol::matrix::MatrixRef;
use diffsol::{
    ConstantOp, DefaultDenseMatrix, FaerSparseLU, FaerSparseMat, FaerVec, LinearSolver, Matrix,
    NalgebraLU, NalgebraMat, NalgebraVec, NonLinearOp, NonLinearOpJacobian, OdeBuilder,
    OdeEquations, OdeEquationsRef, OdeSolverMethod, OdeSolverState, OdeSolverStopReason, Op,
    RkState, Tableau, UnitCallable, Vector, VectorCommon, VectorIndex, VectorRef,
};
use nalgebra::DMatrix;
use serde_json::{json, Value};

use kirchhoff::flatten::flatten;
use kirchhoff::netlist::load_str;
use kirchhoff::sim::system::ModelSystem;
use kirchhoff::sim::{SimRequest, Solver};
use kirchhoff::solve::{DaeSystem, DENSE_MAX_STATES};

// ------------------------------------------------------------ the problem

/// Source amplitude [Pa] and rise time [s].
const P0: f64 = 5e6;
const T_RISE: f64 = 0.1;
/// Per line segment: inertance [Pa·s²/m³], resistance [Pa·s/m³], volume [m³], bulk modulus [Pa].
const I_SEG: f64 = 5e5;
const R_SEG: f64 = 1e8;
const V_SEG: f64 = 1e-7;
const K_BULK: f64 = 1.5e9;
/// Piston area [m²]; per chain link: mass [kg], stiffness [N/m], damping [N·s/m].
const AREA: f64 = 1e-4;
const M_SEG: f64 = 0.05;
const K_SEG: f64 = 1e7;
const D_SEG: f64 = 20.0;
const T_END: f64 = 0.2;
const DT_OUT: f64 = 1e-3;
const RTOL: f64 = 1e-6;
const ATOL: f64 = 1e-9;
/// Kirchhoff's nominal magnitudes (crates/flatten/src/dae.rs `nominal_of`): atol_i = atol·nominal_i.
const NOM_Q: f64 = 1e-5;
const NOM_P: f64 = 1e5;
const NOM_X: f64 = 1.0;
const NOM_V: f64 = 1.0;

/// Output times k·DT_OUT, k = 0..=200.
fn n_out() -> usize {
    (T_END / DT_OUT).round() as usize + 1
}

/// Canonical state order of every solution file: per segment (I_i.q, V_i.p),
/// then per mass (m_j.x, m_j.v) — also the hand-written state vector.
fn canonical_names(n: usize) -> Vec<String> {
    let mut v = Vec::with_capacity(4 * n);
    for i in 1..=n {
        v.push(format!("I{i}.q"));
        v.push(format!("V{i}.p"));
    }
    for j in 1..=n {
        v.push(format!("m{j}.x"));
        v.push(format!("m{j}.v"));
    }
    v
}

fn nominals(n: usize) -> Vec<f64> {
    let mut v = Vec::with_capacity(4 * n);
    for _ in 0..n {
        v.push(NOM_Q);
        v.push(NOM_P);
    }
    for _ in 0..n {
        v.push(NOM_X);
        v.push(NOM_V);
    }
    v
}

/// The raised-cosine source pressure.
fn source(t: f64) -> f64 {
    if t < T_RISE {
        0.5 * P0 * (1.0 - (std::f64::consts::PI * t / T_RISE).cos())
    } else {
        P0
    }
}

/// The chain as a Kirchhoff netlist (library parts only).
fn netlist(n: usize) -> String {
    let mut comps = serde_json::Map::new();
    let mut conns: Vec<Value> = Vec::new();
    comps.insert(
        "source".into(),
        json!({"type": "signal.Expression",
               "params": {"expr": "=if(t < T_rise, P0*(1 - cos(pi*t/T_rise))/2, P0)"}}),
    );
    comps.insert("pump".into(), json!({"type": "hydraulic.PressureSource"}));
    conns.push(json!(["source.y", "pump.p_set"]));
    conns.push(json!(["pump.port", "I1.a"]));
    for i in 1..=n {
        comps.insert(
            format!("I{i}"),
            json!({"type": "hydraulic.Inertance", "params": {"I": "=I_seg"}}),
        );
        comps.insert(
            format!("R{i}"),
            json!({"type": "hydraulic.LaminarResistance", "params": {"R": "=R_seg"}}),
        );
        comps.insert(
            format!("V{i}"),
            json!({"type": "hydraulic.Volume", "params": {"V": "=V_seg"}}),
        );
        let next = if i < n {
            format!("I{}.a", i + 1)
        } else {
            "piston.port".to_string()
        };
        conns.push(json!([format!("I{i}.b"), format!("R{i}.a")]));
        conns.push(json!([format!("R{i}.b"), format!("V{i}.port"), next]));
    }
    comps.insert(
        "piston".into(),
        json!({"type": "hydraulic.Piston", "params": {"area": "=A_piston"}}),
    );
    conns.push(json!(["piston.rod", "m1.a"]));
    for j in 1..=n {
        comps.insert(
            format!("m{j}"),
            json!({"type": "translational.Mass", "params": {"m": "=m_seg"}}),
        );
        comps.insert(
            format!("sd{j}"),
            json!({"type": "translational.SpringDamper", "params": {"k": "=k_seg", "d": "=d_seg"}}),
        );
        let next = if j < n {
            format!("m{}.a", j + 1)
        } else {
            "wall.flange".to_string()
        };
        conns.push(json!([format!("m{j}.b"), format!("sd{j}.a")]));
        conns.push(json!([format!("sd{j}.b"), next]));
    }
    comps.insert("wall".into(), json!({"type": "translational.Fixed"}));
    let model = json!({
        "format": "kirchhoff/1",
        "name": format!("line_chain_{n}"),
        "description": format!(
            "Benchmark (a) of docs/performance.md, generated by benches/suite.rs: a raised-cosine 5 MPa \
             source (0.1 s rise, then held) drives a {n}-segment line (per segment: inertance 5e5 Pa*s^2/m^3, \
             laminar resistance 1e8 Pa*s/m^3, volume 1e-7 m^3 of a 1.5 GPa fluid) into a 1 cm^2 piston pushing \
             {n} masses of 50 g joined by spring-dampers (1e7 N/m, 20 N*s/m) to a wall. Linear: the bench \
             measures every solver against its matrix-exponential solution."),
        "parameters": {
            "P0": "5 MPa", "T_rise": "0.1 s",
            "I_seg": I_SEG, "R_seg": R_SEG, "V_seg": V_SEG, "A_piston": AREA,
            "m_seg": M_SEG, "k_seg": K_SEG, "d_seg": D_SEG
        },
        "fluids": {"oil": {"density": "850 kg/m^3", "bulk_modulus": "1.5 GPa", "viscosity": "10 mPa*s"}},
        "components": comps,
        "connections": conns,
        "outputs": [format!("V{n}.p"), "m1.x", format!("m{n}.x")],
        "experiment": {"t_end": "0.2 s", "output_interval": "1 ms", "rtol": RTOL, "atol": ATOL}
    });
    serde_json::to_string_pretty(&model).expect("serialisable") + "\n"
}

// ------------------------------------------------------ hand-written model

/// y = [q_1, p_1, …, q_N, p_N, x_1, v_1, …, x_N, v_N]:
///
/// ```text
/// I q_i' = p_{i−1} − p_i − R q_i          (p_0 = p_s(t))
/// C p_i' = q_i − q_{i+1}                  (q_{N+1} = A v_1, C = V/K)
/// x_j'   = v_j
/// m v_j' = δ_{j1} A p_N + f_j − f_{j−1},  f_j = k (x_{j+1} − x_j) + d (v_{j+1} − v_j)
/// ```
/// with x_{N+1} = v_{N+1} = 0 (the wall) and f_0 = 0.
#[derive(Clone)]
struct LineChain {
    n: usize,
    inv_i: f64,
    r: f64,
    inv_c: f64,
    area: f64,
    inv_m: f64,
    k: f64,
    d: f64,
}

impl LineChain {
    fn new(n: usize) -> Self {
        LineChain {
            n,
            inv_i: 1.0 / I_SEG,
            r: R_SEG,
            inv_c: K_BULK / V_SEG,
            area: AREA,
            inv_m: 1.0 / M_SEG,
            k: K_SEG,
            d: D_SEG,
        }
    }

    #[inline(never)]
    fn rhs(&self, t: f64, y: &[f64], out: &mut [f64]) {
        let n = self.n;
        let (h, m) = y.split_at(2 * n);
        let (dh, dm) = out.split_at_mut(2 * n);
        let v1 = m[1];
        let mut p_prev = source(t);
        for i in 0..n {
            let (q, p) = (h[2 * i], h[2 * i + 1]);
            let q_next = if i + 1 < n {
                h[2 * i + 2]
            } else {
                self.area * v1
            };
            dh[2 * i] = (p_prev - p - self.r * q) * self.inv_i;
            dh[2 * i + 1] = (q - q_next) * self.inv_c;
            p_prev = p;
        }
        let mut f_prev = -self.area * p_prev; // f_0 − A p_N: the piston's push on mass 1
        for j in 0..n {
            let (x, v) = (m[2 * j], m[2 * j + 1]);
            let (xn, vn) = if j + 1 < n {
                (m[2 * j + 2], m[2 * j + 3])
            } else {
                (0.0, 0.0)
            };
            let f = self.k * (xn - x) + self.d * (vn - v);
            dm[2 * j] = v;
            dm[2 * j + 1] = (f - f_prev) * self.inv_m;
            f_prev = f;
        }
    }

    /// (row, col) pattern of the Jacobian.
    fn pattern(&self) -> Vec<(usize, usize)> {
        let n = self.n;
        let mut p = Vec::new();
        let (qi, pi) = (|i: usize| 2 * i, |i: usize| 2 * i + 1);
        let (xi, vi) = (|j: usize| 2 * n + 2 * j, |j: usize| 2 * n + 2 * j + 1);
        for i in 0..n {
            if i > 0 {
                p.push((qi(i), pi(i - 1)));
            }
            p.push((qi(i), qi(i)));
            p.push((qi(i), pi(i)));
            p.push((pi(i), qi(i)));
            p.push((pi(i), if i + 1 < n { qi(i + 1) } else { vi(0) }));
        }
        for j in 0..n {
            p.push((xi(j), vi(j)));
            if j == 0 {
                p.push((vi(0), pi(n - 1)));
            }
            for jj in j.saturating_sub(1)..(j + 2).min(n) {
                p.push((vi(j), xi(jj)));
                p.push((vi(j), vi(jj)));
            }
        }
        p
    }

    /// Jacobian values in the order of [`pattern`](Self::pattern) (constant,
    /// but recomputed per call like a generated one).
    #[inline(never)]
    fn jacobian(&self, out: &mut [f64]) {
        let n = self.n;
        let mut o = 0;
        let mut put = |v: f64| {
            out[o] = v;
            o += 1;
        };
        for i in 0..n {
            if i > 0 {
                put(self.inv_i);
            }
            put(-self.r * self.inv_i);
            put(-self.inv_i);
            put(self.inv_c);
            put(-(if i + 1 < n { 1.0 } else { self.area }) * self.inv_c);
        }
        for j in 0..n {
            put(1.0);
            if j == 0 {
                put(self.area * self.inv_m);
            }
            if j > 0 {
                put(self.k * self.inv_m);
                put(self.d * self.inv_m);
            }
            // f_j − f_{j−1}: −k(1 + [j>0]) … the wall link counts on the last mass too
            let links = if j > 0 { 2.0 } else { 1.0 };
            put(-links * self.k * self.inv_m);
            put(-links * self.d * self.inv_m);
            if j + 1 < n {
                put(self.k * self.inv_m);
                put(self.d * self.inv_m);
            }
        }
    }

    /// Dense A and b (y' = A y + b u(t)).
    fn dense(&self) -> (DMatrix<f64>, Vec<f64>) {
        let s = 4 * self.n;
        let mut a = DMatrix::zeros(s, s);
        let mut vals = vec![0.0; self.pattern().len()];
        self.jacobian(&mut vals);
        for (&(r, c), &v) in self.pattern().iter().zip(&vals) {
            a[(r, c)] += v;
        }
        let mut b = vec![0.0; s];
        b[0] = self.inv_i;
        (a, b)
    }
}

// ---------------------------------------------------------- exact answer

/// The exact solution at the output times, rows of 4N values (canonical order).
///
/// Scaled states z = S y with S = diag(√I, √C, √k, √m) per kind, so that the
/// conservative part of Â = S A S⁻¹ is nearly skew-symmetric and all its
/// entries are of the size of the natural frequencies (√(1/IC) ≈ 1.7e5 s⁻¹):
/// the balancing the Padé/scaling-and-squaring exponential needs (the
/// unscaled A spans 1e-6 … 1e16).
///
/// During the rise u(t) = P0/2·(1 − cos ωt), ω = π/T_rise, is produced by
/// three extra states a = (cos ωt, sin ωt, 1): a₀' = −ω a₁, a₁' = ω a₀,
/// a₂' = 0 and u = P0/2·(a₂ − a₀), so the forced response is the free
/// response of the augmented autonomous system, z(t+Δt) = exp(Â₁Δt) z(t)
/// with no quadrature. After T_rise, u = P0·c with c' = 0 (Â₂). Φ₁ = exp(Â₁Δt),
/// Φ₂ = exp(Â₂Δt), Δt = 1 ms (nalgebra's Al-Mohy–Higham Padé-13
/// scaling-and-squaring), applied 100 times each (T_rise is a multiple of Δt).
fn reference(n: usize) -> Vec<f64> {
    let chain = LineChain::new(n);
    let (a, b) = chain.dense();
    let s = 4 * n;
    let scale: Vec<f64> = (0..s)
        .map(|k| {
            if k < 2 * n {
                if k % 2 == 0 {
                    I_SEG.sqrt()
                } else {
                    (V_SEG / K_BULK).sqrt()
                }
            } else if k % 2 == 0 {
                K_SEG.sqrt()
            } else {
                M_SEG.sqrt()
            }
        })
        .collect();
    let omega = std::f64::consts::PI / T_RISE;
    // phase 1: [z; cos; sin; 1]
    let mut a1 = DMatrix::<f64>::zeros(s + 3, s + 3);
    for r in 0..s {
        for c in 0..s {
            let v = a[(r, c)];
            if v != 0.0 {
                a1[(r, c)] = scale[r] * v / scale[c];
            }
        }
        let bu = scale[r] * b[r] * 0.5 * P0;
        a1[(r, s)] = -bu;
        a1[(r, s + 2)] = bu;
    }
    a1[(s, s + 1)] = -omega;
    a1[(s + 1, s)] = omega;
    // phase 2: [z; 1]
    let mut a2 = DMatrix::<f64>::zeros(s + 1, s + 1);
    a2.view_mut((0, 0), (s, s))
        .copy_from(&a1.view((0, 0), (s, s)));
    for r in 0..s {
        a2[(r, s)] = scale[r] * b[r] * P0;
    }
    let t0 = Instant::now();
    let phi1 = (a1 * DT_OUT).exp();
    let phi2 = (a2 * DT_OUT).exp();
    eprintln!(
        "reference N = {n}: two exponentials of order {} in {:.1} s",
        s + 3,
        t0.elapsed().as_secs_f64()
    );
    let steps_rise = (T_RISE / DT_OUT).round() as usize;
    let mut out = Vec::with_capacity(n_out() * s);
    let mut z1 = nalgebra::DVector::<f64>::zeros(s + 3);
    z1[s] = 1.0;
    z1[s + 2] = 1.0;
    let push = |out: &mut Vec<f64>, z: &[f64]| {
        out.extend(z[..s].iter().zip(&scale).map(|(zi, si)| zi / si));
    };
    push(&mut out, z1.as_slice());
    for _ in 0..steps_rise {
        z1 = &phi1 * &z1;
        push(&mut out, z1.as_slice());
    }
    let mut z2 = nalgebra::DVector::<f64>::zeros(s + 1);
    z2.rows_mut(0, s).copy_from(&z1.rows(0, s));
    z2[s] = 1.0;
    for _ in steps_rise + 1..n_out() {
        z2 = &phi2 * &z2;
        push(&mut out, z2.as_slice());
    }
    out
}

// ------------------------------------------------------- hand on diffsol

trait Backend: Matrix<T = f64> {
    type LS: LinearSolver<Self>;
    fn slice(v: &Self::V) -> &[f64];
    fn slice_mut(v: &mut Self::V) -> &mut [f64];
}

impl Backend for NalgebraMat<f64> {
    type LS = NalgebraLU<f64>;
    fn slice(v: &NalgebraVec<f64>) -> &[f64] {
        v.inner().as_slice()
    }
    fn slice_mut(v: &mut NalgebraVec<f64>) -> &mut [f64] {
        diffsol::Vector::inner_mut(v).as_mut_slice()
    }
}

impl Backend for FaerSparseMat<f64> {
    type LS = FaerSparseLU<f64>;
    fn slice(v: &FaerVec<f64>) -> &[f64] {
        v.inner().col_as_slice(0)
    }
    fn slice_mut(v: &mut FaerVec<f64>) -> &mut [f64] {
        diffsol::Vector::inner_mut(v).col_as_slice_mut(0)
    }
}

type Index<M> = <<M as diffsol::MatrixCommon>::V as Vector>::Index;

struct HandEqn<M: Backend> {
    chain: LineChain,
    n: usize,
    ctx: M::C,
    sparsity: M::Sparsity,
    dst: Index<M>,
    src: Index<M>,
    values: RefCell<M::V>,
    init: RefCell<Vec<f64>>,
    params: M::V,
    rhs_evals: Cell<usize>,
    jac_evals: Cell<usize>,
}

impl<M: Backend> HandEqn<M> {
    fn new(chain: LineChain) -> Self {
        let n = 4 * chain.n;
        let ctx = M::C::default();
        let pattern = chain.pattern();
        let sparsity = M::Sparsity::try_from_indices(n, n, pattern.clone()).expect("pattern");
        let dst = sparsity.get_index(&pattern, ctx.clone());
        let src = Index::<M>::from_vec((0..pattern.len()).collect(), ctx.clone());
        HandEqn {
            chain,
            n,
            values: RefCell::new(M::V::zeros(pattern.len(), ctx.clone())),
            params: M::V::zeros(0, ctx.clone()),
            init: RefCell::new(vec![0.0; n]),
            ctx,
            sparsity,
            dst,
            src,
            rhs_evals: Cell::new(0),
            jac_evals: Cell::new(0),
        }
    }
}

struct HandRhs<'a, M: Backend>(&'a HandEqn<M>);
struct HandInit<'a, M: Backend>(&'a HandEqn<M>);

macro_rules! hand_op {
    ($t:ident) => {
        impl<M: Backend> Op for $t<'_, M> {
            type T = f64;
            type V = M::V;
            type M = M;
            type C = M::C;
            fn context(&self) -> &M::C {
                &self.0.ctx
            }
            fn nstates(&self) -> usize {
                self.0.n
            }
            fn nout(&self) -> usize {
                self.0.n
            }
            fn nparams(&self) -> usize {
                0
            }
        }
    };
}
hand_op!(HandRhs);
hand_op!(HandInit);

impl<M: Backend> NonLinearOp for HandRhs<'_, M> {
    fn call_inplace(&self, x: &M::V, t: f64, y: &mut M::V) {
        self.0.rhs_evals.set(self.0.rhs_evals.get() + 1);
        self.0.chain.rhs(t, M::slice(x), M::slice_mut(y));
    }
}

impl<M: Backend> NonLinearOpJacobian for HandRhs<'_, M> {
    fn jac_mul_inplace(&self, _x: &M::V, _t: f64, v: &M::V, y: &mut M::V) {
        let e = self.0;
        e.jac_evals.set(e.jac_evals.get() + 1);
        let mut values = e.values.borrow_mut();
        let values = M::slice_mut(&mut values);
        e.chain.jacobian(values);
        let (v, y) = (M::slice(v), M::slice_mut(y));
        y.fill(0.0);
        for (&(r, c), &a) in e.chain.pattern().iter().zip(values.iter()) {
            y[r] += a * v[c];
        }
    }
    fn jacobian_inplace(&self, _x: &M::V, _t: f64, y: &mut M) {
        let e = self.0;
        e.jac_evals.set(e.jac_evals.get() + 1);
        let mut values = e.values.borrow_mut();
        e.chain.jacobian(M::slice_mut(&mut values));
        y.set_data_with_indices(&e.dst, &e.src, &values);
    }
    fn jacobian_sparsity(&self) -> Option<M::Sparsity> {
        Some(self.0.sparsity.clone())
    }
}

impl<M: Backend> ConstantOp for HandInit<'_, M> {
    fn call_inplace(&self, _t: f64, y: &mut M::V) {
        M::slice_mut(y).copy_from_slice(&self.0.init.borrow());
    }
}

impl<M: Backend> Op for HandEqn<M> {
    type T = f64;
    type V = M::V;
    type M = M;
    type C = M::C;
    fn context(&self) -> &M::C {
        &self.ctx
    }
    fn nstates(&self) -> usize {
        self.n
    }
    fn nout(&self) -> usize {
        self.n
    }
    fn nparams(&self) -> usize {
        0
    }
}

impl<'a, M: Backend> OdeEquationsRef<'a> for HandEqn<M> {
    type Rhs = HandRhs<'a, M>;
    type Mass = UnitCallable<M>;
    type Root = UnitCallable<M>;
    type Init = HandInit<'a, M>;
    type Out = UnitCallable<M>;
    type Reset = UnitCallable<M>;
}

impl<M: Backend> OdeEquations for HandEqn<M> {
    fn rhs(&self) -> HandRhs<'_, M> {
        HandRhs(self)
    }
    fn mass(&self) -> Option<UnitCallable<M>> {
        None
    }
    fn root(&self) -> Option<UnitCallable<M>> {
        None
    }
    fn init(&self) -> HandInit<'_, M> {
        HandInit(self)
    }
    fn set_params(&mut self, _p: &M::V) {}
    fn get_params(&self, p: &mut M::V) {
        p.copy_from(&self.params);
    }
}

#[derive(Default)]
struct HandStats {
    steps: usize,
    rejected: usize,
    lu: usize,
    newton: usize,
}

/// The chain on diffsol's ESDIRK34, as Kirchhoff's driver runs it: per-state
/// atol, a solver started at 0 and restarted at T_rise (where the source's
/// second derivative jumps; Kirchhoff restarts there on its time event),
/// output rows interpolated at the 1 ms grid.
fn hand_solve<M>(n: usize, rtol: f64, atol: f64) -> (Vec<f64>, HandStats, usize, usize)
where
    M: Backend,
    M::V: DefaultDenseMatrix<T = f64, C = M::C>,
    for<'b> &'b M::V: VectorRef<M::V>,
    for<'b> &'b M: MatrixRef<M>,
{
    let chain = LineChain::new(n);
    let s = 4 * n;
    let eqn = HandEqn::<M>::new(chain.clone());
    let atol_v: Vec<f64> = nominals(n).iter().map(|v| atol * v).collect();
    let mut problem = OdeBuilder::<M>::new()
        .rtol(rtol)
        .atol(atol_v)
        .t0(0.0)
        .h0(1.0)
        .build_from_eqn(eqn)
        .expect("problem");
    problem.ode_options.max_number_timesteps = 10_000_000;
    let problem = problem;
    let order = Tableau::<f64>::esdirk34().order();
    let mut out = Vec::with_capacity(n_out() * s);
    out.extend(std::iter::repeat_n(0.0, s));
    let mut k = 1;
    let mut y = vec![0.0; s];
    let mut dy = vec![0.0; s];
    let mut stats = HandStats::default();
    let mut scratch = M::V::zeros(s, M::C::default());
    let mut t = 0.0;
    for stop in [T_RISE, T_END] {
        problem.eqn.init.borrow_mut().copy_from_slice(&y);
        let mut state: RkState<M::V> = RkState::new_without_initialise(&problem).expect("state");
        chain.rhs(t, &y, &mut dy);
        {
            let st = state.as_mut();
            M::slice_mut(st.y).copy_from_slice(&y);
            M::slice_mut(st.dy).copy_from_slice(&dy);
            *st.t = t;
            *st.h = 1.0;
        }
        state.set_step_size(1.0, &problem.atol, problem.rtol, &problem.eqn, order);
        {
            let st = state.as_mut();
            if !(*st.h > 0.0 && *st.h <= stop - t) {
                *st.h = stop - t;
            }
        }
        let mut solver = problem.esdirk34_solver::<M::LS>(state).expect("solver");
        solver.set_stop_time(stop).expect("stop");
        loop {
            let reason = solver.step().expect("step");
            let ts = solver.state().t;
            while k < n_out() && (k as f64) * DT_OUT <= ts + 1e-12 {
                let tk = k as f64 * DT_OUT;
                if (tk - ts).abs() <= 1e-12 {
                    out.extend_from_slice(M::slice(solver.state().y));
                } else {
                    solver
                        .interpolate_inplace(tk, &mut scratch)
                        .expect("interp");
                    out.extend_from_slice(M::slice(&scratch));
                }
                k += 1;
            }
            if let OdeSolverStopReason::TstopReached = reason {
                break;
            }
        }
        let st = solver.get_statistics();
        stats.steps += st.number_of_steps;
        stats.rejected += st.number_of_error_test_failures + st.number_of_nonlinear_solver_fails;
        stats.lu += st.number_of_linear_solver_setups;
        stats.newton += st.number_of_nonlinear_solver_iterations;
        y.copy_from_slice(M::slice(solver.state().y));
        t = stop;
    }
    let (r, j) = (problem.eqn.rhs_evals.get(), problem.eqn.jac_evals.get());
    // the two start-of-segment derivatives above
    (out, stats, r + 2, j)
}

// ---------------------------------------------------------------- helpers

fn suite_dir() -> PathBuf {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench-suite");
    std::fs::create_dir_all(&d).expect("target/bench-suite");
    d
}

fn chain_model_path(n: usize) -> PathBuf {
    suite_dir().join(format!("line_chain_{n}.json"))
}

fn write_f64(path: &Path, v: &[f64]) {
    let mut bytes = Vec::with_capacity(v.len() * 8);
    for x in v {
        bytes.extend_from_slice(&x.to_le_bytes());
    }
    std::fs::write(path, bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
}

fn read_f64(path: &Path) -> Option<Vec<f64>> {
    let b = std::fs::read(path).ok()?;
    Some(
        b.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect(),
    )
}

/// CPU time of this (single-threaded) process's main thread since it
/// started [s] (/proc/self/schedstat, ns resolution): unlike wall time it
/// does not count waiting for the CPU on a loaded machine.
fn cpu_s() -> f64 {
    std::fs::read_to_string("/proc/self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

/// Peak resident memory of this process [KiB].
fn vm_hwm_kib() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Median time of one call of `f` in ns (batches of about 5 ms, 15 of them).
fn time_call(mut f: impl FnMut()) -> f64 {
    let batch = Duration::from_millis(5);
    let mut reps = 1usize;
    loop {
        let t = Instant::now();
        for _ in 0..reps {
            f();
        }
        let e = t.elapsed();
        if e >= batch / 4 {
            reps = ((reps as f64) * batch.as_secs_f64() / e.as_secs_f64()).ceil() as usize;
            break;
        }
        reps *= 4;
    }
    let per: Vec<f64> = (0..15)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..reps {
                f();
            }
            t.elapsed().as_secs_f64() * 1e9 / reps as f64
        })
        .collect();
    median(per)
}

/// Errors of a solution against the reference: (max over states and output
/// times of |y − y_ref| / max_t |y_ref| per state, the same for the piston
/// pressure p_N alone).
fn errors(n: usize, sol: &[f64], reference: &[f64]) -> Option<(f64, f64)> {
    let s = 4 * n;
    if sol.len() != reference.len() || sol.len() != n_out() * s {
        return None;
    }
    let mut peak = vec![0.0f64; s];
    for row in reference.chunks_exact(s) {
        for (p, v) in peak.iter_mut().zip(row) {
            *p = p.max(v.abs());
        }
    }
    let mut err = vec![0.0f64; s];
    for (row, rrow) in sol.chunks_exact(s).zip(reference.chunks_exact(s)) {
        for i in 0..s {
            let e = (row[i] - rrow[i]).abs();
            err[i] = if e.is_finite() {
                err[i].max(e)
            } else {
                f64::INFINITY
            };
        }
    }
    let rel: Vec<f64> = err.iter().zip(&peak).map(|(e, p)| e / p).collect();
    Some((rel.iter().copied().fold(0.0, f64::max), rel[2 * n - 1]))
}

// ---------------------------------------------------------------- children

fn child(args: &[String]) -> Value {
    let case = args[0].as_str();
    let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(0);
    let start = Instant::now();
    let mut v = match case {
        "reference" => {
            let r = reference(n);
            write_f64(&suite_dir().join(format!("ref_{n}.bin")), &r);
            json!({})
        }
        "kirchhoff" => child_kirchhoff(n),
        "hand" => {
            let cpu0 = cpu_s();
            let (sol, st, rhs, jac) = if 4 * n <= DENSE_MAX_STATES {
                hand_solve::<NalgebraMat<f64>>(n, RTOL, ATOL)
            } else {
                hand_solve::<FaerSparseMat<f64>>(n, RTOL, ATOL)
            };
            let wall = start.elapsed().as_secs_f64();
            let solve_cpu = cpu_s() - cpu0;
            write_f64(&suite_dir().join(format!("sol_hand_{n}.bin")), &sol);
            json!({"solve_s": wall, "solve_cpu_s": solve_cpu, "steps": st.steps, "rejected": st.rejected, "lu": st.lu,
                   "newton": st.newton, "rhs": rhs, "jac": jac})
        }
        "hand-tight" => {
            // the reference checked against a tight hand-written run
            let (sol, st, _, _) = if 4 * n <= DENSE_MAX_STATES {
                hand_solve::<NalgebraMat<f64>>(n, 1e-10, 1e-13)
            } else {
                hand_solve::<FaerSparseMat<f64>>(n, 1e-10, 1e-13)
            };
            write_f64(&suite_dir().join(format!("sol_tight_{n}.bin")), &sol);
            json!({"steps": st.steps})
        }
        "evals" => child_evals(n),
        "flatten" => child_flatten(n),
        "model" => child_model(
            &args[1],
            args.get(2).map(|s| s.as_str()),
            args.get(3).map(|s| s.as_str()),
        ),
        "map" => child_map(&args[1]),
        "rhs" => child_rhs(&args[1]),
        other => json!({"error": format!("unknown case {other}")}),
    };
    v["wall_s"] = json!(start.elapsed().as_secs_f64());
    v["cpu_s"] = json!(cpu_s());
    v["vmhwm_kib"] = json!(vm_hwm_kib());
    v
}

fn sim_request(outputs: Option<Vec<String>>, t_end: Option<f64>) -> SimRequest {
    SimRequest {
        t_end,
        outputs,
        ..SimRequest::default()
    }
}

/// What `kirchhoff simulate line_chain_N.json` does, through the library:
/// read, load, flatten, set up from the model's experiment, simulate, and
/// collect the output columns (written after the clock stops).
fn child_kirchhoff(n: usize) -> Value {
    let t0 = Instant::now();
    let path = chain_model_path(n);
    let text = std::fs::read_to_string(&path).expect("model file");
    let model = load_str(&text, &path).expect("load");
    let t1 = Instant::now();
    let dae = flatten(&model).expect("flatten");
    let t2 = Instant::now();
    let names = canonical_names(n);
    let s = sim_request(Some(names.clone()), None)
        .resolve(&model, &dae)
        .expect("setup");
    let r = kirchhoff::sim::simulate_from(&dae, &s, None, None).expect("simulate");
    let t3 = Instant::now();
    // rows at the output grid (an event instant appears twice: left and right limits)
    let mut sol = Vec::with_capacity(n_out() * names.len());
    let mut k = 0;
    for (row, &t) in r.time.iter().enumerate() {
        if k < n_out() && (t - k as f64 * DT_OUT).abs() < 1e-12 {
            sol.extend(r.columns.iter().map(|c| c[row]));
            k += 1;
        }
    }
    write_f64(&suite_dir().join(format!("sol_kirchhoff_{n}.bin")), &sol);
    let st = &r.stats;
    json!({
        "load_s": (t1 - t0).as_secs_f64(), "flatten_s": (t2 - t1).as_secs_f64(),
        "simulate_s": (t3 - t2).as_secs_f64(), "total_s": (t3 - t0).as_secs_f64(),
        "solver_s": st.wall_time.as_secs_f64(),
        "states": dae.size(), "n_diff": dae.n_diff,
        "steps": st.steps, "rejected": st.rejected_steps, "rhs": st.rhs_evals,
        "jac": st.jacobian_evals, "lu": st.lu_factorisations, "newton": st.newton_iterations,
        "restarts": st.restarts, "roots": st.root_evals,
    })
}

/// One residual and one Jacobian evaluation as the solver calls them
/// (`DaeSystem` on `ModelSystem`, prelude hoisted) against the hand-written
/// code, after checking both give the same numbers at a random state.
fn child_evals(n: usize) -> Value {
    let path = chain_model_path(n);
    let model = load_str(&std::fs::read_to_string(&path).expect("model"), &path).expect("load");
    let dae = flatten(&model).expect("flatten");
    // native code from the first timed call: left to the lazy compile, the
    // switch could land inside the timed batches and the median be the
    // interpreter's (at N = 1000 the compile comes after ~600 calls)
    dae.compile_native();
    let sys = ModelSystem::new(&dae, RTOL);
    // relations (the source's `t < T_rise`) set from the start, as a run does
    sys.initialize(0.0, &mut dae.y0()).expect("initialise");
    let names = canonical_names(n);
    let canon: BTreeMap<&str, usize> = names
        .iter()
        .enumerate()
        .map(|(i, s)| (s.as_str(), i))
        .collect();
    let map: Vec<usize> = dae
        .states
        .iter()
        .map(|s| {
            *canon
                .get(s.name.as_str())
                .unwrap_or_else(|| panic!("state {} is not a canonical state", s.name))
        })
        .collect();
    let chain = LineChain::new(n);
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let nom = nominals(n);
    let yc: Vec<f64> = nom.iter().map(|s| s * 10.0 * lcg(&mut seed)).collect();
    let y: Vec<f64> = map.iter().map(|&c| yc[c]).collect();
    let t = 0.05;
    let mut out = vec![0.0; dae.size()];
    let mut out_c = vec![0.0; 4 * n];
    sys.rhs(t, &y, &mut out);
    chain.rhs(t, &yc, &mut out_c);
    // relative to the largest derivative of the same kind (q', p', x', v'):
    // single rows may cancel to nearly zero at a random state
    let kind = |c: usize| 2 * usize::from(c >= 2 * n) + c % 2;
    let mut kind_scale = [0.0f64; 4];
    for (c, v) in out_c.iter().enumerate() {
        kind_scale[kind(c)] = kind_scale[kind(c)].max(v.abs());
    }
    let rhs_diff = map
        .iter()
        .zip(&out)
        .map(|(&c, v)| (v - out_c[c]).abs() / kind_scale[kind(c)])
        .fold(0.0, f64::max);
    let pattern = DaeSystem::jacobian_pattern(&sys);
    let mut jv = vec![0.0; pattern.len()];
    sys.jacobian(t, &y, &mut jv);
    let hp = chain.pattern();
    let mut hv = vec![0.0; hp.len()];
    chain.jacobian(&mut hv);
    let mut hand: BTreeMap<(usize, usize), f64> = hp.iter().copied().zip(hv).collect();
    let mut jac_diff = 0.0f64;
    for (&(r, c), &v) in pattern.iter().zip(&jv) {
        let h = hand.remove(&(map[r], map[c])).unwrap_or(0.0);
        jac_diff = jac_diff.max((v - h).abs() / h.abs().max(1e-300));
    }
    for v in hand.values() {
        if *v != 0.0 {
            jac_diff = f64::INFINITY;
        }
    }
    let rhs_ns = time_call(|| {
        sys.rhs(t, black_box(&y), &mut out);
        black_box(&mut out);
    });
    let hand_rhs_ns = time_call(|| {
        chain.rhs(t, black_box(&yc), &mut out_c);
        black_box(&mut out_c);
    });
    let jac_ns = time_call(|| {
        sys.jacobian(t, black_box(&y), &mut jv);
        black_box(&mut jv);
    });
    let mut hv = vec![0.0; hp.len()];
    let hand_jac_ns = time_call(|| {
        chain.jacobian(black_box(&mut hv));
        black_box(&mut hv);
    });
    json!({"rhs_ns": rhs_ns, "hand_rhs_ns": hand_rhs_ns, "jac_ns": jac_ns, "hand_jac_ns": hand_jac_ns,
           "rhs_diff": rhs_diff, "jac_diff": jac_diff, "nnz": pattern.len(), "hand_nnz": hp.len()})
}

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

/// (e) load + flatten of the chain: median of up to 5 runs.
fn child_flatten(n: usize) -> Value {
    let path = chain_model_path(n);
    let text = std::fs::read_to_string(&path).expect("model");
    let (mut lt, mut ft) = (Vec::new(), Vec::new());
    let start = Instant::now();
    let mut info = String::new();
    for _ in 0..5 {
        let t0 = Instant::now();
        let model = load_str(&text, &path).expect("load");
        let t1 = Instant::now();
        let dae = flatten(&model).expect("flatten");
        ft.push(t1.elapsed().as_secs_f64());
        lt.push((t1 - t0).as_secs_f64());
        info = format!("{:?}", dae.info);
        if start.elapsed() > Duration::from_secs(20) {
            break;
        }
    }
    json!({"runs": lt.len(), "load_s": median(lt), "flatten_s": median(ft), "info": info})
}

/// (b), (c): a shipped model through `kirchhoff simulate`'s path for `t_end`.
/// A shipped model to `t_end`, with the model's solver or `solver`.
fn child_model(file: &str, t_end: Option<&str>, solver: Option<&str>) -> Value {
    let t0 = Instant::now();
    let path = PathBuf::from(file);
    let text = std::fs::read_to_string(&path).expect("model");
    let model = load_str(&text, &path).expect("load");
    let dae = flatten(&model).expect("flatten");
    let t1 = Instant::now();
    let request = SimRequest {
        solver: solver.map(|s| s.parse::<Solver>().expect("a solver name")),
        ..sim_request(
            None,
            t_end.map(|t| {
                kirchhoff::netlist::parse_quantity(t)
                    .expect("t_end, a time")
                    .0
            }),
        )
    };
    let s = request.resolve(&model, &dae).expect("setup");
    let r = kirchhoff::sim::simulate_from(&dae, &s, None, None).expect("simulate");
    let st = &r.stats;
    json!({"load_flatten_s": (t1 - t0).as_secs_f64(), "total_s": t0.elapsed().as_secs_f64(),
           "states": dae.size(), "steps": st.steps, "rejected": st.rejected_steps, "rhs": st.rhs_evals,
           "jac": st.jacobian_evals, "lu": st.lu_factorisations, "events": st.events, "t_end": s.t_end})
}

/// One right-hand side of a shipped model at its start state, after enough
/// calls for native code (the cost per call a transient pays).
fn child_rhs(file: &str) -> Value {
    let path = PathBuf::from(file);
    let text = std::fs::read_to_string(&path).expect("model");
    let model = load_str(&text, &path).expect("load");
    let dae = flatten(&model).expect("flatten");
    // native now, not after the interpreter's share of the timed calls
    let native = dae.compile_native();
    let sys = ModelSystem::new(&dae, RTOL);
    let mut y = dae.y0();
    sys.initialize(0.0, &mut y).expect("initialise");
    let mut out = vec![0.0; dae.size()];
    let rhs_ns = time_call(|| {
        sys.rhs(1e-3, black_box(&y), &mut out);
    });
    json!({"rhs_ns": rhs_ns, "states": dae.size(), "native": native})
}

/// (d): a 100 × 100 stability map (static equilibrium, linearisation and
/// modes at every point): μ = 0…2 × P = 0.5…12 MPa, or the axes a model names
/// in a top-level `"bench_map": {"x": [name, start, stop], "y": [...]}`.
fn child_map(file: &str) -> Value {
    let t0 = Instant::now();
    let path = PathBuf::from(file);
    let text = std::fs::read_to_string(&path).expect("model");
    let raw: Value = serde_json::from_str(&text).expect("json");
    let model = load_str(&text, &path).expect("load");
    let dae = flatten(&model).expect("flatten");
    // the μ–P map of docs/models/sinou_whirl.md (after Sinou et al. 2006, Fig. 27)
    // unless the model names its own axes
    let axis = |key: &str, default: (&str, f64, f64)| -> (String, f64, f64) {
        match raw.get("bench_map").and_then(|m| m.get(key)) {
            Some(a) => (
                a[0].as_str().expect("name").to_string(),
                a[1].as_f64().expect("start"),
                a[2].as_f64().expect("stop"),
            ),
            None => (default.0.to_string(), default.1, default.2),
        }
    };
    let (xn, x0, x1) = axis("x", ("mu", 0.0, 2.0));
    let (yn, y0, y1) = axis("y", ("P", 0.5e6, 12e6));
    let pts = 100;
    let lin = |a: f64, b: f64| -> Vec<f64> {
        (0..pts)
            .map(|i| a + (b - a) * i as f64 / (pts - 1) as f64)
            .collect()
    };
    let t1 = Instant::now();
    let grid = kirchhoff::analysis::sweep_grid(
        &dae,
        &[xn.clone(), yn.clone()],
        &lin(x0, x1),
        &lin(y0, y1),
        &dae.y0(),
        &|| {},
    );
    let map_s = t1.elapsed().as_secs_f64();
    let failed = grid.iter().flatten().filter(|p| p.is_err()).count();
    let unstable = grid
        .iter()
        .flatten()
        .filter_map(|p| p.as_ref().ok())
        .filter(|p| p.modes.iter().any(|m| !m.stable))
        .count();
    json!({"load_flatten_s": (t1 - t0).as_secs_f64(), "map_s": map_s, "total_s": t0.elapsed().as_secs_f64(),
           "states": dae.size(), "x": [xn, x0, x1], "y": [yn, y0, y1], "failed": failed,
           "unstable": unstable, "threads": rayon::current_num_threads()})
}

// ---------------------------------------------------------------- parent

struct Run {
    json: Value,
    /// Spawn to exit, seen by the parent.
    process_s: f64,
}

/// Runs this binary as `--child args…`; None (with the reason printed) on failure.
fn run_child(args: &[String]) -> Option<Run> {
    run_child_limited(args, None)
}

/// Runs this binary as `--child args…`, killed after `limit`; None (with the
/// reason printed) on failure or timeout.
fn run_child_limited(args: &[String], limit: Option<Duration>) -> Option<Run> {
    let exe = std::env::current_exe().expect("current exe");
    let t0 = Instant::now();
    let mut child = Command::new(exe)
        .arg("--child")
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("spawn child");
    // drain stdout on a thread so that a chatty child cannot block on a full pipe
    let mut stdout = child.stdout.take().expect("piped stdout");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut stdout, &mut s);
        s
    });
    let status = loop {
        match child.try_wait() {
            Ok(Some(st)) => break st,
            Ok(None) if limit.is_some_and(|l| t0.elapsed() > l) => {
                let _ = child.kill();
                let _ = child.wait();
                println!(
                    "  child {args:?} killed after {:.0} s",
                    t0.elapsed().as_secs_f64()
                );
                return None;
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(2)),
            Err(e) => {
                println!("  child {args:?}: {e}");
                return None;
            }
        }
    };
    let process_s = t0.elapsed().as_secs_f64();
    let text = reader.join().unwrap_or_default();
    if !status.success() {
        println!("  child {args:?} failed: {status}");
        return None;
    }
    let line = text.lines().rev().find(|l| l.starts_with('{'))?;
    Some(Run {
        json: serde_json::from_str(line).expect("child JSON"),
        process_s,
    })
}

fn f(v: &Value, k: &str) -> f64 {
    v.get(k).and_then(Value::as_f64).unwrap_or(f64::NAN)
}

fn u(v: &Value, k: &str) -> String {
    v.get(k)
        .and_then(Value::as_u64)
        .map_or("–".into(), |x| x.to_string())
}

fn mib(v: &Value) -> f64 {
    f(v, "vmhwm_kib") / 1024.0
}

/// One peer run at one tolerance.
struct PeerRun {
    tool: String,
    rtol: f64,
    time_s: f64,
    cpu_s: f64,
    err: f64,
    err_p: f64,
}

/// A peer command line: (label, program, arguments before the common ones).
fn peer_commands(have_octave: bool) -> Vec<(String, String, Vec<String>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("bench/peers");
    let py = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let script = |s: &str| dir.join(s).to_string_lossy().into_owned();
    let mut v = vec![
        (
            "SciPy Radau".into(),
            py.clone(),
            vec![
                script("scipy_line_chain.py"),
                "--method".into(),
                "Radau".into(),
            ],
        ),
        (
            "SciPy BDF".into(),
            py.clone(),
            vec![
                script("scipy_line_chain.py"),
                "--method".into(),
                "BDF".into(),
            ],
        ),
        (
            "CasADi IDAS".into(),
            py.clone(),
            vec![
                script("casadi_line_chain.py"),
                "--plugin".into(),
                "idas".into(),
            ],
        ),
        (
            "CasADi CVODES".into(),
            py.clone(),
            vec![
                script("casadi_line_chain.py"),
                "--plugin".into(),
                "cvodes".into(),
            ],
        ),
        (
            "CasADi CVODES max_order 2".into(),
            py.clone(),
            vec![
                script("casadi_line_chain.py"),
                "--plugin".into(),
                "cvodes".into(),
                "--max-order".into(),
                "2".into(),
            ],
        ),
    ];
    if have_octave {
        let oct = |extra: &[&str]| {
            let mut a = vec!["-q".to_string(), script("octave_line_chain.m")];
            a.extend(extra.iter().map(|s| s.to_string()));
            a
        };
        v.push(("Octave ode15s".into(), "octave-cli".into(), oct(&[])));
        v.push((
            "Octave ode15s MaxOrder 2".into(),
            "octave-cli".into(),
            oct(&["--max-order", "2"]),
        ));
    }
    v
}

fn python_has(module: &str) -> bool {
    let py = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    Command::new(py)
        .args(["-c", &format!("import {module}")])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

fn have_program(p: &str) -> bool {
    Command::new(p)
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Runs one peer with a wall-clock limit; the peer prints a JSON line.
fn run_peer(
    prog: &str,
    pre: &[String],
    n: usize,
    rtol: f64,
    atol: f64,
    out: &Path,
    timeout: Duration,
) -> Result<Value, String> {
    let mut child = Command::new(prog)
        .args(pre)
        .args([
            "--n".to_string(),
            n.to_string(),
            "--rtol".into(),
            format!("{rtol:e}"),
            "--atol".into(),
            format!("{atol:e}"),
            "--out".into(),
            out.to_string_lossy().into_owned(),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("spawn {prog}: {e}"))?;
    let t0 = Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(_)) => break,
            Ok(None) if t0.elapsed() > timeout => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(format!("timeout after {:.0} s", timeout.as_secs_f64()));
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(20)),
            Err(e) => return Err(e.to_string()),
        }
    }
    let o = child.wait_with_output().map_err(|e| e.to_string())?;
    let text = String::from_utf8_lossy(&o.stdout);
    let Some(line) = text.lines().rev().find(|l| l.trim_start().starts_with('{')) else {
        let err = String::from_utf8_lossy(&o.stderr);
        return Err(format!(
            "no result ({}): {}",
            o.status,
            err.lines().last().unwrap_or("")
        ));
    };
    serde_json::from_str(line).map_err(|e| format!("bad JSON from {prog}: {e}"))
}

/// log-log interpolation of a peer's integration time at the error `target`
/// over its tolerance runs; `~` marks an extrapolation beyond its runs.
fn time_at_error(
    runs: &[&PeerRun],
    target: f64,
    time: impl Fn(&PeerRun) -> f64,
) -> Option<(f64, bool)> {
    let mut pts: Vec<(f64, f64)> = runs
        .iter()
        .filter(|r| r.err.is_finite() && r.err > 0.0 && time(r) > 0.0)
        .map(|r| (r.err.ln(), time(r).ln()))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let x = target.ln();
    // a bracketing pair of runs: log–log interpolation
    for w in pts.windows(2) {
        if w[0].0 <= x && x <= w[1].0 {
            let t = if w[1].0 - w[0].0 < 1e-12 {
                w[0].1.min(w[1].1)
            } else {
                w[0].1 + (w[1].1 - w[0].1) * (x - w[0].0) / (w[1].0 - w[0].0)
            };
            return Some((t.exp(), false));
        }
    }
    // otherwise the run nearest in error, marked
    let near = pts
        .iter()
        .min_by(|a, b| (a.0 - x).abs().total_cmp(&(b.0 - x).abs()))?;
    Some((near.1.exp(), true))
}

struct Opts {
    ns: Vec<usize>,
    peers: bool,
    timeout: Duration,
    runs: usize,
    only: Option<Vec<String>>,
    /// Peers with one of these labels are not run.
    skip_peers: Vec<String>,
}

impl Opts {
    fn want(&self, c: &str) -> bool {
        self.only.as_ref().is_none_or(|o| o.iter().any(|x| x == c))
    }
}

fn parse_opts(args: &[String]) -> Opts {
    let mut o = Opts {
        ns: vec![10, 200, 1000],
        peers: true,
        timeout: Duration::from_secs(300),
        runs: 3,
        only: None,
        skip_peers: Vec::new(),
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--n" => {
                o.ns = it
                    .next()
                    .expect("--n 10,200")
                    .split(',')
                    .map(|s| s.parse().expect("chain size"))
                    .collect()
            }
            "--no-peers" => o.peers = false,
            "--skip-peer" => o
                .skip_peers
                .push(it.next().expect("--skip-peer LABEL").clone()),
            "--peer-timeout" => {
                o.timeout =
                    Duration::from_secs_f64(it.next().expect("seconds").parse().expect("seconds"))
            }
            "--runs" => o.runs = it.next().expect("K").parse().expect("K"),
            "--only" => {
                o.only = Some(
                    it.next()
                        .expect("--only a,b")
                        .split(',')
                        .map(String::from)
                        .collect(),
                )
            }
            _ => {} // cargo passes --bench
        }
    }
    o
}

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let ncpu = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!("{ncpu} CPUs, {cpu}")
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Some(i) = args.iter().position(|a| a == "--child") {
        let v = child(&args[i + 1..]);
        println!("{v}");
        return;
    }
    if let Some(i) = args.iter().position(|a| a == "--write-model") {
        let path = &args[i + 1];
        let n: usize = args[i + 2].parse().expect("N");
        std::fs::write(path, netlist(n)).expect("write model");
        println!("wrote {path}");
        return;
    }
    let o = parse_opts(&args);
    println!("# Kirchhoff benchmark suite ({})", machine());
    println!();
    for &n in &o.ns {
        std::fs::write(chain_model_path(n), netlist(n)).expect("write model");
    }

    // ---- (a) the line chain, with the hand-written floor and the peers
    let mut summary: Vec<(usize, f64, f64, f64, f64)> = Vec::new(); // n, wall, cpu, err, MiB
    let mut ratio_rows: Vec<String> = Vec::new();
    if o.want("a") {
        let have_py = python_has("numpy");
        let have_scipy = have_py && python_has("scipy");
        let have_casadi = have_py && python_has("casadi");
        let have_octave = have_program("octave-cli");
        println!("(a) line chain, 0.2 s, ESDIRK34, rtol {RTOL:e}, atol {ATOL:e} × nominal; err = max over states and 1 ms output times of |y − y_exact| / max_t |y_exact| (err p: piston pressure alone); cpu = CPU time of the process (Kirchhoff, from exec) or of the integration (others)");
        println!();
        println!("| N | states | what | wall s | cpu s | load / flatten / simulate s | steps | rejected | rhs | jac | LU | err | err p | peak MiB |");
        println!("|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
        for &n in &o.ns {
            let ref_path = suite_dir().join(format!("ref_{n}.bin"));
            let reference = match read_f64(&ref_path).filter(|r| r.len() == n_out() * 4 * n) {
                Some(r) => r,
                None => {
                    run_child(&["reference".into(), n.to_string()]).expect("reference");
                    read_f64(&ref_path).expect("reference file")
                }
            };
            if n <= 200 {
                if let Some(r) = run_child(&["hand-tight".into(), n.to_string()]) {
                    let sol = read_f64(&suite_dir().join(format!("sol_tight_{n}.bin")))
                        .unwrap_or_default();
                    let (e, ep) = errors(n, &sol, &reference).unwrap_or((f64::NAN, f64::NAN));
                    println!(
                        "| {n} | {} | check of the exact answer: hand-written at rtol 1e-10, atol 1e-13 × nominal | {:.3} | | – | {} | | | | | {e:.2e} | {ep:.2e} | |",
                        4 * n, r.process_s, u(&r.json, "steps")
                    );
                }
            }
            // Kirchhoff: median of runs
            let mut kruns = Vec::new();
            for _ in 0..(if n >= 1000 { 1 } else { o.runs }) {
                if let Some(r) = run_child(&["kirchhoff".into(), n.to_string()]) {
                    kruns.push(r);
                }
            }
            if kruns.is_empty() {
                continue;
            }
            let kwall = median(kruns.iter().map(|r| r.process_s).collect());
            let kcpu = median(kruns.iter().map(|r| f(&r.json, "cpu_s")).collect());
            let k = &kruns.last().expect("a run").json;
            let ksol =
                read_f64(&suite_dir().join(format!("sol_kirchhoff_{n}.bin"))).unwrap_or_default();
            let (kerr, kerr_p) = errors(n, &ksol, &reference).unwrap_or((f64::NAN, f64::NAN));
            println!(
                "| {n} | {} | Kirchhoff (whole process, median of {}) | {kwall:.3} | {kcpu:.3} | {:.3} / {:.3} / {:.3} | {} | {} | {} | {} | {} | {kerr:.2e} | {kerr_p:.2e} | {:.1} |",
                u(k, "states"), kruns.len(), f(k, "load_s"), f(k, "flatten_s"), f(k, "simulate_s"),
                u(k, "steps"), u(k, "rejected"), u(k, "rhs"), u(k, "jac"), u(k, "lu"), mib(k)
            );
            summary.push((n, kwall, kcpu, kerr, mib(k)));
            // hand-written
            let mut hruns = Vec::new();
            for _ in 0..(if n >= 1000 { 1 } else { o.runs }) {
                if let Some(r) = run_child(&["hand".into(), n.to_string()]) {
                    hruns.push(r);
                }
            }
            if let Some(h) = hruns.last() {
                let hs = median(hruns.iter().map(|r| f(&r.json, "solve_s")).collect());
                let hc = median(hruns.iter().map(|r| f(&r.json, "solve_cpu_s")).collect());
                let hp = median(hruns.iter().map(|r| r.process_s).collect());
                let hsol =
                    read_f64(&suite_dir().join(format!("sol_hand_{n}.bin"))).unwrap_or_default();
                let (he, hep) = errors(n, &hsol, &reference).unwrap_or((f64::NAN, f64::NAN));
                let hj = &h.json;
                println!(
                    "| {n} | {} | hand-written on diffsol (solve alone; process {hp:.3} s) | {hs:.3} | {hc:.3} | – | {} | {} | {} | {} | {} | {he:.2e} | {hep:.2e} | {:.1} |",
                    4 * n, u(hj, "steps"), u(hj, "rejected"), u(hj, "rhs"), u(hj, "jac"), u(hj, "lu"), mib(hj)
                );
                let ks = f(k, "simulate_s");
                let per_rhs_k = ks / f(k, "rhs");
                let per_rhs_h = hs / f(hj, "rhs");
                ratio_rows.push(format!(
                    "| {n} | hand-written diffsol: solve {hs:.3} s (cpu {hc:.3} s), err {he:.1e} | Kirchhoff process / hand solve: wall {:.2}, cpu {:.2}; Kirchhoff simulate / hand solve {:.2}; per rhs evaluation (solve time / rhs count) {:.2} ({:.2} vs {:.2} µs) |",
                    kwall / hs, kcpu / hc, ks / hs, per_rhs_k / per_rhs_h, per_rhs_k * 1e6, per_rhs_h * 1e6
                ));
            }
            if let Some(e) = run_child(&["evals".into(), n.to_string()]) {
                let j = &e.json;
                let line = format!(
                    "one rhs / one Jacobian evaluation: Kirchhoff {:.0} / {:.0} ns, hand {:.0} / {:.0} ns, ratio {:.2} / {:.2} (max rel diff {:.1e} / {:.1e}; nnz {} / {})",
                    f(j, "rhs_ns"), f(j, "jac_ns"), f(j, "hand_rhs_ns"), f(j, "hand_jac_ns"),
                    f(j, "rhs_ns") / f(j, "hand_rhs_ns"), f(j, "jac_ns") / f(j, "hand_jac_ns"),
                    f(j, "rhs_diff"), f(j, "jac_diff"), u(j, "nnz"), u(j, "hand_nnz")
                );
                println!("| {n} | | {line} | | | | | | | | | | | |");
                ratio_rows.push(format!("| {n} | {line} | target ≤ 1.5 |"));
            }
            // peers: rtol 1e-6 first, then tighter or looser (atol = rtol / 1000, × nominal)
            // until their error brackets Kirchhoff's
            if o.peers && o.want("peers") {
                let mut pruns: Vec<PeerRun> = Vec::new();
                for (label, prog, pre) in peer_commands(have_octave) {
                    let needs = if label.starts_with("SciPy") {
                        have_scipy
                    } else if label.starts_with("CasADi") {
                        have_casadi
                    } else {
                        have_octave
                    };
                    if o.skip_peers.contains(&label) {
                        println!(
                            "| {n} | | {label}: skipped (--skip-peer) | | | | | | | | | | | |"
                        );
                        continue;
                    }
                    if !needs {
                        println!("| {n} | | {label}: not installed (sh bench/peers/install.sh) | | | | | | | | | | | |");
                        continue;
                    }
                    let mut rtol = RTOL;
                    let mut dir = 0.0f64;
                    for _attempt in 0..4 {
                        let atol = rtol * (ATOL / RTOL);
                        let out = suite_dir().join(format!("sol_peer_{n}.bin"));
                        let _ = std::fs::remove_file(&out);
                        let j = match run_peer(&prog, &pre, n, rtol, atol, &out, o.timeout) {
                            Ok(j) => j,
                            Err(e) => {
                                println!("| {n} | {} | {label} rtol {rtol:.0e}: {e} | | | | | | | | | | | |", 4 * n);
                                break;
                            }
                        };
                        let sol = read_f64(&out).unwrap_or_default();
                        let (e, ep) = errors(n, &sol, &reference).unwrap_or((f64::NAN, f64::NAN));
                        let (t, c) = (f(&j, "time_s"), f(&j, "cpu_s"));
                        println!(
                            "| {n} | {} | {label} rtol {rtol:.0e} (integration alone) | {t:.3} | {c:.3} | – | {} | {} | {} | {} | {} | {e:.2e} | {ep:.2e} | {:.1} |",
                            4 * n, u(&j, "steps"), u(&j, "rejected"), u(&j, "rhs"), u(&j, "jac"), u(&j, "lu"),
                            f(&j, "maxrss_kib") / 1024.0
                        );
                        let _ = std::io::stdout().flush();
                        pruns.push(PeerRun {
                            tool: label.clone(),
                            rtol,
                            time_s: t,
                            cpu_s: c,
                            err: e,
                            err_p: ep,
                        });
                        if !e.is_finite() {
                            break;
                        }
                        // which way to Kirchhoff's error; stop once it is bracketed
                        let want = if e > kerr { 1.0 } else { -1.0 };
                        if dir != 0.0 && want != dir {
                            break;
                        }
                        dir = want;
                        // a peer that would take longer than its timeout at a tighter tolerance is not run
                        if want > 0.0 && t * 2.0 > o.timeout.as_secs_f64() {
                            break;
                        }
                        rtol = if want > 0.0 { rtol / 10.0 } else { rtol * 10.0 };
                        if rtol > 1e-3 {
                            break;
                        }
                    }
                }
                let mut labels: Vec<String> = pruns.iter().map(|r| r.tool.clone()).collect();
                labels.dedup();
                for label in labels {
                    let runs: Vec<&PeerRun> = pruns.iter().filter(|r| r.tool == label).collect();
                    let same = runs.iter().find(|r| r.rtol == RTOL);
                    let same_txt = same.map_or("–".to_string(), |r| {
                        format!(
                            "{:.3} s (cpu {:.3}), err {:.1e} (p {:.1e}): ratio wall {:.2}, cpu {:.2}",
                            r.time_s, r.cpu_s, r.err, r.err_p, r.time_s / kwall, r.cpu_s / kcpu
                        )
                    });
                    let eq_w = time_at_error(&runs, kerr, |r| r.time_s);
                    let eq_c = time_at_error(&runs, kerr, |r| r.cpu_s);
                    let eq_txt = match (eq_w, eq_c) {
                        (Some((w, xw)), Some((c, xc))) => {
                            let m = if xw || xc { "~" } else { "" };
                            format!(
                                "{m}{w:.3} s (cpu {m}{c:.3}): ratio wall {m}{:.2}, cpu {m}{:.2}",
                                w / kwall,
                                c / kcpu
                            )
                        }
                        _ => "–".to_string(),
                    };
                    ratio_rows.push(format!("| {n} | {label} | {same_txt} | {eq_txt} |"));
                }
            }
            let _ = std::io::stdout().flush();
        }
        println!();
        println!("ratios: peer time / Kirchhoff whole-process time (> 1: Kirchhoff faster), wall and CPU. Equal accuracy: the peer's time interpolated log–log between its two runs whose errors bracket Kirchhoff's (~: not bracketed, the nearest run)");
        println!();
        println!("| N | baseline | at the same tolerances | at Kirchhoff's accuracy |");
        println!("|---:|---|---|---|");
        for r in &ratio_rows {
            println!("{r}");
        }
        if summary.len() >= 2 {
            let (a, b) = (summary.first().unwrap(), summary.last().unwrap());
            println!();
            println!(
                "growth N = {} → {}: wall × {:.1}, cpu × {:.1}, peak memory × {:.1} (target ≤ 150 for N 10 → 1000)",
                a.0, b.0, b.1 / a.1, b.2 / a.2, b.4 / a.4
            );
        }
        println!();
    }

    // ---- (b) (c) shipped models
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // (file, title, solver: None = the model's own)
    let cases = [
        (
            "b",
            "models/brakes/liette_caliper.json",
            "(b) liette caliper, 3 s",
            None,
        ),
        (
            "c",
            // the separating contact law: with the full-contact closed forms the whirl
            // grows without bound and leaves the law's validity by 0.06 s
            "models/brakes/chevillot_70dof_separating.json",
            "(c) 70-DOF chevillot transient (separating contact), 3 s, tsit45 (target < 2 s)",
            // the explicit method is the fastest and the most accurate set-up here
            // (docs/performance.md, "(c): where the steps go")
            Some("tsit45"),
        ),
    ];
    for (key, file, title, solver) in cases {
        if !o.want(key) {
            continue;
        }
        let p = root.join(file);
        if !p.exists() {
            println!("{title}: not yet built ({file})");
            continue;
        }
        match run_child_limited(
            &[
                "model".into(),
                p.to_string_lossy().into_owned(),
                "3 s".into(),
            ]
            .into_iter()
            .chain(solver.map(String::from))
            .collect::<Vec<String>>(),
            Some(o.timeout),
        ) {
            Some(r) => {
                let j = &r.json;
                println!(
                    "{title}: process {:.3} s (load + flatten {:.3} s), {} states, {} steps, {} rejected, {} rhs, {} jac, {} LU, {} events, peak {:.1} MiB",
                    r.process_s, f(j, "load_flatten_s"), u(j, "states"), u(j, "steps"), u(j, "rejected"),
                    u(j, "rhs"), u(j, "jac"), u(j, "lu"), u(j, "events"), mib(j)
                );
            }
            None => println!("{title}: failed or timed out (--peer-timeout)"),
        }
    }
    if o.want("c") || o.want("c-rhs") {
        let p = root.join("models/brakes/chevillot_70dof_separating.json");
        match run_child_limited(
            &["rhs".into(), p.to_string_lossy().into_owned()],
            Some(o.timeout),
        ) {
            Some(r) => println!(
                "(c) one right-hand side of the 70-DOF model ({} states, native code: {}): {:.2} µs",
                u(&r.json, "states"),
                r.json["native"],
                f(&r.json, "rhs_ns") / 1e3
            ),
            None => println!("(c) one right-hand side: failed or timed out"),
        }
    }
    if o.want("d") {
        let file = "models/brakes/sinou_whirl.json";
        let p = root.join(file);
        if !p.exists() {
            println!(
                "(d) sinou whirl 100 × 100 stability map (target < 10 s): not yet built ({file})"
            );
        } else {
            match run_child_limited(
                &["map".into(), p.to_string_lossy().into_owned()],
                Some(o.timeout),
            ) {
                Some(r) => {
                    let j = &r.json;
                    println!(
                        "(d) sinou whirl 100 × 100 stability map (target < 10 s): process {:.2} s (map {:.2} s on {} threads), {} states, axes {} × {}, {} failed, {} unstable, peak {:.1} MiB",
                        r.process_s, f(j, "map_s"), u(j, "threads"), u(j, "states"), j["x"], j["y"],
                        u(j, "failed"), u(j, "unstable"), mib(j)
                    );
                }
                None => println!("(d) failed"),
            }
        }
    }
    if o.want("e") {
        let n = *o.ns.iter().max().expect("a size");
        if let Some(r) = run_child(&["flatten".into(), n.to_string()]) {
            let j = &r.json;
            println!(
                "(e) load + flatten of the N = {n} chain (median of {}): {:.3} s + {:.3} s, peak {:.1} MiB; {}",
                u(j, "runs"), f(j, "load_s"), f(j, "flatten_s"), mib(j), j["info"].as_str().unwrap_or("")
            );
        }
    }
}
