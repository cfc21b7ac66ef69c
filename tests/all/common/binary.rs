//! The real `kirchhoff` binary as the tests run it: exit status and both
//! streams, with a panic (exit 101 or "panicked" on standard error) always a
//! test failure — a panic is a bug whatever the input.

use std::path::Path;
use std::process::Command;

/// One finished run of the binary.
pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

/// Run `kirchhoff args` in `dir`.
pub fn kirchhoff_in(dir: &Path, args: &[&str]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_kirchhoff"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("cannot run the kirchhoff binary");
    let run = Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    };
    assert!(
        run.code != 101 && !run.stderr.contains("panicked"),
        "kirchhoff {args:?} panicked (exit {}):\n{}",
        run.code,
        run.stderr
    );
    run
}

/// Run `kirchhoff args` in the repository's root (paths relative to it).
pub fn kirchhoff(args: &[&str]) -> Run {
    kirchhoff_in(Path::new(env!("CARGO_MANIFEST_DIR")), args)
}

/// Run `kirchhoff args` in the repository's root; require exit status `code` and every
/// fragment in the standard error.
pub fn expect_status(args: &[&str], code: i32, fragments: &[&str]) -> Run {
    let run = kirchhoff(args);
    assert_eq!(
        run.code, code,
        "kirchhoff {args:?}: exit status {} (expected {code})\nstderr: {}",
        run.code, run.stderr
    );
    for f in fragments {
        assert!(
            run.stderr.contains(f),
            "kirchhoff {args:?}: the message does not mention `{f}`:\n{}",
            run.stderr
        );
    }
    run
}
