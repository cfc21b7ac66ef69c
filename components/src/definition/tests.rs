use indexmap::IndexMap;
use kirchhoff_netlist::{parse_definition, Definition};

use super::*;
use crate::testing::Isolated;

fn def(json_component: &str) -> Definition {
    let text = format!(r#"{{"format": "kirchhoff/1", "component": {json_component}}}"#);
    parse_definition(&text, std::path::Path::new("part.json")).unwrap_or_else(|e| panic!("{e}"))
}

fn library(defs: &[Definition]) -> Result<Library, DefinitionError> {
    let map: IndexMap<String, Definition> = defs
        .iter()
        .map(|d| (d.type_name.clone(), d.clone()))
        .collect();
    Library::with_definitions(&map)
}

const SPRING: &str = r#"{"type": "user.Spring", "extends": "translational.Compliant",
    "params": {"k": {"unit": "N/m", "min": 0, "exclusive_min": true}},
    "equations": ["f = k*s_rel"]}"#;

#[test]
fn a_definition_lowers_to_the_equations_a_rust_component_writes() {
    let lib = library(&[def(SPRING)]).unwrap();
    let c = lib.lookup("user.Spring").expect("defined");
    let spec = c.spec();
    assert_eq!(
        spec.ports.iter().map(|p| p.name).collect::<Vec<_>>(),
        ["a", "b"],
        "the base's ports"
    );
    assert_eq!(spec.params[0].bounds.to_string(), "> 0");
    let iso = Isolated::new(c, &[("k", 1e3)]).unwrap();
    assert_eq!(
        iso.printed(),
        [
            "0 = s_rel - (b.x - a.x)",
            "0 = b.f - f",
            "0 = f + a.f",
            "0 = f - k*s_rel"
        ]
    );
    // the Rust spring's force law is the same expression in the same pool
    let rust = Isolated::new(
        crate::lookup("translational.Spring").unwrap(),
        &[("k", 1e3)],
    );
    assert!(rust.is_ok());
}

#[test]
fn states_are_the_variables_whose_derivative_appears() {
    let d = def(
        r#"{"type": "user.Mass", "ports": {"a": {"domain": "translational"}},
        "params": {"m": {"unit": "kg"}},
        "vars": {"x": {"unit": "m", "start": "5 mm"}, "v": {"unit": "m/s"}, "p": {"unit": "N*s"}},
        "equations": ["a.x = x", "der(x) = v", "p = m*v", "m*der(v) = a.f"]}"#,
    );
    let lib = library(&[d]).unwrap();
    let spec = lib.lookup("user.Mass").unwrap().spec();
    let states: Vec<(&str, bool, Option<f64>)> = spec
        .vars
        .iter()
        .map(|v| (v.name, v.state, v.start))
        .collect();
    assert_eq!(
        states,
        [
            ("x", true, Some(0.005)),
            ("v", true, None),
            ("p", false, None)
        ]
    );
}

fn error_of(component: &str) -> DefinitionError {
    match library(&[def(component)]) {
        Ok(_) => panic!("accepted: {component}"),
        Err(e) => e,
    }
}

#[test]
fn issue14_unknown_name_in_an_equation_is_named_with_a_suggestion() {
    let e = error_of(
        r#"{"type": "user.Spring", "extends": "translational.Compliant",
        "params": {"k": {"unit": "N/m"}}, "equations": ["f = k*s_rell"]}"#,
    );
    assert_eq!(e.path(), "part.json: component.equations[0]");
    let msg = e.to_string();
    assert!(msg.contains("unknown name `s_rell`"), "{msg}");
    assert!(msg.contains("did you mean `s_rel`?"), "{msg}");
    assert!(msg.contains("`f = k*s_rell`"), "{msg}");
}

#[test]
fn issue14_unbalanced_definition_counts_equations_and_unknowns() {
    let e = error_of(
        r#"{"type": "user.Mass", "ports": {"a": {"domain": "translational"}},
        "params": {"m": {"unit": "kg"}}, "vars": {"x": {"unit": "m"}, "v": {"unit": "m/s"}},
        "equations": ["a.x = x", "der(x) = v"]}"#,
    );
    let msg = e.to_string();
    assert!(
        msg.contains("2 equations for 3 unknowns (`x`, `v`, `a.f`)"),
        "{msg}"
    );
    assert_eq!(e.path(), "part.json: component.equations");
}

