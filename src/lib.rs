//! # kirchhoff — the facade
//!
//! Re-exports the pipeline crates in pipeline order and ships the
//! `kirchhoff` binary. Its tests/ hold the cross-crate validation tests.
//!
//! netlist → components → flatten → solve → analysis → sim → cli

pub use kirchhoff_analysis as analysis;
pub use kirchhoff_cli as cli;
pub use kirchhoff_components as components;
pub use kirchhoff_flatten as flatten;
pub use kirchhoff_netlist as netlist;
pub use kirchhoff_sim as sim;
pub use kirchhoff_solve as solve;
pub use kirchhoff_symbolic as symbolic;
