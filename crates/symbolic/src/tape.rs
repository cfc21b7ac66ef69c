//! Compiling expressions to a flat evaluation program.
//!
//! A [`Tape`] is a list of instructions in dependency order, one register
//! per instruction; evaluating it is a single forward loop with no tree walk
//! and no allocation (the caller owns the register buffer).

use std::collections::HashMap;

use crate::node::{eval_bin, eval_un, BinOp, ExprId, Leaf, Node, Pool, RelOp, UnOp};

/// Where a leaf's value comes from at evaluation time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Load {
    /// Entry of the solver's state vector.
    Y(u32),
    /// Entry of the parameter vector.
    P(u32),
    Time,
    Const(f64),
}

#[derive(Clone, Copy, Debug)]
pub(crate) enum Instr {
    Const(f64),
    Y(u32),
    P(u32),
    T,
    Un(UnOp, u32),
    Bin(BinOp, u32, u32),
    /// A relation; `event` is its zero-crossing index when its value is frozen between events.
    Rel(RelOp, u32, u32, Option<u32>),
    If(u32, u32, u32),
    /// Σ c_k·y[i_k] over the terms of the tape's dot row of this index ([`DotRow`]).
    Dot(u32),
}

/// Fewest terms a sum of constant multiples of states needs to become one
/// [`Instr::Dot`]. Below it the sum stays arithmetic: a call and a loop
/// cost what a few additions do.
const MIN_DOT_TERMS: usize = 16;

/// A sum of constant multiples of state entries, `Σ_k coef[k]·y[idx[k]]`:
/// a row of a dense numeric matrix times the velocities (a modal damping
/// matrix, a reduced stiffness). As separate instructions each term is a
/// multiplication by its own constant — code the size of the matrix, which
/// for a 76 × 76 block overflows the instruction cache and cost 55 % of the
/// 70-DOF brake's right-hand side; as a row it is one tight loop over
/// data. The interpreter and native code call the same [`DotRow::eval`],
/// so their values agree bit for bit.
/// A sum compiled as a dot row plus the parts of it compiled on their own:
/// `row ± rest[0] ± rest[1] …` (true: added, false: subtracted).
struct DotSum {
    row: DotRow,
    rest: Vec<(ExprId, bool)>,
}

#[derive(Clone, Debug, PartialEq)]
pub(crate) struct DotRow {
    coef: Box<[f64]>,
    idx: Box<[u32]>,
    /// The largest entry of `idx` (the interpreter checks it on every call).
    max_idx: u32,
}

impl DotRow {
    fn new(coef: Vec<f64>, idx: Vec<u32>) -> Self {
        let max_idx = idx.iter().copied().max().unwrap_or(0);
        Self {
            coef: coef.into(),
            idx: idx.into(),
            max_idx,
        }
    }

    /// Largest state index the row reads.
    pub(crate) fn max_index(&self) -> u32 {
        self.max_idx
    }

    /// Σ coef[k]·y[idx[k]] in four interleaved partial sums (independent
    /// additions the processor overlaps), added as (s0 + s1) + (s2 + s3).
    /// The sums start from −0, the identity of IEEE addition, so that a row
    /// of −0 terms is −0 as the arithmetic would give.
    ///
    /// # Safety
    /// `y` must point to at least `max_index() + 1` values.
    #[inline]
    pub(crate) unsafe fn eval_raw(&self, y: *const f64) -> f64 {
        let mut acc = [-0.0f64; 4];
        let n = self.coef.len();
        let whole = n - n % 4;
        let mut k = 0;
        while k < whole {
            for (l, a) in acc.iter_mut().enumerate() {
                // SAFETY: the caller guarantees every index is in bounds of `y`
                *a += self.coef[k + l] * unsafe { *y.add(self.idx[k + l] as usize) };
            }
            k += 4;
        }
        for (l, a) in acc.iter_mut().enumerate().take(n - whole) {
            *a += self.coef[whole + l] * unsafe { *y.add(self.idx[whole + l] as usize) };
        }
        (acc[0] + acc[1]) + (acc[2] + acc[3])
    }

    /// [`DotRow::eval_raw`] on a slice (panics when `y` is too short, as any load would).
    #[inline]
    pub(crate) fn eval(&self, y: &[f64]) -> f64 {
        assert!(
            (self.max_index() as usize) < y.len(),
            "state vector too short for a dot row"
        );
        // SAFETY: just checked
        unsafe { self.eval_raw(y.as_ptr()) }
    }
}

/// A compiled set of expressions. Instructions that depend only on
/// constants and run-constant parameters form a prelude, evaluated once per
/// parameter set ([`Tape::prepare`]); the rest is evaluated on every call
/// ([`Tape::eval_prepared`]). [`Tape::eval`] does both.
///
/// With the default `jit` feature a tape that has been evaluated often
/// enough is compiled to native code (see [`Tape::compile_native`]), which
/// then serves the same calls with the same values; `KIRCHHOFF_NO_JIT=1`
/// keeps every tape interpreted.
#[derive(Clone, Debug)]
pub struct Tape {
    /// (destination register, instruction), in dependency order.
    pub(crate) pre: Vec<(u32, Instr)>,
    main: Vec<(u32, Instr)>,
    /// One register per instruction.
    n_regs: usize,
    /// The prelude results the per-call part or the outputs read, in
    /// register order. Both preludes also store them side by side after
    /// the registers (at `n_regs + i`), where native code reads them: a few
    /// values a repetition apart in memory instead of one per
    /// instruction's register, so that a large model's per-call reads stay
    /// in the data cache.
    pre_out: Vec<u32>,
    outputs: Vec<u32>,
    /// The rows of the [`Instr::Dot`] instructions (shared with native code, which points into them).
    dots: std::sync::Arc<[DotRow]>,
    #[cfg(feature = "jit")]
    native: native::Slot,
}

