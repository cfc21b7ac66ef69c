//! Issue 14 (and issue 18 item 3): the catalogue entries of component
//! definitions and of parameter domains, each through the real binary on
//! its fixture under tests/fixtures/catalogue/: exit status 1, the message
//! starts with the JSON location (or the flag) and says what was expected.
//! Their sections are in docs/errors.md.

use crate::common;

use common::binary::expect_status;

fn expect(args: &[&str], fragments: &[&str]) {
    let run = expect_status(args, 1, fragments);
    assert!(run.stderr.starts_with("error: "), "{}", run.stderr);
    assert!(run.stdout.is_empty(), "{}", run.stdout);
}

fn check(fixture: &str, fragments: &[&str]) {
    expect(
        &["check", &format!("tests/fixtures/catalogue/{fixture}")],
        fragments,
    );
}

/// Unknown name in a definition's equation, with "did you mean" (`DefinitionError::UnknownName`).
#[test]
fn issue14_def_unknown_name() {
    check(
        "def_unknown_name.json",
        &[
            "error: definitions.user.Spring.equations[0]:",
            "unknown name `s_rell` in equation `f = k*s_rell`",
            "did you mean `s_rel`?",
        ],
    );
}

/// A definition with fewer equations than unknowns (`DefinitionError::Unbalanced`).
#[test]
fn issue14_def_unbalanced() {
    check(
        "def_unbalanced.json",
        &[
            "error: definitions.user.Spring.equations:",
            "3 equations for 4 unknowns (`s_rel`, `f`, `a.f`, `b.f`)",
        ],
    );
}

/// A term of the wrong dimension in a definition file (`DefinitionError::DimensionMismatch`).
#[test]
fn issue14_def_dimension() {
    check(
        "def_dimension.json",
        &[
            "parts/bad_spring.json: component.equations[0]:",
            "in equation `f = k*s_rel + k*s_rel^2`",
            "the term `k*s_rel^2` has dimension N*m but `f` has N",
        ],
    );
}

/// `der()` of a parameter (`DefinitionError::DerOfParameter`).
#[test]
fn issue14_def_der_parameter() {
    check(
        "def_der_parameter.json",
        &[
            "definitions.user.Spring.equations[0]:",
            "`der(k)` is the derivative of a constant",
        ],
    );
}

/// Definitions that extend each other (`DefinitionError::ExtendsCycle`).
#[test]
fn issue14_def_extends_cycle() {
    check(
        "def_extends_cycle.json",
        &[
            "definitions.user.B.extends:",
            "in a cycle: user.A -> user.B -> user.A",
        ],
    );
}

/// A definition named like a library type (`DefinitionError::ShadowsLibrary`).
#[test]
fn issue14_def_shadows_library() {
    check(
        "def_shadows_library.json",
        &[
            "definitions.translational.Spring.type:",
            "`translational.Spring` is a type of the built-in library",
        ],
    );
}

/// A port of an unknown domain (`NetlistError::UnknownDomain`).
#[test]
fn issue14_def_unknown_domain() {
    check(
        "def_unknown_domain.json",
        &[
            "definitions.user.Spring.ports.a.domain:",
            "unknown port domain `translation`",
            "`translational`",
        ],
    );
}

/// A partial model used as a component (`FlattenError::PartialType`).
#[test]
fn issue14_def_partial_type() {
    check(
        "def_partial_type.json",
        &[
            "components.spring.type:",
            "`translational.Compliant` is a partial model",
        ],
    );
}

/// A mass of −1 kg (`FlattenError::OutOfDomain`).
#[test]
fn issue18_negative_mass() {
    check(
        "negative_mass.json",
        &[
            "error: components.mass.params.m:",
            "mass.m = -1 is outside its physical domain: it must be > 0",
        ],
    );
}

/// A volume of 0 m³ (`FlattenError::OutOfDomain`).
#[test]
fn issue18_zero_volume() {
    check(
        "zero_volume.json",
        &["components.vol.params.V:", "vol.V = 0", "must be > 0"],
    );
}

/// A fluid of negative viscosity (`FlattenError::OutOfDomain`).
#[test]
fn issue18_negative_viscosity() {
    check(
        "negative_viscosity.json",
        &[
            "fluids.oil.viscosity:",
            "fluids.oil.viscosity = -0.01",
            "must be > 0",
        ],
    );
}

/// `--set` of a physically impossible value names the flag (`FlattenError::OutOfDomain`).
#[test]
fn issue18_set_negative_mass() {
    expect(
        &[
            "simulate",
            "tests/fixtures/catalogue/ok.json",
            "--set",
            "mass.m=-2",
        ],
        &["error: --set mass.m:", "mass.m = -2", "must be > 0"],
    );
}

/// A sweep range reaching outside the domain is refused before the sweep, naming the point.
#[test]
fn issue18_sweep_point_out_of_domain() {
    expect(
        &[
            "sweep",
            "tests/fixtures/catalogue/ok.json",
            "--param",
            "mass.m=-1:1:3",
        ],
        &["error: --param mass.m = -1:", "mass.m = -1", "must be > 0"],
    );
}

/// Every entry of this file has a section in docs/errors.md.
#[test]
fn issue14_entries_are_documented() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/errors.md"))
        .expect("docs/errors.md");
    for id in [
        "def_unknown_name",
        "def_unbalanced",
        "def_dimension",
        "def_der_parameter",
        "def_extends_cycle",
        "def_shadows_library",
        "def_unknown_domain",
        "def_partial_type",
        "negative_mass",
        "zero_volume",
        "negative_viscosity",
        "set_out_of_domain",
    ] {
        assert!(doc.contains(&format!("### `{id}`")), "no section `{id}`");
    }
}
