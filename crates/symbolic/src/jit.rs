//! Native code for tapes: a [Cranelift](https://cranelift.dev) JIT of the
//! flat instruction list.
//!
//! A tape compiles to two functions with one C signature,
//! `fn(t, y, p, modes, regs, out)`:
//!
//! - the *prelude* (parameter-only arithmetic) stores into `regs` the
//!   prelude results the main part or the outputs read (the interpreter's
//!   [`Tape::prepare`](crate::Tape::prepare) stores all);
//! - the *main* part keeps its values in machine registers (SSA values, spilled
//!   by the register allocator as needed), reads prelude results from `regs`
//!   and parameters from `p` directly, and stores the outputs into `out`.
//!
//! Every operation gives the interpreter's value bit for bit: arithmetic,
//! `sqrt`, `abs` and negation are the IEEE operations themselves; min/max,
//! sign, relations and selects are written with comparisons that reproduce
//! Rust's `f64::min`/`max` (a NaN operand yields the other operand) and the
//! interpreter's NaN rules; transcendental functions and `pow` call the same
//! Rust functions the interpreter calls (`eval_un`, `eval_bin`).
//!
//! Bounds are checked once per call by the caller ([`Native::fits`]), not per load.

use cranelift_codegen::ir::condcodes::FloatCC;
use cranelift_codegen::ir::{types, AbiParam, BlockArg, InstBuilder, MemFlags, Signature, Value};
use cranelift_codegen::settings::{self, Configurable};
use cranelift_codegen::Context;
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::Module;

use crate::node::{eval_bin, BinOp, RelOp, UnOp};
use crate::tape::{DotRow, Instr};

/// `fn(t, y, p, modes (null: none), regs, out)`.
pub(crate) type Entry =
    unsafe extern "C" fn(f64, *const f64, *const f64, *const u8, *mut f64, *mut f64);

/// A tape's compiled code. The code is immutable once finalised, so it may
/// be called from any thread.
pub(crate) struct Native {
    module: Option<JITModule>,
    /// The dot rows the code points into, kept alive with it.
    _dots: std::sync::Arc<[DotRow]>,
    /// The prelude and the main part, each as consecutive chunks.
    pub(crate) pre: Vec<Entry>,
    pub(crate) main: Vec<Entry>,
    /// Minimum lengths of y, p, modes, regs and out the code reads or writes.
    need_y: usize,
    need_p: usize,
    need_modes: usize,
    need_regs: usize,
    need_out: usize,
}

// SAFETY: the module is only kept to own the executable memory; after
// `finalize_definitions` nothing mutates it, and the functions touch only
// the memory passed to them.
unsafe impl Send for Native {}
unsafe impl Sync for Native {}

impl Drop for Native {
    fn drop(&mut self) {
        if let Some(m) = self.module.take() {
            // SAFETY: the function pointers die with `self`; no caller holds
            // them beyond a call made through `&self`.
            unsafe { m.free_memory() };
        }
    }
}

impl Native {
    /// Whether the slices are long enough for the code (otherwise the
    /// interpreter runs, and reports the mistake as it always has).
    #[inline]
    pub(crate) fn fits(
        &self,
        y: &[f64],
        p: &[f64],
        modes: Option<&[bool]>,
        regs: &[f64],
        out: &[f64],
    ) -> bool {
        y.len() >= self.need_y
            && p.len() >= self.need_p
            && modes.is_none_or(|m| m.len() >= self.need_modes)
            && regs.len() >= self.need_regs
            && out.len() >= self.need_out
    }

    /// [`Native::fits`] for the prelude, which reads only `p` and writes only `regs`.
    #[inline]
    pub(crate) fn fits_prelude(&self, p: &[f64], regs: &[f64]) -> bool {
        p.len() >= self.need_p && regs.len() >= self.need_regs
    }
}

macro_rules! unary {
    ($($name:ident => $f:ident),*) => {
        $(extern "C" fn $name(x: f64) -> f64 { x.$f() })*
    };
}
unary!(f_sin => sin, f_cos => cos, f_tan => tan, f_asin => asin, f_acos => acos,
       f_atan => atan, f_exp => exp, f_ln => ln, f_log10 => log10, f_tanh => tanh);

extern "C" fn f_pow(a: f64, b: f64) -> f64 {
    eval_bin(BinOp::Pow, a, b)
}
extern "C" fn f_atan2(a: f64, b: f64) -> f64 {
    a.atan2(b)
}
/// An [`Instr::Dot`]: the interpreter's [`DotRow`] evaluation itself.
extern "C" fn f_dot(row: *const DotRow, y: *const f64) -> f64 {
    // SAFETY: `row` points into the rows `Native` keeps alive, and
    // `Native::fits` checked that `y` holds every index the rows read
    unsafe { (*row).eval_raw(y) }
}

/// Why a tape was left to the interpreter.
#[derive(Debug)]
pub(crate) struct JitError(#[allow(dead_code)] pub String);

fn err(e: impl std::fmt::Display) -> JitError {
    JitError(e.to_string())
}

fn new_module() -> Result<JITModule, JitError> {
    let mut flags = settings::builder();
    flags.set("opt_level", "speed").map_err(err)?;
    flags.set("use_colocated_libcalls", "false").map_err(err)?;
    flags.set("is_pic", "false").map_err(err)?;
    let isa = cranelift_native::builder()
        .map_err(err)?
        .finish(settings::Flags::new(flags))
        .map_err(err)?;
    Ok(JITModule::new(JITBuilder::with_isa(
        isa,
        cranelift_module::default_libcall_names(),
    )))
}

/// Instructions per compiled function. Cranelift's register allocation and
/// optimisation grow faster than linearly with the size of one function (a
/// 22 000-instruction tape took 4 s as one function), so a long part is cut
/// into chunks run one after the other; values a later chunk needs pass
/// through `regs`.
const CHUNK: usize = 1024;

/// Tests set a small chunk to exercise values passed between chunks (any
/// chunk size gives the same values, so concurrent tests may share it).
#[cfg(test)]
static TEST_CHUNK: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(CHUNK);

fn chunk_len() -> usize {
    #[cfg(test)]
    return TEST_CHUNK.load(std::sync::atomic::Ordering::Relaxed);
    #[cfg(not(test))]
    CHUNK
}

/// A piece of the main part as it is compiled: instructions `start..end`
/// one after the other, or `count` repetitions of the `len` instructions
/// from `start` as one loop.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Segment {
    Straight {
        start: usize,
        end: usize,
    },
    Loop {
        start: usize,
        len: usize,
        count: usize,
    },
}

impl Segment {
    fn start(self) -> usize {
        match self {
            Segment::Straight { start, .. } | Segment::Loop { start, .. } => start,
        }
    }
    fn end(self) -> usize {
        match self {
            Segment::Straight { end, .. } => end,
            Segment::Loop { start, len, count } => start + len * count,
        }
    }
}

/// Longest loop body the loop finder tries, in instructions.
const MAX_BODY: usize = 512;
/// Fewest repetitions worth a loop.
const MIN_COUNT: usize = 3;
/// Fewest instructions (body × repetitions) worth a loop. Straight code of
/// that size still fits the instruction cache, so below it a loop's counter,
/// pointer updates and branch cost more than the smaller code saves
/// (benches/chain.rs, docs/performance.md).
const MIN_ROLLED: usize = 256;

#[cfg(test)]
static TEST_MIN_ROLLED: std::sync::atomic::AtomicUsize =
    std::sync::atomic::AtomicUsize::new(MIN_ROLLED);

fn min_rolled() -> usize {
    #[cfg(test)]
    return TEST_MIN_ROLLED.load(std::sync::atomic::Ordering::Relaxed);
    #[cfg(not(test))]
    MIN_ROLLED
}

/// Where an operand's value comes from, as the loop finder compares
/// repetitions: a leaf loaded where it is used, a value the main part
/// computes (its position), or a prelude result in `regs`.
#[derive(Clone, Copy, PartialEq)]
enum Src {
    Y(u32),
    P(u32),
    Const(u64),
    T,
    Main(usize),
    Regs(u32),
}

/// The main part as the loop finder and the loop emitter read it.
struct Layout<'a> {
    main: &'a [(u32, Instr)],
    inline: &'a [Option<Instr>],
    /// Position in `main` of each register it computes (`usize::MAX` otherwise).
    pos_of: &'a [usize],
    /// Where in `regs` each prelude result the main part reads is.
    home: &'a [u32],
    out_of: &'a [Vec<usize>],
}