/// Native code of a tape: compiled lazily, once the interpreter has done
/// enough of the tape's work to pay for compiling it.
#[cfg(feature = "jit")]
pub(crate) mod native {
    use std::sync::atomic::{AtomicU64, Ordering};
    use std::sync::{Arc, OnceLock};

    use crate::jit::Native;

    /// Instructions the interpreter runs on a tape before it is compiled, in
    /// units of the tape's length. Cranelift takes 5–10 µs per instruction
    /// here and the interpreter about 2.6 ns (benches/chain.rs,
    /// docs/performance.md), so compiling costs what another 2000–4000
    /// interpreted evaluations would. A transient makes 10⁴ or more; tapes
    /// evaluated only a few times (outputs, start-up, one-off analyses) are
    /// never compiled.
    pub(super) const WORK_BEFORE_COMPILE: u64 = 400;
    /// Tapes shorter than this stay interpreted: a call costs little more
    /// than the native call would.
    pub(super) const MIN_INSTRUCTIONS: usize = 8;

    /// Calls served by native preludes and main parts (tests check the native path really runs).
    #[cfg(test)]
    pub(crate) static NATIVE_CALLS: (AtomicU64, AtomicU64) = (AtomicU64::new(0), AtomicU64::new(0));

    /// Whether native code may be used at all (`KIRCHHOFF_NO_JIT=1` forbids it).
    pub(crate) fn enabled() -> bool {
        static ON: OnceLock<bool> = OnceLock::new();
        *ON.get_or_init(|| {
            std::env::var("KIRCHHOFF_NO_JIT").map_or(true, |v| v.is_empty() || v == "0")
        })
    }

    #[derive(Default)]
    pub(super) struct Slot {
        pub(super) code: OnceLock<Option<Arc<Native>>>,
        /// Interpreted work so far, in instructions (racy counting is fine: it only times the compile).
        pub(super) work: AtomicU64,
    }

    impl Slot {
        /// Count `work` interpreted instructions; true when it is time to compile.
        #[inline]
        pub(super) fn tick(&self, work: usize, size: usize) -> bool {
            let w = self.work.load(Ordering::Relaxed) + work as u64;
            self.work.store(w, Ordering::Relaxed);
            w >= WORK_BEFORE_COMPILE * size as u64
        }
    }

    impl Clone for Slot {
        fn clone(&self) -> Self {
            let code = OnceLock::new();
            if let Some(c) = self.code.get() {
                let _ = code.set(c.clone());
            }
            Slot {
                code,
                work: AtomicU64::new(self.work.load(Ordering::Relaxed)),
            }
        }
    }

    impl std::fmt::Debug for Slot {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            let state = match self.code.get() {
                None => "not compiled",
                Some(None) => "interpreted",
                Some(Some(_)) => "native",
            };
            f.write_str(state)
        }
    }
}

/// Builds tapes from expressions of one pool.
pub struct TapeBuilder<'a> {
    pool: &'a Pool,
    load: &'a dyn Fn(Leaf) -> Option<Load>,
    events: &'a HashMap<ExprId, u32>,
    /// Parameters that may change during a run (discrete values): never in the prelude.
    varying: &'a [bool],
}

impl<'a> TapeBuilder<'a> {
    /// `load` maps each leaf to its runtime source (None: the leaf may not
    /// appear, compiling fails naming it); `events` maps relation nodes to
    /// zero-crossing indices.
    pub fn new(
        pool: &'a Pool,
        load: &'a dyn Fn(Leaf) -> Option<Load>,
        events: &'a HashMap<ExprId, u32>,
    ) -> Self {
        Self {
            pool,
            load,
            events,
            varying: &[],
        }
    }

    /// Mark parameters that change during a run (index → true); the others
    /// are constant for a run and their arithmetic moves to the prelude.
    pub fn with_varying_params(mut self, varying: &'a [bool]) -> Self {
        self.varying = varying;
        self
    }

