//! One test per entry of docs/errors.md: the real `kirchhoff` binary on the
//! netlists of tests/fixtures/catalogue/ (and some of tests/fixtures/errors/)
//! exits with the documented status, and its message has the JSON location
//! (or the flag) and what was expected. No run may panic (exit 101).
//!
//! The entries are generated from one table; when a message changes, update
//! the fragments here and the message in docs/errors.md.

use crate::common;

use common::binary::{expect_status, kirchhoff, Run};
use std::process::Command;

/// Run `args`; require the exit status, every fragment in the standard error,
/// and no result on standard output.
fn expect(args: &[&str], code: i32, fragments: &[&str]) -> Run {
    let run = expect_status(args, code, fragments);
    if code == 1 || code == 3 {
        assert!(
            run.stderr.starts_with("error: "),
            "kirchhoff {args:?}: the message does not start with `error: `:\n{}",
            run.stderr
        );
        // a run that fails after computing rows prints them, and says so (issue 18.14)
        let partial = code == 3 && run.stderr.contains("(a partial result)");
        assert!(
            run.stdout.is_empty() || partial && run.stdout.starts_with("time,"),
            "kirchhoff {args:?}: a failing run printed results:\n{}",
            run.stdout
        );
    }
    run
}

/// The model file cannot be read (`NetlistError::Io`).
#[test]
fn netlist_io() {
    expect(
        &["check", "tests/fixtures/catalogue/no_such_model.json"],
        1,
        &["no_such_model.json", "cannot read the netlist"],
    );
}

/// Invalid JSON (`NetlistError::InvalidJson`).
#[test]
fn netlist_invalid_json() {
    expect(
        &["check", "tests/fixtures/errors/invalid_json.json"],
        1,
        &[
            "invalid_json.json",
            "invalid JSON at line 6, column 3",
            "trailing comma",
        ],
    );
}

/// A key holds the wrong kind of JSON value (`NetlistError::WrongType`).
#[test]
fn netlist_wrong_type() {
    expect(
        &["check", "tests/fixtures/catalogue/wrong_type.json"],
        1,
        &["components:", "expected an object, found an array"],
    );
}

/// `null` as a value (`NetlistError::WrongType`).
#[test]
fn netlist_null_value() {
    expect(
        &["check", "tests/fixtures/catalogue/null_value.json"],
        1,
        &["components.mass.params.m", "found null"],
    );
}

/// Unknown key (`NetlistError::UnknownKey`).
#[test]
fn netlist_unknown_key() {
    expect(
        &["check", "tests/fixtures/catalogue/unknown_key.json"],
        1,
        &["components.spring.parms", "unknown key `parms`", "`params`"],
    );
}

/// Missing required key (`NetlistError::MissingKey`).
#[test]
fn netlist_missing_key() {
    expect(
        &["check", "tests/fixtures/catalogue/missing_key.json"],
        1,
        &["components.mass", "missing required key `type`"],
    );
}

/// A key repeated in one object (a parameter) (`NetlistError::DuplicateKey`).
#[test]
fn netlist_duplicate_key() {
    expect(
        &["check", "tests/fixtures/catalogue/duplicate_key.json"],
        1,
        &["parameters.k", "duplicate parameter `k`"],
    );
}

/// Two components with one name (`NetlistError::DuplicateKey`).
#[test]
fn netlist_duplicate_instance() {
    expect(
        &["check", "tests/fixtures/errors/duplicate_instance.json"],
        1,
        &["components.mass", "duplicate instance name `mass`"],
    );
}

/// Wrong `format` (`NetlistError::Format`).
#[test]
fn netlist_format() {
    expect(
        &["check", "tests/fixtures/catalogue/format.json"],
        1,
        &[
            "format:",
            "expected \"kirchhoff/1\"",
            "found \"kirchhoff/2\"",
        ],
    );
}

/// No `format` (`NetlistError::Format`).
#[test]
fn netlist_format_missing() {
    expect(
        &["check", "tests/fixtures/catalogue/format_missing.json"],
        1,
        &["format:", "found nothing", "\"format\": \"kirchhoff/1\""],
    );
}

/// Invalid instance name (`NetlistError::InvalidName`).
#[test]
fn netlist_invalid_name() {
    expect(
        &["check", "tests/fixtures/catalogue/invalid_name.json"],
        1,
        &[
            "components.my-mass",
            "invalid instance name `my-mass`",
            "letters, digits and `_`",
        ],
    );
}

/// Reserved parameter name (`NetlistError::ReservedName`).
#[test]
fn netlist_reserved_name() {
    expect(
        &["check", "tests/fixtures/catalogue/reserved_name.json"],
        1,
        &["parameters.pi", "`pi` is reserved"],
    );
}

/// Unit that does not parse (`NetlistError::UnparsableUnit`).
#[test]
fn netlist_unparsable_unit() {
    expect(
        &["check", "tests/fixtures/errors/unparsable_unit.json"],
        1,
        &[
            "components.mass.params.m",
            "unknown unit `kgg`",
            "did you mean `kg`?",
        ],
    );
}

/// Unit of the wrong dimension (`NetlistError::DimensionMismatch`).
#[test]
fn netlist_wrong_dimension() {
    expect(
        &["check", "tests/fixtures/errors/wrong_dimension.json"],
        1,
        &["components.spring.params.k", "`kN*s/m`", "expected N/m"],
    );
}

/// Kinematic viscosity where a dynamic one is expected (`NetlistError::DimensionMismatch`).
#[test]
fn netlist_fluid_viscosity_kinematic() {
    expect(
        &[
            "check",
            "tests/fixtures/catalogue/fluid_viscosity_kinematic.json",
        ],
        1,
        &["fluids.oil.viscosity", "`cSt`", "m^2/s", "expected Pa*s"],
    );
}

/// Super-component parameter override of the wrong dimension (`NetlistError::DimensionMismatch`).
#[test]
fn netlist_super_param_dimension() {
    expect(
        &[
            "check",
            "tests/fixtures/catalogue/super_param_dimension.json",
        ],
        1,
        &["components.pad.params.k_pad", "unit `kg`", "expected N/m"],
    );
}

/// Expression of the wrong dimension (`NetlistError::ExprDimensionMismatch`).
#[test]
fn netlist_expr_dimension_mismatch() {
    expect(
        &[
            "check",
            "tests/fixtures/catalogue/expr_dimension_mismatch.json",
        ],
        1,
        &[
            "components.spring.params.k",
            "`=2*m0` has dimension kg",
            "expected N/m",
        ],
    );
}

/// Inconsistent dimensions inside an expression (`NetlistError::ExprDimension`).
#[test]
fn netlist_expr_dimension() {
    expect(
        &["check", "tests/fixtures/catalogue/expr_dimension.json"],
        1,
        &[
            "parameters.a",
            "`=sin(L)`",
            "must be dimensionless, found m",
        ],
    );
}

