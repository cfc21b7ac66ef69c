//! The real `kirchhoff` binary on invalid netlists (tests/fixtures/errors/):
//! exit status 1 and a message that names the JSON location and what was
//! expected (docs/spec/netlist.md "Errors", docs/spec/cli.md "Exit
//! status"); `check --json` on an error; a usage error exits 2.

use crate::common;

use common::binary::kirchhoff;
use std::path::PathBuf;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/errors")
        .join(name)
}

/// `kirchhoff check <fixture>`: exit status 1; the standard error.
fn check_fails(name: &str) -> String {
    let path = fixture(name);
    assert!(path.is_file(), "missing fixture {}", path.display());
    let run = kirchhoff(&["check", path.to_str().unwrap()]);
    assert_eq!(
        run.code, 1,
        "check {name}: exit status {} (expected 1)\nstderr: {}",
        run.code, run.stderr
    );
    assert!(
        run.stdout.is_empty(),
        "check {name}: unexpected standard output: {}",
        run.stdout
    );
    run.stderr
}

/// Require every fragment in the message.
fn assert_mentions(stderr: &str, fragments: &[&str]) {
    for f in fragments {
        assert!(
            stderr.contains(f),
            "the message does not mention `{f}`:\n{stderr}"
        );
    }
}

fn fixtures() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(fixture(""))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".json"))
        .collect();
    names.sort();
    names
}

