//! What the commands write, written so that a failure never leaves a damaged file and never
//! panics:
//!
//! * files are **replaced atomically**: the content goes to a temporary file in the same
//!   folder (so that the final rename stays on one file system), is flushed to disk, and is
//!   renamed over the destination only when complete. A full disk, a crash or a failing
//!   plot leaves the previous file as it was; two concurrent runs leave one complete file.
//!   A command that writes several files ([`Staged`]) renames them only when all of them
//!   were written.
//! * standard output is written with [`print`] (the [`out!`] and [`outln!`] macros), which
//!   turns a closed pipe (`kirchhoff simulate … | head -1`) into
//!   [`CliError::OutputClosed`], a quiet exit with status 0 as ripgrep and fd do, and any
//!   other failure (`> /dev/full`) into an error naming standard output (exit 1), where
//!   `println!` would panic.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::CliError;

/// A file being written: the content is in a temporary file beside `dest` until
/// [`Staged::commit`]; dropped uncommitted, the temporary file is removed and `dest` is
/// untouched.
#[derive(Debug)]
pub struct Staged {
    tmp: PathBuf,
    dest: PathBuf,
    committed: bool,
}

impl Staged {
    /// A temporary name beside `dest`, hidden, unique to this process and call, keeping the
    /// extension last (writers such as the plot backends choose the format by it).
    pub fn new(dest: &Path) -> Self {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let stem = dest
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let ext = dest
            .extension()
            .map(|e| format!(".{}", e.to_string_lossy()))
            .unwrap_or_default();
        let name = format!(".{stem}.kirchhoff-{}-{n}.tmp{ext}", std::process::id());
        Staged {
            tmp: dest.with_file_name(name),
            dest: dest.to_path_buf(),
            committed: false,
        }
    }

    /// Stage `bytes` for `dest`: written and flushed to disk under the temporary name.
    pub fn write(dest: &Path, bytes: &[u8]) -> Result<Self, CliError> {
        Staged::write_with(dest, |w| w.write_all(bytes))
    }

    /// Stage what `fill` writes (buffered) for `dest`, flushed to disk under the temporary
    /// name: for output streamed row by row.
    pub fn write_with(
        dest: &Path,
        fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<Self, CliError> {
        let staged = Staged::new(dest);
        let write = || -> std::io::Result<()> {
            let file = std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&staged.tmp)?;
            let mut w = std::io::BufWriter::new(file);
            fill(&mut w)?;
            w.into_inner().map_err(|e| e.into_error())?.sync_all()
        };
        write().map_err(|e| staged.error(e))?;
        Ok(staged)
    }

    /// Where the content is written until the commit.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Rename the finished file over the destination.
    pub fn commit(mut self) -> Result<(), CliError> {
        std::fs::rename(&self.tmp, &self.dest).map_err(|e| self.error(e))?;
        self.committed = true;
        Ok(())
    }

    fn error(&self, e: std::io::Error) -> CliError {
        CliError::Io {
            path: self.dest.display().to_string(),
            message: format!("cannot write: {e}"),
        }
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.committed {
            // nothing to report: the temporary file may never have been created
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Replace `dest` with `bytes`, atomically.
pub fn write_file(dest: &Path, bytes: impl AsRef<[u8]>) -> Result<(), CliError> {
    Staged::write(dest, bytes.as_ref())?.commit()
}

/// Commit files staged together: each rename happens only after every file was written.
pub fn commit_all(files: impl IntoIterator<Item = Staged>) -> Result<(), CliError> {
    files.into_iter().try_for_each(Staged::commit)
}

/// Write `text` to standard output (and flush it, so that a closed pipe is found here).
pub fn print(text: &str) -> Result<(), CliError> {
    print_with(|w| w.write_all(text.as_bytes()))
}

/// Stream what `fill` writes (buffered) to standard output.
pub fn print_with(
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), CliError> {
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    fill(&mut out)
        .and_then(|()| out.flush())
        .map_err(|e| match e.kind() {
            std::io::ErrorKind::BrokenPipe => CliError::OutputClosed,
            _ => CliError::Io {
                path: "standard output".into(),
                message: format!("cannot write: {e}"),
            },
        })
}

/// `print!` to standard output through [`print`]: a `Result` to propagate with `?`.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::output::print(&format!($($arg)*))
    };
}
pub(crate) use out;

/// `println!` to standard output through [`print`]: a `Result` to propagate with `?`.
macro_rules! outln {
    () => {
        $crate::output::print("\n")
    };
    ($($arg:tt)*) => {
        $crate::output::print(&format!("{}\n", format_args!($($arg)*)))
    };
}
pub(crate) use outln;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_staged_file_replaces_the_destination_only_when_committed() {
        let dir = std::env::temp_dir().join(format!("kirchhoff-output-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let dest = dir.join("result.csv");
        std::fs::write(&dest, "old").unwrap();
        let staged = Staged::write(&dest, b"new").unwrap();
        assert_eq!(
            std::fs::read_to_string(&dest).unwrap(),
            "old",
            "not yet committed"
        );
        assert!(staged.path().exists());
        assert_eq!(
            staged.path().extension().unwrap(),
            "csv",
            "the extension stays last"
        );
        drop(staged);
        assert_eq!(
            std::fs::read_to_string(&dest).unwrap(),
            "old",
            "dropped: untouched"
        );
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            1,
            "no temporary file left"
        );
        write_file(&dest, "new").unwrap();
        assert_eq!(std::fs::read_to_string(&dest).unwrap(), "new");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