#[test]
fn issue14_dimension_mismatch_names_the_term_and_both_dimensions() {
    // k·s_rel² is not a force
    let e = error_of(
        r#"{"type": "user.Spring", "extends": "translational.Compliant",
        "params": {"k": {"unit": "N/m"}}, "equations": ["f = k*s_rel + k*s_rel^2"]}"#,
    );
    match &e {
        DefinitionError::DimensionMismatch {
            path,
            equation,
            term,
            found,
            expected,
            reference,
        } => {
            assert_eq!(path, "part.json: component.equations[0]");
            assert_eq!(equation, "f = k*s_rel + k*s_rel^2");
            assert_eq!(term, "k*s_rel^2");
            assert_eq!(reference, "f");
            assert_eq!(*expected, Dimension::FORCE);
            assert_eq!(*found, Dimension::FORCE * Dimension::LENGTH);
        }
        other => panic!("{other}"),
    }
    // inside a term: the argument of a transcendental function must be dimensionless
    let e = error_of(
        r#"{"type": "user.Spring", "extends": "translational.Compliant",
        "params": {"k": {"unit": "N/m"}}, "equations": ["f = k*sin(s_rel)"]}"#,
    );
    assert!(
        matches!(e, DefinitionError::TermDimension { ref term, .. } if term == "k*sin(s_rel)"),
        "{e}"
    );
}

#[test]
fn issue14_der_of_a_parameter_is_refused() {
    let e = error_of(
        r#"{"type": "user.Spring", "extends": "translational.Compliant",
        "params": {"k": {"unit": "N/m"}}, "equations": ["f = k*s_rel + der(k)*s_rel*1"]}"#,
    );
    assert!(
        matches!(e, DefinitionError::DerOfParameter { ref argument, .. } if argument == "k"),
        "{e}"
    );
}

#[test]
fn issue14_a_cycle_of_extends_is_refused_with_the_chain() {
    let a = def(r#"{"type": "user.A", "extends": "user.B", "partial": true}"#);
    let b = def(r#"{"type": "user.B", "extends": "user.A", "partial": true}"#);
    let e = library(&[a, b]).err().expect("a cycle");
    match &e {
        DefinitionError::ExtendsCycle { chain, .. } => {
            assert_eq!(chain, &["user.A", "user.B", "user.A"]);
        }
        other => panic!("{other}"),
    }
}

#[test]
fn issue14_a_definition_may_not_shadow_a_library_type() {
    let e = error_of(
        r#"{"type": "translational.Spring", "ports": {"a": {"domain": "translational"}},
        "equations": ["a.f = 0"]}"#,
    );
    assert!(
        matches!(e, DefinitionError::ShadowsLibrary { ref type_name, .. } if type_name == "translational.Spring"),
        "{e}"
    );
    // a built-in definition too
    let e = error_of(r#"{"type": "translational.Compliant", "partial": true}"#);
    assert!(matches!(e, DefinitionError::ShadowsLibrary { .. }), "{e}");
}

#[test]
fn extends_of_an_unknown_base_suggests_the_close_one() {
    let e = error_of(r#"{"type": "user.S", "extends": "translational.Complaint"}"#);
    assert!(
        e.to_string()
            .contains("did you mean `translational.Compliant`?"),
        "{e}"
    );
}

#[test]
fn a_derived_definition_cannot_redeclare_a_base_port() {
    let e = error_of(
        r#"{"type": "user.S", "extends": "translational.Compliant",
        "ports": {"a": {"domain": "translational"}}, "equations": ["f = 0"]}"#,
    );
    assert!(
        matches!(e, DefinitionError::Redeclared { what: "port", .. }),
        "{e}"
    );
}

#[test]
fn the_builtin_definitions_load_and_their_partials_are_not_components() {
    let lib = Library::builtin();
    assert!(lib.is_partial("translational.Compliant"));
    assert!(lib.is_partial("hydraulic.TwoPort"));
    assert!(lib.lookup("translational.Compliant").is_none());
    // every Rust component is still found through the library value
    for c in crate::registry::rust_registry() {
        assert!(lib.lookup(c.spec().type_name).is_some());
    }
}