impl Layout<'_> {
    fn src(&self, o: u32) -> Src {
        match self.inline[o as usize] {
            Some(Instr::Y(k)) => Src::Y(k),
            Some(Instr::P(k)) => Src::P(k),
            Some(Instr::Const(c)) => Src::Const(c.to_bits()),
            Some(_) => Src::T,
            None if self.pos_of[o as usize] != usize::MAX => Src::Main(self.pos_of[o as usize]),
            None => Src::Regs(self.home[o as usize]),
        }
    }

    /// The operation and the kinds of its operands, which every repetition
    /// of an instruction shares (a quick filter before [`Layout::repeats`]).
    fn shape(&self, i: usize) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        let ins = self.main[i].1;
        std::mem::discriminant(&ins).hash(&mut h);
        match ins {
            Instr::Un(op, _) => op.hash(&mut h),
            Instr::Bin(op, _, _) => op.hash(&mut h),
            Instr::Rel(op, _, _, ev) => (op, ev.is_some()).hash(&mut h),
            _ => {}
        }
        for o in ins.operands().into_iter().flatten() {
            let kind: u8 = match self.src(o) {
                Src::Y(_) => 0,
                Src::P(_) => 1,
                Src::Const(_) => 2,
                Src::T => 3,
                Src::Main(_) => 4,
                Src::Regs(_) => 5,
            };
            kind.hash(&mut h);
        }
        h.finish()
    }

    /// Whether instruction `i + len` does what instruction `i` does, one
    /// repetition later. Pushes onto `steps` what has to stay the same from
    /// each repetition to the next: the index steps of its loads and stores,
    /// and how a computed operand is reached (from the same repetition or
    /// the one before, at a fixed distance, or one value computed before the
    /// loop). Events are never rolled (their frozen-mode branch stays straight).
    fn repeats(&self, i: usize, len: usize, steps: &mut Vec<i64>) -> bool {
        let (r0, a) = self.main[i];
        let (r1, b) = self.main[i + len];
        let operand = |x: u32, y: u32, steps: &mut Vec<i64>| -> bool {
            let step = |tag: i64, k0: u32, k1: u32, steps: &mut Vec<i64>| {
                steps.extend([tag, k1 as i64 - k0 as i64]);
                true
            };
            match (self.src(x), self.src(y)) {
                (Src::Y(k0), Src::Y(k1)) => step(1, k0, k1, steps),
                (Src::P(k0), Src::P(k1)) => step(2, k0, k1, steps),
                (Src::Regs(k0), Src::Regs(k1)) => step(3, k0, k1, steps),
                (Src::Const(c0), Src::Const(c1)) => c0 == c1,
                (Src::T, Src::T) => true,
                (Src::Main(p0), Src::Main(p1)) => {
                    if i - p0 == i + len - p1 && i - p0 <= len {
                        steps.extend([4, (i - p0) as i64]);
                        true
                    } else if p0 == p1 {
                        steps.extend([5, p0 as i64]);
                        true
                    } else {
                        false
                    }
                }
                _ => false,
            }
        };
        let same = match (a, b) {
            // leaves are emitted at their uses
            (Instr::Y(_), Instr::Y(_))
            | (Instr::P(_), Instr::P(_))
            | (Instr::Const(_), Instr::Const(_))
            | (Instr::T, Instr::T) => return true,
            (Instr::Un(o, x), Instr::Un(q, y)) => o == q && operand(x, y, steps),
            (Instr::Bin(o, x, z), Instr::Bin(q, y, w)) => {
                o == q && operand(x, y, steps) && operand(z, w, steps)
            }
            (Instr::Rel(o, x, z, None), Instr::Rel(q, y, w, None)) => {
                o == q && operand(x, y, steps) && operand(z, w, steps)
            }
            (Instr::If(c, x, z), Instr::If(d, y, w)) => {
                operand(c, d, steps) && operand(x, y, steps) && operand(z, w, steps)
            }
            _ => false,
        };
        let (o0, o1) = (&self.out_of[r0 as usize], &self.out_of[r1 as usize]);
        if !same || o0.len() != o1.len() {
            return false;
        }
        steps.push(r1 as i64 - r0 as i64);
        steps.extend(o0.iter().zip(o1).map(|(a, b)| *b as i64 - *a as i64));
        true
    }

    /// Whether every value the repetitions share, computed in the main
    /// part, is computed before the loop.
    fn closed(&self, s: usize, len: usize) -> bool {
        (s..s + len).all(|i| {
            let (a, b) = (self.main[i].1, self.main[i + len].1);
            a.operands()
                .into_iter()
                .zip(b.operands())
                .all(|pair| match pair {
                    (Some(x), Some(y)) => match (self.src(x), self.src(y)) {
                        (Src::Main(p0), Src::Main(p1)) if p0 == p1 => p0 < s,
                        _ => true,
                    },
                    _ => true,
                })
        })
    }

    /// Cut the main part into straight pieces and loops: from each position,
    /// the body length (up to [`MAX_BODY`]) whose repetitions cover the most
    /// instructions, if they are enough to be worth a loop.
    fn find_loops(&self, min_rolled: usize) -> Vec<Segment> {
        let n = self.main.len();
        let shape: Vec<u64> = (0..n).map(|i| self.shape(i)).collect();
        let mut segs = Vec::new();
        let (mut s, mut straight_from) = (0, 0);
        // the steps of each pair (k, k + len) of the current trial, and where each starts
        let (mut steps, mut at): (Vec<i64>, Vec<usize>) = (Vec::new(), Vec::new());
        // a bound on the comparisons: a long repeated run that cannot be a
        // loop (a value computed inside it that every repetition reads) is
        // scanned again from each of its positions, which is quadratic; past
        // the bound the rest stays straight code
        let mut budget = 64 * n + 1_000_000;
        while s < n && budget > 0 {
            let mut best: Option<(usize, usize)> = None;
            for len in 1..=MAX_BODY.min((n - s) / MIN_COUNT) {
                if shape[s] != shape[s + len] {
                    continue;
                }
                steps.clear();
                at.clear();
                let mut k = 0;
                while s + k + len < n && shape[s + k] == shape[s + k + len] && budget > 0 {
                    budget -= 1;
                    let from = steps.len();
                    at.push(from);
                    let ok = self.repeats(s + k, len, &mut steps)
                        && (k < len || steps[at[k - len]..at[k - len + 1]] == steps[from..]);
                    if !ok {
                        break;
                    }
                    k += 1;
                }
                let count = k / len + 1;
                if count >= MIN_COUNT
                    && len * count >= min_rolled
                    && best.is_none_or(|(l, c)| len * count > l * c)
                    && self.closed(s, len)
                {
                    best = Some((len, count));
                }
            }
            match best {
                Some((len, count)) => {
                    if straight_from < s {
                        segs.push(Segment::Straight {
                            start: straight_from,
                            end: s,
                        });
                    }
                    segs.push(Segment::Loop {
                        start: s,
                        len,
                        count,
                    });
                    s += len * count;
                    straight_from = s;
                }
                None => s += 1,
            }
        }
        if straight_from < n {
            segs.push(Segment::Straight {
                start: straight_from,
                end: n,
            });
        }
        segs
    }
}

/// Group segments into functions of at most `chunk` compiled instructions
/// (a loop counts its body once and is never cut).
fn into_chunks(segs: &[Segment], chunk: usize) -> Vec<Vec<Segment>> {
    let mut chunks: Vec<Vec<Segment>> = vec![Vec::new()];
    let mut room = chunk;
    for &seg in segs {
        match seg {
            Segment::Loop { len, .. } => {
                if len > room && !chunks.last().is_some_and(|c| c.is_empty()) {
                    chunks.push(Vec::new());
                    room = chunk;
                }
                chunks.last_mut().expect("one chunk at least").push(seg);
                room = room.saturating_sub(len);
            }
            Segment::Straight { start, end } => {
                let mut a = start;
                while a < end {
                    if room == 0 {
                        chunks.push(Vec::new());
                        room = chunk;
                    }
                    let b = end.min(a + room);
                    chunks
                        .last_mut()
                        .expect("one chunk at least")
                        .push(Segment::Straight { start: a, end: b });
                    room -= b - a;
                    a = b;
                }
            }
        }
    }
    chunks
}

