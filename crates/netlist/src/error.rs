//! The error type of netlist loading. Every variant names the JSON location
//! (`components.hose.params.length`, `connections[3][1]`; prefixed with the
//! file for content from another file: `models/parts/pad.json: components.k`).

use std::path::PathBuf;

use thiserror::Error;

use crate::expr::{DimError, EvalError, ExprError};
use crate::units::{Dimension, UnitError};

fn ticks(list: &[String]) -> String {
    if list.is_empty() {
        return "none".to_string();
    }
    let v: Vec<String> = list.iter().map(|s| format!("`{s}`")).collect();
    v.join(", ")
}

fn examples(d: &Dimension) -> String {
    ticks(&d.example_units())
}

fn found_text(f: &Option<String>) -> String {
    match f {
        Some(s) => format!("\"{s}\""),
        None => "nothing (add `\"format\": \"kirchhoff/1\"`)".to_string(),
    }
}

fn hint(s: &Option<String>) -> String {
    match s {
        Some(s) => format!(" (did you mean `{s}`?)"),
        None => String::new(),
    }
}

fn chain_text(c: &[String]) -> String {
    c.join(" -> ")
}

fn file_chain(c: &[PathBuf]) -> String {
    let v: Vec<String> = c.iter().map(|p| p.display().to_string()).collect();
    v.join(" -> ")
}

/// Everything that can be wrong with a netlist.
#[derive(Debug, Error)]
pub enum NetlistError {
    #[error("{}: cannot read the netlist: {source}", .file.display())]
    Io {
        file: PathBuf,
        source: std::io::Error,
    },

    /// `path` is the JSON location of the value at that position (empty at the top level).
    #[error("{}: invalid JSON at line {line}, column {column}{}: {message}", .file.display(), if .path.is_empty() { String::new() } else { format!(" (in `{}`)", .path) })]
    InvalidJson {
        file: PathBuf,
        line: usize,
        column: usize,
        path: String,
        message: String,
    },

    #[error("{path}: expected {expected}, found {found}")]
    WrongType {
        path: String,
        expected: &'static str,
        found: &'static str,
    },

    /// `path` is the location of the unknown key itself.
    #[error("{path}: unknown key `{key}` (allowed here: {})", ticks(.allowed))]
    UnknownKey {
        path: String,
        key: String,
        allowed: Vec<String>,
    },

    /// `path` is the object that lacks the key.
    #[error("{path}: missing required key `{key}`")]
    MissingKey { path: String, key: String },

    /// `path` is the location of the repeated key (`components.spring`).
    #[error("{path}: duplicate {what} `{name}` (each may appear only once)")]
    DuplicateKey {
        path: String,
        what: &'static str,
        name: String,
    },

    #[error("{path}: expected \"kirchhoff/1\", found {}", found_text(.found))]
    Format { path: String, found: Option<String> },

    #[error("{path}: invalid {what} name `{name}`: {rule}")]
    InvalidName {
        path: String,
        what: &'static str,
        name: String,
        rule: &'static str,
    },

    #[error("{path}: `{name}` is reserved (the time `t`, `pi` and function names cannot be parameter names)")]
    ReservedName { path: String, name: String },

    /// A string that starts with a number but whose unit does not parse.
    #[error("{path}: {source}")]
    UnparsableUnit { path: String, source: UnitError },

    #[error("{path}: unit `{unit}` has dimension {found}, expected {expected} (e.g. {})", examples(.expected))]
    DimensionMismatch {
        path: String,
        unit: String,
        found: Dimension,
        expected: Dimension,
    },

    #[error("{path}: `={text}` has dimension {found}, expected {expected} (e.g. {})", examples(.expected))]
    ExprDimensionMismatch {
        path: String,
        text: String,
        found: Dimension,
        expected: Dimension,
    },

    #[error("{path}: in `={text}`: {source}")]
    ExprDimension {
        path: String,
        text: String,
        source: DimError,
    },

    #[error("{path}: expected a quantity in {expected} (e.g. {}), found {found}", examples(.expected))]
    NotAQuantity {
        path: String,
        found: String,
        expected: Dimension,
    },

    #[error("{path}: invalid expression `={text}`: {source}")]
    ExprSyntax {
        path: String,
        text: String,
        source: ExprError,
    },

    #[error("{path}: unknown name `{name}` in `={text}`: neither a model parameter nor `<instance>.<parameter>`{}", hint(.suggestion))]
    UnknownName {
        path: String,
        name: String,
        text: String,
        suggestion: Option<String>,
    },

    #[error("{path}: the time `t` may appear only in component parameters (such as signal.Expression's `expr`), not here")]
    TimeNotAllowed { path: String },

    #[error("{path}: parameters depend on each other in a cycle: {}", chain_text(.chain))]
    ParameterCycle { path: String, chain: Vec<String> },

