//! What ends a simulation request unsuccessfully, in the user's terms.

use std::fmt;

use kirchhoff_analysis::AnalysisError;
use kirchhoff_flatten::FlattenError;
use kirchhoff_netlist::NetlistError;
use kirchhoff_solve::SolveError;

use crate::SimResult;

/// A setting of a [`crate::SimRequest`]. Each shell names it its own way in messages (the CLI
/// as a flag, `--t-end`; Python as a keyword, `t_end`); [`Setting::name`] is the neutral name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Setting {
    TEnd,
    OutputInterval,
    Rtol,
    Atol,
    Solver,
    Initial,
    Outputs,
}

impl Setting {
    /// The setting's name as a field of [`crate::SimRequest`] (and a Python keyword).
    pub fn name(self) -> &'static str {
        match self {
            Setting::TEnd => "t_end",
            Setting::OutputInterval => "output_interval",
            Setting::Rtol => "rtol",
            Setting::Atol => "atol",
            Setting::Solver => "solver",
            Setting::Initial => "initial",
            Setting::Outputs => "outputs",
        }
    }
}

/// Where a value that failed came from: the request itself, or the model (its JSON path,
/// e.g. `experiment.t_end` or `outputs[2]`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Origin {
    Given(Setting),
    Model(String),
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Origin::Given(s) => f.write_str(s.name()),
            Origin::Model(path) => f.write_str(path),
        }
    }
}

/// Everything that ends a simulation request unsuccessfully.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The netlist is invalid (its JSON path is in the error).
    #[error("{0}")]
    Netlist(#[from] NetlistError),
    /// The model cannot be flattened (the equations or variables are named in the error).
    #[error("{0}")]
    Flatten(#[from] FlattenError),
    /// A setting is out of range or does not apply to this model.
    #[error("{origin}: {message}")]
    Setting { origin: Origin, message: String },
    /// Neither the request nor the model's experiment gives an end time.
    #[error("t_end: the model has no experiment.t_end; give t_end")]
    NoEndTime,
    /// A requested output is not a variable of the model.
    #[error("{origin}: `{name}` is not a variable of the model{suggestion}")]
    UnknownOutput {
        origin: Origin,
        name: String,
        /// ` (did you mean [...]?)`, or empty.
        suggestion: String,
    },
    /// A requested output is a variable but has no expression over the solver's unknowns.
    #[error("outputs: `{name}` cannot be computed")]
    NotComputable { name: String },
    /// An override names no parameter of the model.
    #[error("set {name}: no such parameter (component parameters are `component.param`; model parameters: {known})")]
    UnknownParameter { name: String, known: String },
    /// An override of a parameter the equations were built from (see
    /// [`FlattenError::StructuralOverride`]).
    #[error("set {name}: `{name}` is fixed when the model is flattened; to change it, edit the netlist or make a variant that `extends` the model and sets it")]
    StructuralParameter { name: String },
    /// An override's value is not a number, a quantity of the parameter's dimension, or an
    /// expression of the model's parameters.
    #[error("set {name}: {message}")]
    OverrideValue { name: String, message: String },
    /// `initial: equilibrium` asked for a start at the static equilibrium, and there is none.
    #[error("initial equilibrium: {source}")]
    InitialEquilibrium { source: AnalysisError },
    /// The integrator, the consistent initialisation or the event iteration failed.
    #[error("numerical failure: {source}")]
    Solve {
        source: SolveError,
        /// The time the run had reached, where the solver says.
        t: Option<f64>,
        /// The output rows computed before the failure (up to the last accepted step; none
        /// when the run failed before its first step).
        partial: Box<SimResult>,
    },
    /// An output became infinite or NaN.
    #[error("numerical failure at t = {t}: {message}")]
    NonFinite {
        t: f64,
        message: String,
        /// The rows before the one that was not finite.
        partial: Box<SimResult>,
    },
    /// The run left a component's physical domain (a negative liquid volume, an absolute
    /// pressure below zero): the model no longer describes what it stands for.
    #[error("numerical failure at t = {t}: the model left its physical domain: {component}: {quantity} = {value:e} < 0{}", since.map(|s| format!(" (it was ≥ 0 at t = {s})")).unwrap_or_default())]
    PhysicalLimit {
        t: f64,
        /// The last output row where the limit held.
        since: Option<f64>,
        component: String,
        quantity: String,
        value: f64,
        /// The rows up to the last one within the limits.
        partial: Box<SimResult>,
    },
    /// The run was interrupted (its interrupt flag was set) at time `t`.
    #[error("interrupted at t = {t}")]
    Interrupted { t: f64, partial: Box<SimResult> },
}

impl SimError {
    /// The command-line exit status the contract gives this failure: 1 bad input, 3
    /// numerical failure, 130 interrupted.
    pub fn exit_code(&self) -> u8 {
        match self {
            SimError::InitialEquilibrium { .. }
            | SimError::Solve { .. }
            | SimError::NonFinite { .. }
            | SimError::PhysicalLimit { .. } => 3,
            SimError::Interrupted { .. } => 130,
            _ => 1,
        }
    }

    /// The time a numerical failure or interruption happened at, where it is known.
    pub fn time(&self) -> Option<f64> {
        match self {
            SimError::Solve { t, .. } => *t,
            SimError::NonFinite { t, .. }
            | SimError::PhysicalLimit { t, .. }
            | SimError::Interrupted { t, .. } => Some(*t),
            _ => None,
        }
    }

    /// The rows computed before a numerical failure or interruption.
    pub fn partial(&self) -> Option<&SimResult> {
        match self {
            SimError::Solve { partial, .. }
            | SimError::NonFinite { partial, .. }
            | SimError::PhysicalLimit { partial, .. }
            | SimError::Interrupted { partial, .. } => Some(partial),
            _ => None,
        }
    }
}

/// The time a solver error names, if any.
pub(crate) fn solve_error_time(e: &SolveError) -> Option<f64> {
    match e {
        SolveError::InitialNewton { t, .. }
        | SolveError::StepFailed { t, .. }
        | SolveError::TooManySteps { t, .. }
        | SolveError::NonFinite { t, .. }
        | SolveError::Chattering { t, .. }
        | SolveError::SlidingMode { t, .. }
        | SolveError::Interpolation { t, .. }
        | SolveError::Interrupted { t } => Some(*t),
        SolveError::Event(e) => Some(e.t),
        _ => None,
    }
}
