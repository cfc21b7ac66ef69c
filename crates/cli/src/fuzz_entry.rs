//! The fuzzing entry point: arbitrary bytes through the whole front half of
//! the pipeline (parse → validate → flatten → one residual and Jacobian
//! evaluation, interpreted and as native code).
//!
//! The cargo-fuzz target in `fuzz/` and the regression test
//! `tests/fuzz_regressions.rs` both call [`run`], so every input the fuzzer
//! ever kept is replayed by the ordinary test suite. The function must never
//! panic: a malformed netlist ends in `Err`, a well-formed one in `Ok` with
//! the size of the system it flattened to.

use std::path::Path;

use crate::CliError;

/// How far an input got and what it produced.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Unknowns of the flattened DAE.
    pub unknowns: usize,
    /// Residual rows that evaluated to a finite number at the start point.
    pub finite_rows: usize,
}

/// Why an input stopped before the residual evaluation.
#[derive(Debug, thiserror::Error)]
pub enum FuzzError {
    #[error("input is not UTF-8: {0}")]
    NotUtf8(#[from] std::str::Utf8Error),
    /// Boxed: `CliError` is large and this result is returned per input.
    #[error("{0}")]
    Pipeline(Box<CliError>),
}

impl From<CliError> for FuzzError {
    fn from(e: CliError) -> Self {
        FuzzError::Pipeline(Box::new(e))
    }
}

/// The file name inputs are attributed to in messages. Relative `extends`
/// and super-component paths resolve against its (non-existent) directory,
/// so inputs cannot reach the repository's own netlists by accident.
const ORIGIN: &str = "fuzz-input/netlist.json";

/// Parse, validate and flatten `data` as a netlist, then evaluate the
/// residual `F(0, y0, p)` and its Jacobian with the relations taken as they
/// stand at the start: by the interpreter, then by the tapes' native code,
/// which must give the same values.
///
/// # Panics
///
/// When native code and interpreter disagree: a compiler bug the fuzzer is
/// meant to find (every operation of the native code is specified to give
/// the interpreter's value bit for bit).
pub fn run(data: &[u8]) -> Result<Outcome, FuzzError> {
    let text = std::str::from_utf8(data)?;
    let model = kirchhoff_netlist::load_str(text, Path::new(ORIGIN)).map_err(CliError::from)?;
    let dae = kirchhoff_flatten::flatten(&model).map_err(CliError::from)?;
    if let Some(outs) = &model.outputs {
        kirchhoff_sim::check_output_names(&dae, outs)
            .map_err(|e| FuzzError::from(crate::CliError::from(e)))?;
    }
    let y = dae.y0();
    let mut regs = vec![0.0; dae.scratch_len()];
    let modes = dae.relations_now(0.0, &y, &dae.p, &mut regs);
    let mut out = vec![0.0; dae.size()];
    dae.rhs(0.0, &y, &dae.p, Some(&modes), &mut regs, &mut out);
    let mut jac = vec![0.0; dae.jac.len()];
    dae.jacobian(0.0, &y, &dae.p, Some(&modes), &mut regs, &mut jac);
    // tapes too short to compile stay interpreted and compare equal trivially
    dae.compile_native();
    {
        let (mut out_n, mut jac_n) = (vec![0.0; out.len()], vec![0.0; jac.len()]);
        dae.rhs(0.0, &y, &dae.p, Some(&modes), &mut regs, &mut out_n);
        dae.jacobian(0.0, &y, &dae.p, Some(&modes), &mut regs, &mut jac_n);
        // equal, or both NaN (a zero's sign from min/max is unspecified in Rust itself)
        let first_difference = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .position(|(x, z)| !(x == z || (x.is_nan() && z.is_nan())))
        };
        if let Some(i) = first_difference(&out, &out_n) {
            panic!(
                "native code gives residual row {i} = {}, the interpreter {}",
                out_n[i], out[i]
            );
        }
        if let Some(k) = first_difference(&jac, &jac_n) {
            panic!(
                "native code gives Jacobian entry {k} = {}, the interpreter {}",
                jac_n[k], jac[k]
            );
        }
    }
    Ok(Outcome {
        unknowns: dae.size(),
        finite_rows: out.iter().filter(|v| v.is_finite()).count(),
    })
}
