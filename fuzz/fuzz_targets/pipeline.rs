//! parse → validate → flatten → one residual evaluation on arbitrary bytes.
//! Any `Err` is a correct answer; only a panic, abort, hang or OOM is a bug.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = kirchhoff_cli::fuzz_entry::run(data);
});