#[cfg(test)]
thread_local! {
    /// Loops made by the last compile on this thread (tests check loops form).
    static LOOPS_MADE: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
    /// Copy loops of outputs made on this thread so far.
    static COPY_LOOPS_MADE: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// Compile a tape's prelude and main part.
pub(crate) fn compile(
    pre: &[(u32, Instr)],
    main: &[(u32, Instr)],
    n_regs: usize,
    pre_out: &[u32],
    outputs: &[u32],
    dots: &std::sync::Arc<[DotRow]>,
) -> Result<Native, JitError> {
    let chunk = chunk_len();
    let mut module = new_module()?;
    let ptr = module.target_config().pointer_type();
    let mut sig = module.make_signature();
    sig.params.push(AbiParam::new(types::F64));
    for _ in 0..5 {
        sig.params.push(AbiParam::new(ptr));
    }
    // which registers hold compile-time constants (for pow's x² fast path)
    let mut konst: Vec<Option<f64>> = vec![None; n_regs];
    for &(r, ins) in pre {
        if let Instr::Const(c) = ins {
            konst[r as usize] = Some(c);
        }
    }
    // leaves (loads of y and p, time, constants) are emitted where they are
    // used, each use its own load: a load with one use folds into the
    // arithmetic instruction, and nothing long-lived is left for the
    // register allocator to spill (keeping each leaf in a register from its
    // first to its last use doubled the stores at N = 1000)
    let mut inline: Vec<Option<Instr>> = vec![None; n_regs];
    let mut need = Needs::default();
    for &(r, ins) in pre.iter().chain(main) {
        match ins {
            Instr::Y(k) => need.y = need.y.max(k as usize + 1),
            Instr::P(k) => need.p = need.p.max(k as usize + 1),
            Instr::Dot(k) => need.y = need.y.max(dots[k as usize].max_index() as usize + 1),
            _ => {}
        }
        if ins.is_leaf() {
            inline[r as usize] = Some(ins);
        }
    }
    let mut pos_of: Vec<usize> = vec![usize::MAX; n_regs];
    for (i, &(r, _)) in main.iter().enumerate() {
        pos_of[r as usize] = i;
    }
    // each output is stored as soon as the main part computes it (keeping it
    // in a register to the end of the chunk made the register allocator
    // spill), or at the end of the last chunk when it is a leaf or the
    // prelude computes it
    let mut out_of: Vec<Vec<usize>> = vec![Vec::new(); n_regs];
    let mut late: Vec<(usize, u32)> = Vec::new();
    for (i, &r) in outputs.iter().enumerate() {
        if pos_of[r as usize] != usize::MAX && inline[r as usize].is_none() {
            out_of[r as usize].push(i);
        } else {
            late.push((i, r));
        }
    }
    // where values live in `regs`: the prelude results the main part reads
    // side by side after the registers (the interpreter's prelude stores them
    // there too), values passed between functions after those, other prelude
    // values a later prelude function reads at their own register
    let mut home: Vec<u32> = (0..n_regs as u32).collect();
    for (i, &r) in pre_out.iter().enumerate() {
        home[r as usize] = (n_regs + i) as u32;
    }
    let pre_home = home.clone();
    let layout = Layout {
        main,
        inline: &inline,
        pos_of: &pos_of,
        home: &pre_home,
        out_of: &out_of,
    };
    // repeated patterns (a line's segments, a chain's links) become loops,
    // so that the code of a large model stays in the instruction cache
    let segs = if main.is_empty() {
        Vec::new()
    } else {
        layout.find_loops(min_rolled())
    };
    #[cfg(test)]
    LOOPS_MADE.with(|c| {
        c.set(
            segs.iter()
                .filter(|s| matches!(s, Segment::Loop { .. }))
                .count(),
        )
    });
    let main_chunks = into_chunks(&segs, chunk);
    let pre_chunks: Vec<Vec<Segment>> = if pre.is_empty() {
        vec![Vec::new()]
    } else {
        (0..pre.len())
            .step_by(chunk)
            .map(|a| {
                vec![Segment::Straight {
                    start: a,
                    end: pre.len().min(a + chunk),
                }]
            })
            .collect()
    };
    // registers another chunk reads are stored to `regs`: main-part values a
    // later main chunk reads, prelude values the main part or a later prelude
    // chunk reads
    let mut chunk_of: Vec<u32> = vec![u32::MAX; n_regs];
    for (c, segs) in main_chunks.iter().enumerate() {
        for seg in segs {
            for &(r, _) in &main[seg.start()..seg.end()] {
                chunk_of[r as usize] = c as u32;
            }
        }
    }
    let mut spill = vec![false; n_regs];
    let mut last_use = vec![0usize; n_regs];
    for (i, &(r, ins)) in main.iter().enumerate() {
        let c = chunk_of[r as usize];
        for o in ins.operands().into_iter().flatten() {
            let oc = chunk_of[o as usize];
            if oc == u32::MAX || oc < c {
                spill[o as usize] = true;
            }
            last_use[o as usize] = i;
        }
    }
    let mut pre_chunk: Vec<u32> = vec![u32::MAX; n_regs];
    for (i, &(r, _)) in pre.iter().enumerate() {
        pre_chunk[r as usize] = (i / chunk) as u32;
    }
    for (i, &(_, ins)) in pre.iter().enumerate() {
        for o in ins.operands().into_iter().flatten() {
            if (pre_chunk[o as usize] as usize) < i / chunk {
                spill[o as usize] = true;
            }
        }
    }
    for &r in pre_out {
        spill[r as usize] = true;
    }
    // a loop's values read after it (by later code or another chunk) are
    // stored to `regs` in every repetition, at the register of that repetition
    for seg in &segs {
        if let Segment::Loop { start, len, count } = *seg {
            let end = start + len * count;
            for j in 0..len {
                let regs_of = (0..count).map(|k| main[start + k * len + j].0 as usize);
                if regs_of.clone().any(|r| spill[r] || last_use[r] >= end) {
                    regs_of.for_each(|r| spill[r] = true);
                }
            }
        }
    }
    for (r, s) in spill.iter_mut().enumerate() {
        if inline[r].is_some() {
            *s = false;
        }
    }
    let mut n_home = n_regs + pre_out.len();
    for &(r, _) in main {
        if spill[r as usize] {
            home[r as usize] = n_home as u32;
            n_home += 1;
        }
    }
    let mut ctx = module.make_context();
    let mut fctx = FunctionBuilderContext::new();
    let mut ids = (Vec::new(), Vec::new());
    for (is_pre, chunks) in [(true, &pre_chunks), (false, &main_chunks)] {
        for (k, part) in chunks.iter().enumerate() {
            ctx.func.signature = sig.clone();
            emit(
                &mut ctx,
                &mut fctx,
                ptr,
                if is_pre { pre } else { main },
                part,
                if is_pre { None } else { Some(&layout) },
                Role {
                    outputs: if !is_pre && k + 1 == chunks.len() {
                        &late
                    } else {
                        &[]
                    },
                    out_of: if is_pre { &[] } else { &out_of },
                    spill: &spill,
                    home: &home,
                    inline: &inline,
                },
                n_regs,
                &konst,
                dots,
                &mut need,
            );
            let id = module.declare_anonymous_function(&sig).map_err(err)?;
            module.define_function(id, &mut ctx).map_err(err)?;
            module.clear_context(&mut ctx);
            if is_pre { &mut ids.0 } else { &mut ids.1 }.push(id);
        }
    }
    module.finalize_definitions().map_err(err)?;
    // SAFETY: every function was built with `sig`, which is `Entry`'s C signature.
    let entry =
        |id| unsafe { std::mem::transmute::<*const u8, Entry>(module.get_finalized_function(id)) };
    let (pre_fns, main_fns) = (
        ids.0.iter().map(|&i| entry(i)).collect(),
        ids.1.iter().map(|&i| entry(i)).collect(),
    );
    Ok(Native {
        module: Some(module),
        _dots: dots.clone(),
        pre: pre_fns,
        main: main_fns,
        need_y: need.y,
        need_p: need.p,
        need_modes: need.modes,
        need_regs: n_home,
        need_out: outputs.len(),
    })
}

/// What a chunk stores: the registers marked in `spill` (those another
/// chunk or code after a loop reads), the outputs it computes (`out_of`)
/// and, at its end, `outputs` (index in `out`, register); it reads the
/// leaves marked in `inline` where they are used.
struct Role<'a> {
    outputs: &'a [(usize, u32)],
    /// Output indices of each register computed by the main part.
    out_of: &'a [Vec<usize>],
    spill: &'a [bool],
    /// Where in `regs` a stored value goes.
    home: &'a [u32],
    inline: &'a [Option<Instr>],
}

#[derive(Default)]
struct Needs {
    y: usize,
    p: usize,
    modes: usize,
}

