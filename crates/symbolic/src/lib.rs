//! # kirchhoff-symbolic — the symbolic core
//!
//! Pipeline position: used by every stage that writes or transforms equations
//! (components emit expressions, flattening simplifies and differentiates them,
//! the solver-facing system evaluates their compiled tapes). It is data plus
//! pure transformations: it knows nothing of netlists, components or solvers,
//! and must not depend on any other Kirchhoff crate.
//!
//! * [`Pool`]: a hash-consed expression DAG. Building an expression that
//!   already exists returns the existing node, so shared subexpressions are
//!   shared structurally; constants are folded as nodes are built.
//! * Leaves are unknown variables ([`Node::Var`]), their time derivatives
//!   ([`Node::Der`]), parameters ([`Node::Param`]) and time.
//! * Piecewise physics is written with [`Node::IfElse`] and relations
//!   ([`RelOp`]), never with Rust `if` on values, so events and derivatives
//!   can see it.
//! * [`Pool::diff`] differentiates symbolically; [`Pool::time_derivative`]
//!   forms the total derivative d/dt used by index reduction.
//! * [`Tape`] compiles a set of expressions to a flat instruction list,
//!   evaluated without walking the tree.

mod diff;
#[cfg(feature = "jit")]
mod jit;
mod node;
mod print;
mod tape;

pub use diff::Partials;
pub use node::{BinOp, ExprId, Leaf, Node, Pool, RelOp, UnOp};
pub use print::Printer;
pub use tape::{Load, Tape, TapeBuilder};
