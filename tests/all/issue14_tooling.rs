//! Issue 14, item 8: `kirchhoff library` lists definitions from files with
//! real values (numbers, `null`, domains, choices — no Rust debug strings),
//! and `check --json` reports the model's own components.

use crate::common;

use common::binary::kirchhoff;

fn json(args: &[&str]) -> serde_json::Value {
    let run = kirchhoff(args);
    assert_eq!(run.code, 0, "{args:?}: {}", run.stderr);
    serde_json::from_str(run.stdout.trim()).unwrap_or_else(|e| panic!("{e}: {}", run.stdout))
}

#[test]
fn issue14_library_json_gives_values_units_domains_and_choices() {
    let v = json(&["library", "--json", "translational.Mass"]);
    let m = &v["params"][0];
    assert_eq!(m["name"], "m");
    assert_eq!(
        m["default"],
        serde_json::Value::Null,
        "a required mass has no default"
    );
    assert_eq!(m["required"], true);
    assert_eq!(m["unit"], "kg");
    assert_eq!(m["domain"]["text"], "> 0");
    assert_eq!(m["domain"]["exclusive_min"], true);
    assert_eq!(v["source"], "rust");
    // no Rust debug strings anywhere in the whole listing
    let all = kirchhoff(&["library", "--json"]);
    for debug in ["Number(", "Required", "Optional", "Text(\""] {
        assert!(!all.stdout.contains(debug), "`{debug}` in library --json");
    }
    let pipe = json(&["library", "--json", "hydraulic.Pipe"]);
    let model = pipe["params"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "model")
        .unwrap()
        .clone();
    assert_eq!(model["default"], "distributed");
    assert!(model["choices"].as_array().unwrap().len() >= 4, "{model}");
    // a built-in definition says so and where it is written
    let mc = json(&["library", "--json", "brake.MasterCylinder"]);
    assert_eq!(mc["source"], "built-in definition");
    assert!(mc["file"].as_str().unwrap().contains("MasterCylinder.json"));
}

#[test]
fn issue14_library_lists_the_definitions_of_a_file() {
    let v = json(&[
        "library",
        "--json",
        "--with",
        "tests/fixtures/definitions/free_vibration.json",
    ]);
    let types: Vec<&str> = v
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["source"] == "definition")
        .map(|c| c["type"].as_str().unwrap())
        .collect();
    assert_eq!(types, ["user.Wall", "user.SpringDamper", "user.Mass"]);
    let text = kirchhoff(&[
        "library",
        "--with",
        "tests/fixtures/definitions/cubic_spring.json",
    ]);
    assert!(
        text.stdout
            .lines()
            .any(|l| l.starts_with("user.CubicSpring") && l.contains("cubic_spring.json")),
        "{}",
        text.stdout
    );
}

#[test]
fn issue14_check_json_reports_user_components() {
    let v = json(&[
        "check",
        "--json",
        "tests/fixtures/definitions/free_vibration.json",
    ]);
    let users = v["user_components"].as_array().unwrap();
    let names: Vec<(&str, &str)> = users
        .iter()
        .map(|u| (u["name"].as_str().unwrap(), u["type"].as_str().unwrap()))
        .collect();
    assert_eq!(
        names,
        [
            ("wall", "user.Wall"),
            ("spring", "user.SpringDamper"),
            ("mass", "user.Mass")
        ]
    );
    assert!(users[2]["definition"]
        .as_str()
        .unwrap()
        .contains("mass.json"));
}