/// Emit one function: `segs` of `list` (the prelude when `layout` is None,
/// else the main part).
#[allow(clippy::too_many_arguments)]
fn emit(
    ctx: &mut Context,
    fctx: &mut FunctionBuilderContext,
    ptr: types::Type,
    list: &[(u32, Instr)],
    segs: &[Segment],
    layout: Option<&Layout>,
    role: Role,
    n_regs: usize,
    konst: &[Option<f64>],
    dots: &[DotRow],
    need: &mut Needs,
) {
    let mut b = FunctionBuilder::new(&mut ctx.func, fctx);
    let entry = b.create_block();
    b.append_block_params_for_function_params(entry);
    b.switch_to_block(entry);
    b.seal_block(entry);
    let params = b.block_params(entry).to_vec();
    let (t, y, p, modes, regs, out) = (
        params[0], params[1], params[2], params[3], params[4], params[5],
    );
    // y, p, modes and the prelude registers do not change during a call;
    // loads of y, p and `regs` are not marked read-only, so that the
    // optimiser does not merge the loads of one address into one long-lived
    // value
    let ro = MemFlags::trusted().with_readonly();
    let ld = MemFlags::trusted();
    let rw = MemFlags::trusted();
    let mut un_sig = Signature::new(b.func.signature.call_conv);
    un_sig.params.push(AbiParam::new(types::F64));
    un_sig.returns.push(AbiParam::new(types::F64));
    let un_sig = b.import_signature(un_sig);
    let mut bin_sig = Signature::new(b.func.signature.call_conv);
    bin_sig.params.push(AbiParam::new(types::F64));
    bin_sig.params.push(AbiParam::new(types::F64));
    bin_sig.returns.push(AbiParam::new(types::F64));
    let bin_sig = b.import_signature(bin_sig);
    let mut dot_sig = Signature::new(b.func.signature.call_conv);
    dot_sig.params.push(AbiParam::new(ptr));
    dot_sig.params.push(AbiParam::new(ptr));
    dot_sig.returns.push(AbiParam::new(types::F64));
    let dot_sig = b.import_signature(dot_sig);
    // value of each register defined in this function's straight code
    let mut val: Vec<Option<Value>> = vec![None; n_regs];
    let mut zero_one: Option<(Value, Value)> = None;
    let mut sign_mask: Option<Value> = None;
    let has_modes = layout.map(|_| {
        b.ins()
            .icmp_imm(cranelift_codegen::ir::condcodes::IntCC::NotEqual, modes, 0)
    });

    macro_rules! get {
        ($r:expr) => {{
            let r = $r as usize;
            match (val[r], role.inline[r]) {
                (Some(v), _) => v,
                (None, Some(Instr::P(k))) => {
                    b.ins().load(types::F64, ld, p, (8 * k as usize) as i32)
                }
                (None, Some(Instr::Y(k))) => {
                    b.ins().load(types::F64, ld, y, (8 * k as usize) as i32)
                }
                (None, Some(Instr::Const(c))) => b.ins().f64const(c),
                (None, Some(_)) => t,
                (None, None) => b
                    .ins()
                    .load(types::F64, ld, regs, (8 * role.home[r]) as i32),
            }
        }};
    }
    macro_rules! call1 {
        ($f:expr, $x:expr) => {{
            let f: extern "C" fn(f64) -> f64 = $f;
            let callee = b.ins().iconst(ptr, f as usize as i64);
            let call = b.ins().call_indirect(un_sig, callee, &[$x]);
            b.inst_results(call)[0]
        }};
    }
    macro_rules! bool_to_f64 {
        ($c:expr) => {{
            let (z, o) =
                *zero_one.get_or_insert_with(|| (b.ins().f64const(0.0), b.ins().f64const(1.0)));
            b.ins().select($c, o, z)
        }};
    }
    // the value of a computing instruction (not a leaf, not an event
    // relation) from the values of its operands
    macro_rules! arith {
        ($ins:expr, $a:expr) => {{
            let a: [Value; 3] = $a;
            let (x, z) = (a[0], a[1]);
            match $ins {
                Instr::Un(op, _) => match op {
                    // x ^ sign bit, the mask made once per chunk (fneg
                    // would build it at every use), same bits as fneg
                    UnOp::Neg => {
                        let m = *sign_mask.get_or_insert_with(|| b.ins().f64const(-0.0));
                        b.ins().bxor(x, m)
                    }
                    UnOp::Abs => b.ins().fabs(x),
                    UnOp::Sqrt => b.ins().sqrt(x),
                    UnOp::Sign => {
                        let z = b.ins().f64const(0.0);
                        let one = b.ins().f64const(1.0);
                        let m1 = b.ins().f64const(-1.0);
                        let gt = b.ins().fcmp(FloatCC::GreaterThan, x, z);
                        let lt = b.ins().fcmp(FloatCC::LessThan, x, z);
                        let s = b.ins().select(lt, m1, z);
                        b.ins().select(gt, one, s)
                    }
                    UnOp::Not => {
                        let z = b.ins().f64const(0.0);
                        let c = b.ins().fcmp(FloatCC::Equal, x, z);
                        bool_to_f64!(c)
                    }
                    // transcendental functions: the Rust functions the interpreter calls
                    UnOp::Sin => call1!(f_sin, x),
                    UnOp::Cos => call1!(f_cos, x),
                    UnOp::Tan => call1!(f_tan, x),
                    UnOp::Asin => call1!(f_asin, x),
                    UnOp::Acos => call1!(f_acos, x),
                    UnOp::Atan => call1!(f_atan, x),
                    UnOp::Exp => call1!(f_exp, x),
                    UnOp::Log => call1!(f_ln, x),
                    UnOp::Log10 => call1!(f_log10, x),
                    UnOp::Tanh => call1!(f_tanh, x),
                },
                Instr::Bin(op, _, rb) => match op {
                    BinOp::Add => b.ins().fadd(x, z),
                    BinOp::Sub => b.ins().fsub(x, z),
                    BinOp::Mul => b.ins().fmul(x, z),
                    BinOp::Div => b.ins().fdiv(x, z),
                    BinOp::Pow if konst[rb as usize] == Some(2.0) => b.ins().fmul(x, x),
                    BinOp::Pow | BinOp::Atan2 => {
                        let f: extern "C" fn(f64, f64) -> f64 =
                            if op == BinOp::Pow { f_pow } else { f_atan2 };
                        let callee = b.ins().iconst(ptr, f as usize as i64);
                        let call = b.ins().call_indirect(bin_sig, callee, &[x, z]);
                        b.inst_results(call)[0]
                    }
                    // Rust's f64::min/max: the smaller (larger) one, and a NaN operand yields the other
                    BinOp::Min | BinOp::Max => {
                        let cc = if op == BinOp::Min {
                            FloatCC::LessThan
                        } else {
                            FloatCC::GreaterThan
                        };
                        let c = b.ins().fcmp(cc, x, z);
                        let m = b.ins().select(c, x, z);
                        let z_nan = b.ins().fcmp(FloatCC::Unordered, z, z);
                        b.ins().select(z_nan, x, m)
                    }
                    BinOp::And | BinOp::Or => {
                        let zero = b.ins().f64const(0.0);
                        let cx = b.ins().fcmp(FloatCC::NotEqual, x, zero);
                        let cz = b.ins().fcmp(FloatCC::NotEqual, z, zero);
                        let c = if op == BinOp::And {
                            b.ins().band(cx, cz)
                        } else {
                            b.ins().bor(cx, cz)
                        };
                        bool_to_f64!(c)
                    }
                },
                Instr::Rel(op, ..) => {
                    let c = b.ins().fcmp(float_cc(op), x, z);
                    bool_to_f64!(c)
                }
                Instr::If(..) => {
                    let zero = b.ins().f64const(0.0);
                    let cond = b.ins().fcmp(FloatCC::NotEqual, x, zero);
                    b.ins().select(cond, z, a[2])
                }
                Instr::Dot(k) => {
                    let f: extern "C" fn(*const DotRow, *const f64) -> f64 = f_dot;
                    let callee = b.ins().iconst(ptr, f as usize as i64);
                    let row = b.ins().iconst(ptr, &dots[k as usize] as *const DotRow as i64);
                    let call = b.ins().call_indirect(dot_sig, callee, &[row, y]);
                    b.inst_results(call)[0]
                }
                Instr::Const(_) | Instr::Y(_) | Instr::P(_) | Instr::T => {
                    unreachable!("leaves are emitted at their uses")
                }
            }
        }};
    }

    for &seg in segs {
        match seg {
            Segment::Straight { start, end } => {
                for &(r, ins) in &list[start..end] {
                    if ins.is_leaf() {
                        // emitted at each use (see `compile`)
                        continue;
                    }
                    let v = match (ins, has_modes) {
                        (Instr::Rel(op, ra, rb, Some(k)), Some(has)) => {
                            let (x, z) = (get!(ra), get!(rb));
                            // frozen between events: the mode when modes are given
                            need.modes = need.modes.max(k as usize + 1);
                            let frozen = b.create_block();
                            let live = b.create_block();
                            let join = b.create_block();
                            b.append_block_param(join, types::F64);
                            b.ins().brif(has, frozen, &[], live, &[]);
                            b.switch_to_block(frozen);
                            b.seal_block(frozen);
                            let m = b.ins().uload8(types::I32, ro, modes, k as i32);
                            let (zv, ov) = (b.ins().f64const(0.0), b.ins().f64const(1.0));
                            let fv = b.ins().select(m, ov, zv);
                            b.ins().jump(join, &[fv.into()]);
                            b.switch_to_block(live);
                            b.seal_block(live);
                            let c = b.ins().fcmp(float_cc(op), x, z);
                            let (zv, ov) = (b.ins().f64const(0.0), b.ins().f64const(1.0));
                            let lv = b.ins().select(c, ov, zv);
                            b.ins().jump(join, &[lv.into()]);
                            b.switch_to_block(join);
                            b.seal_block(join);
                            // constants made before the branch belong to a block that still dominates
                            b.block_params(join)[0]
                        }
                        _ => {
                            let mut a = [t; 3];
                            for (slot, o) in a.iter_mut().zip(ins.operands()) {
                                if let Some(o) = o {
                                    *slot = get!(o);
                                }
                            }
                            arith!(ins, a)
                        }
                    };
                    val[r as usize] = Some(v);
                    if role.spill[r as usize] {
                        let at = 8 * role.home[r as usize] as i32;
                        b.ins().store(rw, v, regs, at);
                    }
                    if let Some(outs) = role.out_of.get(r as usize) {
                        for &i in outs {
                            b.ins().store(rw, v, out, (8 * i) as i32);
                        }
                    }
                }
            }
            Segment::Loop { start, len, count } => {
                let lay = layout.expect("loops are made in the main part only");
                // Each repetition k reads the leaves, prelude results and
                // writes the outputs and stores of repetition 0 shifted by k
                // index steps: one pointer per (array, step), advanced each
                // repetition. Values of the repetition before are block
                // parameters ("carried"); values computed before the loop
                // are used as they are.
                let bases = [y, p, regs, out];
                let mut ptrs: Vec<(usize, i64)> = Vec::new();
                let mut carried: Vec<usize> = Vec::new();
                let pair = |j: usize| (list[start + j], list[start + len + j]);
                let index_step = |k0: u32, k1: u32| k1 as i64 - k0 as i64;
                for j in 0..len {
                    let ((r0, a), (r1, c)) = pair(j);
                    if a.is_leaf() {
                        continue;
                    }
                    let mut want = |base: usize, step: i64| {
                        if step != 0 && !ptrs.contains(&(base, step)) {
                            ptrs.push((base, step));
                        }
                    };
                    for (x, z) in a.operands().into_iter().zip(c.operands()) {
                        let (Some(x), Some(z)) = (x, z) else { continue };
                        match (lay.src(x), lay.src(z)) {
                            (Src::Y(k0), Src::Y(k1)) => want(0, index_step(k0, k1)),
                            (Src::P(k0), Src::P(k1)) => want(1, index_step(k0, k1)),
                            (Src::Regs(k0), Src::Regs(k1)) => want(2, index_step(k0, k1)),
                            (Src::Main(p0), Src::Main(p1)) if p0 != p1 && p0 < start => {
                                let slot = p0 + len - start;
                                if !carried.contains(&slot) {
                                    carried.push(slot);
                                }
                            }
                            _ => {}
                        }
                    }
                    if role.spill[r0 as usize] {
                        want(
                            2,
                            index_step(role.home[r0 as usize], role.home[r1 as usize]),
                        );
                    }
                    for (&o0, &o1) in role.out_of[r0 as usize]
                        .iter()
                        .zip(&role.out_of[r1 as usize])
                    {
                        want(3, o1 as i64 - o0 as i64);
                    }
                }
                let mut first = Vec::with_capacity(carried.len());
                for &slot in &carried {
                    first.push(get!(list[start + slot - len].0));
                }
                let lp = Loop::open(&mut b, ptr, bases, ptrs, &first);
                let at = |base: usize, step: i64| lp.at(base, step);
                let mut local: Vec<Option<Value>> = vec![None; len];
                for j in 0..len {
                    let ((r0, a), (r1, c)) = pair(j);
                    if a.is_leaf() {
                        continue;
                    }
                    let mut args = [t; 3];
                    for (slot, (x, z)) in args
                        .iter_mut()
                        .zip(a.operands().into_iter().zip(c.operands()))
                    {
                        let (Some(x), Some(z)) = (x, z) else { continue };
                        *slot = match (lay.src(x), lay.src(z)) {
                            (Src::Y(k0), Src::Y(k1)) => b.ins().load(
                                types::F64,
                                ld,
                                at(0, index_step(k0, k1)),
                                8 * k0 as i32,
                            ),
                            (Src::P(k0), Src::P(k1)) => b.ins().load(
                                types::F64,
                                ld,
                                at(1, index_step(k0, k1)),
                                8 * k0 as i32,
                            ),
                            (Src::Regs(k0), Src::Regs(k1)) => b.ins().load(
                                types::F64,
                                ld,
                                at(2, index_step(k0, k1)),
                                8 * k0 as i32,
                            ),
                            (Src::Main(p0), Src::Main(p1)) if p0 == p1 => get!(x),
                            (Src::Main(p0), _) if p0 >= start => {
                                local[p0 - start].expect("computed earlier in the repetition")
                            }
                            (Src::Main(p0), _) => {
                                let slot = p0 + len - start;
                                let k = carried.iter().position(|&s| s == slot);
                                lp.carried(k.expect("collected"))
                            }
                            _ => get!(x),
                        };
                    }
                    let v = arith!(a, args);
                    local[j] = Some(v);
                    if role.spill[r0 as usize] {
                        let (h0, h1) = (role.home[r0 as usize], role.home[r1 as usize]);
                        b.ins()
                            .store(rw, v, at(2, index_step(h0, h1)), 8 * h0 as i32);
                    }
                    for (&o0, &o1) in role.out_of[r0 as usize]
                        .iter()
                        .zip(&role.out_of[r1 as usize])
                    {
                        b.ins()
                            .store(rw, v, at(3, o1 as i64 - o0 as i64), 8 * o0 as i32);
                    }
                }
                let next: Vec<Value> = carried
                    .iter()
                    .map(|&slot| local[slot].expect("a computed value"))
                    .collect();
                lp.close(&mut b, &next, count);
            }
        }
    }
    // outputs the main part does not compute (a linear model's Jacobian is
    // all of them): repeated runs are copied by loops, the rest one by one
    let srcs: Vec<CopySrc> = role
        .outputs
        .iter()
        .map(|&(_, r)| copy_src(r, role.inline, role.home))
        .collect();
    let outs: Vec<usize> = role.outputs.iter().map(|&(i, _)| i).collect();
    let mut next = 0;
    let runs = copy_runs(&srcs, &outs);
    #[cfg(test)]
    COPY_LOOPS_MADE.with(|c| c.set(c.get() + runs.len()));
    for (start, len, count) in runs {
        for &(i, r) in &role.outputs[next..start] {
            let v = get!(r);
            b.ins().store(rw, v, out, (8 * i) as i32);
        }
        // the body copies `unroll` repetitions; the repetitions left over are copied one by one
        let unroll = (COPY_BODY / len).clamp(1, count);
        let iters = count / unroll;
        let bases = [y, p, regs, out];
        let step_of = |j: usize| -> (i64, i64) {
            let (a, c) = (srcs[start + j], srcs[start + len + j]);
            (
                c.index - a.index,
                outs[start + len + j] as i64 - outs[start + j] as i64,
            )
        };
        // one pointer per (array, step per iteration); constants and time need none
        let mut ptrs: Vec<(usize, i64)> = Vec::new();
        for j in 0..len {
            let (ss, so) = step_of(j);
            for (base, step) in [(srcs[start + j].base, ss), (3, so)] {
                let want = (base, step * unroll as i64);
                if base <= 3 && want.1 != 0 && !ptrs.contains(&want) {
                    ptrs.push(want);
                }
            }
        }
        let lp = Loop::open(&mut b, ptr, bases, ptrs, &[]);
        let at = |base: usize, step: i64| lp.at(base, step);
        for u in 0..unroll {
            for j in 0..len {
                let (ss, so) = step_of(j);
                let src = srcs[start + j];
                let v = match src.base {
                    BASE_CONST => b.ins().f64const(f64::from_bits(src.index as u64)),
                    BASE_TIME => t,
                    base => {
                        let off = 8 * (src.index + u as i64 * ss);
                        b.ins()
                            .load(types::F64, ld, at(base, ss * unroll as i64), off as i32)
                    }
                };
                let off = 8 * (outs[start + j] as i64 + u as i64 * so);
                b.ins().store(rw, v, at(3, so * unroll as i64), off as i32);
            }
        }
        lp.close(&mut b, &[], iters);
        next = start + iters * unroll * len;
        for &(i, r) in &role.outputs[next..start + len * count] {
            let v = get!(r);
            b.ins().store(rw, v, out, (8 * i) as i32);
        }
        next = start + len * count;
    }
    for &(i, r) in &role.outputs[next..] {
        let v = get!(r);
        b.ins().store(rw, v, out, (8 * i) as i32);
    }
    b.ins().return_(&[]);
    b.finalize();
}

