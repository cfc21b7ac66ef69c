//! What can go wrong exporting an FMU or running one. Inside the FMU every error reaches the
//! importer's logger as its `Display` text (the text `kirchhoff simulate` prints for the same
//! model error) with the status `fmi2Error`.

use std::path::PathBuf;

use kirchhoff_sim::SimError;
use kirchhoff_solve::SolveError;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum FmuError {
    /// The model itself is wrong (netlist, flattening, overrides, experiment); boxed, as
    /// it is large and every entry point returns this type.
    #[error("{0}")]
    Model(Box<SimError>),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("writing the FMU archive {path}: {source}")]
    Zip {
        path: PathBuf,
        #[source]
        source: zip::result::ZipError,
    },
    /// The model names other files (`extends`, a component type by file), which the archive
    /// does not carry yet.
    #[error(
        "the model reads other files ({message}); an FMU carries the model file alone: \
         expected a self-contained netlist"
    )]
    ExternalFile { message: String },
    #[error(
        "the FMU's shared library was not found at {path}: build it with `cargo build \
         --release -p kirchhoff-fmu`, or name it with KIRCHHOFF_FMU_LIB"
    )]
    LibraryNotFound { path: PathBuf },
    #[error("FMI {version} export is not implemented yet: expected --fmi 2")]
    UnsupportedVersion { version: u8 },
    // ---- at run time, inside the FMU
    #[error(
        "fmuResourceLocation `{location}`: expected a file:// URI of the FMU's resources folder"
    )]
    ResourceUri { location: String },
    #[error("the FMU's resources folder {dir} has no {file}: the archive was not extracted whole")]
    MissingResource { dir: PathBuf, file: &'static str },
    #[error("resources/settings.json: {message}")]
    Settings { message: String },
    #[error("GUID `{given}` does not match this FMU's `{expected}` (a modelDescription.xml from another export?)")]
    Guid { given: String, expected: String },
    #[error("value reference {vr} is not one of this FMU's (0..{end})")]
    UnknownValueReference { vr: u32, end: u32 },
    #[error("{call}: `{name}` cannot be set: {reason}")]
    NotSettable {
        call: &'static str,
        name: String,
        reason: &'static str,
    },
    #[error("{call} is not allowed {phase}: {expected}")]
    Phase {
        call: &'static str,
        phase: &'static str,
        expected: &'static str,
    },
    #[error("{call}: {what} has {given} values, expected {expected}")]
    Length {
        call: &'static str,
        what: &'static str,
        given: usize,
        expected: usize,
    },
    #[error("fmi2DoStep: the communication point {given} s is not the FMU's time {time} s")]
    CommunicationPoint { given: f64, time: f64 },
    #[error("{call}: {what} is not supported by this FMU")]
    Unsupported {
        call: &'static str,
        what: &'static str,
    },
    /// The integrator or the event logic failed; the time reached is in the message.
    #[error("{call} at t = {t} s: {source}")]
    Solve {
        call: &'static str,
        t: f64,
        #[source]
        source: SolveError,
    },
}

impl From<SimError> for FmuError {
    fn from(e: SimError) -> Self {
        FmuError::Model(Box::new(e))
    }
}
