//! # kirchhoff-cli — the `kirchhoff` command
//!
//! Pipeline position: the last stage. It drives the pipeline (load →
//! flatten → analyse → report) for the command-line contract of
//! docs/spec/cli.md and maps every failure to its exit status:
//! 1 invalid model or input, 2 usage, 3 numerical failure. Nothing else in
//! the workspace depends on it.
// Errors carry their location and what was expected in the user's terms; they
// are built once, on the way out, so their size does not matter.
#![allow(clippy::result_large_err)]

pub mod diagram;
pub mod display;
pub mod flags;
pub mod fmu;
pub mod fuzz_entry;
mod library;
pub mod linear;
pub mod orbit;
mod output;
mod plot;
pub mod post;
pub mod report;
pub mod simulate;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use kirchhoff_flatten::{Dae, FlattenError};
use kirchhoff_netlist::{Model, NetlistError};

pub use kirchhoff_sim::equations_text;
use kirchhoff_sim::{Origin, Setting, SimError};

/// Everything that ends a command unsuccessfully.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error("{0}")]
    Netlist(#[from] NetlistError),
    #[error("{0}")]
    Flatten(#[from] FlattenError),
    #[error("{flag}: {message}")]
    Flag { flag: String, message: String },
    #[error("{path}: {message}")]
    Io { path: String, message: String },
    #[error("numerical failure: {0}")]
    Numerical(#[from] kirchhoff_solve::SolveError),
    #[error("numerical failure at t = {t}: {message}")]
    NonFinite { t: f64, message: String },
    /// Ctrl-C during a sweep: the finished points were written.
    #[error("interrupted: {done} of {total} sweep points done{}", .written.as_ref().map(|w| format!("; the finished points are in {w}")).unwrap_or_default())]
    Interrupted {
        done: usize,
        total: usize,
        written: Option<String>,
    },
    #[error("{flag}: {source}")]
    Analysis {
        flag: String,
        source: kirchhoff_analysis::AnalysisError,
    },
    #[error("{path}: no column `{name}`; the file has: {available}")]
    UnknownColumn {
        path: String,
        name: String,
        available: String,
    },
    #[error("{path}: {location}: {message}")]
    ResultFormat {
        path: String,
        location: String,
        message: String,
    },
    #[error("--window {start:e}:{end:e} lies outside the data ({t_first:e} s to {t_last:e} s)")]
    WindowOutsideData {
        start: f64,
        end: f64,
        t_first: f64,
        t_last: f64,
    },
    #[error("{what}: {got} samples, at least {need} needed")]
    TooFewSamples {
        what: String,
        got: usize,
        need: usize,
    },
    #[error("{flag} does not apply to --method {method}")]
    FlagNotApplicable { flag: String, method: String },
    #[error("numerical failure: {what} overflowed to a non-finite value")]
    NonFiniteOutput { what: String },
    /// A run failed after writing the rows it had computed (issue 18.14): the failure, then
    /// where its partial result went.
    #[error("{source}\nnote: {note}")]
    Partial { source: Box<CliError>, note: String },
    /// No point of a sweep could be computed.
    #[error("numerical failure: all {points} sweep points failed; the first: {first}")]
    SweepFailed { points: usize, first: String },
    /// A run left a component's physical domain (the library's message, with the time).
    #[error("{message}")]
    PhysicalLimit { message: String },
    /// Standard output was closed by its reader (`| head`): the command stops quietly.
    #[error("standard output closed")]
    OutputClosed,
    /// `kirchhoff fmu` (the model's own errors are mapped as every command maps them).
    #[error("{0}")]
    Fmu(kirchhoff_fmu::FmuError),
}

/// The command line names a setting by its flag.
fn flag_of(origin: Origin) -> String {
    match origin {
        Origin::Model(path) => path,
        Origin::Given(s) => match s {
            Setting::TEnd => "--t-end",
            Setting::OutputInterval => "--output-interval",
            Setting::Rtol => "--rtol",
            Setting::Atol => "--atol",
            Setting::Solver => "--solver",
            Setting::Initial => "--initial",
            Setting::Outputs => "--vars",
        }
        .to_string(),
    }
}

impl From<SimError> for CliError {
    /// The library's errors in the command line's terms (flags for settings, `--set NAME`
    /// for overrides); the messages are the ones the command has always printed.
    fn from(e: SimError) -> Self {
        match e {
            SimError::Netlist(e) => CliError::Netlist(e),
            SimError::Flatten(e) => CliError::Flatten(e),
            SimError::Setting { origin, message } => CliError::Flag {
                flag: flag_of(origin),
                message,
            },
            SimError::NoEndTime => CliError::Flag {
                flag: "--t-end".into(),
                message: "the model has no experiment.t_end; give --t-end".into(),
            },
            SimError::UnknownOutput {
                origin,
                name,
                suggestion,
            } => CliError::Flatten(FlattenError::UnknownOutput {
                path: flag_of(origin),
                name,
                suggestion,
            }),
            SimError::NotComputable { name } => CliError::Flag {
                flag: "--vars".into(),
                message: format!("`{name}` cannot be computed"),
            },
            SimError::UnknownParameter { name, known } => {
                CliError::Flatten(FlattenError::UnknownOverride {
                    path: format!("--set {name}"),
                    name,
                    known,
                })
            }
            SimError::StructuralParameter { name } => {
                CliError::Flatten(FlattenError::StructuralOverride {
                    flag: format!("--set {name}"),
                    name,
                })
            }
            SimError::OverrideValue { name, message } => CliError::Flag {
                flag: format!("--set {name}"),
                message,
            },
            SimError::InitialEquilibrium { source } => CliError::Analysis {
                flag: "--initial equilibrium".into(),
                source,
            },
            SimError::Solve { source, .. } => CliError::Numerical(source),
            SimError::NonFinite { t, message, .. } => CliError::NonFinite { t, message },
            e @ SimError::PhysicalLimit { .. } => CliError::PhysicalLimit {
                message: e.to_string(),
            },
            SimError::Interrupted { t, .. } => {
                CliError::Numerical(kirchhoff_solve::SolveError::Interrupted { t })
            }
        }
    }
}

impl CliError {
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Partial { source, .. } => source.exit_code(),
            CliError::Numerical(_)
            | CliError::NonFinite { .. }
            | CliError::Analysis { .. }
            | CliError::NonFiniteOutput { .. }
            | CliError::PhysicalLimit { .. }
            | CliError::SweepFailed { .. } => 3,
            CliError::FlagNotApplicable { .. } => 2,
            // 128 + SIGINT, as a shell reports a process ended by Ctrl-C
            CliError::Interrupted { .. } => 130,
            _ => 1,
        }
    }

    /// The JSON location (or flag) the error is about, for `check --json`.
    pub fn path(&self) -> String {
        match self {
            CliError::Partial { source, .. } => source.path(),
            CliError::Flatten(e) => e.path().unwrap_or_default(),
            CliError::Netlist(e) => e.path().to_string(),
            CliError::Flag { flag, .. } => flag.clone(),
            CliError::Io { path, .. } => path.clone(),
            CliError::UnknownColumn { path, .. } | CliError::ResultFormat { path, .. } => {
                path.clone()
            }
            CliError::WindowOutsideData { .. } => "--window".into(),
            CliError::FlagNotApplicable { flag, .. } => flag.clone(),
            _ => String::new(),
        }
    }
}