/// Text as a super-component parameter (`NetlistError::NonScalarParameter`).
#[test]
fn netlist_super_param_text() {
    expect(
        &["check", "tests/fixtures/catalogue/super_param_text.json"],
        1,
        &["components.pad.params.k_pad", "found text"],
    );
}

/// Text where a quantity is expected (`NetlistError::NotAQuantity`).
#[test]
fn netlist_not_a_quantity() {
    expect(
        &["check", "tests/fixtures/catalogue/not_a_quantity.json"],
        1,
        &[
            "fluids.oil.density",
            "expected a quantity in kg/m^3",
            "found text `heavy`",
        ],
    );
}

/// Expression syntax error (`NetlistError::ExprSyntax`).
#[test]
fn netlist_expr_syntax() {
    expect(
        &["check", "tests/fixtures/catalogue/expr_syntax.json"],
        1,
        &[
            "parameters.k",
            "invalid expression `=(1 + 2`",
            "column 7",
            "expected `)`",
        ],
    );
}

/// An expression too long to evaluate safely (`NetlistError::ExprSyntax`):
/// 1100 terms in one flat sum exceed the bound of 1000 on a tree's height.
#[test]
fn netlist_expr_too_long() {
    expect(
        &["check", "tests/fixtures/catalogue/expr_too_long.json"],
        1,
        &[
            "parameters.n",
            "column 3999",
            "expression too long: more than 1000 operators in a row",
        ],
    );
}

/// Unknown name in an expression (`NetlistError::UnknownName`).
#[test]
fn netlist_unknown_name() {
    expect(
        &["check", "tests/fixtures/catalogue/unknown_name.json"],
        1,
        &[
            "components.spring.params.k",
            "unknown name `kk`",
            "did you mean `k`?",
        ],
    );
}

/// The time `t` in a model parameter (`NetlistError::TimeNotAllowed`).
#[test]
fn netlist_time_not_allowed() {
    expect(
        &["check", "tests/fixtures/catalogue/time_not_allowed.json"],
        1,
        &[
            "parameters.a",
            "the time `t` may appear only in component parameters",
        ],
    );
}

/// Parameters defined in a cycle (`NetlistError::ParameterCycle`).
#[test]
fn netlist_parameter_cycle() {
    expect(
        &["check", "tests/fixtures/catalogue/parameter_cycle.json"],
        1,
        &["parameters.a", "in a cycle", "a -> b -> a"],
    );
}

/// A list as a model parameter (`NetlistError::NonScalarParameter`).
#[test]
fn netlist_non_scalar_parameter() {
    expect(
        &[
            "check",
            "tests/fixtures/catalogue/non_scalar_parameter.json",
        ],
        1,
        &[
            "parameters.a",
            "must be a number, a quantity, a boolean or an expression",
            "found a list",
        ],
    );
}

/// `extends` names a missing file (`NetlistError::MissingFile`).
#[test]
fn netlist_missing_extends() {
    expect(
        &["check", "tests/fixtures/errors/missing_extends.json"],
        1,
        &["extends:", "cannot read", "no_such_base.json"],
    );
}

/// A netlist that extends itself (`NetlistError::FileCycle`).
#[test]
fn netlist_extends_cycle() {
    expect(
        &["check", "tests/fixtures/catalogue/extends_cycle.json"],
        1,
        &["extends:", "in a cycle", "extends_cycle.json -> "],
    );
}

/// Super-components that include each other (`NetlistError::FileCycle`).
#[test]
fn netlist_super_cycle() {
    expect(
        &["check", "tests/fixtures/errors/super_cycle.json"],
        1,
        &[
            "components.inner.type",
            "in a cycle",
            "cycle_a.json -> ",
            "cycle_b.json -> ",
        ],
    );
}

/// A file without `ports` used as a super-component (`NetlistError::NoPorts`).
#[test]
fn netlist_no_ports() {
    expect(
        &["check", "tests/fixtures/catalogue/no_ports.json"],
        1,
        &["components.part.type", "declares no `ports`"],
    );
}

/// Unknown super-component parameter (`NetlistError::UnknownSuperParam`).
#[test]
fn netlist_unknown_super_param() {
    expect(
        &["check", "tests/fixtures/catalogue/unknown_super_param.json"],
        1,
        &[
            "components.pad.params.k_pda",
            "`k_pda` is not a model parameter",
            "`k_pad`",
        ],
    );
}

/// Unknown super-component port (`NetlistError::UnknownSuperPort`).
#[test]
fn netlist_unknown_super_port() {
    expect(
        &["check", "tests/fixtures/catalogue/unknown_super_port.json"],
        1,
        &["connections[0][0]", "has no port `side`", "`back`, `face`"],
    );
}

/// Connection to a component that does not exist (`NetlistError::UnknownInstance`).
#[test]
fn netlist_unknown_instance() {
    expect(
        &["check", "tests/fixtures/catalogue/unknown_instance.json"],
        1,
        &[
            "connections[0][1]",
            "no component `mas`",
            "did you mean `mass`?",
        ],
    );
}

/// A port reference without a dot (`NetlistError::BadPortRef`).
#[test]
fn netlist_bad_port_ref() {
    expect(
        &["check", "tests/fixtures/catalogue/bad_port_ref.json"],
        1,
        &[
            "connections[0][1]",
            "expected `<instance>.<port>`",
            "found `mass`",
        ],
    );
}

/// A connection of one port (`NetlistError::ShortConnection`).
#[test]
fn netlist_short_connection() {
    expect(
        &["check", "tests/fixtures/catalogue/short_connection.json"],
        1,
        &["connections[0]", "at least 2 ports, found 1"],
    );
}

/// `remove` names a component the base lacks (`NetlistError::RemoveUnknown`).
#[test]
fn netlist_remove_unknown() {
    expect(
        &["check", "tests/fixtures/catalogue/remove_unknown.json"],
        1,
        &["remove[0]", "no component `damper` to remove"],
    );
}

/// One fluid name, two definitions (`NetlistError::FluidClash`).
#[test]
fn netlist_fluid_clash() {
    expect(
        &["check", "tests/fixtures/catalogue/fluid_clash.json"],
        1,
        &["fluids.oil", "fluid `oil` is also defined, differently"],
    );
}

/// A setting outside its choices (`NetlistError::InvalidChoice`).
#[test]
fn netlist_invalid_choice() {
    expect(
        &["check", "tests/fixtures/catalogue/invalid_choice.json"],
        1,
        &[
            "initial:",
            "expected one of `given`, `equilibrium`",
            "found `steady`",
        ],
    );
}

/// An out-of-range experiment setting (`NetlistError::InvalidValue`).
#[test]
fn netlist_invalid_value() {
    expect(
        &["check", "tests/fixtures/catalogue/invalid_value.json"],
        1,
        &["experiment.rtol", "expected a positive number", "found -1"],
    );
}

/// An experiment setting that evaluates to infinity (`NetlistError::NonFinite`).
#[test]
fn netlist_experiment_non_finite() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/experiment_non_finite.json",
        ],
        1,
        &["experiment.t_end", "evaluates to inf"],
    );
}