/// Elements a copy loop's body copies (repetitions of a short run are unrolled to this).
const COPY_BODY: usize = 16;
/// Fewest outputs worth a copy loop.
const MIN_COPIED: usize = 64;
const BASE_CONST: usize = 4;
const BASE_TIME: usize = 5;

/// Where a copied output comes from: `base` 0 y, 1 p, 2 regs (`index` into
/// them), [`BASE_CONST`] (`index` = the bits), [`BASE_TIME`].
#[derive(Clone, Copy, PartialEq)]
struct CopySrc {
    base: usize,
    index: i64,
}

fn copy_src(r: u32, inline: &[Option<Instr>], home: &[u32]) -> CopySrc {
    let (base, index) = match inline[r as usize] {
        Some(Instr::Y(k)) => (0, k as i64),
        Some(Instr::P(k)) => (1, k as i64),
        Some(Instr::Const(c)) => (BASE_CONST, c.to_bits() as i64),
        Some(_) => (BASE_TIME, 0),
        None => (2, home[r as usize] as i64),
    };
    CopySrc { base, index }
}

/// Runs of outputs `(start, len, count)` that repeat with period `len`:
/// each position of the period copies from the same array (or the same
/// constant) with source and output indices stepping by constants.
fn copy_runs(srcs: &[CopySrc], outs: &[usize]) -> Vec<(usize, usize, usize)> {
    let n = srcs.len();
    let step = |k: usize, len: usize| -> Option<(i64, i64)> {
        let (a, c) = (srcs[k], srcs[k + len]);
        let same_source = a.base == c.base && (a.base < BASE_CONST || a.index == c.index);
        same_source.then(|| (c.index - a.index, outs[k + len] as i64 - outs[k] as i64))
    };
    let mut runs = Vec::new();
    let mut s = 0;
    while s < n {
        let mut best: Option<(usize, usize)> = None;
        for len in 1..=COPY_BODY.min((n - s) / 2) {
            let mut k = 0;
            while s + k + len < n {
                match step(s + k, len) {
                    Some(d) if k < len || step(s + k - len, len) == Some(d) => k += 1,
                    _ => break,
                }
            }
            let count = k / len + 1;
            if count >= 2
                && len * count >= MIN_COPIED
                && best.is_none_or(|(l, c)| len * count > l * c)
            {
                best = Some((len, count));
            }
        }
        match best {
            Some((len, count)) => {
                runs.push((s, len, count));
                s += len * count;
            }
            None => s += 1,
        }
    }
    runs
}