#[derive(Parser, Debug)]
#[command(
    name = "kirchhoff",
    version,
    about = "Equation-based acausal modelling of coupled mechanical-hydraulic systems"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Load, validate and flatten a model; report its size.
    Check {
        model: PathBuf,
        /// Machine-readable report.
        #[arg(long)]
        json: bool,
    },
    /// Print the flattened (raw) and the simplified system.
    Equations {
        model: PathBuf,
        /// Only the raw system, as the components emitted it.
        #[arg(long)]
        raw: bool,
    },
    /// Integrate the model in time and write the results.
    Simulate(simulate::SimulateArgs),
    /// Find the static equilibrium (all derivatives zero).
    Equilibrium {
        model: PathBuf,
        /// Time at which sources are evaluated.
        #[arg(long, allow_hyphen_values = true)]
        t: Option<String>,
        /// Start Newton from the transient's state (and discrete state) at this time instead
        /// of the start values; sources are then evaluated there unless --t is given.
        #[arg(long, allow_hyphen_values = true)]
        from_time: Option<String>,
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
        #[arg(long)]
        json: bool,
    },
    /// Linearise at an operating point and list the modes.
    Modes {
        model: PathBuf,
        /// The operating point: `equilibrium` (default).
        #[arg(long)]
        at: Option<String>,
        /// Take the operating point at this time of a transient instead.
        #[arg(long, allow_hyphen_values = true)]
        at_time: Option<String>,
        /// With `--at equilibrium`: start its Newton iteration from the transient's state at
        /// this time (as `equilibrium --from-time`).
        #[arg(long, allow_hyphen_values = true)]
        from_time: Option<String>,
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
        /// Only modes up to this frequency.
        #[arg(long, value_parser = flags::finite)]
        max_freq: Option<f64>,
        /// Only oscillatory modes: hide real eigenvalues and those at round-off size
        /// (rigid-body and free coordinates).
        #[arg(long)]
        oscillatory: bool,
        #[arg(long)]
        json: bool,
    },
    /// The linear model at the equilibrium (descriptor form and state space) as JSON.
    Linearize(linear::LinearizeArgs),
    /// Frequency response from a parameter (input) to a variable (output) at the equilibrium.
    Freqresp(linear::FreqrespArgs),
    /// Sweep one or two parameters: modes at each point's equilibrium.
    Sweep(linear::SweepArgs),
    /// A periodic orbit (limit cycle) by shooting: period, Floquet multipliers, one period.
    Orbit(orbit::OrbitArgs),
    /// List the component library, or describe one component.
    Library {
        /// A component type such as translational.Mass.
        #[arg(value_name = "TYPE")]
        type_name: Option<String>,
        #[arg(long)]
        json: bool,
        /// Write the markdown reference pages into this folder.
        #[arg(long, value_name = "DIR")]
        markdown: Option<PathBuf>,
        /// Also list the component definitions of this file: a definition
        /// file, or a netlist (its `library`, `definitions` and definition types).
        #[arg(long = "with", value_name = "FILE")]
        with: Vec<PathBuf>,
    },
    /// Spectrum of result columns: FFT, STFT spectrogram or Morlet wavelet scalogram.
    Spectrum(post::SpectrumArgs),
    /// Mean, min, max, peak-to-peak, RMS and std of result columns over a time window.
    Metrics(post::MetricsArgs),
    /// Draw the netlist as a schematic (SVG or PNG).
    Diagram(diagram::DiagramArgs),
    /// Write one self-contained HTML report: diagram, parameters, check, plots, modes, sweep.
    Report(report::ReportArgs),
    /// Export the model as an FMU (FMI 2.0, Model Exchange and Co-Simulation).
    Fmu(fmu::FmuArgs),
}