#[test]
fn a_valid_model_checks_ok() {
    let run = kirchhoff(&["check", "models/msl/Translational_Oscillator.json"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
}

#[test]
fn invalid_json_names_the_file_line_and_column() {
    let e = check_fails("invalid_json.json");
    assert_mentions(
        &e,
        &[
            "invalid_json.json",
            "invalid JSON",
            "line 6, column 3",
            "trailing comma",
        ],
    );
}

#[test]
fn unknown_component_type_names_the_type_key_and_suggests() {
    let e = check_fails("unknown_type.json");
    assert_mentions(
        &e,
        &[
            "components.mass.type",
            "unknown component type `translational.Masss`",
            "`translational.Mass`",
        ],
    );
}

#[test]
fn unknown_port_names_the_connection_and_lists_the_ports() {
    let e = check_fails("unknown_port.json");
    assert_mentions(&e, &["connections[1][0]", "no port `c`", "`a`, `b`"]);
}

#[test]
fn unknown_parameter_names_it_and_lists_the_parameters() {
    let e = check_fails("unknown_param.json");
    assert_mentions(
        &e,
        &[
            "components.spring.params.c",
            "no parameter `c`",
            "`k`, `s_rel0`",
        ],
    );
}

#[test]
fn missing_parameter_names_it_and_its_unit() {
    let e = check_fails("missing_param.json");
    assert_mentions(
        &e,
        &["components.spring.params", "needs parameter `k`", "N/m"],
    );
}

#[test]
fn wrong_unit_dimension_names_the_unit_found_and_expected() {
    let e = check_fails("wrong_dimension.json");
    assert_mentions(
        &e,
        &[
            "components.spring.params.k",
            "`kN*s/m`",
            "dimension N*s/m",
            "expected N/m",
        ],
    );
}

#[test]
fn unparsable_unit_names_the_parameter_and_the_text() {
    let e = check_fails("unparsable_unit.json");
    assert_mentions(
        &e,
        &["components.mass.params.m", "unknown unit `kgg`", "`1 kgg`"],
    );
}

#[test]
fn unparsable_unit_suggests_the_unit_meant() {
    let e = check_fails("unparsable_unit.json");
    assert_mentions(&e, &["did you mean `kg`?"]);
    assert!(
        !e.contains("kg*g"),
        "suggests a unit of the wrong dimension:\n{e}"
    );
}

#[test]
fn ports_of_different_domains_in_one_connection() {
    let e = check_fails("mixed_domains.json");
    assert_mentions(
        &e,
        &[
            "connections[1]",
            "`mass.b` is a translational port",
            "`inertia.a` is a rotational port",
        ],
    );
}

#[test]
fn unconnected_signal_input_is_an_error() {
    let e = check_fails("unconnected_input.json");
    assert_mentions(
        &e,
        &[
            "components.force",
            "signal input `force.f` is not connected",
            "connect an output",
        ],
    );
}

#[test]
fn two_outputs_driving_one_input() {
    let e = check_fails("two_drivers.json");
    assert_mentions(
        &e,
        &["connections[0]", "`one.y`, `two.y`", "exactly one source"],
    );
}

#[test]
fn duplicated_instance_name() {
    let e = check_fails("duplicate_instance.json");
    assert_mentions(&e, &["components.mass", "duplicate instance name `mass`"]);
}

#[test]
fn missing_extends_file() {
    let e = check_fails("missing_extends.json");
    assert_mentions(&e, &["extends", "no_such_base.json", "cannot read"]);
}

#[test]
fn cycle_of_super_components() {
    let e = check_fails("super_cycle.json");
    assert_mentions(
        &e,
        &[
            "components.inner.type",
            "in a cycle",
            "cycle_a.json -> ",
            "cycle_b.json -> ",
        ],
    );
}

#[test]
fn over_constrained_two_position_sources_on_one_flange() {
    let e = check_fails("over_constrained.json");
    assert_mentions(
        &e,
        &[
            "connections[2]",
            "over-constrained",
            "pos1.flange.x",
            "pos2.flange.x",
        ],
    );
}

#[test]
fn unbalanced_model_names_the_undetermined_variable() {
    let e = check_fails("unbalanced.json");
    assert_mentions(&e, &["unbalanced", "under-constrained", "pos1.flange.f"]);
}

#[test]
fn unbalanced_model_names_the_json_location() {
    let e = check_fails("unbalanced.json");
    assert!(
        e.contains("connections[1]") || e.contains("components.pos1"),
        "no JSON location:\n{e}"
    );
}

#[test]
fn force_on_a_massless_spring_with_a_free_end() {
    let e = check_fails("force_on_free_spring.json");
    assert_mentions(&e, &["spring.b"]);
}

#[test]
fn force_on_a_massless_spring_names_the_location_and_the_cause() {
    let e = check_fails("force_on_free_spring.json");
    assert_mentions(&e, &["components.spring"]);
    assert!(
        !e.contains("prescribe the same motion"),
        "misleading hint:\n{e}"
    );
}

#[test]
fn check_json_on_an_error_prints_ok_false_with_path_and_message() {
    let path = fixture("unknown_param.json");
    let run = kirchhoff(&["check", "--json", path.to_str().unwrap()]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    let v: serde_json::Value =
        serde_json::from_str(run.stdout.trim()).expect("check --json printed no JSON");
    assert_eq!(v["ok"], false);
    let errors = v["errors"].as_array().expect("no `errors` array");
    assert_eq!(errors.len(), 1, "{v}");
    assert_eq!(errors[0]["path"], "components.spring.params.c");
    assert!(
        errors[0]["message"]
            .as_str()
            .unwrap()
            .contains("no parameter `c`"),
        "{v}"
    );
}

/// Every fixture: `check --json` exits 1 with `{"ok": false, "errors": [{"path", "message"}]}`.
#[test]
fn check_json_reports_every_fixture() {
    for name in fixtures() {
        let path = fixture(&name);
        let run = kirchhoff(&["check", "--json", path.to_str().unwrap()]);
        assert_eq!(run.code, 1, "check --json {name}: exit status {}", run.code);
        let v: serde_json::Value = serde_json::from_str(run.stdout.trim())
            .unwrap_or_else(|e| panic!("{name}: not JSON ({e}): {}", run.stdout));
        assert_eq!(v["ok"], false, "{name}: {v}");
        let errors = v["errors"]
            .as_array()
            .unwrap_or_else(|| panic!("{name}: no `errors` array: {v}"));
        assert!(!errors.is_empty(), "{name}: empty `errors`");
        for e in errors {
            assert!(
                e["path"].is_string() && e["message"].is_string(),
                "{name}: {e}"
            );
        }
    }
}

#[test]
fn check_json_path_is_a_json_location_for_every_fixture() {
    let mut empty = Vec::new();
    for name in fixtures() {
        let path = fixture(&name);
        let run = kirchhoff(&["check", "--json", path.to_str().unwrap()]);
        let v: serde_json::Value = serde_json::from_str(run.stdout.trim()).unwrap();
        if v["errors"][0]["path"].as_str().unwrap_or("").is_empty() {
            empty.push(format!("{name}: {}", v["errors"][0]["message"]));
        }
    }
    assert!(
        empty.is_empty(),
        "errors without a path:\n{}",
        empty.join("\n")
    );
}

#[test]
fn unknown_flag_is_a_usage_error() {
    let path = fixture("unknown_param.json");
    let run = kirchhoff(&["check", "--bogus", path.to_str().unwrap()]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert_mentions(&run.stderr, &["--bogus", "Usage"]);
}