    /// Compile `roots`; output i of the tape is the value of roots[i].
    pub fn compile(&self, roots: &[ExprId]) -> Result<Tape, Leaf> {
        let order = self.pool.topo_order(roots);
        let (dot_of, absorbed) = self.find_dots(&order, roots);
        let mut dots: Vec<DotRow> = Vec::new();
        let mut reg: HashMap<ExprId, u32> = HashMap::with_capacity(order.len());
        let mut constant: Vec<bool> = Vec::with_capacity(order.len());
        let (mut pre, mut main) = (Vec::new(), Vec::new());
        // x / c with c constant for the run becomes x · (1/c), the reciprocal
        // made once in the prelude: a multiplication costs a fifth of a
        // division, and brake models divide by masses, volumes and areas on
        // every call (within 1 ulp of the quotient)
        let mut reciprocal: HashMap<u32, u32> = HashMap::new();
        let mut one: Option<u32> = None;
        for e in order {
            if absorbed.contains(&e) {
                continue;
            }
            if let Some(sum) = dot_of.get(&e) {
                let mut r = constant.len() as u32;
                constant.push(false);
                main.push((r, Instr::Dot(dots.len() as u32)));
                dots.push(sum.row.clone());
                // the parts compiled on their own come before the sum in `order`
                for &(x, plus) in &sum.rest {
                    let op = if plus { BinOp::Add } else { BinOp::Sub };
                    let next = constant.len() as u32;
                    constant.push(false);
                    main.push((next, Instr::Bin(op, r, reg[&x])));
                    r = next;
                }
                reg.insert(e, r);
                continue;
            }
            let (ins, is_const) = match self.pool.node(e) {
                Node::Const(b) => (Instr::Const(f64::from_bits(b)), true),
                Node::Leaf(l) => match (self.load)(l).ok_or(l)? {
                    Load::Y(i) => (Instr::Y(i), false),
                    Load::P(i) => (
                        Instr::P(i),
                        !self.varying.get(i as usize).copied().unwrap_or(false),
                    ),
                    Load::Time => (Instr::T, false),
                    Load::Const(c) => (Instr::Const(c), true),
                },
                Node::Un(op, a) => (Instr::Un(op, reg[&a]), constant[reg[&a] as usize]),
                Node::Bin(BinOp::Div, a, b)
                    if constant[reg[&b] as usize] && !constant[reg[&a] as usize] =>
                {
                    let rb = reg[&b];
                    let inv = match reciprocal.get(&rb) {
                        Some(&inv) => inv,
                        None => {
                            let r1 = *one.get_or_insert_with(|| {
                                let r = constant.len() as u32;
                                constant.push(true);
                                pre.push((r, Instr::Const(1.0)));
                                r
                            });
                            let inv = constant.len() as u32;
                            constant.push(true);
                            pre.push((inv, Instr::Bin(BinOp::Div, r1, rb)));
                            reciprocal.insert(rb, inv);
                            inv
                        }
                    };
                    (Instr::Bin(BinOp::Mul, reg[&a], inv), false)
                }
                Node::Bin(op, a, b) => (
                    Instr::Bin(op, reg[&a], reg[&b]),
                    constant[reg[&a] as usize] && constant[reg[&b] as usize],
                ),
                Node::Rel(op, a, b) => {
                    let ev = self.events.get(&e).copied();
                    (
                        Instr::Rel(op, reg[&a], reg[&b], ev),
                        ev.is_none() && constant[reg[&a] as usize] && constant[reg[&b] as usize],
                    )
                }
                Node::IfElse(c, a, b) => (
                    Instr::If(reg[&c], reg[&a], reg[&b]),
                    constant[reg[&c] as usize]
                        && constant[reg[&a] as usize]
                        && constant[reg[&b] as usize],
                ),
            };
            let r = constant.len() as u32;
            reg.insert(e, r);
            constant.push(is_const);
            if is_const {
                pre.push((r, ins));
            } else {
                main.push((r, ins));
            }
        }
        let outputs: Vec<u32> = roots.iter().map(|r| reg[r]).collect();
        let mut read = vec![false; constant.len()];
        for o in main
            .iter()
            .flat_map(|&(_, ins)| ins.operands())
            .flatten()
            .chain(outputs.iter().copied())
        {
            read[o as usize] = true;
        }
        // leaves are loaded where they are used, not read from registers
        let pre_out = pre
            .iter()
            .filter(|&&(r, ins)| read[r as usize] && !ins.is_leaf())
            .map(|&(r, _)| r)
            .collect();
        Ok(Tape {
            pre,
            main,
            n_regs: constant.len(),
            pre_out,
            outputs,
            dots: dots.into(),
            #[cfg(feature = "jit")]
            native: Default::default(),
        })
    }