/// Unknown component type (`FlattenError::UnknownType`).
#[test]
fn flatten_unknown_type() {
    expect(
        &["check", "tests/fixtures/errors/unknown_type.json"],
        1,
        &[
            "components.mass.type",
            "unknown component type `translational.Masss`",
            "`translational.Mass`",
        ],
    );
}

/// Unknown component parameter (`FlattenError::UnknownParam`).
#[test]
fn flatten_unknown_param() {
    expect(
        &["check", "tests/fixtures/errors/unknown_param.json"],
        1,
        &[
            "components.spring.params.c",
            "no parameter `c`",
            "`k`, `s_rel0`",
        ],
    );
}

/// Missing required parameter (`FlattenError::MissingParam`).
#[test]
fn flatten_missing_param() {
    expect(
        &["check", "tests/fixtures/errors/missing_param.json"],
        1,
        &["components.spring.params", "needs parameter `k`", "N/m"],
    );
}

/// Text where a number is expected (`FlattenError::ParamValue`).
#[test]
fn flatten_param_value() {
    expect(
        &["check", "tests/fixtures/catalogue/param_value.json"],
        1,
        &[
            "components.mass.params.m",
            "expected a number, a quantity with a unit, or an `=expression`",
            "`heavy`",
        ],
    );
}

/// A parameter combination the component rejects (`FlattenError::Component`).
#[test]
fn flatten_component_error() {
    expect(
        &["check", "tests/fixtures/catalogue/component_error.json"],
        1,
        &[
            "components.source",
            "parameter `p`",
            "connect the `p_set` input",
        ],
    );
}

/// Unknown port (`FlattenError::UnknownPort`).
#[test]
fn flatten_unknown_port() {
    expect(
        &["check", "tests/fixtures/errors/unknown_port.json"],
        1,
        &["connections[1][0]", "no port `c`", "`a`, `b`"],
    );
}

/// Ports of two domains in one connection (`FlattenError::MixedDomains`).
#[test]
fn flatten_mixed_domains() {
    expect(
        &["check", "tests/fixtures/errors/mixed_domains.json"],
        1,
        &[
            "connections[1]",
            "`mass.b` is a translational port",
            "`inertia.a` is a rotational port",
        ],
    );
}

/// Two signal outputs driving one input (`FlattenError::SignalDrivers`).
#[test]
fn flatten_two_drivers() {
    expect(
        &["check", "tests/fixtures/errors/two_drivers.json"],
        1,
        &["connections[0]", "`one.y`, `two.y`", "exactly one source"],
    );
}

/// Signal inputs joined without an output (`FlattenError::NoSignalDriver`).
#[test]
fn flatten_no_signal_driver() {
    expect(
        &["check", "tests/fixtures/catalogue/no_signal_driver.json"],
        1,
        &["connections[0]", "`f1.f`, `f2.f`", "no output drives them"],
    );
}

/// Unconnected signal input (`FlattenError::UnconnectedInput`).
#[test]
fn flatten_unconnected_input() {
    expect(
        &["check", "tests/fixtures/errors/unconnected_input.json"],
        1,
        &[
            "components.force",
            "signal input `force.f` is not connected",
        ],
    );
}

/// Start value for a variable the component lacks (`FlattenError::UnknownInitVar`).
#[test]
fn flatten_unknown_init_var() {
    expect(
        &["check", "tests/fixtures/catalogue/unknown_init_var.json"],
        1,
        &[
            "components.mass.init.q",
            "no variable `q` to initialise",
            "`x`, `v`",
        ],
    );
}

/// Start value for a variable that is not a state (`FlattenError::InitNotState`).
#[test]
fn flatten_init_not_state() {
    expect(
        &["check", "tests/fixtures/catalogue/init_not_state.json"],
        1,
        &[
            "components.spring.init.f",
            "cannot give a start value to `spring.f`",
        ],
    );
}

/// `outputs` names no variable (`FlattenError::UnknownOutput`).
#[test]
fn flatten_unknown_output() {
    expect(
        &["check", "tests/fixtures/catalogue/unknown_output.json"],
        1,
        &["outputs[0]", "`mass.y` is not a variable of the model"],
    );
}

/// `--set` names no parameter (`FlattenError::UnknownOverride`).
#[test]
fn flatten_unknown_override() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--set",
            "nosuch=1",
        ],
        1,
        &["--set nosuch", "no such parameter", "k_nom"],
    );
}

/// `--set` or `sweep --param` of a number fixed at flattening (`FlattenError::StructuralOverride`).
#[test]
fn flatten_structural_override() {
    let f = "tests/fixtures/catalogue/structural_override.json";
    let fixed = "is fixed when the model is flattened";
    let how = "edit the netlist or make a variant that `extends` the model";
    // `m` is named by ModalDamping's M, `modal.K[1,1]` is read itself
    expect(
        &["simulate", f, "--set", "m=4"],
        1,
        &["--set m:", "`m`", fixed, how],
    );
    expect(
        &["modes", f, "--set", "modal.K[1,1]=2e3"],
        1,
        &["--set modal.K[1,1]:", fixed],
    );
    expect(
        &["sweep", f, "--param", "k=1kN/m:2kN/m:3"],
        1,
        &["--param k:", "`k`", fixed, how],
    );
    expect(
        &[
            "freqresp", f, "--input", "m", "--output", "mass.x", "--freq", "1:10:3",
        ],
        1,
        &["--input m:", fixed],
    );
    // the ratio is symbolic and stays free, as are the mass and spring themselves
    for ok in ["modal.zeta=0.1", "mass.m=3", "spring.k=2e3"] {
        expect(&["modes", f, "--set", ok], 0, &[]);
    }
    expect(&["sweep", f, "--param", "modal.zeta=0.01:0.1:2"], 0, &[]);
    // the separating contact law places n_theta rays when it is flattened
    expect(
        &[
            "simulate",
            "models/brakes/chevillot_70dof_separating.json",
            "--set",
            "contact1.n_theta=8",
        ],
        1,
        &["--set contact1.n_theta:", fixed],
    );
}

/// Unbalanced model (`FlattenError::Unbalanced`).
#[test]
fn flatten_unbalanced() {
    expect(
        &["check", "tests/fixtures/errors/unbalanced.json"],
        1,
        &["unbalanced", "under-constrained", "pos1.flange.f"],
    );
}

/// Structurally singular model (force on a massless free spring) (`FlattenError::Singular`).
#[test]
fn flatten_singular() {
    expect(
        &["check", "tests/fixtures/errors/force_on_free_spring.json"],
        1,
        &["components.spring", "spring.b"],
    );
}

/// Contradictory constraints (two position sources on one flange) (`FlattenError::Contradiction`).
#[test]
fn flatten_contradiction() {
    expect(
        &["check", "tests/fixtures/errors/over_constrained.json"],
        1,
        &[
            "connections[2]",
            "over-constrained",
            "pos1.flange.x",
            "pos2.flange.x",
        ],
    );
}

