//! # kirchhoff-flatten — from a netlist to one DAE
//!
//! Pipeline position: after netlist loading (kirchhoff-netlist) and the
//! component library (kirchhoff-components), before the solvers. It
//! instantiates components, joins them by Kirchhoff's laws, eliminates
//! aliases, checks the balance, matches and orders the equations (BLT),
//! solves what can be solved explicitly, and compiles the rest into a
//! semi-explicit index-1 DAE with its exact sparse Jacobian ([`Dae`]).
//!
//! It must not depend on the solver crates: they take its [`Dae`] through
//! their own traits.
// Errors carry their location and what was expected in the user's terms; they
// are built once, on the way out, so their size does not matter.
#![allow(clippy::result_large_err)]

mod alias;
mod causalize;
mod dae;
mod error;
mod instantiate;
mod params;

pub use causalize::max_matching;
pub use dae::{Dae, FlattenInfo, GuardInfo, StateInfo};
pub use error::FlattenError;
pub use instantiate::to_symbolic;
pub use params::{ParamSource, ParamTable};

use kirchhoff_netlist::Model;

/// Flatten a loaded model into its DAE.
pub fn flatten(model: &Model) -> Result<Dae, FlattenError> {
    let mut inst = instantiate::instantiate(model)?;
    let red = alias::eliminate(&mut inst)?;
    let causal = causalize::causalize(&mut inst, &red)?;
    Dae::build(inst, red, causal)
}
