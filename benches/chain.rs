//! Scaling benchmark: a chain of N masses joined by springs and dampers,
//! fixed at one end (`cargo bench --bench chain`).
//!
//! ```text
//! fixed ─[spring1 ∥ damper1]─ mass1 ─[spring2 ∥ damper2]─ mass2 ─ … ─ massN
//! ```
//!
//! m = 1 kg, k = 1e4 N/m, d = 1 N·s/m per link, every mass at rest at x = 0
//! except the last, displaced by 10 mm. For each N it measures
//!
//! - flattening: `load_str` + `flatten` of a netlist generated here (median),
//! - one residual evaluation `Dae::rhs` and one `Dae::jacobian` (median ns),
//! - the same right-hand side and Jacobian written by hand over slices, and
//!   the ratio tape / hand-written, after checking both give the same numbers
//!   (states matched by name, `massI.x` / `massI.v`) at the benchmark's
//!   parameters and at per-element varied ones,
//! - a 1 s transient through `run_simulation` (ESDIRK34, rtol 1e-6,
//!   atol 1e-8): wall time, steps and solver counters, once more with the
//!   x86 FTZ/DAZ flags set (subnormals flushed to zero) for comparison,
//! - Jacobian nonzeros, the instruction mix and memory of the compiled tapes.
//!
//! Arguments (after `--`): chain lengths (default `10 100 1000`);
//! `--no-transient` skips the transient; `--quick` takes fewer samples;
//! `--flatten-only` times only loading and flattening (a scaling study);
//! `--equations` prints the flattened rows of each chain and exits;
//! `--ftz` sets the x86 flush-to-zero / denormals-are-zero flags first (a
//! diagnosis: how much of the time goes to subnormal arithmetic);
//! `--calls K` makes K calls of each evaluation (full and prepared rhs and
//! Jacobian, hand-written rhs and Jacobian) in functions named `count_*` and
//! exits: run it under `valgrind --tool=callgrind` for instruction counts
//! per call (stable where wall times are not).
//! This is a benchmark, not a test: nothing here asserts on time.

use std::collections::HashMap;
use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

use kirchhoff::flatten::{flatten, Dae};
use kirchhoff::netlist::load_str;
use kirchhoff::sim::{InitialMode, SimOptions};
use kirchhoff::solve::Method;
use kirchhoff::symbolic::{BinOp, ExprId, Leaf, Load, Node, RelOp, TapeBuilder, UnOp};

const M: f64 = 1.0;
const K: f64 = 1e4;
const D: f64 = 1.0;
const X_LAST: f64 = 0.01;

// ---------------------------------------------------------------- netlist