/// Unknown flag (`clap (usage)`).
#[test]
fn cli_usage_unknown_flag() {
    expect(
        &["simulate", "tests/fixtures/catalogue/ok.json", "--bogus"],
        2,
        &["--bogus", "Usage"],
    );
}

/// Missing MODEL argument (`clap (usage)`).
#[test]
fn cli_usage_missing_model() {
    expect(&["check"], 2, &["<MODEL>", "Usage"]);
}

/// Unknown command (`clap (usage)`).
#[test]
fn cli_usage_unknown_command() {
    expect(&["frobnicate"], 2, &["frobnicate", "Usage"]);
}

/// A number too large for a double (`NetlistError::InvalidJson`), located by its JSON path.
#[test]
fn netlist_number_out_of_range() {
    expect(
        &["check", "tests/fixtures/catalogue/number_out_of_range.json"],
        1,
        &["in `components.mass.params.m`", "number out of range"],
    );
}

/// A table whose times do not increase (`FlattenError::Component`).
#[test]
fn flatten_table_times_decreasing() {
    expect(
        &[
            "check",
            "tests/fixtures/catalogue/table_times_decreasing.json",
        ],
        1,
        &[
            "components.profile.params.time",
            "increase strictly",
            "time[2] = 0.5 s",
        ],
    );
}

/// `check` refuses an experiment `simulate` would refuse (`CliError::Flag`).
#[test]
fn cli_check_experiment() {
    expect(
        &[
            "check",
            "tests/fixtures/catalogue/experiment_negative_t_end.json",
        ],
        1,
        &["experiment.t_end", "must be a positive time"],
    );
}

/// NaN given to a flag (`CliError::Flag`).
#[test]
fn cli_flag_not_finite() {
    expect(
        &[
            "equilibrium",
            "tests/fixtures/catalogue/ok.json",
            "--t",
            "NaN",
        ],
        1,
        &["--t", "not a finite number"],
    );
    for args in [
        vec![
            "modes",
            "tests/fixtures/catalogue/ok.json",
            "--max-freq",
            "NaN",
        ],
        vec![
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--rtol",
            "inf",
        ],
    ] {
        expect_status(&args, 2, &["not a finite number"]);
    }
    for grid in ["1:NaN:4", "NaN:10:4"] {
        expect(
            &[
                "freqresp",
                "tests/fixtures/catalogue/ok.json",
                "--input",
                "spring.k",
                "--output",
                "mass.x",
                "--freq",
                grid,
            ],
            1,
            &["--freq", "not a finite number"],
        );
    }
    expect(
        &[
            "sweep",
            "tests/fixtures/catalogue/ok.json",
            "--param",
            "spring.k=NaN:2:3",
        ],
        1,
        &["--param", "not a finite number"],
    );
}

/// A grid of more than a million points (`CliError::Flag`).
#[test]
fn cli_flag_grid_too_large() {
    expect(
        &[
            "freqresp",
            "tests/fixtures/catalogue/ok.json",
            "--input",
            "spring.k",
            "--output",
            "mass.x",
            "--freq",
            "1:100:1e7",
        ],
        1,
        &["--freq", "too large", "80.0 MB"],
    );
    expect(
        &[
            "sweep",
            "tests/fixtures/catalogue/ok.json",
            "--param",
            "spring.k=1:2:1000000000",
        ],
        1,
        &["--param", "too large"],
    );
}

/// An output interval whose result would not fit in memory (`CliError::Flag`).
#[test]
fn cli_flag_output_rows() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--output-interval",
            "1e-12",
        ],
        1,
        &["--output-interval", "400.0 GB", "choose a longer interval"],
    );
}

/// A parameter that makes the equations overflow (`AnalysisError::NonFinite`).
#[test]
fn analysis_non_finite() {
    expect(
        &[
            "equilibrium",
            "tests/fixtures/catalogue/ok.json",
            "--set",
            "mass.m=1e-320",
        ],
        3,
        &["not finite at the operating point", "der(mass.v)"],
    );
}

/// Non-positive `--t-end` (`CliError::Flag`).
#[test]
fn cli_flag_t_end() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--t-end",
            "-1",
        ],
        1,
        &["--t-end", "must be a positive time", "-1"],
    );
}

/// Non-positive `--output-interval` (`CliError::Flag`).
#[test]
fn cli_flag_output_interval() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--output-interval",
            "0",
        ],
        1,
        &["--output-interval", "must be positive"],
    );
}

/// Unknown `--solver` (`CliError::Flag`).
#[test]
fn cli_flag_solver() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--solver",
            "foo",
        ],
        1,
        &[
            "--solver",
            "unknown method `foo`",
            "esdirk34, trbdf2, bdf, tsit45",
        ],
    );
}

/// The explicit `--solver tsit45` on a model with algebraic unknowns (`CliError::Flag`): an
/// explicit method has no Newton iteration to solve the algebraic equations with.
#[test]
fn cli_flag_solver_explicit() {
    expect(
        &[
            "simulate",
            "models/examples/quarter_brake.json",
            "--solver",
            "tsit45",
        ],
        1,
        &[
            "--solver",
            "tsit45 is explicit",
            "algebraic unknowns",
            "esdirk34, trbdf2 or bdf",
        ],
    );
}

/// Unknown `--initial` (`CliError::Flag`).
#[test]
fn cli_flag_initial() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--initial",
            "foo",
        ],
        1,
        &["--initial", "`foo`", "expected given or equilibrium"],
    );
}

/// `--vars` names no variable (`CliError::Flag`).
#[test]
fn cli_flag_vars() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--vars",
            "mass.y",
        ],
        1,
        &["--vars", "`mass.y` is not a variable of the model"],
    );
}

/// `--set` without `=` (`CliError::Flag`).
#[test]
fn cli_flag_set_syntax() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--set",
            "k_nom",
        ],
        1,
        &["--set k_nom", "expected NAME=VALUE"],
    );
}

/// `--set` value of the wrong dimension (`CliError::Flag`).
#[test]
fn cli_flag_set_dimension() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--set",
            "spring.k=1kg",
        ],
        1,
        &["--set spring.k", "`1kg` has dimension kg", "expected N/m"],
    );
}

/// `--set` value that is not a quantity (`CliError::Flag`).
#[test]
fn cli_flag_set_value() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--set",
            "spring.k=abc",
        ],
        1,
        &["--set spring.k", "`abc` is not a number or a quantity"],
    );
}

/// `--out` of an unknown kind (`CliError::Flag`).
#[test]
fn cli_flag_out_extension() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--out",
            "results.txt",
        ],
        1,
        &["--out", "must end in .csv or .json"],
    );
}

/// `--out` names the model itself (`CliError::Flag`).
#[test]
fn cli_flag_out_model() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--out",
            "tests/fixtures/catalogue/ok.json",
        ],
        1,
        &["--out", "refusing to overwrite the model file"],
    );
}