/// A counted loop being emitted: its header block's parameters are the
/// repetition counter, one pointer per (array, index step per repetition)
/// and the values carried from one repetition to the next.
struct Loop {
    header: cranelift_codegen::ir::Block,
    exit: cranelift_codegen::ir::Block,
    bases: [Value; 4],
    ptrs: Vec<(usize, i64)>,
    params: Vec<Value>,
}

impl Loop {
    /// Jump into a new loop block (pointers start at `bases` = y, p, regs,
    /// out; carried values at `first`) and continue emitting in it.
    fn open(
        b: &mut FunctionBuilder,
        ptr: types::Type,
        bases: [Value; 4],
        ptrs: Vec<(usize, i64)>,
        first: &[Value],
    ) -> Loop {
        let header = b.create_block();
        let exit = b.create_block();
        b.append_block_param(header, ptr);
        for _ in &ptrs {
            b.append_block_param(header, ptr);
        }
        for _ in first {
            b.append_block_param(header, types::F64);
        }
        let mut init: Vec<BlockArg> = vec![b.ins().iconst(ptr, 0).into()];
        init.extend(ptrs.iter().map(|&(base, _)| BlockArg::from(bases[base])));
        init.extend(first.iter().map(|&v| BlockArg::from(v)));
        b.ins().jump(header, &init);
        b.switch_to_block(header);
        let params = b.block_params(header).to_vec();
        Loop {
            header,
            exit,
            bases,
            ptrs,
            params,
        }
    }

    /// The pointer into array `base` stepping `step` elements per repetition.
    fn at(&self, base: usize, step: i64) -> Value {
        if step == 0 {
            self.bases[base]
        } else {
            let q = self.ptrs.iter().position(|&q| q == (base, step));
            self.params[1 + q.expect("pointer collected before the loop")]
        }
    }

    /// The `k`-th value carried from the repetition before.
    fn carried(&self, k: usize) -> Value {
        self.params[1 + self.ptrs.len() + k]
    }

    /// Advance the counter and the pointers, carry `next`, repeat while
    /// fewer than `count` repetitions are done, and continue after the loop.
    fn close(self, b: &mut FunctionBuilder, next: &[Value], count: usize) {
        let k = b.ins().iadd_imm(self.params[0], 1);
        let mut args: Vec<BlockArg> = vec![k.into()];
        for (q, &(_, step)) in self.ptrs.iter().enumerate() {
            args.push(b.ins().iadd_imm(self.params[1 + q], 8 * step).into());
        }
        args.extend(next.iter().map(|&v| BlockArg::from(v)));
        let more = b.ins().icmp_imm(
            cranelift_codegen::ir::condcodes::IntCC::UnsignedLessThan,
            k,
            count as i64,
        );
        b.ins().brif(more, self.header, &args, self.exit, &[]);
        b.seal_block(self.header);
        b.switch_to_block(self.exit);
        b.seal_block(self.exit);
    }
}

fn float_cc(op: RelOp) -> FloatCC {
    match op {
        RelOp::Lt => FloatCC::LessThan,
        RelOp::Le => FloatCC::LessThanOrEqual,
        RelOp::Gt => FloatCC::GreaterThan,
        RelOp::Ge => FloatCC::GreaterThanOrEqual,
        RelOp::Eq => FloatCC::Equal,
        RelOp::Ne => FloatCC::NotEqual,
    }
}
#[cfg(test)]
mod tests {
    use std::collections::HashMap;

    use super::{CHUNK, TEST_CHUNK, TEST_MIN_ROLLED};
    use crate::node::{BinOp, ExprId, Leaf, Pool, RelOp, UnOp};
    use crate::tape::{Load, TapeBuilder};

