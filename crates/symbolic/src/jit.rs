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
use cranelift_codegen::ir::{types, AbiParam, InstBuilder, MemFlags, Signature, Value};
use cranelift_codegen::settings::{self, Configurable};
use cranelift_codegen::Context;
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::Module;

use crate::node::{eval_bin, BinOp, RelOp, UnOp};
use crate::tape::Instr;

/// `fn(t, y, p, modes (null: none), regs, out)`.
pub(crate) type Entry =
    unsafe extern "C" fn(f64, *const f64, *const f64, *const u8, *mut f64, *mut f64);

/// A tape's compiled code. The code is immutable once finalised, so it may
/// be called from any thread.
pub(crate) struct Native {
    module: Option<JITModule>,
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

/// Compile a tape's prelude and main part.
pub(crate) fn compile(
    pre: &[(u32, Instr)],
    main: &[(u32, Instr)],
    n_regs: usize,
    outputs: &[u32],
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
    for &(r, ins) in pre.iter().chain(main) {
        if matches!(ins, Instr::P(_) | Instr::Const(_) | Instr::Y(_) | Instr::T) {
            inline[r as usize] = Some(ins);
        }
    }
    // registers another chunk reads are stored to `regs`: main-part values a
    // later main chunk reads, prelude values the main part or a later prelude
    // chunk reads
    let mut chunk_of: Vec<u32> = vec![u32::MAX; n_regs];
    for (i, &(r, _)) in main.iter().enumerate() {
        chunk_of[r as usize] = (i / chunk) as u32;
    }
    let mut pre_chunk: Vec<u32> = vec![u32::MAX; n_regs];
    for (i, &(r, _)) in pre.iter().enumerate() {
        pre_chunk[r as usize] = (i / chunk) as u32;
    }
    let mut spill = vec![false; n_regs];
    for (i, &(_, ins)) in main.iter().enumerate() {
        let c = (i / chunk) as u32;
        for o in operands(ins).into_iter().flatten() {
            let oc = chunk_of[o as usize];
            if oc == u32::MAX || oc < c {
                spill[o as usize] = true;
            }
        }
    }
    for (i, &(_, ins)) in pre.iter().enumerate() {
        for o in operands(ins).into_iter().flatten() {
            if (pre_chunk[o as usize] as usize) < i / chunk {
                spill[o as usize] = true;
            }
        }
    }
    // each output is stored as soon as its main chunk computes it (keeping it
    // in a register to the end of the chunk made the register allocator
    // spill), or at the end of the last chunk when it is a leaf or the
    // prelude computes it
    let mut out_of: Vec<Vec<usize>> = vec![Vec::new(); n_regs];
    let mut late: Vec<(usize, u32)> = Vec::new();
    for (i, &r) in outputs.iter().enumerate() {
        if chunk_of[r as usize] != u32::MAX && inline[r as usize].is_none() {
            out_of[r as usize].push(i);
        } else {
            if inline[r as usize].is_none() {
                spill[r as usize] = true;
            }
            late.push((i, r));
        }
    }
    for (r, s) in spill.iter_mut().enumerate() {
        if inline[r].is_some() {
            *s = false;
        }
    }
    let mut need = Needs::default();
    let mut ctx = module.make_context();
    let mut fctx = FunctionBuilderContext::new();
    let mut ids = (Vec::new(), Vec::new());
    let pre_chunks: Vec<&[(u32, Instr)]> = if pre.is_empty() {
        vec![&[]]
    } else {
        pre.chunks(chunk).collect()
    };
    let main_chunks: Vec<&[(u32, Instr)]> = if main.is_empty() {
        vec![&[]]
    } else {
        main.chunks(chunk).collect()
    };
    for (is_pre, chunks) in [(true, &pre_chunks), (false, &main_chunks)] {
        for (k, part) in chunks.iter().enumerate() {
            ctx.func.signature = sig.clone();
            emit(
                &mut ctx,
                &mut fctx,
                ptr,
                part,
                Role {
                    is_pre,
                    outputs: if !is_pre && k + 1 == chunks.len() {
                        &late
                    } else {
                        &[]
                    },
                    out_of: if is_pre { &[] } else { &out_of },
                    spill: &spill,
                    inline: &inline,
                },
                n_regs,
                &konst,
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
        pre: pre_fns,
        main: main_fns,
        need_y: need.y,
        need_p: need.p,
        need_modes: need.modes,
        need_regs: n_regs,
        need_out: outputs.len(),
    })
}

/// The registers an instruction reads.
fn operands(ins: Instr) -> [Option<u32>; 3] {
    match ins {
        Instr::Const(_) | Instr::Y(_) | Instr::P(_) | Instr::T => [None; 3],
        Instr::Un(_, a) => [Some(a), None, None],
        Instr::Bin(_, a, b) | Instr::Rel(_, a, b, _) => [Some(a), Some(b), None],
        Instr::If(c, a, b) => [Some(c), Some(a), Some(b)],
    }
}

/// What a chunk is: part of the prelude or of the main part; it stores the
/// registers marked in `spill` (those another chunk reads), the outputs it
/// computes (`out_of`) and, at its end, `outputs` (index in `out`,
/// register); it reads the leaves marked in `inline` where they are used.
struct Role<'a> {
    is_pre: bool,
    outputs: &'a [(usize, u32)],
    /// Output indices of each register computed by the main part.
    out_of: &'a [Vec<usize>],
    spill: &'a [bool],
    inline: &'a [Option<Instr>],
}

#[derive(Default)]
struct Needs {
    y: usize,
    p: usize,
    modes: usize,
}

#[allow(clippy::too_many_arguments)]
fn emit(
    ctx: &mut Context,
    fctx: &mut FunctionBuilderContext,
    ptr: types::Type,
    part: &[(u32, Instr)],
    role: Role,
    n_regs: usize,
    konst: &[Option<f64>],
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
    // value of each register defined in this part, or loaded from `regs` once
    let mut val: Vec<Option<Value>> = vec![None; n_regs];
    let mut zero_one: Option<(Value, Value)> = None;
    let mut sign_mask: Option<Value> = None;
    let is_pre = role.is_pre;
    let has_modes = if is_pre {
        None
    } else {
        Some(
            b.ins()
                .icmp_imm(cranelift_codegen::ir::condcodes::IntCC::NotEqual, modes, 0),
        )
    };

    macro_rules! get {
        ($r:expr) => {{
            let r = $r as usize;
            match (val[r], role.inline[r]) {
                (Some(v), _) => v,
                (None, Some(Instr::P(k))) => {
                    need.p = need.p.max(k as usize + 1);
                    b.ins().load(types::F64, ld, p, (8 * k as usize) as i32)
                }
                (None, Some(Instr::Y(k))) => {
                    need.y = need.y.max(k as usize + 1);
                    b.ins().load(types::F64, ld, y, (8 * k as usize) as i32)
                }
                (None, Some(Instr::Const(c))) => b.ins().f64const(c),
                (None, Some(_)) => t,
                (None, None) => b.ins().load(types::F64, ld, regs, (8 * r) as i32),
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

    for &(r, ins) in part {
        let v = match ins {
            // leaves: emitted at each use (see `compile`)
            Instr::Const(_) | Instr::Y(_) | Instr::P(_) | Instr::T => continue,
            Instr::Un(op, a) => {
                let x = get!(a);
                match op {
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
                }
            }
            Instr::Bin(op, ra, rb) => {
                let (x, z) = (get!(ra), get!(rb));
                match op {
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
                }
            }
            Instr::Rel(op, ra, rb, ev) => {
                let (x, z) = (get!(ra), get!(rb));
                let cc = match op {
                    RelOp::Lt => FloatCC::LessThan,
                    RelOp::Le => FloatCC::LessThanOrEqual,
                    RelOp::Gt => FloatCC::GreaterThan,
                    RelOp::Ge => FloatCC::GreaterThanOrEqual,
                    RelOp::Eq => FloatCC::Equal,
                    RelOp::Ne => FloatCC::NotEqual,
                };
                match (ev, has_modes) {
                    (Some(k), Some(has)) => {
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
                        let c = b.ins().fcmp(cc, x, z);
                        let (zv, ov) = (b.ins().f64const(0.0), b.ins().f64const(1.0));
                        let lv = b.ins().select(c, ov, zv);
                        b.ins().jump(join, &[lv.into()]);
                        b.switch_to_block(join);
                        b.seal_block(join);
                        // constants made before the branch belong to a block that still dominates
                        b.block_params(join)[0]
                    }
                    _ => {
                        let c = b.ins().fcmp(cc, x, z);
                        bool_to_f64!(c)
                    }
                }
            }
            Instr::If(c, ra, rb) => {
                let (cv, x, z) = (get!(c), get!(ra), get!(rb));
                let zero = b.ins().f64const(0.0);
                let cond = b.ins().fcmp(FloatCC::NotEqual, cv, zero);
                b.ins().select(cond, x, z)
            }
        };
        val[r as usize] = Some(v);
        if role.spill[r as usize] {
            b.ins().store(rw, v, regs, (8 * r as usize) as i32);
        }
        if let Some(outs) = role.out_of.get(r as usize) {
            for &i in outs {
                b.ins().store(rw, v, out, (8 * i) as i32);
            }
        }
    }
    for &(i, r) in role.outputs {
        let v = get!(r);
        b.ins().store(rw, v, out, (8 * i) as i32);
    }
    b.ins().return_(&[]);
    b.finalize();
}

#[cfg(test)]
mod tests {
    use std::collections::HashMap;

    use super::{CHUNK, TEST_CHUNK};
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