/// `--plot` of an unknown kind (`CliError::Flag`).
#[test]
fn cli_flag_plot_extension() {
    // (the simulation runs and prints its CSV before the --plot name is checked:
    // see bug_plot_extension_is_checked_after_the_run)
    expect_status(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--plot",
            "results.gif",
        ],
        1,
        &["--plot", "must end in .png or .svg"],
    );
}

/// `--units` names no unit (`CliError::Flag`), before the run.
#[test]
fn cli_flag_units() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--plot",
            "x.svg",
            "--units",
            "furlong",
        ],
        1,
        &["--units furlong", "unknown unit `furlong`"],
    );
}

/// `--units VAR=UNIT` of the wrong dimension (`CliError::Flag`).
#[test]
fn cli_flag_units_dimension() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--plot",
            "x.svg",
            "--units",
            "mass.x=bar",
        ],
        1,
        &[
            "--units mass.x=bar",
            "`mass.x` is in m",
            "expected a unit such as m, mm",
        ],
    );
}

/// `--plot-group` mixing units (`CliError::Flag`).
#[test]
fn cli_flag_plot_group() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--plot",
            "x.svg",
            "--plot-group",
            "mass.x,spring.f",
        ],
        1,
        &[
            "--plot-group mass.x,spring.f",
            "shown in m",
            "one value axis",
        ],
    );
}

/// `report --out` that is not HTML (`CliError::Flag`).
#[test]
fn cli_flag_report_out() {
    expect(
        &[
            "report",
            "tests/fixtures/catalogue/ok.json",
            "--out",
            "r.htm",
        ],
        1,
        &["--out", "`r.htm`", "name the file .html"],
    );
}

/// `--out` in a folder that does not exist (`CliError::Io`).
#[test]
fn cli_io_out() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--out",
            "no_such_dir/results.csv",
        ],
        1,
        &["no_such_dir/results.csv", "No such file or directory"],
    );
}

/// `equilibrium --t` that is not a time (`CliError::Flag`).
#[test]
fn cli_flag_equilibrium_t() {
    expect(
        &[
            "equilibrium",
            "tests/fixtures/catalogue/ok.json",
            "--t",
            "abc",
        ],
        1,
        &["--t:", "`abc` is not a quantity"],
    );
}

/// `modes --at` other than `equilibrium` (`CliError::Flag`).
#[test]
fn cli_flag_modes_at() {
    expect(
        &["modes", "tests/fixtures/catalogue/ok.json", "--at", "foo"],
        1,
        &["--at", "`foo`", "expected `equilibrium`"],
    );
}

/// `modes --from-time` together with `--at-time` (`CliError::Flag`).
#[test]
fn cli_flag_modes_from_time() {
    expect(
        &[
            "modes",
            "tests/fixtures/catalogue/ok.json",
            "--at-time",
            "0.1",
            "--from-time",
            "0.1",
        ],
        1,
        &["--from-time", "`--at equilibrium`", "give one of the two"],
    );
}

/// `sweep --param` without START:STOP:COUNT (`CliError::Flag`).
#[test]
fn cli_flag_sweep_param_syntax() {
    expect(
        &[
            "sweep",
            "tests/fixtures/catalogue/ok.json",
            "--param",
            "k_nom=1:2",
        ],
        1,
        &["--param k_nom=1:2", "expected NAME=START:STOP:COUNT"],
    );
}

/// `sweep --param` with COUNT < 2 (`CliError::Flag`).
#[test]
fn cli_flag_sweep_param_count() {
    expect(
        &[
            "sweep",
            "tests/fixtures/catalogue/ok.json",
            "--param",
            "k_nom=1:2:1",
        ],
        1,
        &["--param k_nom=1:2:1", "COUNT must be at least 2"],
    );
}

/// `sweep --param` names no parameter (`CliError::Flag`).
#[test]
fn cli_flag_sweep_param_unknown() {
    expect(
        &[
            "sweep",
            "tests/fixtures/catalogue/ok.json",
            "--param",
            "nosuch=1:2:3",
        ],
        1,
        &["--param nosuch", "no such parameter"],
    );
}

/// More than two swept parameters (`CliError::Flag`).
#[test]
fn cli_flag_sweep_three() {
    expect(
        &[
            "sweep",
            "tests/fixtures/catalogue/ok.json",
            "--param",
            "k_nom=1:2:2",
            "--param",
            "spring.k=1:2:2",
            "--param",
            "mass.m=1:2:2",
        ],
        1,
        &["--param", "at most two swept parameters"],
    );
}

/// `sweep --log` over a range through zero (`CliError::Flag`).
#[test]
fn cli_flag_sweep_log() {
    expect(
        &[
            "sweep",
            "tests/fixtures/catalogue/ok.json",
            "--param",
            "k_nom=-1:1:3",
            "--log",
        ],
        1,
        &[
            "--param k_nom=-1:1:3",
            "--log needs positive START and STOP",
        ],
    );
}

/// `sweep --out` that is not CSV (`CliError::Flag`).
#[test]
fn cli_flag_sweep_out() {
    expect(
        &[
            "sweep",
            "tests/fixtures/catalogue/ok.json",
            "--param",
            "k_nom=1:2:2",
            "--out",
            "sweep.json",
        ],
        1,
        &["--out", "the sweep table is CSV"],
    );
}

/// `--refine-hopf` with two swept parameters (`CliError::Flag`).
#[test]
fn cli_flag_refine_hopf() {
    expect(
        &[
            "sweep",
            "tests/fixtures/catalogue/ok.json",
            "--param",
            "k_nom=1:2:2",
            "--param",
            "mass.m=1:2:2",
            "--refine-hopf",
        ],
        1,
        &["--refine-hopf", "needs exactly one swept parameter"],
    );
}

/// `freqresp --input` names no parameter (`CliError::Flag`).
#[test]
fn cli_flag_freqresp_input() {
    expect(
        &[
            "freqresp",
            "tests/fixtures/catalogue/ok.json",
            "--input",
            "nosuch",
            "--output",
            "mass.x",
            "--freq",
            "1:10:5",
        ],
        1,
        &["--input nosuch", "no such parameter"],
    );
}

/// `freqresp --output` names no variable (`CliError::Flag`).
#[test]
fn cli_flag_freqresp_output() {
    expect(
        &[
            "freqresp",
            "tests/fixtures/catalogue/ok.json",
            "--input",
            "k_nom",
            "--output",
            "mass.y",
            "--freq",
            "1:10:5",
        ],
        1,
        &["--output mass.y", "no such variable"],
    );
}

/// `freqresp --freq` without START:STOP:COUNT (`CliError::Flag`).
#[test]
fn cli_flag_freqresp_freq() {
    expect(
        &[
            "freqresp",
            "tests/fixtures/catalogue/ok.json",
            "--input",
            "k_nom",
            "--output",
            "mass.x",
            "--freq",
            "1:10",
        ],
        1,
        &["--freq 1:10", "expected START:STOP:COUNT"],
    );
}