/// Run the command line; the exit status follows the contract.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    let json = matches!(cli.command, Command::Check { json: true, .. });
    // (equilibrium --json prints its own failure object on standard output)
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        // the reader has what it wanted (`kirchhoff simulate … | head`): no message, success
        Err(CliError::OutputClosed) => ExitCode::SUCCESS,
        Err(e) => {
            if json {
                let report = serde_json::json!({"ok": false, "errors": [{"path": e.path(), "message": e.to_string()}]});
                let _ = crate::output::outln!("{report}");
            } else {
                eprintln!("error: {e}");
            }
            ExitCode::from(e.exit_code())
        }
    }
}

pub fn load(path: &Path) -> Result<(Model, Dae), CliError> {
    Ok(kirchhoff_sim::load(path)?)
}

pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Check { model, json } => {
            let (m, dae) = load(&model)?;
            let report = kirchhoff_sim::check(&m, &dae)?;
            if json {
                crate::output::outln!("{}", report.to_json())?;
            } else {
                let r = &report;
                crate::output::outln!(
                    "{}: ok — {} components; {} raw equations, {} aliases eliminated; {} states, {} algebraic unknowns, index {}; {} event conditions",
                    m.name, r.components, r.raw_equations, r.aliases_eliminated, r.states, r.algebraics, r.index, r.events
                )?;
            }
            Ok(())
        }
        Command::Equations { model, raw } => {
            let (_, dae) = load(&model)?;
            crate::output::out!("{}", equations_text(&dae, raw))?;
            Ok(())
        }
        Command::Simulate(args) => simulate::command(args),
        Command::Library {
            type_name,
            json,
            markdown,
            with,
        } => library::command(type_name, json, markdown, &with),
        Command::Sweep(args) => linear::sweep_command(args),
        Command::Orbit(args) => orbit::command(args),
        Command::Spectrum(args) => post::spectrum_command(args),
        Command::Metrics(args) => post::metrics_command(args),
        Command::Diagram(args) => diagram::command(args),
        Command::Report(args) => report::command(args),
        Command::Fmu(args) => fmu::command(args),
        Command::Freqresp(args) => linear::freqresp_command(args),
        Command::Linearize(args) => linear::linearize_command(args),
        Command::Equilibrium {
            model,
            t,
            from_time,
            set,
            json,
        } => linear::equilibrium_command(&model, t, from_time, &set, json),
        Command::Modes {
            model,
            at,
            at_time,
            from_time,
            set,
            max_freq,
            oscillatory,
            json,
        } => {
            let shown = linear::ModeFilter {
                max_freq,
                oscillatory,
            };
            linear::modes_command(&model, at, at_time, from_time, &set, shown, json)
        }
    }
}