    #[error("{path}: a model parameter must be a number, a quantity, a boolean or an expression, found {found}")]
    NonScalarParameter { path: String, found: &'static str },

    /// A file named by `extends` or a super-component `type` cannot be read.
    #[error("{path}: cannot read `{}`: {source}", .file.display())]
    MissingFile {
        path: String,
        file: PathBuf,
        source: std::io::Error,
    },

    #[error("{path}: netlist files include each other in a cycle: {}", file_chain(.chain))]
    FileCycle { path: String, chain: Vec<PathBuf> },

    #[error(
        "{path}: files nest more than {limit} deep (`extends` bases, super-components and definition files, each inside the one before): `{}` would be level {}; outermost: `{}`",
        .file.display(), .limit + 1, .outermost.display()
    )]
    FilesTooDeep {
        path: String,
        file: PathBuf,
        outermost: PathBuf,
        limit: usize,
    },

    #[error("{path}: `{}` is used as a super-component but declares no `ports`", .file.display())]
    NoPorts { path: String, file: PathBuf },

    #[error("{path}: `{name}` is not a model parameter of super-component `{}` (its parameters: {})", .file.display(), ticks(.known))]
    UnknownSuperParam {
        path: String,
        name: String,
        file: PathBuf,
        known: Vec<String>,
    },

    #[error("{path}: super-component `{instance}` has no port `{port}` (its ports: {})", ticks(.known))]
    UnknownSuperPort {
        path: String,
        instance: String,
        port: String,
        known: Vec<String>,
    },

    #[error("{path}: no component `{instance}` (in `{reference}`){}", hint(.suggestion))]
    UnknownInstance {
        path: String,
        instance: String,
        reference: String,
        suggestion: Option<String>,
    },

    #[error("{path}: expected `<instance>.<port>`, found `{found}`")]
    BadPortRef { path: String, found: String },

    #[error("{path}: a connection needs at least 2 ports, found {count}")]
    ShortConnection { path: String, count: usize },

    #[error("{path}: the base netlist has no component `{name}` to remove")]
    RemoveUnknown { path: String, name: String },

    #[error("{path}: fluid `{name}` is also defined, differently, at {other}")]
    FluidClash {
        path: String,
        name: String,
        other: String,
    },

    #[error("{path}: expected one of {}, found `{found}`", ticks(.allowed))]
    InvalidChoice {
        path: String,
        found: String,
        allowed: Vec<String>,
    },

    #[error("{path}: expected {expected}, found {found}")]
    InvalidValue {
        path: String,
        found: String,
        expected: &'static str,
    },

    /// An override (`--set NAME=VALUE`) names nothing in the model.
    #[error("{name}: no model parameter `{name}` and no component parameter of that name to set{}", hint(.suggestion))]
    UnknownOverride {
        name: String,
        suggestion: Option<String>,
    },

    #[error("{path}: `{name}` has no value in the netlist (component defaults are known only to the component library), so it cannot be evaluated here")]
    UnresolvedReference { path: String, name: String },

    #[error("{path}: unknown port domain `{found}` (known: {})", ticks(.allowed))]
    UnknownDomain {
        path: String,
        found: String,
        allowed: Vec<String>,
    },

    #[error("{path}: invalid equation `{text}`: {source}")]
    EquationSyntax {
        path: String,
        text: String,
        source: ExprError,
    },

    #[error("{path}: {value} is outside the parameter's physical domain (it must be {bounds})")]
    OutOfDomain {
        path: String,
        value: f64,
        bounds: String,
    },

    #[error("{path}: component type `{type_name}` is also defined, differently, at {other}")]
    DefinitionClash {
        path: String,
        type_name: String,
        other: String,
    },

    #[error("{path}: evaluates to {value}")]
    NonFinite { path: String, value: f64 },

    #[error("{path}: cannot evaluate `={text}`: {source}")]
    Eval {
        path: String,
        text: String,
        source: EvalError,
    },
}

impl NetlistError {
    /// The location the error is about: a JSON path (with a file prefix for
    /// content from another file), a file for I/O and JSON syntax errors, or
    /// the override name.
    pub fn path(&self) -> String {
        use NetlistError::*;
        match self {
            Io { file, .. } => file.display().to_string(),
            InvalidJson { file, path, .. } if path.is_empty() => file.display().to_string(),
            InvalidJson { file, path, .. } => format!("{}: {path}", file.display()),
            UnknownOverride { name, .. } => name.clone(),
            WrongType { path, .. }
            | UnknownKey { path, .. }
            | MissingKey { path, .. }
            | DuplicateKey { path, .. }
            | Format { path, .. }
            | InvalidName { path, .. }
            | ReservedName { path, .. }
            | UnparsableUnit { path, .. }
            | DimensionMismatch { path, .. }
            | ExprDimensionMismatch { path, .. }
            | ExprDimension { path, .. }
            | NotAQuantity { path, .. }
            | ExprSyntax { path, .. }
            | UnknownName { path, .. }
            | TimeNotAllowed { path }
            | UnknownDomain { path, .. }
            | EquationSyntax { path, .. }
            | OutOfDomain { path, .. }
            | DefinitionClash { path, .. }
            | ParameterCycle { path, .. }
            | NonScalarParameter { path, .. }
            | MissingFile { path, .. }
            | FileCycle { path, .. }
            | FilesTooDeep { path, .. }
            | NoPorts { path, .. }
            | UnknownSuperParam { path, .. }
            | UnknownSuperPort { path, .. }
            | UnknownInstance { path, .. }
            | BadPortRef { path, .. }
            | ShortConnection { path, .. }
            | RemoveUnknown { path, .. }
            | FluidClash { path, .. }
            | InvalidChoice { path, .. }
            | InvalidValue { path, .. }
            | UnresolvedReference { path, .. }
            | NonFinite { path, .. }
            | Eval { path, .. } => path.clone(),
        }
    }

    /// The message without the leading location (for `{"path", "message"}`
    /// error reports).
    pub fn message(&self) -> String {
        let full = self.to_string();
        let prefix = format!("{}: ", self.path());
        match full.strip_prefix(&prefix) {
            Some(rest) => rest.to_string(),
            None => full,
        }
    }
}
