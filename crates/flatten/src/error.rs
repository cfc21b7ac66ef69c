//! Errors of flattening, in the user's terms: the JSON location, the
//! component, the port, what was found and what was expected.

use kirchhoff_components::ComponentError;
use kirchhoff_netlist::NetlistError;

#[derive(Debug, thiserror::Error)]
pub enum FlattenError {
    #[error(transparent)]
    Netlist(#[from] NetlistError),

    #[error(transparent)]
    Definition(#[from] kirchhoff_components::DefinitionError),

    #[error("{path}: `{type_name}` is a partial model, a base for `extends` in a component definition; it cannot be used as a component")]
    PartialType { path: String, type_name: String },

    #[error("{path}: {name} = {value} is outside its physical domain: it must be {bounds}")]
    OutOfDomain {
        path: String,
        name: String,
        value: f64,
        bounds: String,
    },

    #[error("{path}: unknown component type `{type_name}`{suggestion}")]
    UnknownType {
        path: String,
        type_name: String,
        suggestion: String,
    },

    #[error("{path}: component `{component}` ({type_name}) has no parameter `{param}`; its parameters are: {available}")]
    UnknownParam {
        path: String,
        component: String,
        type_name: String,
        param: String,
        available: String,
    },

    #[error("{path}: component `{component}` ({type_name}) needs parameter `{param}` ({doc})")]
    MissingParam {
        path: String,
        component: String,
        type_name: String,
        param: String,
        doc: String,
    },

    #[error("{path}: expected {expected}, found {found}")]
    ParamValue {
        path: String,
        expected: String,
        found: String,
    },

    #[error("{path}: component `{component}`: {source}")]
    Component {
        path: String,
        component: String,
        source: ComponentError,
    },

    #[error("{path}: component `{component}` ({type_name}) has no port `{port}`; its ports are: {available}")]
    UnknownPort {
        path: String,
        component: String,
        type_name: String,
        port: String,
        available: String,
    },

    #[error("{path}: `{port_a}` is a {domain_a} port but `{port_b}` is a {domain_b} port; one connection joins ports of one domain")]
    MixedDomains {
        path: String,
        port_a: String,
        domain_a: String,
        port_b: String,
        domain_b: String,
    },

    #[error(
        "{path}: signal outputs {outputs} drive the same inputs; a signal has exactly one source"
    )]
    SignalDrivers { path: String, outputs: String },

    #[error("{path}: signal inputs {inputs} are connected together but no output drives them")]
    NoSignalDriver { path: String, inputs: String },

    #[error(
        "{path}: signal input `{component}.{port}` is not connected; connect an output to it{hint}"
    )]
    UnconnectedInput {
        path: String,
        component: String,
        port: String,
        hint: String,
    },

    #[error("{path}: component `{component}` ({type_name}) has no variable `{var}` to initialise; its variables are: {available}")]
    UnknownInitVar {
        path: String,
        component: String,
        type_name: String,
        var: String,
        available: String,
    },

    #[error("{path}: cannot give a start value to `{var}`: {reason}")]
    InitNotState {
        path: String,
        var: String,
        reason: String,
    },

    #[error("{path}: `{name}` is not a variable of the model{suggestion}")]
    UnknownOutput {
        path: String,
        name: String,
        suggestion: String,
    },

    #[error("parameter `{name}`: {message}")]
    ParamEval { name: String, message: String },

    #[error("{path}: no such parameter (component parameters are `component.param`; model parameters: {known})")]
    UnknownOverride {
        path: String,
        name: String,
        known: String,
    },

    /// An override (`--set`, `sweep --param`, an `--input`) of a parameter
    /// whose number a component used to build its equations (`Scope::value`).
    #[error("{flag}: `{name}` is fixed when the model is flattened: a component built its equations from its number, and they would not follow a new value; to change it, edit the netlist or make a variant that `extends` the model and sets it")]
    StructuralOverride { flag: String, name: String },

    #[error(
        "{path}: the model is unbalanced: {equations} equations for {unknowns} unknowns.{}{}",
        fmt_list(
            "\n  equations with no unknown left to determine (over-constrained)",
            excess
        ),
        fmt_list(
            "\n  variables no equation determines (under-constrained)",
            undetermined
        )
    )]
    Unbalanced {
        path: String,
        equations: usize,
        unknowns: usize,
        excess: Vec<String>,
        undetermined: Vec<String>,
    },

    #[error(
        "{path}: the model is structurally singular: {}{}\n  hint: {hint}",
        fmt_list("\n  these equations compete for the same unknowns", equations),
        fmt_list("\n  these variables are left undetermined", variables)
    )]
    Singular {
        path: String,
        equations: Vec<String>,
        variables: Vec<String>,
        hint: String,
    },

    #[error("{path}: {origin}: the equation {equation} reduces to {reduced} = 0, which {why} (over-constrained: {hint})")]
    Contradiction {
        path: String,
        origin: String,
        equation: String,
        reduced: String,
        why: String,
        hint: String,
    },
}

fn fmt_list(title: &str, items: &[String]) -> String {
    if items.is_empty() {
        return String::new();
    }
    let mut s = format!("{title}:");
    for i in items.iter().take(12) {
        s.push_str("\n    ");
        s.push_str(i);
    }
    if items.len() > 12 {
        s.push_str(&format!("\n    … and {} more", items.len() - 12));
    }
    s
}

impl FlattenError {
    /// The JSON location of the problem, when it has one.
    pub fn path(&self) -> Option<String> {
        use FlattenError::*;
        match self {
            UnknownType { path, .. }
            | PartialType { path, .. }
            | OutOfDomain { path, .. }
            | UnknownParam { path, .. }
            | MissingParam { path, .. }
            | ParamValue { path, .. }
            | Component { path, .. }
            | UnknownPort { path, .. }
            | MixedDomains { path, .. }
            | SignalDrivers { path, .. }
            | NoSignalDriver { path, .. }
            | UnconnectedInput { path, .. }
            | UnknownInitVar { path, .. }
            | InitNotState { path, .. }
            | UnknownOutput { path, .. }
            | UnknownOverride { path, .. }
            | Unbalanced { path, .. }
            | Singular { path, .. }
            | Contradiction { path, .. } => Some(path.clone()),
            StructuralOverride { flag, .. } => Some(flag.clone()),
            Netlist(e) => Some(e.path()),
            Definition(e) => Some(e.path().to_string()),
            ParamEval { .. } => None,
        }
    }
}