fn netlist(n: usize) -> String {
    let mut comps =
        vec![r#""fixed": { "type": "translational.Fixed", "params": { "x0": 0 } }"#.to_string()];
    let mut conns = Vec::new();
    for i in 1..=n {
        let x0 = if i == n { X_LAST } else { 0.0 };
        comps.push(format!(
            r#""mass{i}": {{ "type": "translational.Mass", "params": {{ "m": {M:?} }}, "init": {{ "x": {x0:?}, "v": 0 }} }}"#
        ));
        comps.push(format!(
            r#""spring{i}": {{ "type": "translational.Spring", "params": {{ "k": {K:?} }} }}"#
        ));
        comps.push(format!(
            r#""damper{i}": {{ "type": "translational.Damper", "params": {{ "d": {D:?} }} }}"#
        ));
        let left = if i == 1 {
            "fixed.flange".to_string()
        } else {
            format!("mass{}.b", i - 1)
        };
        conns.push(format!(r#"["{left}", "spring{i}.a", "damper{i}.a"]"#));
        conns.push(format!(r#"["spring{i}.b", "damper{i}.b", "mass{i}.a"]"#));
    }
    format!(
        "{{\n  \"format\": \"kirchhoff/1\",\n  \"name\": \"Chain{n}\",\n  \"components\": {{\n    {}\n  }},\n  \"connections\": [\n    {}\n  ]\n}}\n",
        comps.join(",\n    "),
        conns.join(",\n    ")
    )
}

// ------------------------------------------------------- hand-written model

/// The chain's parameters, one entry per mass / link (link i joins mass i−1,
/// or the fixed flange, to mass i).
struct Chain {
    m: Vec<f64>,
    /// Mass lengths (the flanges sit at x ± L/2; 0 here, but kept like the model keeps them).
    l: Vec<f64>,
    k: Vec<f64>,
    d: Vec<f64>,
    s0: Vec<f64>,
    x_fixed: f64,
}

impl Chain {
    fn new(n: usize) -> Self {
        Chain {
            m: vec![M; n],
            l: vec![0.0; n],
            k: vec![K; n],
            d: vec![D; n],
            s0: vec![0.0; n],
            x_fixed: 0.0,
        }
    }

    /// x' = v; m_i v_i' = f_{i+1} − f_i with the link force
    /// f_i = k_i (s_i − s0_i) + d_i (v_i − v_{i−1}), s_i = (x_i − L_i/2) − (x_{i−1} + L_{i−1}/2)
    /// (the fixed flange instead of x_{i−1} + L_{i−1}/2 for the first link).
    /// `y = [x_1..x_N, v_1..v_N]`, `out` likewise.
    #[inline(never)]
    fn rhs(&self, y: &[f64], out: &mut [f64]) {
        let n = self.m.len();
        let (x, v) = y.split_at(n);
        let (dx, dv) = out.split_at_mut(n);
        dx.copy_from_slice(v);
        let (mut xb_prev, mut v_prev) = (self.x_fixed, 0.0);
        let mut f_left = 0.0;
        for i in 0..n {
            let half = 0.5 * self.l[i];
            let f = self.k[i] * (x[i] - half - xb_prev - self.s0[i]) + self.d[i] * (v[i] - v_prev);
            if i > 0 {
                dv[i - 1] = (f - f_left) / self.m[i - 1];
            }
            f_left = f;
            xb_prev = x[i] + half;
            v_prev = v[i];
        }
        dv[n - 1] = -f_left / self.m[n - 1];
    }

    /// The structural pattern of the Jacobian, in the hand-written layout.
    fn jac_pattern(&self) -> Vec<(usize, usize)> {
        let n = self.m.len();
        let mut p = Vec::new();
        for i in 0..n {
            p.push((i, n + i));
        }
        for i in 0..n {
            for j in i.saturating_sub(1)..(i + 2).min(n) {
                p.push((n + i, j));
                p.push((n + i, n + j));
            }
        }
        p
    }

    /// Jacobian values in the order of `jac_pattern` (constant for this linear model,
    /// but recomputed from the parameters like a generated one would be).
    #[inline(never)]
    fn jacobian(&self, out: &mut [f64]) {
        let n = self.m.len();
        let mut o = 0;
        for _ in 0..n {
            out[o] = 1.0;
            o += 1;
        }
        for i in 0..n {
            let inv_m = 1.0 / self.m[i];
            let (kl, dl) = (self.k[i], self.d[i]);
            let (kr, dr) = if i + 1 < n {
                (self.k[i + 1], self.d[i + 1])
            } else {
                (0.0, 0.0)
            };
            if i > 0 {
                out[o] = kl * inv_m;
                out[o + 1] = dl * inv_m;
                o += 2;
            }
            out[o] = -(kl + kr) * inv_m;
            out[o + 1] = -(dl + dr) * inv_m;
            o += 2;
            if i + 1 < n {
                out[o] = kr * inv_m;
                out[o + 1] = dr * inv_m;
                o += 2;
            }
        }
    }
}

// ---------------------------------------------------------------- timing

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Median time of one call of `f`, in ns: batches of calls sized to about
/// `batch` each, `samples` batches.
fn time_call(mut f: impl FnMut(), batch: Duration, samples: usize) -> f64 {
    // warm up and size the batch
    let mut reps = 1usize;
    loop {
        let t = Instant::now();
        for _ in 0..reps {
            f();
        }
        let e = t.elapsed();
        if e >= batch / 4 {
            reps = ((reps as f64) * batch.as_secs_f64() / e.as_secs_f64())
                .ceil()
                .max(1.0) as usize;
            break;
        }
        reps *= 4;
    }
    let mut per = Vec::with_capacity(samples);
    for _ in 0..samples {
        let t = Instant::now();
        for _ in 0..reps {
            f();
        }
        per.push(t.elapsed().as_secs_f64() * 1e9 / reps as f64);
    }
    median(per)
}

/// Run `f` at least `min` and at most `max` times, stopping once `budget`
/// is spent; returns the sorted wall times in seconds and the last result.
fn repeat<T>(min: usize, max: usize, budget: Duration, mut f: impl FnMut() -> T) -> (Vec<f64>, T) {
    let start = Instant::now();
    let mut times = Vec::new();
    loop {
        let t = Instant::now();
        let r = black_box(f());
        times.push(t.elapsed().as_secs_f64());
        if times.len() >= max || (times.len() >= min && start.elapsed() >= budget) {
            times.sort_by(|a, b| a.partial_cmp(b).unwrap());
            return (times, r);
        }
    }
}

/// Deterministic pseudo-random numbers in [−1, 1).
fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

/// A copy of the parameter vector with every element's parameters varied,
/// and the hand-written chain with the same values.
fn varied_parameters(dae: &Dae, n: usize, seed: &mut u64) -> (Chain, Vec<f64>) {
    let mut c = Chain::new(n);
    let mut p = dae.p.clone();
    let mut set = |name: String, v: f64| {
        let i = *dae
            .params
            .by_name
            .get(&name)
            .unwrap_or_else(|| panic!("no parameter {name}"));
        p[i as usize] = v;
    };
    c.x_fixed = 0.05;
    set("fixed.x0".into(), c.x_fixed);
    for i in 0..n {
        c.m[i] = M * (1.0 + 0.5 * lcg(seed));
        c.l[i] = 0.1 * (1.0 + lcg(seed));
        c.k[i] = K * (1.0 + 0.5 * lcg(seed));
        c.s0[i] = 0.2 * (1.0 + lcg(seed));
        c.d[i] = D * (1.0 + 0.5 * lcg(seed));
        set(format!("mass{}.m", i + 1), c.m[i]);
        set(format!("mass{}.L", i + 1), c.l[i]);
        set(format!("spring{}.k", i + 1), c.k[i]);
        set(format!("spring{}.s_rel0", i + 1), c.s0[i]);
        set(format!("damper{}.d", i + 1), c.d[i]);
    }
    (c, p)
}

/// Largest differences between the tape and the hand-written code, relative
/// to the largest magnitude, for the right-hand side and the Jacobian (every
/// entry of either pattern; an entry in one pattern only counts fully).
fn compare(
    dae: &Dae,
    p: &[f64],
    chain: &Chain,
    hand_index: &[Option<usize>],
    y_hand: &[f64],
    regs: &mut [f64],
) -> (f64, f64) {
    let n = chain.m.len();
    let y: Vec<f64> = hand_index.iter().map(|h| y_hand[h.unwrap()]).collect();
    let mut out = vec![0.0; dae.size()];
    let mut out_hand = vec![0.0; 2 * n];
    dae.rhs(0.0, &y, p, None, regs, &mut out);
    chain.rhs(y_hand, &mut out_hand);
    let scale = out_hand.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let rhs_diff = hand_index
        .iter()
        .zip(&out)
        .map(|(h, v)| (v - out_hand[h.unwrap()]).abs())
        .fold(0.0, f64::max)
        / scale;

    let pattern = dae.jacobian_pattern();
    let mut jv = vec![0.0; pattern.len()];
    dae.jacobian(0.0, &y, p, None, regs, &mut jv);
    let hand_pattern = chain.jac_pattern();
    let mut jv_hand = vec![0.0; hand_pattern.len()];
    chain.jacobian(&mut jv_hand);
    let mut hand_map: HashMap<(usize, usize), f64> = hand_pattern
        .iter()
        .copied()
        .zip(jv_hand.iter().copied())
        .collect();
    let jscale = jv_hand.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let mut jac_diff = 0.0f64;
    for (&(i, j), &v) in pattern.iter().zip(&jv) {
        let key = (hand_index[i].unwrap(), hand_index[j].unwrap());
        let h = hand_map.remove(&key).unwrap_or(0.0);
        jac_diff = jac_diff.max((v - h).abs());
    }
    // entries the Dae's pattern lacks
    for v in hand_map.values() {
        jac_diff = jac_diff.max(v.abs());
    }
    (rhs_diff, jac_diff / jscale)
}

// ---------------------------------------------------------------- tapes

/// Same shape as the (private) instruction enum of `kirchhoff_symbolic::Tape`,
/// only to know its size.
#[allow(dead_code)]
enum InstrShape {
    Const(f64),
    Y(u32),
    P(u32),
    T,
    Un(UnOp, u32),
    Bin(BinOp, u32, u32),
    Rel(RelOp, u32, u32, Option<u32>),
    If(u32, u32, u32),
}

/// Instruction counts of the residual and Jacobian tapes, recompiled here
/// from the Dae's public expressions (the Dae's own tapes are private; the
/// compilation is deterministic, and the larger register buffer is checked
/// against `Dae::scratch_len`), and the time Cranelift takes to compile each
/// to native code (ms; `None` when the tapes stay interpreted).
fn tape_sizes(dae: &Dae) -> ((usize, usize), usize, Option<(f64, f64)>) {
    let mut index_of: HashMap<u32, u32> = HashMap::new();
    for (i, s) in dae.states.iter().enumerate() {
        match dae.pool.node(dae.variables[&s.name]) {
            Node::Leaf(Leaf::Var(v)) => {
                index_of.insert(v, i as u32);
            }
            other => panic!("state {} is not a leaf: {other:?}", s.name),
        }
    }
    let load = |l: Leaf| match l {
        Leaf::Var(v) => index_of.get(&v).map(|&i| Load::Y(i)),
        Leaf::Param(i) => Some(Load::P(i)),
        Leaf::Time => Some(Load::Time),
        Leaf::Der(_) => None,
    };
    let events = HashMap::new();
    let tb = TapeBuilder::new(&dae.pool, &load, &events);
    let rhs = tb.compile(&dae.rows).expect("rhs tape");
    let jac_exprs: Vec<ExprId> = dae.jac.iter().map(|&(_, _, e)| e).collect();
    let jac = tb.compile(&jac_exprs).expect("jacobian tape");
    let compile_ms = |t: &kirchhoff::symbolic::Tape| {
        let start = Instant::now();
        t.compile_native()
            .then(|| start.elapsed().as_secs_f64() * 1e3)
    };
    let native = compile_ms(&rhs).zip(compile_ms(&jac));
    (
        (rhs.n_instructions(), jac.n_instructions()),
        rhs.n_registers().max(jac.n_registers()),
        native,
    )
}

/// Instruction mix of a tape compiled from `roots` (one instruction per
/// reachable node): (state loads, parameter loads and constants, operations,
/// operations on parameters only). The last are recomputed at every
/// evaluation although they change only with the parameters.
fn tape_mix(dae: &Dae, roots: &[ExprId]) -> (usize, usize, usize, usize) {
    let order = dae.pool.topo_order(roots);
    let mut param_only: HashMap<ExprId, bool> = HashMap::with_capacity(order.len());
    let (mut y, mut pc, mut ops, mut hoistable) = (0, 0, 0, 0);
    for e in order {
        let node = dae.pool.node(e);
        let po = match node {
            Node::Const(_) | Node::Leaf(Leaf::Param(_)) => {
                pc += 1;
                true
            }
            Node::Leaf(_) => {
                y += 1;
                false
            }
            _ => {
                ops += 1;
                let po = dae
                    .pool
                    .children(e)
                    .into_iter()
                    .flatten()
                    .all(|c| param_only[&c]);
                hoistable += po as usize;
                po
            }
        };
        param_only.insert(e, po);
    }
    (y, pc, ops, hoistable)
}

// ---------------------------------------------------------------- one N

struct Row {
    n: usize,
    states: usize,
    algebraics: usize,
    load_ms: f64,
    flatten_ms: f64,
    rhs_ns: f64,
    hand_rhs_ns: f64,
    rhs_diff: f64,
    jac_ns: f64,
    hand_jac_ns: f64,
    jac_diff: f64,
    /// `*_prepared` calls: the prelude (parameter-only part) evaluated once
    /// beforehand, as the transient does.
    rhs_prep_ns: f64,
    jac_prep_ns: f64,
    /// Cranelift compile time of the rhs and Jacobian tapes, ms.
    compile_ms: Option<(f64, f64)>,
    nnz: usize,
    tape_instrs: (usize, usize),
    rhs_mix: (usize, usize, usize, usize),
    jac_mix: (usize, usize, usize, usize),
    pool_nodes: usize,
    transient: Option<Transient>,
}

struct Transient {
    wall_s: f64,
    /// Wall time with FTZ/DAZ set.
    ftz_wall_s: Option<f64>,
    runs: usize,
    steps: usize,
    rejected: usize,
    rhs_evals: usize,
    jac_evals: usize,
    lu: usize,
    solver_s: f64,
    x_last_end: f64,
}

fn bench(n: usize, transient: bool, quick: bool) -> Row {
    let text = netlist(n);
    let origin = Path::new("chain.json");
    let budget = Duration::from_secs_f64(if quick { 1.0 } else { 5.0 });
    let batch = Duration::from_millis(if quick { 2 } else { 5 });
    let samples = if quick { 11 } else { 31 };

    // ---- flattening
    let (load_t, _) = repeat(3, 21, budget / 2, || load_str(&text, origin).expect("load"));
    let model = load_str(&text, origin).expect("load");
    let (flat_t, _) = repeat(3, 21, budget, || flatten(&model).expect("flatten"));
    let dae = flatten(&model).expect("flatten");
    let (load_ms, flatten_ms) = (median(load_t) * 1e3, median(flat_t) * 1e3);

    // ---- state order: hand-written index of each Dae state
    let size = dae.size();
    let algebraics = size - dae.n_diff;
    let hand_index: Vec<Option<usize>> = dae
        .states
        .iter()
        .map(|s| {
            let (comp, var) = s.name.rsplit_once('.')?;
            let i: usize = comp.strip_prefix("mass")?.parse().ok()?;
            match var {
                "x" => Some(i - 1),
                "v" => Some(n + i - 1),
                _ => None,
            }
        })
        .collect();
    let mapped = hand_index.iter().filter(|h| h.is_some()).count();
    assert_eq!(
        mapped,
        2 * n,
        "expected massI.x and massI.v among the states: {:?}",
        dae.states.iter().map(|s| &s.name).collect::<Vec<_>>()
    );
    assert_eq!(algebraics, 0, "the chain should reduce to an ODE");

    // ---- the tape and the hand-written code give the same numbers: at the
    // benchmark's parameters and at varied ones (every mass, spring and damper
    // different, nonzero L, s_rel0 and x0), which a mix-up of links would fail
    let chain = Chain::new(n);
    let mut seed = 0x2545_f491_4f6c_dd1d;
    let y_hand: Vec<f64> = (0..2 * n).map(|_| 0.01 * lcg(&mut seed)).collect();
    let y: Vec<f64> = hand_index.iter().map(|h| y_hand[h.unwrap()]).collect();
    let mut regs = vec![0.0; dae.scratch_len().max(1)];
    let (varied, p_varied) = varied_parameters(&dae, n, &mut seed);
    let (d1, j1) = compare(&dae, &dae.p, &chain, &hand_index, &y_hand, &mut regs);
    let (d2, j2) = compare(&dae, &p_varied, &varied, &hand_index, &y_hand, &mut regs);
    // enough calls for the tapes to be compiled to native code (unless
    // KIRCHHOFF_NO_JIT=1), outside the timings; then compare again
    let mut out = vec![0.0; size];
    let nnz = dae.jac.len();
    let mut jv = vec![0.0; nnz];
    for _ in 0..1000 {
        dae.rhs(0.0, &y, &dae.p, None, &mut regs, &mut out);
        dae.jacobian(0.0, &y, &dae.p, None, &mut regs, &mut jv);
    }
    let (d3, j3) = compare(&dae, &dae.p, &chain, &hand_index, &y_hand, &mut regs);
    let (d4, j4) = compare(&dae, &p_varied, &varied, &hand_index, &y_hand, &mut regs);
    let (rhs_diff, jac_diff) = (d1.max(d2).max(d3).max(d4), j1.max(j2).max(j3).max(j4));

    // ---- one residual evaluation
    let mut out_hand = vec![0.0; 2 * n];
    let rhs_ns = time_call(
        || {
            dae.rhs(
                0.0,
                black_box(&y),
                &dae.p,
                None,
                black_box(&mut regs),
                &mut out,
            );
            black_box(&mut out);
        },
        batch,
        samples,
    );
    let hand_rhs_ns = time_call(
        || {
            chain.rhs(black_box(&y_hand), &mut out_hand);
            black_box(&mut out_hand);
        },
        batch,
        samples,
    );

    // ---- one Jacobian evaluation
    let mut jv_hand = vec![0.0; chain.jac_pattern().len()];
    let jac_ns = time_call(
        || {
            dae.jacobian(
                0.0,
                black_box(&y),
                &dae.p,
                None,
                black_box(&mut regs),
                &mut jv,
            );
            black_box(&mut jv);
        },
        batch,
        samples,
    );
    let hand_jac_ns = time_call(
        || {
            chain.jacobian(black_box(&mut jv_hand));
            black_box(&mut jv_hand);
        },
        batch,
        samples,
    );

    // ---- the prepared calls the transient makes (each tape its own registers)
    let (mut rr, mut jr) = (regs.clone(), regs.clone());
    dae.prepare_rhs(&dae.p, &mut rr);
    dae.prepare_jacobian(&dae.p, &mut jr);
    let rhs_prep_ns = time_call(
        || {
            dae.rhs_prepared(
                0.0,
                black_box(&y),
                &dae.p,
                None,
                black_box(&mut rr),
                &mut out,
            );
            black_box(&mut out);
        },
        batch,
        samples,
    );
    let jac_prep_ns = time_call(
        || {
            dae.jacobian_prepared(
                0.0,
                black_box(&y),
                &dae.p,
                None,
                black_box(&mut jr),
                &mut jv,
            );
            black_box(&mut jv);
        },
        batch,
        samples,
    );

    let (tape_instrs, buffer, compile_ms) = tape_sizes(&dae);
    assert_eq!(
        buffer,
        dae.scratch_len(),
        "recompiled tapes differ from the Dae's"
    );

    // ---- transient
    let transient = transient.then(|| {
        let setup = SimOptions {
            t_end: 1.0,
            output_interval: 1e-3,
            rtol: 1e-6,
            atol: 1e-8,
            solver: Method::Esdirk34,
            outputs: vec!["mass1.x".into(), format!("mass{n}.x"), format!("mass{n}.v")],
            initial: InitialMode::Given,
        };
        let mut solver_times = Vec::new();
        let (times, r) = repeat(1, 5, budget * 2, || {
            let r = kirchhoff::sim::simulate(&dae, &setup).expect("transient");
            solver_times.push(r.stats.wall_time.as_secs_f64());
            r
        });
        // the same run with subnormals flushed to zero, to show their cost
        let ftz = with_ftz(|| {
            repeat(1, 5, budget * 2, || {
                kirchhoff::sim::simulate(&dae, &setup).expect("transient")
            })
        });
        let s = &r.stats;
        if let Some((_, rf)) = &ftz {
            if rf.stats.steps != s.steps {
                println!(
                    "note: N = {n}: {} steps with FTZ/DAZ, {} without",
                    rf.stats.steps, s.steps
                );
            }
        }
        Transient {
            runs: times.len(),
            wall_s: median(times),
            ftz_wall_s: ftz.map(|(t, _)| median(t)),
            steps: s.steps,
            rejected: s.rejected_steps,
            rhs_evals: s.rhs_evals,
            jac_evals: s.jacobian_evals,
            lu: s.lu_factorisations,
            solver_s: median(solver_times),
            x_last_end: *r.columns[1].last().unwrap(),
        }
    });

    Row {
        n,
        states: dae.n_diff,
        algebraics,
        load_ms,
        flatten_ms,
        rhs_ns,
        hand_rhs_ns,
        rhs_diff,
        jac_ns,
        hand_jac_ns,
        jac_diff,
        rhs_prep_ns,
        jac_prep_ns,
        compile_ms,
        nnz,
        tape_instrs,
        rhs_mix: tape_mix(&dae, &dae.rows),
        jac_mix: tape_mix(
            &dae,
            &dae.jac.iter().map(|&(_, _, e)| e).collect::<Vec<_>>(),
        ),
        pool_nodes: dae.pool.len(),
        transient,
    }
}

/// `k` calls of each evaluation, each loop in its own function so that
/// callgrind's inclusive count of `count_*` divided by `k` is the cost of one
/// call (after 1000 warm-up calls, which compile the tapes to native code).
fn count_calls(n: usize, k: usize) {
    let dae =
        flatten(&load_str(&netlist(n), Path::new("chain.json")).expect("load")).expect("flatten");
    let chain = Chain::new(n);
    let y = vec![0.001; dae.size()];
    let mut regs = vec![0.0; dae.scratch_len().max(1)];
    let mut out = vec![0.0; dae.size()];
    let mut jv = vec![0.0; dae.jac.len()];
    let mut jv_hand = vec![0.0; chain.jac_pattern().len()];
    for _ in 0..1000 {
        dae.rhs(0.0, &y, &dae.p, None, &mut regs, &mut out);
        dae.jacobian(0.0, &y, &dae.p, None, &mut regs, &mut jv);
    }
    #[inline(never)]
    fn count_rhs_full(dae: &Dae, k: usize, y: &[f64], regs: &mut [f64], out: &mut [f64]) {
        for _ in 0..k {
            dae.rhs(
                0.0,
                black_box(y),
                &dae.p,
                None,
                black_box(&mut *regs),
                &mut *out,
            );
        }
    }
    #[inline(never)]
    fn count_rhs_prepared(dae: &Dae, k: usize, y: &[f64], regs: &mut [f64], out: &mut [f64]) {
        dae.prepare_rhs(&dae.p, regs);
        for _ in 0..k {
            dae.rhs_prepared(
                0.0,
                black_box(y),
                &dae.p,
                None,
                black_box(&mut *regs),
                &mut *out,
            );
        }
    }
    #[inline(never)]
    fn count_jac_full(dae: &Dae, k: usize, y: &[f64], regs: &mut [f64], out: &mut [f64]) {
        for _ in 0..k {
            dae.jacobian(
                0.0,
                black_box(y),
                &dae.p,
                None,
                black_box(&mut *regs),
                &mut *out,
            );
        }
    }
    #[inline(never)]
    fn count_jac_prepared(dae: &Dae, k: usize, y: &[f64], regs: &mut [f64], out: &mut [f64]) {
        dae.prepare_jacobian(&dae.p, regs);
        for _ in 0..k {
            dae.jacobian_prepared(
                0.0,
                black_box(y),
                &dae.p,
                None,
                black_box(&mut *regs),
                &mut *out,
            );
        }
    }
    #[inline(never)]
    fn count_hand_rhs(chain: &Chain, k: usize, y: &[f64], out: &mut [f64]) {
        for _ in 0..k {
            chain.rhs(black_box(y), &mut *out);
        }
    }
    #[inline(never)]
    fn count_hand_jac(chain: &Chain, k: usize, out: &mut [f64]) {
        for _ in 0..k {
            chain.jacobian(black_box(&mut *out));
        }
    }
    count_rhs_full(&dae, k, &y, &mut regs, &mut out);
    count_rhs_prepared(&dae, k, &y, &mut regs, &mut out);
    count_jac_full(&dae, k, &y, &mut regs, &mut jv);
    count_jac_prepared(&dae, k, &y, &mut regs, &mut jv);
    count_hand_rhs(&chain, k, &y, &mut out);
    count_hand_jac(&chain, k, &mut jv_hand);
    println!("N = {n}: {k} calls of each done");
}

/// Loading and flattening alone, for chain lengths beyond the main table.
fn flatten_scaling(ns: &[usize], quick: bool) {
    println!("| N | load ms | flatten ms | (load + flatten) µs/N | runs |");
    println!("|---:|---:|---:|---:|---:|");
    let budget = Duration::from_secs_f64(if quick { 1.0 } else { 5.0 });
    for &n in ns {
        let text = netlist(n);
        let origin = Path::new("chain.json");
        let (load_t, model) = repeat(3, 21, budget / 2, || load_str(&text, origin).expect("load"));
        let (flat_t, _) = repeat(1, 21, budget, || flatten(&model).expect("flatten"));
        let runs = flat_t.len();
        let (l, f) = (median(load_t) * 1e3, median(flat_t) * 1e3);
        println!(
            "| {n} | {l:.2} | {f:.2} | {:.1} | {runs} |",
            (l + f) * 1e3 / n as f64
        );
    }
}

/// Set FTZ and DAZ in MXCSR for this thread (x86-64 only).
fn flush_subnormals_to_zero() {
    set_mxcsr(mxcsr() | FTZ_DAZ);
    println!("(FTZ/DAZ set: subnormal results and inputs are flushed to zero)");
}

const FTZ_DAZ: u32 = 0x8040;

#[allow(deprecated)]
fn mxcsr() -> u32 {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: reads this thread's SSE control register.
    unsafe {
        std::arch::x86_64::_mm_getcsr()
    }
    #[cfg(not(target_arch = "x86_64"))]
    0
}

#[allow(deprecated)]
fn set_mxcsr(_v: u32) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: changes only how this thread's SSE arithmetic rounds and treats subnormals.
    unsafe {
        std::arch::x86_64::_mm_setcsr(_v)
    }
}

/// Run `f` with FTZ/DAZ set on this thread (None off x86-64), restoring the flags after.
fn with_ftz<T>(f: impl FnOnce() -> T) -> Option<T> {
    if !cfg!(target_arch = "x86_64") {
        return None;
    }
    let old = mxcsr();
    set_mxcsr(old | FTZ_DAZ);
    let r = f();
    set_mxcsr(old);
    Some(r)
}

fn main() {
    let mut ns = Vec::new();
    let (mut transient, mut quick, mut flatten_only, mut equations) = (true, false, false, false);
    let mut calls: Option<usize> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--calls" => calls = args.next().and_then(|k| k.parse().ok()),
            "--flatten-only" => flatten_only = true,
            "--equations" => equations = true,
            "--ftz" => flush_subnormals_to_zero(),
            "--no-transient" => transient = false,
            "--quick" => quick = true,
            _ => {
                if let Ok(n) = a.parse::<usize>() {
                    ns.push(n);
                } // other flags (cargo passes --bench) are ignored
            }
        }
    }
    if ns.is_empty() {
        ns = vec![10, 100, 1000];
    }
    if equations {
        for &n in &ns {
            let dae = flatten(&load_str(&netlist(n), Path::new("chain.json")).expect("load"))
                .expect("flatten");
            println!("N = {n}: {:?}", dae.info);
            for r in &dae.printed() {
                println!("  {r}");
            }
        }
        return;
    }
    if flatten_only {
        flatten_scaling(&ns, quick);
        return;
    }
    if let Some(k) = calls {
        for &n in &ns {
            count_calls(n, k);
        }
        return;
    }
    let instr = std::mem::size_of::<InstrShape>();
    let node = std::mem::size_of::<Node>();

    println!("chain of N masses, springs and dampers (m = {M} kg, k = {K:e} N/m, d = {D} N·s/m); times are medians");
    println!();
    println!("| N | states | load + flatten ms | rhs ns | hand ns | ratio | max rel diff | jac ns | hand ns | ratio | max rel diff | jac nnz | nnz/N | tapes rhs+jac KiB |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut rows = Vec::new();
    for &n in &ns {
        let r = bench(n, transient, quick);
        let tape_kib = (r.tape_instrs.0 + r.tape_instrs.1) as f64 * instr as f64 / 1024.0;
        println!(
            "| {} | {} | {:.2} + {:.2} = {:.2} | {:.0} | {:.0} | {:.2} | {:.1e} | {:.0} | {:.0} | {:.2} | {:.1e} | {} | {:.2} | {:.1} |",
            r.n,
            r.states,
            r.load_ms,
            r.flatten_ms,
            r.load_ms + r.flatten_ms,
            r.rhs_ns,
            r.hand_rhs_ns,
            r.rhs_ns / r.hand_rhs_ns,
            r.rhs_diff,
            r.jac_ns,
            r.hand_jac_ns,
            r.jac_ns / r.hand_jac_ns,
            r.jac_diff,
            r.nnz,
            r.nnz as f64 / r.n as f64,
            tape_kib,
        );
        rows.push(r);
    }

    println!();
    println!(
        "evaluation, ours / hand-written (full: prelude + per-call part, as `Dae::rhs`; prepared: per-call part, as the transient):"
    );
    println!();
    println!("| N | code | rhs ns full | prepared | hand | ratio full | ratio prepared | jac ns full | prepared | hand | ratio full | ratio prepared | compile ms rhs + jac |");
    println!("|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in &rows {
        println!(
            "| {} | {} | {:.0} | {:.0} | {:.0} | {:.2} | {:.2} | {:.0} | {:.0} | {:.0} | {:.2} | {:.2} | {} |",
            r.n,
            if r.compile_ms.is_some() { "native" } else { "interpreted" },
            r.rhs_ns,
            r.rhs_prep_ns,
            r.hand_rhs_ns,
            r.rhs_ns / r.hand_rhs_ns,
            r.rhs_prep_ns / r.hand_rhs_ns,
            r.jac_ns,
            r.jac_prep_ns,
            r.hand_jac_ns,
            r.jac_ns / r.hand_jac_ns,
            r.jac_prep_ns / r.hand_jac_ns,
            r.compile_ms
                .map_or("-".to_string(), |(a, b)| format!("{a:.2} + {b:.2}")),
        );
    }

    println!();
    println!("tapes ({instr} B per instruction, one f64 register each; pool node {node} B):");
    println!();
    println!("| N | algebraics | rhs instrs | per state | y / p+const / ops / param-only ops | rhs ns/instr | jac instrs | per nnz | y / p+const / ops / param-only ops | jac ns/instr | pool nodes | flatten µs/N |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mix = |m: (usize, usize, usize, usize)| format!("{} / {} / {} / {}", m.0, m.1, m.2, m.3);
    for r in &rows {
        println!(
            "| {} | {} | {} | {:.2} | {} | {:.2} | {} | {:.2} | {} | {:.2} | {} | {:.1} |",
            r.n,
            r.algebraics,
            r.tape_instrs.0,
            r.tape_instrs.0 as f64 / r.states.max(1) as f64,
            mix(r.rhs_mix),
            r.rhs_ns / r.tape_instrs.0 as f64,
            r.tape_instrs.1,
            r.tape_instrs.1 as f64 / r.nnz.max(1) as f64,
            mix(r.jac_mix),
            r.jac_ns / r.tape_instrs.1 as f64,
            r.pool_nodes,
            (r.load_ms + r.flatten_ms) * 1e3 / r.n as f64
        );
    }

    if transient {
        println!();
        println!(
            "transient: 1 s, ESDIRK34, rtol 1e-6, atol 1e-8, output every 1 ms (run_simulation)"
        );
        println!();
        println!("| N | wall s | runs | steps | rejected | rhs evals | jac evals | LU | solver s | est. rhs+jac share | µs/step | wall s, FTZ/DAZ | x_N(1 s) m |");
        println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
        for r in &rows {
            let Some(t) = &r.transient else { continue };
            let model_s = (t.rhs_evals as f64 * r.rhs_ns + t.jac_evals as f64 * r.jac_ns) * 1e-9;
            println!(
                "| {} | {:.3} | {} | {} | {} | {} | {} | {} | {:.3} | {:.1} % | {:.1} | {} | {:.3e} |",
                r.n,
                t.wall_s,
                t.runs,
                t.steps,
                t.rejected,
                t.rhs_evals,
                t.jac_evals,
                t.lu,
                t.solver_s,
                100.0 * model_s / t.wall_s,
                t.wall_s * 1e6 / t.steps.max(1) as f64,
                t.ftz_wall_s.map_or("-".to_string(), |w| format!("{w:.3}")),
                t.x_last_end
            );
        }
    }
}