    /// Sums of at least [`MIN_DOT_TERMS`] constant multiples of states
    /// (`c·y`, `y`, their negations, joined by `+` and `−`) that become one
    /// [`Instr::Dot`], and the nodes inside them that nothing else reads,
    /// which are then not compiled. A part of such a sum that is not a term
    /// or that something else reads too (a shared partial sum, a sine) is
    /// compiled on its own and added to the dot's value afterwards
    /// ([`DotSum::rest`]), so that no term is evaluated twice: every node
    /// is walked at most once, and prefix sums each read elsewhere (a
    /// chain's relative coordinates) stay one addition each.
    fn find_dots(
        &self,
        order: &[ExprId],
        roots: &[ExprId],
    ) -> (HashMap<ExprId, DotSum>, std::collections::HashSet<ExprId>) {
        let mut uses: HashMap<ExprId, u32> = HashMap::with_capacity(order.len());
        for &e in order {
            for c in self.pool.children(e).into_iter().flatten() {
                *uses.entry(c).or_default() += 1;
            }
        }
        for &r in roots {
            *uses.entry(r).or_default() += 1;
        }
        let konst = |e: ExprId| -> Option<f64> {
            match self.pool.node(e) {
                Node::Const(b) => Some(f64::from_bits(b)),
                Node::Leaf(l) => match (self.load)(l) {
                    Some(Load::Const(c)) => Some(c),
                    _ => None,
                },
                _ => None,
            }
        };
        let state = |e: ExprId| -> Option<u32> {
            match self.pool.node(e) {
                Node::Leaf(l) => match (self.load)(l) {
                    Some(Load::Y(i)) => Some(i),
                    _ => None,
                },
                _ => None,
            }
        };
        // a term c·y (or y): its coefficient and state
        let term = |e: ExprId| -> Option<(f64, u32)> {
            if let Some(i) = state(e) {
                return Some((1.0, i));
            }
            match self.pool.node(e) {
                Node::Bin(BinOp::Mul, a, b) => match (konst(a), state(b), konst(b), state(a)) {
                    (Some(c), Some(i), ..) | (_, _, Some(c), Some(i)) => Some((c, i)),
                    _ => None,
                },
                _ => None,
            }
        };
        let is_sum = |e: ExprId| {
            matches!(
                self.pool.node(e),
                Node::Bin(BinOp::Add | BinOp::Sub, ..) | Node::Un(UnOp::Neg, _)
            )
        };
        // a sum's own terms: below it through the sums only it reads (children first)
        let mut own: HashMap<ExprId, usize> = HashMap::new();
        for &e in order {
            if !is_sum(e) {
                continue;
            }
            let n = self
                .pool
                .children(e)
                .into_iter()
                .flatten()
                .map(|c| {
                    if term(c).is_some() {
                        1
                    } else if uses.get(&c) == Some(&1) {
                        own.get(&c).copied().unwrap_or(0)
                    } else {
                        0
                    }
                })
                .fold(0usize, usize::saturating_add);
            own.insert(e, n);
        }
        let (mut dot_of, mut absorbed) = (HashMap::new(), std::collections::HashSet::new());
        for &e in order.iter().rev() {
            if absorbed.contains(&e) || own.get(&e).is_none_or(|&n| n < MIN_DOT_TERMS) {
                continue;
            }
            let (mut coef, mut idx, mut rest) = (Vec::new(), Vec::new(), Vec::new());
            // depth first, left to right: the terms in the order the sum reads them
            let mut stack = vec![(e, 1.0)];
            while let Some((x, sign)) = stack.pop() {
                if x != e {
                    if let Some((c, i)) = term(x) {
                        coef.push(sign * c);
                        idx.push(i);
                        if uses.get(&x) == Some(&1) && state(x).is_none() {
                            absorbed.insert(x);
                        }
                        continue;
                    }
                    if !(is_sum(x) && uses.get(&x) == Some(&1)) {
                        rest.push((x, sign > 0.0));
                        continue;
                    }
                    absorbed.insert(x);
                }
                match self.pool.node(x) {
                    Node::Bin(op, a, b) => {
                        let sb = if op == BinOp::Sub { -sign } else { sign };
                        stack.push((b, sb));
                        stack.push((a, sign));
                    }
                    Node::Un(_, a) => stack.push((a, -sign)),
                    _ => unreachable!("only sums, differences and negations are walked"),
                }
            }
            dot_of.insert(
                e,
                DotSum {
                    row: DotRow::new(coef, idx),
                    rest,
                },
            );
        }
        (dot_of, absorbed)
    }
}

impl Instr {
    /// The registers it reads.
    pub(crate) fn operands(self) -> [Option<u32>; 3] {
        match self {
            Instr::Const(_) | Instr::Y(_) | Instr::P(_) | Instr::T | Instr::Dot(_) => [None; 3],
            Instr::Un(_, a) => [Some(a), None, None],
            Instr::Bin(_, a, b) | Instr::Rel(_, a, b, _) => [Some(a), Some(b), None],
            Instr::If(c, a, b) => [Some(c), Some(a), Some(b)],
        }
    }

    /// Loads and constants: native code emits them where they are used.
    pub(crate) fn is_leaf(self) -> bool {
        matches!(self, Instr::P(_) | Instr::Const(_) | Instr::Y(_) | Instr::T)
    }
}

#[inline(always)]
fn step(
    ins: Instr,
    t: f64,
    y: &[f64],
    p: &[f64],
    modes: Option<&[bool]>,
    regs: &[f64],
    dots: &[DotRow],
) -> f64 {
    match ins {
        Instr::Dot(k) => dots[k as usize].eval(y),
        Instr::Const(c) => c,
        Instr::Y(k) => y[k as usize],
        Instr::P(k) => p[k as usize],
        Instr::T => t,
        Instr::Un(op, a) => eval_un(op, regs[a as usize]),
        Instr::Bin(op, a, b) => eval_bin(op, regs[a as usize], regs[b as usize]),
        Instr::Rel(op, a, b, ev) => {
            let frozen = match (ev, modes) {
                (Some(k), Some(m)) => Some(m[k as usize]),
                _ => None,
            };
            frozen.unwrap_or_else(|| op.apply(regs[a as usize], regs[b as usize])) as u8 as f64
        }
        Instr::If(c, a, b) => {
            if regs[c as usize] != 0.0 {
                regs[a as usize]
            } else {
                regs[b as usize]
            }
        }
    }
}

impl Tape {
    /// Length of the register buffer [`Tape::eval`] needs: one register per
    /// instruction, the prelude results again side by side, and room for the
    /// values native code passes between its functions.
    pub fn n_registers(&self) -> usize {
        self.n_regs + self.pre_out.len() + self.main.len()
    }

    /// Instructions of the prelude and the per-call part.
    pub fn n_instructions(&self) -> usize {
        self.pre.len() + self.main.len()
    }

    pub fn n_outputs(&self) -> usize {
        self.outputs.len()
    }

    /// Dot rows among the per-call instructions (tests check they form).
    #[cfg(test)]
    pub(crate) fn n_dots(&self) -> usize {
        self.main
            .iter()
            .filter(|(_, i)| matches!(i, Instr::Dot(_)))
            .count()
    }