/// `freqresp --freq` with STOP < START (`CliError::Flag`).
#[test]
fn cli_flag_freqresp_range() {
    expect(
        &[
            "freqresp",
            "tests/fixtures/catalogue/ok.json",
            "--input",
            "k_nom",
            "--output",
            "mass.x",
            "--freq",
            "10:1:5",
        ],
        1,
        &["--freq 10:1:5", "STOP > START"],
    );
}

/// `library` of an unknown type (`CliError::Flag`).
#[test]
fn cli_flag_library_type() {
    expect(
        &["library", "translational.Mas"],
        1,
        &["TYPE", "no component type `translational.Mas`"],
    );
}

/// Integration step failure (a state that blows up) (`SolveError::StepFailed`).
#[test]
fn numerical_step_failed() {
    expect(
        &["simulate", "tests/fixtures/catalogue/blow_up.json"],
        3,
        &[
            "numerical failure",
            "integration step failed at t = 0.00068",
            "h = ",
            "mass.x = ",
            "mass.v = ",
        ],
    );
}

/// A NaN parameter is refused before any state can become NaN (`FlattenError::ParamEval`).
#[test]
fn numerical_non_finite_state() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/nan_mass.json",
            "--t-end",
            "0.001",
        ],
        1,
        &["parameter `m0`", "NaN", "parameters.m0", "must be finite"],
    );
}

/// An output that becomes NaN (`CliError::NonFinite`).
#[test]
fn numerical_non_finite_output() {
    expect(
        &["simulate", "tests/fixtures/catalogue/nan_output.json"],
        3,
        &["numerical failure at t = 0.006", "`probe.y` became NaN"],
    );
}

/// The step budget used up (`SolveError::TooManySteps`).
#[test]
fn numerical_too_many_steps() {
    expect(
        &["simulate", "tests/fixtures/catalogue/too_many_steps.json"],
        3,
        &[
            "numerical failure",
            "maximum number of steps",
            "reached at t = ",
        ],
    );
}

/// A tolerance out of range is an input error naming the flag.
#[test]
fn numerical_invalid_option() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--rtol",
            "0",
        ],
        1,
        &["--rtol", "expected 0 < rtol < 1"],
    );
}

/// Consistent initialisation fails (`SolveError::InitialNewton`): the
/// algebraic loop y = y² + 1 has no real root.
#[test]
fn numerical_initial_newton() {
    expect(
        &["simulate", "tests/fixtures/failures/initial_newton.json"],
        3,
        &[
            "numerical failure: consistent initialisation at t = 0 failed",
            "singular algebraic Jacobian",
            "largest residuals: square.y = ",
        ],
    );
}

/// A switch of the continuous equations that the new equations drive straight
/// back across (`SolveError::SlidingMode`): the massless flange pushed into a
/// contact whose force exceeds the push (issue 7).
#[test]
fn numerical_sliding_mode() {
    expect(
        &["simulate", "tests/fixtures/failures/chattering.json"],
        3,
        &[
            "numerical failure: chattering at t = 0.01",
            "contact.gap",
            "sliding mode",
        ],
    );
}

/// Ctrl-C during a sweep (`CliError::Interrupted`): exit 130, the finished
/// points are written (tests/interrupt.rs checks the CSV itself).
#[test]
fn interrupted_sweep() {
    let child = Command::new(env!("CARGO_BIN_EXE_kirchhoff"))
        .args([
            "sweep",
            "models/friction/hoffmann_2dof.json",
            "--param",
            "mu=0:1:400000",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("cannot run the kirchhoff binary");
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .expect("kill")
        .success());
    let out = child.wait_with_output().expect("waiting for kirchhoff");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(130),
        "exit 130 after SIGINT: {stderr}"
    );
    assert!(
        stderr.starts_with("error: interrupted: ")
            && stderr.contains(" of 400000 sweep points done"),
        "the message says how many of how many points were done: {stderr}"
    );
}

/// No static equilibrium (`AnalysisError::NoEquilibrium`).
#[test]
fn numerical_no_equilibrium() {
    expect(
        &[
            "equilibrium",
            "tests/fixtures/catalogue/no_equilibrium.json",
        ],
        3,
        &[
            "equilibrium:",
            "no static equilibrium found",
            "worst equations: der(mass.v)",
        ],
    );
}

/// `modes` without an equilibrium (`AnalysisError::NoEquilibrium`).
#[test]
fn numerical_no_equilibrium_modes() {
    expect(
        &["modes", "tests/fixtures/catalogue/no_equilibrium.json"],
        3,
        &[
            "--at equilibrium",
            "no static equilibrium found",
            "der(mass.v)",
        ],
    );
}

/// `simulate --initial equilibrium` without an equilibrium (`AnalysisError::NoEquilibrium`).
#[test]
fn numerical_no_equilibrium_initial() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/no_equilibrium.json",
            "--initial",
            "equilibrium",
        ],
        3,
        &[
            "--initial equilibrium",
            "no static equilibrium found",
            "der(mass.v)",
        ],
    );
}

/// A closed volume drained below zero absolute pressure (`SimError::PhysicalLimit`).
#[test]
fn physical_limit() {
    expect(
        &["simulate", "tests/fixtures/catalogue/drained_volume.json"],
        3,
        &[
            "numerical failure at t = 0.00067",
            "the model left its physical domain: vol: absolute pressure p + p_atm",
            "(a partial result)",
        ],
    );
}

/// An output naming a file the model reads (issue 18.6).
#[test]
fn overwrite_input() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/extends_variant.json",
            "--out",
            "tests/fixtures/catalogue/drained_volume.json",
        ],
        1,
        &[
            "--out: refusing to overwrite",
            "drained_volume.json`, a file the model reads",
        ],
    );
}

/// A variable listed twice in `--vars` (issue 18.18).
#[test]
fn duplicate_output() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/drained_volume.json",
            "--vars",
            "vol.p,vol.p",
        ],
        1,
        &["--vars: `vol.p` is listed twice; each variable is one column"],
    );
}

