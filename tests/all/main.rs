//! The integration tests, one binary (one link on two cores): each module is one
//! area of validation, as the file name says; `common` holds the shared helpers.

mod common;

mod brake_chevillot;
mod brake_liette;
mod brake_liette_variants;
mod brake_liu;
mod brake_sinou;
mod cli_errors;
mod docs_generated;
mod equations_snapshots;
mod errors_catalogue;
mod friction_emira;
mod fuzz_regressions;
mod hoffmann_flutter;
mod hydraulic_elements;
mod hydraulic_lines;
mod interrupt;
mod issue14_brake_parts;
mod issue14_definitions;
mod issue14_errors;
mod issue14_expressions;
mod issue14_tooling;
mod issue17_views;
mod issue18;
mod issue18_linear;
mod issue18_scaling;
mod issue19;
mod issue20_orbits;
mod jacobian_zoo;
mod linear_analysis;
mod models_zoo;
mod msl;
mod post_processing;
mod rigid_connections;
mod robustness;
mod stability_plots;
mod stiffness_matrix;
