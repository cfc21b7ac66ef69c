//! What can be wrong with a component definition, in its author's terms:
//! the JSON path (with the file), the equation as written, the name or term.

use kirchhoff_netlist::{DimError, Dimension};

fn hint(s: &Option<String>) -> String {
    match s {
        Some(s) => format!(" (did you mean `{s}`?)"),
        None => String::new(),
    }
}

/// A problem with a definition, found when the library is built from it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DefinitionError {
    #[error("{path}: unknown name `{name}` in equation `{equation}`: not a parameter, variable or port variable of `{type_name}`{}", hint(.suggestion))]
    UnknownName {
        path: String,
        type_name: String,
        equation: String,
        name: String,
        suggestion: Option<String>,
    },

    #[error("{path}: `{type_name}` has {equations} equations for {unknowns} unknowns ({names}); a component needs one equation per internal variable, per physical port (its through variable) and per signal output")]
    Unbalanced {
        path: String,
        type_name: String,
        equations: usize,
        unknowns: usize,
        names: String,
    },

    #[error("{path}: in equation `{equation}`, the term `{term}` has dimension {found} but `{reference}` has {expected}")]
    DimensionMismatch {
        path: String,
        equation: String,
        term: String,
        found: Dimension,
        reference: String,
        expected: Dimension,
    },

    #[error("{path}: in equation `{equation}`, the term `{term}`: {source}")]
    TermDimension {
        path: String,
        equation: String,
        term: String,
        source: DimError,
    },

    #[error("{path}: in equation `{equation}`, `der({argument})` is the derivative of a constant: parameters do not change during a run (differentiate a variable)")]
    DerOfParameter {
        path: String,
        equation: String,
        argument: String,
    },

    #[error("{path}: `{target}` in `{equation}` is not an internal variable of `{type_name}` (reinit sets a variable that is a state)")]
    ReinitTarget {
        path: String,
        type_name: String,
        equation: String,
        target: String,
    },

    #[error("{path}: definitions extend each other in a cycle: {}", .chain.join(" -> "))]
    ExtendsCycle { path: String, chain: Vec<String> },

    #[error("{path}: `{base}` is not a component type that can be extended{}", hint(.suggestion))]
    UnknownBase {
        path: String,
        base: String,
        suggestion: Option<String>,
    },

    #[error("{path}: `{type_name}` is a type of the built-in library; give the definition another name (e.g. `user.{}`)", .type_name.rsplit('.').next().unwrap_or(""))]
    ShadowsLibrary { path: String, type_name: String },

    #[error("{path}: {what} `{name}` is already declared by the base `{base}`")]
    Redeclared {
        path: String,
        what: &'static str,
        name: String,
        base: String,
    },
}

impl DefinitionError {
    /// The JSON location the error is about.
    pub fn path(&self) -> &str {
        use DefinitionError::*;
        match self {
            UnknownName { path, .. }
            | Unbalanced { path, .. }
            | DimensionMismatch { path, .. }
            | TermDimension { path, .. }
            | DerOfParameter { path, .. }
            | ReinitTarget { path, .. }
            | ExtendsCycle { path, .. }
            | UnknownBase { path, .. }
            | ShadowsLibrary { path, .. }
            | Redeclared { path, .. } => path,
        }
    }
}