/// Every entry id of this file, in docs/errors.md order.
const ENTRIES: &[&str] = &[
    "physical_limit",
    "overwrite_input",
    "duplicate_output",
    "number_out_of_range",
    "table_times_decreasing",
    "check_experiment",
    "flag_not_finite",
    "flag_grid_too_large",
    "flag_output_rows",
    "analysis_non_finite",
    "expr_too_long",
    "initial_newton",
    "sliding_mode",
    "interrupted",
    "io",
    "invalid_json",
    "wrong_type",
    "null_value",
    "unknown_key",
    "missing_key",
    "duplicate_key",
    "duplicate_instance",
    "format",
    "format_missing",
    "invalid_name",
    "reserved_name",
    "unparsable_unit",
    "wrong_dimension",
    "fluid_viscosity_kinematic",
    "super_param_dimension",
    "expr_dimension_mismatch",
    "expr_dimension",
    "super_param_text",
    "not_a_quantity",
    "expr_syntax",
    "unknown_name",
    "time_not_allowed",
    "parameter_cycle",
    "non_scalar_parameter",
    "missing_extends",
    "extends_cycle",
    "super_cycle",
    "no_ports",
    "unknown_super_param",
    "unknown_super_port",
    "unknown_instance",
    "bad_port_ref",
    "short_connection",
    "remove_unknown",
    "fluid_clash",
    "invalid_choice",
    "invalid_value",
    "experiment_non_finite",
    "unknown_type",
    "unknown_param",
    "missing_param",
    "param_value",
    "component_error",
    "unknown_port",
    "mixed_domains",
    "two_drivers",
    "no_signal_driver",
    "unconnected_input",
    "unknown_init_var",
    "init_not_state",
    "unknown_output",
    "unknown_override",
    "structural_override",
    "unbalanced",
    "singular",
    "contradiction",
    "usage_unknown_flag",
    "usage_missing_model",
    "usage_unknown_command",
    "flag_t_end",
    "flag_output_interval",
    "flag_solver",
    "flag_solver_explicit",
    "flag_initial",
    "flag_vars",
    "flag_set_syntax",
    "flag_set_dimension",
    "flag_set_value",
    "flag_out_extension",
    "flag_out_model",
    "flag_plot_extension",
    "flag_units",
    "flag_units_dimension",
    "flag_plot_group",
    "flag_report_out",
    "io_out",
    "flag_equilibrium_t",
    "flag_modes_at",
    "flag_modes_from_time",
    "flag_sweep_param_syntax",
    "flag_sweep_param_count",
    "flag_sweep_param_unknown",
    "flag_sweep_three",
    "flag_sweep_log",
    "flag_sweep_out",
    "flag_refine_hopf",
    "flag_freqresp_input",
    "flag_freqresp_output",
    "flag_freqresp_freq",
    "flag_freqresp_range",
    "flag_library_type",
    "step_failed",
    "non_finite_state",
    "non_finite_output",
    "too_many_steps",
    "invalid_option",
    "no_equilibrium",
    "no_equilibrium_modes",
    "no_equilibrium_initial",
];

/// The `check MODEL` entries: `check --json` gives `ok: false` and a non-empty
/// JSON location for each.
const CHECK_ENTRIES: &[(&str, &str)] = &[
    (
        "expr_too_long",
        "tests/fixtures/catalogue/expr_too_long.json",
    ),
    ("io", "tests/fixtures/catalogue/no_such_model.json"),
    ("invalid_json", "tests/fixtures/errors/invalid_json.json"),
    ("wrong_type", "tests/fixtures/catalogue/wrong_type.json"),
    ("null_value", "tests/fixtures/catalogue/null_value.json"),
    ("unknown_key", "tests/fixtures/catalogue/unknown_key.json"),
    ("missing_key", "tests/fixtures/catalogue/missing_key.json"),
    (
        "duplicate_key",
        "tests/fixtures/catalogue/duplicate_key.json",
    ),
    (
        "duplicate_instance",
        "tests/fixtures/errors/duplicate_instance.json",
    ),
    ("format", "tests/fixtures/catalogue/format.json"),
    (
        "format_missing",
        "tests/fixtures/catalogue/format_missing.json",
    ),
    ("invalid_name", "tests/fixtures/catalogue/invalid_name.json"),
    (
        "reserved_name",
        "tests/fixtures/catalogue/reserved_name.json",
    ),
    (
        "unparsable_unit",
        "tests/fixtures/errors/unparsable_unit.json",
    ),
    (
        "wrong_dimension",
        "tests/fixtures/errors/wrong_dimension.json",
    ),
    (
        "fluid_viscosity_kinematic",
        "tests/fixtures/catalogue/fluid_viscosity_kinematic.json",
    ),
    (
        "super_param_dimension",
        "tests/fixtures/catalogue/super_param_dimension.json",
    ),
    (
        "expr_dimension_mismatch",
        "tests/fixtures/catalogue/expr_dimension_mismatch.json",
    ),
    (
        "expr_dimension",
        "tests/fixtures/catalogue/expr_dimension.json",
    ),
    (
        "super_param_text",
        "tests/fixtures/catalogue/super_param_text.json",
    ),
    (
        "not_a_quantity",
        "tests/fixtures/catalogue/not_a_quantity.json",
    ),
    ("expr_syntax", "tests/fixtures/catalogue/expr_syntax.json"),
    ("unknown_name", "tests/fixtures/catalogue/unknown_name.json"),
    (
        "time_not_allowed",
        "tests/fixtures/catalogue/time_not_allowed.json",
    ),
    (
        "parameter_cycle",
        "tests/fixtures/catalogue/parameter_cycle.json",
    ),
    (
        "non_scalar_parameter",
        "tests/fixtures/catalogue/non_scalar_parameter.json",
    ),
    (
        "missing_extends",
        "tests/fixtures/errors/missing_extends.json",
    ),
    (
        "extends_cycle",
        "tests/fixtures/catalogue/extends_cycle.json",
    ),
    ("super_cycle", "tests/fixtures/errors/super_cycle.json"),
    ("no_ports", "tests/fixtures/catalogue/no_ports.json"),
    (
        "unknown_super_param",
        "tests/fixtures/catalogue/unknown_super_param.json",
    ),
    (
        "unknown_super_port",
        "tests/fixtures/catalogue/unknown_super_port.json",
    ),
    (
        "unknown_instance",
        "tests/fixtures/catalogue/unknown_instance.json",
    ),
    ("bad_port_ref", "tests/fixtures/catalogue/bad_port_ref.json"),
    (
        "short_connection",
        "tests/fixtures/catalogue/short_connection.json",
    ),
    (
        "remove_unknown",
        "tests/fixtures/catalogue/remove_unknown.json",
    ),
    ("fluid_clash", "tests/fixtures/catalogue/fluid_clash.json"),
    (
        "invalid_choice",
        "tests/fixtures/catalogue/invalid_choice.json",
    ),
    (
        "invalid_value",
        "tests/fixtures/catalogue/invalid_value.json",
    ),
    ("unknown_type", "tests/fixtures/errors/unknown_type.json"),
    ("unknown_param", "tests/fixtures/errors/unknown_param.json"),
    ("missing_param", "tests/fixtures/errors/missing_param.json"),
    ("param_value", "tests/fixtures/catalogue/param_value.json"),
    (
        "component_error",
        "tests/fixtures/catalogue/component_error.json",
    ),
    ("unknown_port", "tests/fixtures/errors/unknown_port.json"),
    ("mixed_domains", "tests/fixtures/errors/mixed_domains.json"),
    ("two_drivers", "tests/fixtures/errors/two_drivers.json"),
    (
        "no_signal_driver",
        "tests/fixtures/catalogue/no_signal_driver.json",
    ),
    (
        "unconnected_input",
        "tests/fixtures/errors/unconnected_input.json",
    ),
    (
        "unknown_init_var",
        "tests/fixtures/catalogue/unknown_init_var.json",
    ),
    (
        "init_not_state",
        "tests/fixtures/catalogue/init_not_state.json",
    ),
    (
        "unknown_output",
        "tests/fixtures/catalogue/unknown_output.json",
    ),
    ("unbalanced", "tests/fixtures/errors/unbalanced.json"),
    (
        "singular",
        "tests/fixtures/errors/force_on_free_spring.json",
    ),
    (
        "contradiction",
        "tests/fixtures/errors/over_constrained.json",
    ),
];

