//! What a component declares: ports, parameters, variables.

use kirchhoff_symbolic::ExprId;

pub use kirchhoff_netlist::Bounds;

use crate::{Dimension, Scope};

/// Physical domain of a port; decides which variables it carries.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Hash)]
pub enum Domain {
    /// position `x` [m] (across), force `f` [N] (through)
    Translational,
    /// angle `phi` [rad] (across), torque `tau` [N·m] (through)
    Rotational,
    /// pressure `p` [Pa gauge] (across), volume flow `q` [m³/s] (through)
    Hydraulic,
    /// a causal real value
    Signal(Causality),
    /// a generalized mechanical coordinate `q` and force `Q`, joinable with
    /// translational or rotational ports (multi-DOF parts such as a
    /// stiffness matrix over mixed displacements and angles)
    Mechanical,
}

#[derive(Clone, Copy, PartialEq, Eq, Debug, Hash)]
pub enum Causality {
    Input,
    Output,
}

impl Domain {
    /// (across name, across dimension, through name, through dimension) for physical domains.
    pub fn variables(self) -> Option<(&'static str, Dimension, &'static str, Dimension)> {
        match self {
            Domain::Translational => Some(("x", Dimension::LENGTH, "f", Dimension::FORCE)),
            Domain::Rotational => Some(("phi", Dimension::NONE, "tau", Dimension::TORQUE)),
            Domain::Hydraulic => Some(("p", Dimension::PRESSURE, "q", Dimension::FLOW)),
            Domain::Mechanical => Some(("q", Dimension::NONE, "Q", Dimension::NONE)),
            Domain::Signal(_) => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Domain::Translational => "translational",
            Domain::Rotational => "rotational",
            Domain::Hydraulic => "hydraulic",
            Domain::Signal(Causality::Input) => "signal input",
            Domain::Signal(Causality::Output) => "signal output",
            Domain::Mechanical => "mechanical (translational or rotational)",
        }
    }

    /// Two ports may share a connection set.
    pub fn compatible(self, other: Domain) -> bool {
        use Domain::*;
        matches!(
            (self, other),
            (Signal(_), Signal(_))
                | (Mechanical, Translational | Rotational | Mechanical)
                | (Translational | Rotational, Mechanical)
        ) || self == other
    }
}

#[derive(Clone, Copy, Debug)]
pub struct PortSpec {
    pub name: &'static str,
    pub domain: Domain,
    /// May be left unconnected without meaning "free end" (the component changes its equations).
    pub optional: bool,
    pub doc: &'static str,
}