    /// Instructions evaluated per call after [`Tape::prepare`] (the rest run once per parameter set).
    pub fn n_per_call(&self) -> usize {
        self.main.len()
    }

    /// Evaluate the prelude (parameter-only arithmetic) into `regs`; call again when parameters change.
    pub fn prepare(&self, p: &[f64], regs: &mut [f64]) {
        #[cfg(feature = "jit")]
        if let Some(n) = self.native(self.pre.len()) {
            if n.fits_prelude(p, regs) {
                #[cfg(test)]
                native::NATIVE_CALLS
                    .0
                    .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                // SAFETY: `fits` checked every index the code reads or writes;
                // the prelude reads only `p` and writes only `regs`.
                for f in &n.pre {
                    unsafe {
                        f(
                            0.0,
                            std::ptr::null(),
                            p.as_ptr(),
                            std::ptr::null(),
                            regs.as_mut_ptr(),
                            std::ptr::null_mut(),
                        )
                    };
                }
                return;
            }
        }
        self.prepare_interpreted(p, regs);
    }

    pub(crate) fn prepare_interpreted(&self, p: &[f64], regs: &mut [f64]) {
        for &(r, ins) in &self.pre {
            regs[r as usize] = step(ins, 0.0, &[], p, None, regs, &self.dots);
        }
        // where native code reads them (it may be compiled before the next prepare)
        for (i, &r) in self.pre_out.iter().enumerate() {
            regs[self.n_regs + i] = regs[r as usize];
        }
    }

    /// Evaluate all outputs, the prelude already in `regs` ([`Tape::prepare`] with the same `p`).
    #[inline]
    pub fn eval_prepared(
        &self,
        t: f64,
        y: &[f64],
        p: &[f64],
        modes: Option<&[bool]>,
        regs: &mut [f64],
        out: &mut [f64],
    ) {
        debug_assert!(regs.len() >= self.n_regs);
        #[cfg(feature = "jit")]
        // the outputs' copies count as work: a tape that is all prelude (a
        // linear model's Jacobian) is still worth compiling when called often
        if let Some(n) = self.native(self.main.len() + self.outputs.len()) {
            if n.fits(y, p, modes, regs, out) {
                #[cfg(test)]
                native::NATIVE_CALLS
                    .1
                    .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                // SAFETY: `fits` checked the length of every slice against
                // the largest index the code reads or writes; `bool` is one
                // byte, 0 or 1.
                let modes = modes.map_or(std::ptr::null(), |m| m.as_ptr().cast::<u8>());
                for f in &n.main {
                    unsafe {
                        f(
                            t,
                            y.as_ptr(),
                            p.as_ptr(),
                            modes,
                            regs.as_mut_ptr(),
                            out.as_mut_ptr(),
                        )
                    };
                }
                return;
            }
            // a native prelude stores only what native code reads
            self.prepare_interpreted(p, regs);
        }
        self.interpret(t, y, p, modes, regs, out);
    }

    pub(crate) fn interpret(
        &self,
        t: f64,
        y: &[f64],
        p: &[f64],
        modes: Option<&[bool]>,
        regs: &mut [f64],
        out: &mut [f64],
    ) {
        for &(r, ins) in &self.main {
            regs[r as usize] = step(ins, t, y, p, modes, regs, &self.dots);
        }
        for (o, &r) in out.iter_mut().zip(&self.outputs) {
            *o = regs[r as usize];
        }
    }

    /// Evaluate all outputs. `modes` holds the frozen values of event
    /// relations; with `None` every relation is evaluated as it stands
    /// (used by Newton solves between events).
    #[inline]
    pub fn eval(
        &self,
        t: f64,
        y: &[f64],
        p: &[f64],
        modes: Option<&[bool]>,
        regs: &mut [f64],
        out: &mut [f64],
    ) {
        self.prepare(p, regs);
        self.eval_prepared(t, y, p, modes, regs, out);
    }

    /// The native code, if compiled; counts `work` interpreted instructions
    /// towards compiling it and compiles when they are enough.
    #[cfg(feature = "jit")]
    #[inline]
    fn native(&self, work: usize) -> Option<&crate::jit::Native> {
        if let Some(c) = self.native.code.get() {
            return c.as_deref();
        }
        let size = self.pre.len() + self.main.len();
        if size < native::MIN_INSTRUCTIONS || !native::enabled() || !self.native.tick(work, size) {
            return None;
        }
        self.compile_now()
    }

    #[cfg(feature = "jit")]
    #[cold]
    fn compile_now(&self) -> Option<&crate::jit::Native> {
        self.native
            .code
            .get_or_init(|| {
                crate::jit::compile(
                    &self.pre,
                    &self.main,
                    self.n_regs,
                    &self.pre_out,
                    &self.outputs,
                    &self.dots,
                )
                .ok()
                .map(std::sync::Arc::new)
            })
            .as_deref()
    }

    /// Compile the tape to native code now instead of after enough
    /// interpreted calls; false when it stays interpreted (no `jit`
    /// feature, `KIRCHHOFF_NO_JIT=1`, or a target Cranelift does not support).
    pub fn compile_native(&self) -> bool {
        #[cfg(feature = "jit")]
        {
            native::enabled() && self.compile_now().is_some()
        }
        #[cfg(not(feature = "jit"))]
        false
    }