#[test]
fn every_entry_is_documented() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/errors.md"))
        .expect("docs/errors.md");
    let missing: Vec<&&str> = ENTRIES
        .iter()
        .filter(|e| !doc.contains(&format!("### `{e}`")))
        .collect();
    assert!(
        missing.is_empty(),
        "entries without a section in docs/errors.md: {missing:?}"
    );
}

#[test]
fn every_catalogue_fixture_has_an_entry() {
    let used = [
        "bad_port_ref.json",
        "blow_up.json",
        "component_error.json",
        "duplicate_key.json",
        "experiment_negative_t_end.json",
        "experiment_non_finite.json",
        "expr_dimension.json",
        "expr_dimension_mismatch.json",
        "expr_syntax.json",
        "expr_too_long.json",
        "extends_cycle.json",
        "fluid_clash.json",
        "fluid_viscosity_kinematic.json",
        "format.json",
        "format_missing.json",
        "init_not_state.json",
        "invalid_choice.json",
        "invalid_name.json",
        "invalid_value.json",
        "missing_key.json",
        "nan_mass.json",
        "nan_output.json",
        "no_equilibrium.json",
        "no_ports.json",
        "no_signal_driver.json",
        "no_such_model.json",
        "non_scalar_parameter.json",
        "not_a_quantity.json",
        "null_value.json",
        "number_out_of_range.json",
        "ok.json",
        "param_value.json",
        "parameter_cycle.json",
        "remove_unknown.json",
        "structural_override.json",
        "reserved_name.json",
        "short_connection.json",
        "super_param_dimension.json",
        "super_param_text.json",
        "table_times_decreasing.json",
        "time_not_allowed.json",
        "too_many_steps.json",
        "unknown_init_var.json",
        "unknown_instance.json",
        "unknown_key.json",
        "unknown_name.json",
        "unknown_output.json",
        "unknown_super_param.json",
        "unknown_super_port.json",
        "wrong_type.json",
        // issue 14 / 18: component definitions and parameter domains (tests/issue14_errors.rs)
        "def_der_parameter.json",
        "def_dimension.json",
        "def_extends_cycle.json",
        "def_partial_type.json",
        "def_shadows_library.json",
        "def_unbalanced.json",
        "def_unknown_domain.json",
        "def_unknown_name.json",
        "negative_mass.json",
        "negative_viscosity.json",
        "zero_volume.json",
        "drained_volume.json",
        "extends_variant.json",
    ];
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/catalogue");
    let mut orphans = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        // parts/ holds bases and super-components; the others are used by tests/robustness.rs
        // (`robust_*`) or document known bugs below (`non_finite.json`).
        if name.ends_with(".json")
            && !used.contains(&name.as_str())
            && !name.starts_with("robust_")
            && !matches!(
                name.as_str(),
                "non_finite.json" | "pipe_huge_segments.json" | "top_level_array.json"
            )
        {
            orphans.push(name);
        }
    }
    assert!(orphans.is_empty(), "fixtures without an entry: {orphans:?}");
}

#[test]
fn check_json_gives_the_location_of_every_check_entry() {
    for (id, model) in CHECK_ENTRIES {
        let run = kirchhoff(&["check", "--json", model]);
        assert_eq!(run.code, 1, "{id}: check --json exit status {}", run.code);
        let v: serde_json::Value = serde_json::from_str(run.stdout.trim())
            .unwrap_or_else(|e| panic!("{id}: check --json printed no JSON ({e}): {}", run.stdout));
        assert_eq!(v["ok"], false, "{id}: {v}");
        let path = v["errors"][0]["path"].as_str().unwrap_or("");
        assert!(
            !path.is_empty(),
            "{id}: check --json gives no location: {v}"
        );
        assert!(
            v["errors"][0]["message"]
                .as_str()
                .is_some_and(|m| !m.is_empty()),
            "{id}: {v}"
        );
    }
}

// ---------------------------------------------------------------- known bugs
// Inputs the tool accepts although they are invalid. Ignored until fixed; run
// with `cargo test --test all errors_catalogue:: -- --ignored`.

/// A component parameter that evaluates to infinity (`m = 1/0`) is accepted by
/// `check` and `simulate`; experiment settings are checked (`experiment_non_finite`).
#[test]
fn non_finite_parameters_are_rejected() {
    expect(
        &["check", "tests/fixtures/catalogue/non_finite.json"],
        1,
        &["parameters.a", "inf", "must be finite"],
    );
}

/// A NaN parameter (`sqrt(-1)`) is accepted by `check`; `simulate` only fails
/// later with "non-finite state" and no location.
#[test]
fn nan_parameters_are_rejected_by_check() {
    expect(
        &["check", "tests/fixtures/catalogue/nan_mass.json"],
        1,
        &["parameters.m0", "NaN"],
    );
}

/// `--t-end 2kg` (a mass) is accepted as 2 s.
#[test]
fn bug_t_end_of_the_wrong_dimension_is_accepted() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--t-end",
            "2kg",
        ],
        1,
        &["--t-end", "kg"],
    );
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--output-interval",
            "1kg",
        ],
        1,
        &["--output-interval", "kg"],
    );
}

/// `--rtol 0` is invalid input (status 1, naming the flag), not a numerical failure (3).
#[test]
fn bug_rtol_out_of_range_is_invalid_input() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--rtol",
            "0",
        ],
        1,
        &["--rtol"],
    );
}

/// `--plot results.gif` is refused only after the whole simulation ran and its
/// CSV was printed on standard output; the flag should be checked first.
#[test]
fn bug_plot_extension_is_checked_after_the_run() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--plot",
            "results.gif",
        ],
        1,
        &["--plot"],
    );
}

/// `hydraulic.Pipe` with `segments: 1e12` aborts (exit 134, "memory allocation
/// of 32000000000016 bytes failed") instead of refusing the value.
#[test]
fn a_huge_pipe_segment_count_is_refused() {
    let run = kirchhoff(&["check", "tests/fixtures/catalogue/pipe_huge_segments.json"]);
    assert_eq!(
        run.code,
        1,
        "exit {}: {}",
        run.code,
        &run.stderr[..run.stderr.len().min(500)]
    );
    assert!(
        run.stderr.contains("components.pipe.params.segments"),
        "{}",
        run.stderr
    );
}

/// A top-level array gives an empty location: `error: : expected an object, found an array`.
#[test]
fn bug_top_level_error_has_an_empty_location() {
    let run = expect(
        &["check", "tests/fixtures/catalogue/top_level_array.json"],
        1,
        &["expected an object, found an array"],
    );
    assert!(!run.stderr.starts_with("error: :"), "{}", run.stderr);
}
