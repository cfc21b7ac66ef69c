//! Every input the fuzzer kept (tests/fixtures/fuzz_corpus/, a minimised
//! corpus of `cargo fuzz run pipeline`, see docs/robustness.md) and every
//! seed netlist (models/, tests/fixtures/catalogue/) goes through the fuzz
//! target's own entry function, `kirchhoff::cli::fuzz_entry::run`: parse →
//! validate → flatten → one residual evaluation. None may panic, and each
//! must finish in bounded time.
//!
//! A stack overflow or an abort cannot be caught in-process; those would end
//! this test binary with a signal, which fails it just the same.

use crate::common;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use common::files_below;
use kirchhoff::cli::fuzz_entry;

/// Per-input budget in the debug test profile. The slowest kept input, a
/// 50 000-segment pipe (about 100 000 states), flattens in ≈ 8 s there:
/// flattening is linear in the segment count (0.4 s at 2000, 1.6 s at 10 000).
const BUDGET: Duration = Duration::from_secs(60);

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Run one input; return how it ended (for the summary) or fail the test.
fn replay(path: &Path) -> Result<(), String> {
    replay_within(path, BUDGET)
}

fn replay_within(path: &Path, budget: Duration) -> Result<(), String> {
    let data = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let start = Instant::now();
    let result = catch_unwind(AssertUnwindSafe(|| fuzz_entry::run(&data)));
    let took = start.elapsed();
    assert!(
        took <= budget,
        "{}: took {took:?}, over the {budget:?} budget (a hang)",
        path.display()
    );
    match result {
        Err(_) => panic!("{}: the pipeline panicked on this input", path.display()),
        Ok(Ok(outcome)) => {
            assert!(
                outcome.finite_rows <= outcome.unknowns,
                "{}: more finite rows than rows",
                path.display()
            );
            Ok(())
        }
        Ok(Err(e)) => {
            let msg = e.to_string();
            assert!(
                !msg.trim().is_empty(),
                "{}: an empty error message",
                path.display()
            );
            Err(msg)
        }
    }
}

#[test]
fn the_kept_fuzz_corpus_replays_without_panic_or_hang() {
    let inputs = files_below(&root().join("tests/fixtures/fuzz_corpus"), None);
    assert!(
        inputs.len() >= 100,
        "the kept corpus has its inputs ({} found)",
        inputs.len()
    );
    let (mut ok, mut refused) = (0, 0);
    for p in &inputs {
        match replay(p) {
            Ok(()) => ok += 1,
            Err(_) => refused += 1,
        }
    }
    eprintln!("fuzz corpus: {ok} inputs flattened and evaluated, {refused} refused with a message");
    assert!(
        ok > 0,
        "some kept inputs are valid models (the corpus reaches the residual)"
    );
    assert!(
        refused > 0,
        "some kept inputs are invalid (the corpus reaches the error paths)"
    );
}

/// The seeds: every shipped model flattens and evaluates through the fuzz
/// entry (relative `extends` cannot resolve from its origin, so those few
/// end in an error naming the missing file, never a panic).
#[test]
fn the_seed_netlists_replay_without_panic() {
    let mut inputs = files_below(&root().join("models"), None);
    let n_models = inputs.len();
    inputs.extend(files_below(&root().join("tests/fixtures/catalogue"), None));
    inputs.retain(|p| p.extension().is_some_and(|e| e == "json"));
    let mut models_ok = 0;
    for (i, p) in inputs.iter().enumerate() {
        // the largest shipped model (chevillot_70dof, 70 DOF) needs ≈ 80 s here
        let r = replay_within(p, 2 * BUDGET);
        if i < n_models {
            // a component definition file is not a netlist (the models naming it load it)
            let definition = std::fs::read_to_string(p).is_ok_and(|t| t.contains("\"component\""));
            match r {
                Ok(()) => models_ok += 1,
                Err(_) if definition => {}
                Err(e) => assert!(
                    e.contains("cannot read"),
                    "{}: a shipped model fails only on an unresolvable relative file: {e}",
                    p.display()
                ),
            }
        }
    }
    assert!(
        models_ok * 2 > n_models,
        "most shipped models are self-contained and reach the residual ({models_ok} of {n_models})"
    );
}

/// Inputs found by hand or by the property tests that a short fuzz input
/// cannot reach: a very long flat expression (stack overflow before the
/// parser bounded a tree's height) and invalid UTF-8.
#[test]
fn pathological_inputs_end_in_errors() {
    let sum = vec!["1"; 50_000].join(" + ");
    let netlist = format!(
        r#"{{"format": "kirchhoff/1", "parameters": {{"a": "={sum}"}}, "components": {{}}}}"#
    );
    let r = catch_unwind(|| fuzz_entry::run(netlist.as_bytes()));
    let err = r
        .expect("no panic on a 50000-term expression")
        .expect_err("a 50000-term expression exceeds the height bound");
    assert!(
        err.to_string().contains("too long"),
        "the message says why: {err}"
    );
    let r = catch_unwind(|| fuzz_entry::run(&[0x7b, 0xff, 0xfe, 0x7d]));
    let err = r
        .expect("no panic on bytes")
        .expect_err("invalid UTF-8 is refused");
    assert!(
        err.to_string().contains("UTF-8"),
        "the message says why: {err}"
    );
}
