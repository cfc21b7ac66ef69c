//! The library's errors as Python exceptions, with their location as attributes.
//!
//! `KirchhoffError` is the base; `NetlistError` (the model file or JSON is invalid),
//! `ModelError` (it cannot be flattened or a name in a call is not in the model),
//! `SettingError` (a keyword argument is out of range) and `NumericalError` (a solve
//! failed: `time`, the rows computed so far in `partial`). Every exception has `path`
//! (the JSON path or keyword), `component` (where one is named) and `time` (for numerical
//! failures), `None` where not applicable.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

use kirchhoff_analysis::AnalysisError;
use kirchhoff_flatten::FlattenError;
use kirchhoff_netlist::NetlistError as NetlistFailure;
use kirchhoff_sim::{Origin, SimError};

create_exception!(
    _native,
    KirchhoffError,
    PyException,
    "Base of every Kirchhoff error."
);
create_exception!(
    _native,
    NetlistError,
    KirchhoffError,
    "The netlist is invalid; `path` is its JSON path."
);
create_exception!(
    _native,
    ModelError,
    KirchhoffError,
    "The model cannot be flattened, or a name given is not in it; `path` and `component` say where."
);
create_exception!(
    _native,
    SettingError,
    KirchhoffError,
    "A keyword argument is out of range or does not apply; `path` names it (or the model's JSON path it came from)."
);
create_exception!(
    _native,
    NumericalError,
    KirchhoffError,
    "A numerical solve failed; `time` is where (None when unknown), `partial` the result computed before it."
);

/// The kinds of exception, chosen by the shell for each error.
#[derive(Clone, Copy)]
pub enum Kind {
    Netlist,
    Model,
    Setting,
    Numerical,
}

/// An error on its way to Python: the kind, the message and the attributes.
pub struct PyKhError {
    pub kind: Kind,
    pub message: String,
    pub path: Option<String>,
    pub component: Option<String>,
    pub time: Option<f64>,
    /// The partial result of a failed run (converted by the caller).
    pub partial: Option<Box<kirchhoff_sim::SimResult>>,
    /// Ctrl-C: raised as KeyboardInterrupt.
    pub interrupted: bool,
}

impl PyKhError {
    pub fn new(kind: Kind, message: impl Into<String>) -> Self {
        Self {
            kind,
            message: message.into(),
            path: None,
            component: None,
            time: None,
            partial: None,
            interrupted: false,
        }
    }

    pub fn at(mut self, path: impl Into<String>) -> Self {
        self.path = Some(path.into());
        self
    }

    /// The component of a parameter `component.param` (none for a model parameter).
    pub fn in_component(mut self, param: &str) -> Self {
        self.component = param.rsplit_once('.').map(|(c, _)| c.to_string());
        self
    }

    /// The Python exception, its attributes set.
    pub fn into_pyerr(self, py: Python<'_>) -> PyErr {
        if self.interrupted {
            return pyo3::exceptions::PyKeyboardInterrupt::new_err(self.message);
        }
        let err = match self.kind {
            Kind::Netlist => NetlistError::new_err(self.message),
            Kind::Model => ModelError::new_err(self.message),
            Kind::Setting => SettingError::new_err(self.message),
            Kind::Numerical => NumericalError::new_err(self.message),
        };
        let value = err.value(py);
        let partial = self
            .partial
            .map(|r| crate::convert::result_dict(py, *r))
            .transpose();
        // attributes are best effort: an exception without them is still the right one
        let _ = value.setattr("path", self.path);
        let _ = value.setattr("component", self.component);
        let _ = value.setattr("time", self.time);
        let _ = value.setattr("partial", partial.ok().flatten());
        err
    }
}

/// The component a JSON path points into (`components.NAME...` or `components[NAME]`).
fn component_of(path: &str) -> Option<String> {
    let rest = path.split_once("components")?.1;
    let rest = rest.trim_start_matches(['.', '[', '"']);
    let end = rest.find(['.', ']', '"', ':', ' ']).unwrap_or(rest.len());
    (end > 0).then(|| rest[..end].to_string())
}

impl From<NetlistFailure> for PyKhError {
    fn from(e: NetlistFailure) -> Self {
        let path = e.path();
        PyKhError {
            component: component_of(&path),
            ..PyKhError::new(Kind::Netlist, e.to_string()).at(path)
        }
    }
}

impl From<FlattenError> for PyKhError {
    fn from(e: FlattenError) -> Self {
        if let FlattenError::Netlist(n) = e {
            return n.into();
        }
        let path = e.path();
        PyKhError {
            component: path.as_deref().and_then(component_of),
            path,
            ..PyKhError::new(Kind::Model, e.to_string())
        }
    }
}

/// An analysis failure; `what` names the step (`equilibrium`, `modes`).
pub fn analysis(what: &str, e: AnalysisError) -> PyKhError {
    PyKhError::new(Kind::Numerical, format!("{what}: {e}")).at(what)
}

impl From<SimError> for PyKhError {
    fn from(e: SimError) -> Self {
        let message = e.to_string();
        let time = e.time();
        match e {
            SimError::Netlist(n) => n.into(),
            SimError::Flatten(f) => f.into(),
            // a bad value in the model's experiment is the netlist's fault
            SimError::Setting {
                origin: Origin::Model(path),
                ..
            } => PyKhError::new(Kind::Netlist, message).at(path),
            SimError::Setting { origin, .. } => {
                PyKhError::new(Kind::Setting, message).at(origin.to_string())
            }
            SimError::UnknownOutput { origin, .. } => {
                PyKhError::new(Kind::Model, message).at(origin.to_string())
            }
            SimError::NoEndTime => PyKhError::new(Kind::Setting, message).at("t_end"),
            SimError::NotComputable { .. } => PyKhError::new(Kind::Model, message).at("outputs"),
            SimError::UnknownParameter { name, .. } => PyKhError::new(Kind::Model, message)
                .at(format!("set[{name:?}]"))
                .in_component(&name),
            SimError::StructuralParameter { name } | SimError::OverrideValue { name, .. } => {
                PyKhError::new(Kind::Setting, message)
                    .at(format!("set[{name:?}]"))
                    .in_component(&name)
            }
            SimError::InitialEquilibrium { source } => analysis("initial equilibrium", source),
            SimError::Solve { partial, .. } | SimError::NonFinite { partial, .. } => PyKhError {
                time,
                partial: Some(partial),
                ..PyKhError::new(Kind::Numerical, message)
            },
            SimError::PhysicalLimit {
                partial, component, ..
            } => PyKhError {
                time,
                partial: Some(partial),
                component: Some(component),
                ..PyKhError::new(Kind::Numerical, message)
            },
            SimError::Interrupted { partial, .. } => PyKhError {
                time,
                partial: Some(partial),
                interrupted: true,
                ..PyKhError::new(Kind::Numerical, message)
            },
        }
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let types = [
        ("KirchhoffError", py.get_type::<KirchhoffError>()),
        ("NetlistError", py.get_type::<NetlistError>()),
        ("ModelError", py.get_type::<ModelError>()),
        ("SettingError", py.get_type::<SettingError>()),
        ("NumericalError", py.get_type::<NumericalError>()),
    ];
    for (name, t) in types {
        // users meet them as `kirchhoff.NetlistError` (re-exported by the package)
        t.setattr("__module__", "kirchhoff")?;
        m.add(name, t)?;
    }
    Ok(())
}