    /// Whether calls run native code.
    pub fn is_native(&self) -> bool {
        #[cfg(feature = "jit")]
        {
            matches!(self.native.code.get(), Some(Some(_)))
        }
        #[cfg(not(feature = "jit"))]
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tape_agrees_with_direct_evaluation() {
        let mut p = Pool::new();
        let x = p.var(0);
        let k = p.param(0);
        let t = p.time();
        let kx = p.mul(k, x);
        let s = p.un(UnOp::Sin, t);
        let e1 = p.add(kx, s);
        let e2 = p.mul(e1, e1);
        let zero = p.zero();
        let c = p.rel(RelOp::Gt, x, zero);
        let e3 = p.if_else(c, e2, kx);
        let load = |l: Leaf| match l {
            Leaf::Var(0) => Some(Load::Y(0)),
            Leaf::Param(0) => Some(Load::P(0)),
            Leaf::Time => Some(Load::Time),
            _ => None,
        };
        let ev = HashMap::new();
        let tape = TapeBuilder::new(&p, &load, &ev)
            .compile(&[e1, e2, e3])
            .unwrap();
        let mut regs = vec![0.0; tape.n_registers()];
        let mut out = [0.0; 3];
        tape.eval(0.3, &[1.5], &[2.0], None, &mut regs, &mut out);
        let direct = |e| {
            p.eval(e, &mut |l| match l {
                Leaf::Var(0) => 1.5,
                Leaf::Param(0) => 2.0,
                _ => 0.3,
            })
        };
        assert_eq!(out[0], direct(e1));
        assert_eq!(out[1], direct(e2));
        assert_eq!(out[2], direct(e3));
    }

    #[test]
    fn frozen_relation_keeps_its_mode_until_an_event() {
        let mut p = Pool::new();
        let x = p.var(0);
        let zero = p.zero();
        let c = p.rel(RelOp::Gt, x, zero);
        let one = p.one();
        let m1 = p.num(-1.0);
        let e = p.if_else(c, one, m1);
        let load = |l: Leaf| matches!(l, Leaf::Var(0)).then_some(Load::Y(0));
        let mut ev = HashMap::new();
        ev.insert(c, 0u32);
        let tape = TapeBuilder::new(&p, &load, &ev).compile(&[e]).unwrap();
        let mut regs = vec![0.0; tape.n_registers()];
        let mut out = [0.0];
        // x is negative but the mode still says "x > 0": the branch must not switch mid-step
        tape.eval(0.0, &[-1e-3], &[], Some(&[true]), &mut regs, &mut out);
        assert_eq!(out[0], 1.0);
        tape.eval(0.0, &[-1e-3], &[], None, &mut regs, &mut out);
        assert_eq!(out[0], -1.0);
    }

    #[test]
    fn parameter_only_arithmetic_runs_once_per_parameter_set() {
        // k·(x − x0) + k²: k² and the load of k run in the prelude, the rest per call
        let mut p = Pool::new();
        let (x, k, x0) = (p.var(0), p.param(0), p.param(1));
        let d = p.sub(x, x0);
        let kd = p.mul(k, d);
        let k2 = p.mul(k, k);
        let e = p.add(kd, k2);
        let load = |l: Leaf| match l {
            Leaf::Var(0) => Some(Load::Y(0)),
            Leaf::Param(i) => Some(Load::P(i)),
            _ => None,
        };
        let ev = HashMap::new();
        let tape = TapeBuilder::new(&p, &load, &ev).compile(&[e]).unwrap();
        assert!(
            tape.n_per_call() < tape.n_registers(),
            "some work moved to the prelude"
        );
        let mut regs = vec![0.0; tape.n_registers()];
        let mut out = [0.0];
        tape.prepare(&[3.0, 1.0], &mut regs);
        tape.eval_prepared(0.0, &[2.0], &[3.0, 1.0], None, &mut regs, &mut out);
        assert_eq!(out[0], 3.0 * (2.0 - 1.0) + 9.0);
        tape.prepare(&[2.0, 0.5], &mut regs);
        tape.eval_prepared(0.0, &[2.0], &[2.0, 0.5], None, &mut regs, &mut out);
        assert_eq!(out[0], 2.0 * 1.5 + 4.0, "a new parameter set after prepare");
        // a varying (discrete) parameter stays in the per-call part
        let varying = [true, false];
        let tape2 = TapeBuilder::new(&p, &load, &ev)
            .with_varying_params(&varying)
            .compile(&[e])
            .unwrap();
        assert!(tape2.n_per_call() > tape.n_per_call());
    }

    /// A tape of `roots` over states only, its outputs at `ys`, and the
    /// expressions' values evaluated directly.
    fn tape_and_direct(p: &Pool, roots: &[ExprId], ys: &[f64]) -> (Tape, Vec<f64>, Vec<f64>) {
        let load = |l: Leaf| match l {
            Leaf::Var(i) => Some(Load::Y(i)),
            _ => None,
        };
        let ev = HashMap::new();
        let tape = TapeBuilder::new(p, &load, &ev).compile(roots).unwrap();
        let mut regs = vec![0.0; tape.n_registers()];
        let mut out = vec![0.0; roots.len()];
        tape.eval(0.0, ys, &[], None, &mut regs, &mut out);
        let direct = roots
            .iter()
            .map(|&r| {
                p.eval(r, &mut |l| match l {
                    Leaf::Var(i) => ys[i as usize],
                    _ => 0.0,
                })
            })
            .collect();
        (tape, out, direct)
    }

    /// The rows of a dense numeric matrix times states (ModalDamping's
    /// C·q̇), however they are written with +, − and negation, become one
    /// dot row each, whose value is the sum's to rounding; a partial sum
    /// another expression also reads stays a value of its own, and a short
    /// or impure sum stays arithmetic.
    #[test]
    fn long_sums_of_constant_multiples_of_states_become_dot_rows() {
        let mut p = Pool::new();
        let n = 40u32;
        let ys: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin() + 0.1).collect();
        let coef = |k: u32| (k as f64 * 1.3).cos() * 10f64.powi(k as i32 % 5 - 2);
        let terms: Vec<ExprId> = (0..n)
            .map(|k| {
                let (c, y) = (p.num(coef(k)), p.var(k));
                p.mul(c, y)
            })
            .collect();
        // a balanced row, and the same terms as a chain of + and − with a negated tail
        let balanced = p.balanced_sum(&terms);
        let mut chain = terms[0];
        for (k, &t) in terms.iter().enumerate().skip(1) {
            chain = if k % 3 == 0 {
                p.sub(chain, t)
            } else {
                p.add(chain, t)
            };
        }
        let tail = p.var(3);
        let neg_tail = p.neg(tail);
        let chain = p.add(chain, neg_tail);
        // a partial sum read twice: inside `shared_twice` and as an output of its own
        let partial = p.balanced_sum(&terms[..20]);
        let y39 = p.var(39);
        let shared_twice = p.add(partial, y39);
        // too short, and impure (a sine among the terms)
        let short = p.balanced_sum(&terms[..10]);
        let sy = p.un(UnOp::Sin, y39);
        let mut impure_terms = terms[..20].to_vec();
        impure_terms.push(sy);
        let impure = p.sum(&impure_terms);
        let roots = [balanced, chain, partial, shared_twice, short, impure];
        let (tape, out, direct) = tape_and_direct(&p, &roots, &ys);
        for (k, &direct) in direct.iter().enumerate() {
            let scale: f64 = (0..n).map(|i| (coef(i) * ys[i as usize]).abs()).sum();
            assert!(
                (out[k] - direct).abs() <= 4.0 * f64::EPSILON * scale,
                "output {k}: {} vs the expression's {direct} (summation order only)",
                out[k]
            );
        }
        // `balanced` (its 16 terms of its own, plus the two groups it shares with `partial`),
        // `chain` and `impure` (plus their shared first three terms, and the sine); `partial`
        // is the sum of two shared groups and `shared_twice` one more term, so no term is
        // evaluated twice; `short` has 10
        assert_eq!(tape.n_dots(), 3, "{:?}", tape.main);
    }