    const UN: [UnOp; 15] = [
        UnOp::Neg,
        UnOp::Sin,
        UnOp::Cos,
        UnOp::Tan,
        UnOp::Asin,
        UnOp::Acos,
        UnOp::Atan,
        UnOp::Exp,
        UnOp::Log,
        UnOp::Log10,
        UnOp::Sqrt,
        UnOp::Abs,
        UnOp::Sign,
        UnOp::Not,
        UnOp::Tanh,
    ];
    const BIN: [BinOp; 10] = [
        BinOp::Add,
        BinOp::Sub,
        BinOp::Mul,
        BinOp::Div,
        BinOp::Pow,
        BinOp::Min,
        BinOp::Max,
        BinOp::Atan2,
        BinOp::And,
        BinOp::Or,
    ];
    const REL: [RelOp; 6] = [
        RelOp::Lt,
        RelOp::Le,
        RelOp::Gt,
        RelOp::Ge,
        RelOp::Eq,
        RelOp::Ne,
    ];
    /// Inputs that exercise the special cases: zeros, infinities, NaN,
    /// values outside asin's domain, negative bases of pow, huge and tiny.
    const SPECIAL: [f64; 14] = [
        0.0,
        1.0,
        -1.0,
        2.0,
        0.5,
        -2.5,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        1e300,
        -1e-300,
        3.0,
        1.5e-310,
        -7.25,
    ];

    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> u64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            self.0 >> 33
        }
        fn below(&mut self, n: usize) -> usize {
            (self.next() % n as u64) as usize
        }
        fn value(&mut self) -> f64 {
            if self.below(3) == 0 {
                SPECIAL[self.below(SPECIAL.len())]
            } else {
                (self.next() as f64 / (1u64 << 31) as f64 - 0.5) * 8.0
            }
        }
    }

    /// Same value, or both NaN (0 and −0 count as equal: Rust's own
    /// `f64::min`/`max` leave the sign of a zero result unspecified).
    fn same(a: f64, b: f64) -> bool {
        a == b || (a.is_nan() && b.is_nan())
    }

    /// Random DAGs over every operator: native code and interpreter agree on
    /// every output, with and without frozen modes, and after `prepare` with a
    /// second parameter set.
    #[test]
    fn native_code_gives_the_interpreters_values_on_random_dags() {
        let mut rng = Lcg(0x9e37_79b9_7f4a_7c15);
        let (ny, np) = (4u32, 4u32);
        for case in 0..60 {
            let mut pool = Pool::new();
            let mut nodes: Vec<ExprId> = Vec::new();
            for i in 0..ny {
                nodes.push(pool.var(i));
            }
            for i in 0..np {
                nodes.push(pool.param(i));
            }
            nodes.push(pool.time());
            nodes.push(pool.num(2.0));
            nodes.push(pool.num(-0.75));
            let mut events = HashMap::new();
            let size = 20 + rng.below(120);
            for _ in 0..size {
                // operands mostly recent, so the DAG is deep as well as wide
                let pick = |rng: &mut Lcg, nodes: &Vec<ExprId>| {
                    let n = nodes.len();
                    if rng.below(2) == 0 {
                        nodes[n - 1 - rng.below(n.min(6))]
                    } else {
                        nodes[rng.below(n)]
                    }
                };
                let a = pick(&mut rng, &nodes);
                let b = pick(&mut rng, &nodes);
                let e = match rng.below(10) {
                    0..=2 => pool.un(UN[rng.below(UN.len())], a),
                    3..=6 => pool.bin(BIN[rng.below(BIN.len())], a, b),
                    7..=8 => {
                        let r = pool.rel(REL[rng.below(REL.len())], a, b);
                        if rng.below(2) == 0 && !events.contains_key(&r) {
                            let k = events.len() as u32;
                            events.insert(r, k);
                        }
                        r
                    }
                    _ => {
                        let c = pick(&mut rng, &nodes);
                        pool.if_else(c, a, b)
                    }
                };
                nodes.push(e);
            }
            let roots: Vec<ExprId> = (0..8).map(|_| nodes[rng.below(nodes.len())]).collect();
            let load = |l: Leaf| match l {
                Leaf::Var(i) => Some(Load::Y(i)),
                Leaf::Param(i) => Some(Load::P(i)),
                Leaf::Time => Some(Load::Time),
                Leaf::Der(_) => None,
            };
            // the last parameter changes during a run: it stays in the per-call part
            let varying = [false, false, false, true];
            let tape = TapeBuilder::new(&pool, &load, &events)
                .with_varying_params(&varying)
                .compile(&roots)
                .unwrap();
            // every other case with chunks of 7 instructions
            TEST_CHUNK.store(
                if case % 2 == 1 { 7 } else { CHUNK },
                std::sync::atomic::Ordering::Relaxed,
            );
            let native = tape.clone();
            assert_eq!(
                native.compile_native(),
                crate::tape::native::enabled(),
                "case {case}: Cranelift supports this host; KIRCHHOFF_NO_JIT=1 refuses"
            );
            if !native.is_native() {
                return;
            }
            let n_modes = events.len();
            let calls = |i: usize| {
                let c = &crate::tape::native::NATIVE_CALLS;
                [&c.0, &c.1][i].load(std::sync::atomic::Ordering::Relaxed)
            };
            let before = (calls(0), calls(1));
            for trial in 0..12 {
                let y: Vec<f64> = (0..ny).map(|_| rng.value()).collect();
                let p: Vec<f64> = (0..np).map(|_| rng.value()).collect();
                let t = rng.value();
                let modes: Vec<bool> = (0..n_modes).map(|_| rng.below(2) == 1).collect();
                for m in [None, Some(&modes[..])] {
                    let mut ri = vec![f64::NAN; tape.n_registers()];
                    let mut rn = ri.clone();
                    let (mut oi, mut on) = (vec![0.0; roots.len()], vec![0.0; roots.len()]);
                    tape.prepare_interpreted(&p, &mut ri);
                    tape.interpret(t, &y, &p, m, &mut ri, &mut oi);
                    native.eval(t, &y, &p, m, &mut rn, &mut on);
                    for k in 0..roots.len() {
                        assert!(
                            same(oi[k], on[k]),
                            "case {case} trial {trial} output {k} (modes {}): interpreter {} native {} \
                             — both evaluate the same instructions with the same IEEE operations",
                            m.is_some(),
                            oi[k],
                            on[k]
                        );
                    }
                }
            }
            // (other tests may add calls concurrently, never remove them)
            assert!(
                calls(0) >= before.0 + 24 && calls(1) >= before.1 + 24,
                "case {case}: every prepare and every evaluation ran native code"
            );
        }
    }

    /// A tape of `roots` without events: variables, parameters and time loaded as they are.
    /// A copy of the tape compiled to native code; None when
    /// `KIRCHHOFF_NO_JIT=1` forbids it (any other refusal fails the test).
    fn compiled(tape: &crate::tape::Tape) -> Option<crate::tape::Tape> {
        let native = tape.clone();
        if native.compile_native() {
            return Some(native);
        }
        assert!(
            !crate::tape::native::enabled(),
            "only KIRCHHOFF_NO_JIT=1 refuses"
        );
        None
    }

    fn tape_of(pool: &Pool, roots: &[ExprId]) -> crate::tape::Tape {
        let load = |l: Leaf| match l {
            Leaf::Var(i) => Some(Load::Y(i)),
            Leaf::Param(i) => Some(Load::P(i)),
            Leaf::Time => Some(Load::Time),
            Leaf::Der(_) => None,
        };
        TapeBuilder::new(pool, &load, &HashMap::new())
            .compile(roots)
            .unwrap()
    }

    /// Tapes made of repeated cells (a chain's links, a line's segments):
    /// each cell a random program over its own values, the cell before,
    /// shifted leaves and parameters, and values shared by all cells. The
    /// loops the finder makes give the interpreter's values on every output,
    /// at any chunk size, and loops do form.
    #[test]
    fn loops_over_repeated_cells_give_the_interpreters_values() {
        let mut rng = Lcg(0x2545_f491_4f6c_dd1d);
        TEST_MIN_ROLLED.store(1, std::sync::atomic::Ordering::Relaxed);
        let mut with_loops = 0;
        let cases = 40;
        for case in 0..cases {
            let mut pool = Pool::new();
            let cells = 4 + rng.below(12) as u32;
            let (y_step, p_step) = (1 + rng.below(3) as u32, rng.below(3) as u32);
            let ny = 3 + y_step * (cells + 1);
            let np = 4 + p_step * (cells + 1);
            let shared = {
                let a = pool.var(0);
                let b = pool.param(1);
                pool.bin(BinOp::Mul, a, b)
            };
            // the cell program: (op, operand picks) drawn once, applied to every cell
            let size = 3 + rng.below(10);
            #[derive(Clone, Copy)]
            enum Pick {
                Own(usize),
                Before(usize),
                Y(u32),
                P(u32),
                Shared,
                Time,
                Num(f64),
            }
            let pick = |rng: &mut Lcg, k: usize| match rng.below(8) {
                0 | 1 if k > 0 => Pick::Own(rng.below(k)),
                2 | 3 => Pick::Before(rng.below(size)),
                4 => Pick::Y(rng.below(y_step as usize + 1) as u32),
                5 => Pick::P(rng.below(p_step as usize + 1) as u32),
                6 => match rng.below(3) {
                    0 => Pick::Shared,
                    1 => Pick::Time,
                    _ => Pick::Num(rng.value()),
                },
                _ => Pick::Y(rng.below(y_step as usize + 1) as u32),
            };
            let program: Vec<(usize, [Pick; 3])> = (0..size)
                .map(|k| {
                    (
                        rng.below(12),
                        [pick(&mut rng, k), pick(&mut rng, k), pick(&mut rng, k)],
                    )
                })
                .collect();
            let mut before: Vec<ExprId> = (0..size).map(|i| pool.var(1 + (i as u32 % 2))).collect();
            let mut roots = Vec::new();
            for c in 0..cells {
                let mut own: Vec<ExprId> = Vec::new();
                for &(op, picks) in &program {
                    let arg = |q: usize, pool: &mut Pool| match picks[q] {
                        Pick::Own(i) => own[i],
                        Pick::Before(i) => before[i],
                        Pick::Y(o) => pool.var(3 + y_step * c + o),
                        Pick::P(o) => {
                            let p = pool.param(3 + p_step * c + o);
                            // parameter arithmetic: a prelude result per cell
                            let two = pool.num(2.0);
                            pool.bin(BinOp::Mul, p, two)
                        }
                        Pick::Shared => shared,
                        Pick::Time => pool.time(),
                        Pick::Num(v) => pool.num(v),
                    };
                    let (a, b, d) = (arg(0, &mut pool), arg(1, &mut pool), arg(2, &mut pool));
                    let e = match op {
                        0 => pool.un(UN[(case + c as usize) % 2 * 11], a), // neg or abs
                        1 => pool.un(UnOp::Sin, a),
                        2..=5 => pool.bin(BIN[op - 2], a, b),
                        6 => pool.bin(BinOp::Min, a, b),
                        7 => pool.bin(BinOp::Max, a, b),
                        8 => pool.rel(RelOp::Lt, a, b),
                        9 => {
                            let r = pool.rel(RelOp::Ge, a, d);
                            pool.if_else(r, a, b)
                        }
                        _ => pool.bin(BinOp::Add, a, b),
                    };
                    own.push(e);
                }
                // a few of each cell's values are outputs, in cell order
                roots.push(own[size - 1]);
                if size > 4 {
                    roots.push(own[size / 2]);
                }
                before = own;
            }
            roots.push(before[0]);
            let tape = tape_of(&pool, &roots);
            TEST_CHUNK.store(
                [CHUNK, 5, 16][case % 3],
                std::sync::atomic::Ordering::Relaxed,
            );
            let Some(native) = compiled(&tape) else {
                return;
            };
            if super::LOOPS_MADE.with(|c| c.get()) > 0 {
                with_loops += 1;
            }
            for trial in 0..6 {
                let y: Vec<f64> = (0..ny).map(|_| rng.value()).collect();
                let p: Vec<f64> = (0..np).map(|_| rng.value()).collect();
                let t = rng.value();
                let mut ri = vec![f64::NAN; tape.n_registers()];
                let mut rn = ri.clone();
                let (mut oi, mut on) = (vec![0.0; roots.len()], vec![0.0; roots.len()]);
                tape.prepare_interpreted(&p, &mut ri);
                tape.interpret(t, &y, &p, None, &mut ri, &mut oi);
                native.eval(t, &y, &p, None, &mut rn, &mut on);
                // registers prepared by the interpreter (as before the tape was compiled)
                let mut rm = vec![f64::NAN; tape.n_registers()];
                let mut om = vec![0.0; roots.len()];
                native.prepare_interpreted(&p, &mut rm);
                native.eval_prepared(t, &y, &p, None, &mut rm, &mut om);
                for k in 0..roots.len() {
                    assert!(
                        same(oi[k], on[k]) && same(oi[k], om[k]),
                        "case {case} trial {trial} output {k}: interpreter {} native {} \
                         (after the interpreter's prepare {}) — a loop repeats the straight \
                         code's operations in the same order",
                        oi[k],
                        on[k],
                        om[k]
                    );
                }
            }
        }
        TEST_CHUNK.store(CHUNK, std::sync::atomic::Ordering::Relaxed);
        TEST_MIN_ROLLED.store(super::MIN_ROLLED, std::sync::atomic::Ordering::Relaxed);
        assert!(
            with_loops * 4 >= cases * 3,
            "{with_loops} of {cases} cell tapes were rolled into loops: repeated cells are what loops are for"
        );
    }

    /// Dense numeric rows times states (ModalDamping's C·q̇), mixed with
    /// other arithmetic that reads them: native code calls the interpreter's
    /// dot-row kernel, so every output agrees bit for bit, in any chunking;
    /// special values (∞, NaN) in the states pass through as the sum would.
    #[test]
    fn dot_rows_give_the_interpreters_values() {
        let mut rng = Lcg(0x6a09_e667_f3bc_c908);
        for case in 0..24 {
            let mut pool = Pool::new();
            let ny = 20 + rng.below(60) as u32;
            let rows = 2 + rng.below(10);
            let mut roots = Vec::new();
            for _ in 0..rows {
                let len = 16 + rng.below(ny as usize);
                let terms: Vec<ExprId> = (0..len)
                    .map(|_| {
                        let y = pool.var(rng.below(ny as usize) as u32);
                        match rng.below(4) {
                            0 => y,
                            1 => pool.neg(y),
                            _ => {
                                // a zero coefficient would drop its term from the sum
                                let c = match rng.value() {
                                    0.0 => 0.25,
                                    v => v,
                                };
                                let c = pool.num(c);
                                pool.mul(c, y)
                            }
                        }
                    })
                    .collect();
                let row = if rng.below(2) == 0 {
                    pool.balanced_sum(&terms)
                } else {
                    let mut acc = terms[0];
                    for &t in &terms[1..] {
                        acc = if rng.below(3) == 0 {
                            pool.sub(acc, t)
                        } else {
                            pool.add(acc, t)
                        };
                    }
                    acc
                };
                // the row read by other arithmetic, as a damping force is
                let k = pool.param(rng.below(3) as u32);
                let scaled = pool.mul(k, row);
                let y0 = pool.var(0);
                let s = pool.un(UnOp::Sin, y0);
                roots.push(pool.add(scaled, s));
                roots.push(row);
            }
            let tape = tape_of(&pool, &roots);
            assert!(
                tape.n_dots() >= rows,
                "case {case}: every row of 16 or more terms is a dot row"
            );
            TEST_CHUNK.store(
                [CHUNK, 3, 7][case % 3],
                std::sync::atomic::Ordering::Relaxed,
            );
            let Some(native) = compiled(&tape) else {
                return;
            };
            for trial in 0..6 {
                let y: Vec<f64> = (0..ny).map(|_| rng.value()).collect();
                let p: Vec<f64> = (0..3).map(|_| rng.value()).collect();
                let mut ri = vec![f64::NAN; tape.n_registers()];
                let mut rn = ri.clone();
                let (mut oi, mut on) = (vec![0.0; roots.len()], vec![0.0; roots.len()]);
                tape.prepare_interpreted(&p, &mut ri);
                tape.interpret(0.0, &y, &p, None, &mut ri, &mut oi);
                native.eval(0.0, &y, &p, None, &mut rn, &mut on);
                for k in 0..roots.len() {
                    assert!(
                        same(oi[k], on[k]),
                        "case {case} trial {trial} output {k}: interpreter {} native {} —                          both evaluate a dot row with the same kernel",
                        oi[k],
                        on[k]
                    );
                }
            }
        }
        TEST_CHUNK.store(CHUNK, std::sync::atomic::Ordering::Relaxed);
    }

    /// Outputs the main part does not compute, in repeated runs (a linear
    /// model's Jacobian: parameter arithmetic, constants, states, time):
    /// copied by loops, with the interpreter's values, whatever the run's
    /// period and length (remainders of the unrolled body included).
    #[test]
    fn copy_loops_give_the_interpreters_outputs() {
        let mut rng = Lcg(0x853c_49e6_748f_ea9b);
        for case in 0..30 {
            let mut pool = Pool::new();
            let cells = 70 + rng.below(90) as u32;
            let period = 1 + rng.below(5);
            let kinds: Vec<usize> = (0..period).map(|_| rng.below(5)).collect();
            let mut roots = Vec::new();
            for c in 0..cells {
                for (j, &k) in kinds.iter().enumerate() {
                    let i = c * period as u32 + j as u32;
                    roots.push(match k {
                        0 => {
                            let a = pool.param(i);
                            let b = pool.param(i + 1);
                            pool.bin(BinOp::Div, a, b)
                        }
                        1 => pool.num(1.5),
                        2 => pool.var(i),
                        3 => pool.time(),
                        _ => pool.param(i),
                    });
                }
            }
            // a few outputs out of the pattern, before and after it
            for _ in 0..rng.below(4) {
                let at = [0, 1, roots.len()][rng.below(3)];
                roots.insert(at, pool.num(-2.0));
            }
            let n = cells as usize * period + 2;
            let tape = tape_of(&pool, &roots);
            let before = super::COPY_LOOPS_MADE.with(|c| c.get());
            let Some(native) = compiled(&tape) else {
                return;
            };
            assert!(
                super::COPY_LOOPS_MADE.with(|c| c.get()) > before,
                "case {case}: {} outputs in runs of period {period} are copied by a loop",
                roots.len()
            );
            let y: Vec<f64> = (0..n).map(|_| rng.value()).collect();
            let p: Vec<f64> = (0..n).map(|_| rng.value()).collect();
            let t = rng.value();
            let mut ri = vec![f64::NAN; tape.n_registers()];
            let mut rn = ri.clone();
            let (mut oi, mut on) = (vec![0.0; roots.len()], vec![f64::NAN; roots.len()]);
            tape.prepare_interpreted(&p, &mut ri);
            tape.interpret(t, &y, &p, None, &mut ri, &mut oi);
            native.eval(t, &y, &p, None, &mut rn, &mut on);
            for k in 0..roots.len() {
                assert!(
                    same(oi[k], on[k]),
                    "case {case} output {k}: interpreter {} native {} — a copy moves the value unchanged",
                    oi[k],
                    on[k]
                );
            }
        }
    }

    /// Slices shorter than the code needs fall back to the interpreter
    /// (which then reports the mistake by panicking on the index, as before).
    #[test]
    fn short_slices_are_not_handed_to_native_code() {
        let mut pool = Pool::new();
        let mut e = pool.var(3);
        for i in 0..10 {
            let p = pool.param(i % 2);
            let s = pool.un(UnOp::Sin, e);
            e = pool.add(s, p);
        }
        let load = |l: Leaf| match l {
            Leaf::Var(i) => Some(Load::Y(i)),
            Leaf::Param(i) => Some(Load::P(i)),
            _ => None,
        };
        let ev = HashMap::new();
        let tape = TapeBuilder::new(&pool, &load, &ev).compile(&[e]).unwrap();
        if !tape.compile_native() {
            assert!(
                !crate::tape::native::enabled(),
                "only KIRCHHOFF_NO_JIT=1 refuses"
            );
            return;
        }
        let mut regs = vec![0.0; tape.n_registers()];
        let mut out = [0.0];
        tape.eval(
            0.0,
            &[0.0, 0.0, 0.0, 0.3],
            &[1.0, 2.0],
            None,
            &mut regs,
            &mut out,
        );
        let mut want = 0.3f64;
        for i in 0..10 {
            want = want.sin() + [1.0, 2.0][i % 2];
        }
        assert_eq!(out[0], want, "sin/add chain evaluated natively");
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || {
            let mut regs = vec![0.0; tape.n_registers()];
            tape.eval(0.0, &[0.0], &[1.0, 2.0], None, &mut regs, &mut [0.0]);
        }));
        assert!(r.is_err(), "y too short: an index panic, not a wild read");
    }
}
