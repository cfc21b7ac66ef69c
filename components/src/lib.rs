//! # kirchhoff-components — the component library
//!
//! Pipeline position: between the netlist (which names components and gives
//! their parameters) and flattening (which instantiates them and joins their
//! equations). Each component is a small type stating its ports, parameters
//! (with units and defaults), variables and equations, one module per domain,
//! with its unit tests beneath it. The [`registry`] lists them all and also
//! generates the reference pages in docs/components/.
//!
//! Depends on the symbolic core (equations are expressions) and on the
//! netlist crate only for [`Dimension`]; it must not depend on flattening or
//! the solvers.

pub mod brake;
pub mod definition;
pub mod dimcheck;
pub mod docs;
pub mod friction;
pub mod hydraulic;
pub mod registry;
pub mod rotational;
mod scope;
pub mod signal;
mod spec;
pub mod testing;
pub mod translational;

pub use definition::{to_symbolic, DefinedComponent, DefinitionError, Library, LowerError};
pub use kirchhoff_netlist::units::Dimension;
pub use registry::{lookup, registry};
pub use scope::{
    DiscreteAllocator, Equation, Ex, Guard, Operand, PortVars, Reinit, Scope, Update, VarAllocator,
};
pub use spec::*;