    /// Random sum-heavy DAGs: partial sums shared between sums and outputs,
    /// terms read elsewhere, negations and differences, sums mixed with
    /// other arithmetic. Whatever becomes a dot row and whatever is left out
    /// of the compiled code, every output keeps the expression's value (to
    /// the rounding of a different summation order).
    #[test]
    fn dot_rows_keep_the_value_of_every_output_on_random_sum_dags() {
        let mut seed = 0x243f_6a88_85a3_08d3u64;
        let mut next = |n: usize| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 33) % n as u64) as usize
        };
        let mut with_dots = 0;
        for case in 0..200 {
            let mut p = Pool::new();
            let ny = 8 + next(40) as u32;
            let ys: Vec<f64> = (0..ny)
                .map(|i| ((i * 7 + case) as f64 * 0.61).sin())
                .collect();
            let mut nodes: Vec<ExprId> = (0..ny).map(|i| p.var(i)).collect();
            for _ in 0..20 + next(200) {
                let a = nodes[next(nodes.len())];
                let b = nodes[next(nodes.len())];
                let e = match next(10) {
                    0..=2 => p.add(a, b),
                    3 => p.sub(a, b),
                    4 => p.neg(a),
                    5 | 6 => {
                        let c = p.num((next(2000) as f64 - 999.5) / 37.0);
                        let y = p.var(next(ny as usize) as u32);
                        p.mul(c, y)
                    }
                    7 => {
                        // a long row of its own
                        let terms: Vec<ExprId> = (0..10 + next(30))
                            .map(|_| {
                                let c = p.num((next(2000) as f64 - 999.5) / 11.0);
                                let y = p.var(next(ny as usize) as u32);
                                p.mul(c, y)
                            })
                            .collect();
                        if next(2) == 0 {
                            p.balanced_sum(&terms)
                        } else {
                            p.sum(&terms)
                        }
                    }
                    8 => p.un(UnOp::Sin, a),
                    _ => p.mul(a, b),
                };
                nodes.push(e);
            }
            let roots: Vec<ExprId> = (0..1 + next(8)).map(|_| nodes[next(nodes.len())]).collect();
            let (tape, out, direct) = tape_and_direct(&p, &roots, &ys);
            if tape.n_dots() > 0 {
                with_dots += 1;
            }
            for (k, &direct) in direct.iter().enumerate() {
                let tol = 1e-9 * direct.abs().max(1.0);
                assert!(
                    (out[k] - direct).abs() <= tol || (out[k].is_nan() && direct.is_nan()),
                    "case {case} output {k}: tape {} vs the expression's {direct}",
                    out[k]
                );
            }
        }
        assert!(
            with_dots >= 50,
            "only {with_dots} of 200 random DAGs made dot rows"
        );
    }

    /// Found by review (fifth session): a dot row took in every shared
    /// partial sum below it, so prefix sums each read elsewhere (a chain's
    /// relative coordinates) cost k terms each — 80 080 dot terms and 300×
    /// the arithmetic for n = 400 — and a sum doubled by `s + s` counted
    /// 2^60 paths (overflow, then an endless walk). Shared parts are now
    /// added after the dot: no term is evaluated twice.
    #[test]
    fn issue6_shared_partial_sums_are_not_expanded_into_dot_rows() {
        let mut p = Pool::new();
        let n = 400u32;
        let mut s = p.var(0);
        let mut roots = Vec::new();
        for k in 1..n {
            let y = p.var(k);
            s = p.add(s, y);
            let q = p.var(n + k);
            roots.push(p.mul(s, q));
        }
        // a 16-term row doubled 60 times, then the row again
        let terms: Vec<ExprId> = (0..16u32)
            .map(|k| {
                let (c, y) = (p.num(k as f64 + 2.0), p.var(k));
                p.mul(c, y)
            })
            .collect();
        let s0 = p.balanced_sum(&terms);
        let mut d = s0;
        for _ in 0..60 {
            d = p.add(d, d);
        }
        roots.push(p.add(d, s0));
        let ys: Vec<f64> = (0..2 * n).map(|i| (i as f64 * 0.1).sin()).collect();
        let (tape, out, direct) = tape_and_direct(&p, &roots, &ys);
        let dot_terms: usize = tape.dots.iter().map(|d| d.coef.len()).sum();
        assert!(
            dot_terms <= 16,
            "only the 16-term row is a dot row, once: {dot_terms} dot terms in {} rows",
            tape.n_dots()
        );
        for (k, (&o, &e)) in out.iter().zip(&direct).enumerate() {
            assert!(
                (o - e).abs() <= 1e-12 * e.abs().max(1.0),
                "output {k}: {o} vs {e}"
            );
        }
    }

    /// A row of −0 terms sums to −0, as the arithmetic does (the sign
    /// decides, for example, which side of atan2's branch cut a value is on).
    #[test]
    fn a_dot_row_of_negative_zeros_is_negative_zero() {
        let mut p = Pool::new();
        let terms: Vec<ExprId> = (0..16u32)
            .map(|k| {
                let y = p.var(k);
                p.neg(y)
            })
            .collect();
        let s = p.sum(&terms);
        let m1 = p.num(-1.0);
        let at = p.bin(BinOp::Atan2, s, m1);
        let (tape, out, direct) = tape_and_direct(&p, &[s, at], &[0.0; 16]);
        assert_eq!(tape.n_dots(), 1);
        assert_eq!(out[0].to_bits(), direct[0].to_bits(), "−0, not +0");
        assert_eq!(out[1], direct[1], "atan2(−0, −1) = −π");
    }

    #[test]
    fn an_unmapped_leaf_is_reported() {
        let mut p = Pool::new();
        let x = p.var(7);
        let load = |_l: Leaf| None;
        let ev = HashMap::new();
        assert_eq!(
            TapeBuilder::new(&p, &load, &ev).compile(&[x]).unwrap_err(),
            Leaf::Var(7)
        );
    }

    /// A tape runs interpreted until the interpreter has done 400 times its
    /// length in work (instructions and output copies), then natively; tiny tapes and `KIRCHHOFF_NO_JIT=1`
    /// stay interpreted. The values never change.
    #[cfg(feature = "jit")]
    #[test]
    fn a_tape_is_compiled_after_enough_interpreted_work() {
        let mut p = Pool::new();
        let mut e = p.var(0);
        for i in 0..12 {
            let k = p.param(i % 3);
            let m = p.mul(e, k);
            e = p.add(m, e);
        }
        let load = |l: Leaf| match l {
            Leaf::Var(0) => Some(Load::Y(0)),
            Leaf::Param(i) => Some(Load::P(i)),
            _ => None,
        };
        let ev = HashMap::new();
        let tape = TapeBuilder::new(&p, &load, &ev).compile(&[e]).unwrap();
        let size = tape.pre.len() + tape.main.len();
        assert!(size >= native::MIN_INSTRUCTIONS, "long enough to compile");
        let mut regs = vec![0.0; tape.n_registers()];
        let (mut out, mut first) = ([0.0], None);
        // a full evaluation is the prelude, the per-call part and the output copies
        let per_call = size + tape.n_outputs();
        let calls = (native::WORK_BEFORE_COMPILE as usize * size).div_ceil(per_call);
        for i in 0..calls + 1 {
            assert_eq!(
                tape.is_native(),
                native::enabled() && i == calls,
                "call {i}: compiled exactly when the work reaches {calls} full evaluations"
            );
            tape.eval(0.0, &[0.7], &[0.1, -0.2, 0.3], None, &mut regs, &mut out);
            assert_eq!(*first.get_or_insert(out[0]), out[0], "same value natively");
        }
        // a tape of one load stays interpreted however often it runs
        let x = p.var(0);
        let tiny = TapeBuilder::new(&p, &load, &ev).compile(&[x]).unwrap();
        for _ in 0..10 * calls {
            tiny.eval(0.0, &[0.7], &[], None, &mut regs, &mut out);
        }
        assert!(!tiny.is_native(), "too short to be worth compiling");
    }
}