/// How a parameter's value is written.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamKind {
    /// A real number with a dimension; may be an `=expr` of model parameters.
    Real,
    /// A JSON integer (segment counts...). Fixed at flattening.
    Integer,
    /// One of the listed strings. Fixed at flattening.
    Choice(&'static [&'static str]),
    /// An expression of time `t` and model parameters (signal.Expression).
    TimeExpr,
    /// A list of reals (all of the declared dimension).
    Vector,
    /// A list of rows of reals.
    Matrix,
    /// The name of one of the model's `fluids` (default: the only one).
    Fluid,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DefaultValue {
    /// Must be given.
    Required,
    Number(f64),
    Text(&'static str),
    /// May be absent; the component's equations then change (documented per parameter).
    Optional,
}

#[derive(Clone, Copy, Debug)]
pub struct ParamSpec {
    pub name: &'static str,
    pub kind: ParamKind,
    pub dim: Dimension,
    pub default: DefaultValue,
    pub doc: &'static str,
    /// The physical domain of a real parameter (a mass > 0): checked when the
    /// model loads, on every `--set` and at every sweep point.
    pub bounds: Bounds,
}

impl ParamSpec {
    /// Only values > 0 (masses, areas, volumes, bulk moduli, viscosities...).
    pub const fn positive(self) -> Self {
        self.bounded(Bounds {
            min: Some(0.0),
            max: None,
            exclusive_min: true,
            exclusive_max: false,
        })
    }
    /// Only values >= 0 (damping coefficients, clearances, absolute pressures...).
    pub const fn non_negative(self) -> Self {
        self.bounded(Bounds {
            min: Some(0.0),
            max: None,
            exclusive_min: false,
            exclusive_max: false,
        })
    }
    pub const fn bounded(mut self, bounds: Bounds) -> Self {
        self.bounds = bounds;
        self
    }
}

#[derive(Clone, Copy, Debug)]
pub struct VarSpec {
    pub name: &'static str,
    pub dim: Dimension,
    /// Preferred as a state (its derivative appears in the equations).
    pub state: bool,
    pub doc: &'static str,
    /// Start value (SI) unless an instance's `init` gives one.
    pub start: Option<f64>,
    /// Typical magnitude (SI) for error control; `None`: one by dimension.
    pub nominal: Option<f64>,
}

/// Everything the library says about one component type.
pub struct ComponentSpec {
    /// `domain.Name`, the netlist's `type`.
    pub type_name: &'static str,
    pub summary: &'static str,
    /// The physics in words and formulas, with sources; printed on the reference page.
    pub doc: &'static str,
    pub ports: &'static [PortSpec],
    pub params: &'static [ParamSpec],
    pub vars: &'static [VarSpec],
}

/// The value of a parameter as a component sees it.
#[derive(Clone, Debug)]
pub enum ParamValue {
    Real(ExprId),
    Integer(i64),
    Text(String),
    Vector(Vec<ExprId>),
    Matrix(Vec<Vec<ExprId>>),
    Fluid(FluidParams),
    Absent,
}

/// A fluid's properties as parameter leaves, and the model's atmospheric pressure.
#[derive(Clone, Debug)]
pub struct FluidParams {
    pub name: String,
    /// ρ [kg/m³]
    pub density: ExprId,
    /// K [Pa], of the pure liquid
    pub bulk_modulus: ExprId,
    /// μ [Pa·s]
    pub viscosity: ExprId,
    /// Further properties by name (e.g. `air_fraction`).
    pub extra: Vec<(String, ExprId)>,
    /// p_atm [Pa] absolute, for components that need absolute pressures.
    pub p_atm: ExprId,
}

/// A component type: its declaration and its equations.
pub trait Component: Sync {
    fn spec(&self) -> &'static ComponentSpec;
    /// Emit the equations into `s`. Errors are problems with the given
    /// parameter values that the declaration cannot express (e.g. a matrix of
    /// the wrong size).
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError>;
    /// The definition a component written as equations was made from
    /// (merged with its base); `None` for a component written in Rust.
    fn definition(&self) -> Option<&kirchhoff_netlist::Definition> {
        None
    }
}

/// A problem with one component's parameters, found while writing its equations.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[error("parameter `{param}`: {expected}")]
pub struct ComponentError {
    pub param: String,
    pub expected: String,
}

// Shorthands that keep the declarations readable.
pub const fn port(name: &'static str, domain: Domain, doc: &'static str) -> PortSpec {
    PortSpec {
        name,
        domain,
        optional: false,
        doc,
    }
}
pub const fn optional_port(name: &'static str, domain: Domain, doc: &'static str) -> PortSpec {
    PortSpec {
        name,
        domain,
        optional: true,
        doc,
    }
}
pub const fn real(
    name: &'static str,
    dim: Dimension,
    default: DefaultValue,
    doc: &'static str,
) -> ParamSpec {
    ParamSpec {
        name,
        kind: ParamKind::Real,
        dim,
        default,
        doc,
        bounds: Bounds::ANY,
    }
}
pub const fn state(name: &'static str, dim: Dimension, doc: &'static str) -> VarSpec {
    VarSpec {
        name,
        dim,
        state: true,
        doc,
        start: None,
        nominal: None,
    }
}
pub const fn var(name: &'static str, dim: Dimension, doc: &'static str) -> VarSpec {
    VarSpec {
        name,
        dim,
        state: false,
        doc,
        start: None,
        nominal: None,
    }
}
pub use DefaultValue::{Number as Default, Optional, Required};
pub const TRANS: Domain = Domain::Translational;
pub const ROT: Domain = Domain::Rotational;
pub const HYD: Domain = Domain::Hydraulic;
pub const SIG_IN: Domain = Domain::Signal(Causality::Input);
pub const SIG_OUT: Domain = Domain::Signal(Causality::Output);
