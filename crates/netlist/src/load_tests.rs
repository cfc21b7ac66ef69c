//! Tests of loading and resolution (fixtures in tests/fixtures/).

use std::path::{Path, PathBuf};

use super::*;
use crate::expr::Expr;
use crate::model::eval_param_table;

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

fn fixture(name: &str) -> PathBuf {
    fixtures().join(name)
}

fn load(name: &str) -> Model {
    load_file(&fixture(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Load inline JSON as if it were a file in the fixtures directory.
fn inline(json: &str) -> Result<Model, NetlistError> {
    load_str(json, &fixture("inline.json"))
}

fn err(json: &str) -> NetlistError {
    match inline(json) {
        Ok(_) => panic!("loaded without error: {json}"),
        Err(e) => e,
    }
}

/// A netlist with the given extra top-level entries.
fn with(body: &str) -> String {
    format!(r#"{{"format": "kirchhoff/1", {body}}}"#)
}

fn label(rel: &str) -> String {
    fixture(rel).display().to_string()
}

#[test]
fn spec_example_loads() {
    let m = load("oscillator.json");
    assert_eq!(m.name, "oscillator");
    assert_eq!(m.description.as_deref(), Some("free text"));
    let k = &m.parameters["k_nom"];
    assert_eq!(k.path, "parameters.k_nom");
    assert_eq!(
        k.value,
        Value::Quantity {
            si: 1e4,
            dim: Dimension::STIFFNESS,
            text: "10 kN/m".into()
        }
    );
    let names: Vec<&str> = m.components.keys().map(String::as_str).collect();
    assert_eq!(names, ["wall", "spring", "mass"]);
    let spring = &m.components["spring"];
    assert_eq!(spring.type_name.value, "translational.Spring");
    assert_eq!(spring.type_name.path, "components.spring.type");
    assert_eq!(spring.path, "components.spring");
    let sk = &spring.params["k"];
    assert_eq!(sk.value, Value::Expr(Expr::Ident("k_nom".into())));
    assert_eq!(sk.path, "components.spring.params.k");
    let mass = &m.components["mass"];
    assert_eq!(mass.params["m"].value, Value::Number(1.0));
    assert_eq!(mass.init["x"].value.as_number(), Some(5e-3));
    assert_eq!(mass.init["v"].value, Value::Number(0.0));
    assert_eq!(mass.init["x"].path, "components.mass.init.x");

    assert_eq!(m.connections.len(), 2);
    let c = &m.connections[1];
    assert_eq!(c.path, "connections[1]");
    assert_eq!(
        c.ports,
        vec![
            PortRef {
                instance: "spring".into(),
                port: "b".into(),
                path: "connections[1][0]".into()
            },
            PortRef {
                instance: "mass".into(),
                port: "a".into(),
                path: "connections[1][1]".into()
            }
        ]
    );
    let outs: Vec<&str> = m
        .outputs
        .as_ref()
        .unwrap()
        .iter()
        .map(|o| o.value.as_str())
        .collect();
    assert_eq!(outs, ["mass.x", "spring.f"]);
    assert_eq!(m.outputs.as_ref().unwrap()[1].path, "outputs[1]");
    assert_eq!(m.initial, Located::new(Initial::Given, "initial"));
    let e = &m.experiment;
    assert_eq!(e.t_end.as_ref().unwrap().value, Value::Number(1.0));
    assert_eq!(
        e.output_interval.as_ref().unwrap().value.as_number(),
        Some(1e-3)
    );
    assert_eq!(e.rtol, Some(Located::new(1e-6, "experiment.rtol")));
    assert_eq!(e.atol.as_ref().unwrap().value, 1e-9);
    let dot4 = &m.fluids["dot4"];
    assert_eq!(dot4.path, "fluids.dot4");
    assert_eq!(dot4.value.bulk_modulus.value.as_number(), Some(1.5e9));
    assert!((dot4.value.viscosity.value.as_number().unwrap() - 1e-2).abs() < 1e-15);
    assert_eq!(dot4.value.density.path, "fluids.dot4.density");
    assert!(m.ports.is_empty());

    let table = eval_param_table(&m, &[]).unwrap();
    assert_eq!(table["k_nom"], 1e4);
}

#[test]
fn spec_page_example_loads() {
    // the example in the contract itself (docs/spec/netlist.md)
    let spec = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/spec/netlist.md");
    let text = std::fs::read_to_string(&spec).unwrap();
    let json = text
        .split("```json")
        .nth(1)
        .and_then(|s| s.split("```").next())
        .unwrap();
    // the same model read from two files: equal but for the files it came from
    let (mut from_spec, mut from_fixture) =
        (load_str(json, &spec).unwrap(), load("oscillator.json"));
    assert_eq!(from_spec.sources, [spec]);
    from_spec.sources.clear();
    from_fixture.sources.clear();
    assert_eq!(from_spec, from_fixture);
}

#[test]
fn docs_examples_parse() {
    // every complete netlist in docs/netlist.md is valid; those that name no
    // other file load completely
    let doc = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/netlist.md");
    let text = std::fs::read_to_string(&doc).unwrap();
    let mut n = 0;
    for block in text.split("```json").skip(1) {
        let json = block.split("```").next().unwrap();
        if !json.contains("\"format\"") {
            continue;
        }
        n += 1;
        if json.contains("\"component\"") {
            // a component definition file
            crate::parse_definition(json, &doc).unwrap_or_else(|e| panic!("{e}\n{json}"));
            continue;
        }
        crate::raw::parse_raw(json, &doc).unwrap_or_else(|e| panic!("{e}\n{json}"));
        if !json.contains("extends") && !json.contains(".json\"") {
            load_str(json, &doc).unwrap_or_else(|e| panic!("{e}\n{json}"));
        }
    }
    assert!(n >= 3, "found only {n} netlists in docs/netlist.md");
}

#[test]
fn extends_replaces_adds_and_removes() {
    let m = load("variant.json");
    assert_eq!(m.name, "two_masses"); // from the base
    assert_eq!(
        m.description.as_deref(),
        Some("damped link, second mass removed")
    );
    let names: Vec<&str> = m.components.keys().map(String::as_str).collect();
    assert_eq!(names, ["wall", "link", "mass", "link2", "sensor"]);
    let link = &m.components["link"];
    assert_eq!(link.type_name.value, "translational.SpringDamper");
    assert_eq!(link.path, "components.link");
    let base = label("base.json");
    assert_eq!(
        m.components["mass"].path,
        format!("{base}: components.mass")
    );
    assert_eq!(
        m.components["mass"].params["m"].path,
        format!("{base}: components.mass.params.m")
    );

    // base connections stay (the mass2 one falls below 2 ports), new appended
    let conns: Vec<Vec<String>> = m
        .connections
        .iter()
        .map(|c| c.ports.iter().map(|p| p.to_string()).collect())
        .collect();
    assert_eq!(
        conns,
        vec![
            vec!["wall.flange", "link.a"],
            vec!["link.b", "mass.a", "link2.a"],
            vec!["mass.b", "sensor.flange"],
        ]
    );
    assert_eq!(m.connections[0].path, format!("{base}: connections[0]"));
    assert_eq!(
        m.connections[1].ports[2].path,
        format!("{base}: connections[1][2]")
    );
    assert_eq!(m.connections[2].path, "connections[0]");

    let outs: Vec<&str> = m
        .outputs
        .as_ref()
        .unwrap()
        .iter()
        .map(|o| o.value.as_str())
        .collect();
    assert_eq!(outs, ["mass.x"]);

    assert_eq!(m.parameters["k_nom"].path, "parameters.k_nom");
    assert_eq!(m.parameters["k_nom"].value.as_number(), Some(2e4));
    assert_eq!(m.parameters["m1"].path, format!("{base}: parameters.m1"));
    assert!(m.parameters.contains_key("d_nom"));
    let keys: Vec<&str> = m.parameters.keys().map(String::as_str).collect();
    assert_eq!(keys, ["k_nom", "m1", "d_nom"]);

    let e = &m.experiment;
    assert_eq!(e.t_end.as_ref().unwrap().value.as_number(), Some(2.0));
    assert_eq!(e.t_end.as_ref().unwrap().path, "experiment.t_end");
    assert_eq!(
        e.rtol.as_ref().unwrap().path,
        format!("{base}: experiment.rtol")
    );

    let t = eval_param_table(&m, &[]).unwrap();
    assert_eq!(t["k_nom"], 2e4);
    assert_eq!(t["m1"], 2.0);
}

#[test]
fn extends_remove_then_re_add_and_port_override() {
    let v = with(
        r#""extends": "base.json", "remove": ["link"],
           "components": {"link": {"type": "translational.Damper", "params": {"d": 1}}},
           "connections": [["wall.flange", "link.a"], ["link.b", "mass.a"]]"#,
    );
    let m = inline(&v).unwrap();
    // removed and added again: at the end, and its old connections are gone
    let names: Vec<&str> = m.components.keys().map(String::as_str).collect();
    assert_eq!(names, ["wall", "mass", "link2", "mass2", "link"]);
    let conns: Vec<String> = m
        .connections
        .iter()
        .map(|c| {
            c.ports
                .iter()
                .map(|p| p.to_string())
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect();
    assert_eq!(
        conns,
        [
            "mass.a link2.a",
            "link2.b mass2.a",
            "wall.flange link.a",
            "link.b mass.a"
        ]
    );
}

#[test]
fn super_components_expand() {
    let m = load("caliper.json");
    let names: Vec<&str> = m.components.keys().map(String::as_str).collect();
    assert_eq!(
        names,
        [
            "wall",
            "pad.k",
            "pad.mass",
            "pad.damp",
            "pair.inner.k",
            "pair.inner.mass",
            "pair.inner.damp",
            "pair.outer.k",
            "pair.outer.mass",
            "pair.outer.damp",
            "disc"
        ]
    );
    let pad_file = label("parts/pad.json");
    let k = &m.components["pad.k"];
    assert_eq!(k.name, "pad.k");
    assert_eq!(k.path, format!("{pad_file}: components.k"));
    assert_eq!(
        k.params["k"].value,
        Value::Expr(Expr::Ident("pad.k_half".into()))
    );
    assert_eq!(
        k.params["k"].path,
        format!("{pad_file}: components.k.params.k")
    );
    assert_eq!(
        m.components["pad.damp"].params["d"].value.to_string(),
        "=0.01*pad.k.k"
    );
    // init override from the outer netlist
    let x = &m.components["pad.mass"].init["x"];
    assert_eq!(x.value.as_number(), Some(1e-3));
    assert_eq!(x.path, "components.pad.init.mass.x");
    assert_eq!(
        m.components["pair.outer.mass"].init["x"].value,
        Value::Number(0.0)
    );

    // parameters: outer first, then each super-component's, overridden
    let p = &m.parameters["pad.k_pad"];
    assert_eq!(p.value, Value::Expr(Expr::Ident("k_nom".into())));
    assert_eq!(p.path, "components.pad.params.k_pad");
    assert_eq!(m.parameters["pad.k_half"].value.to_string(), "=pad.k_pad/2");
    assert_eq!(
        m.parameters["pair.inner.k_pad"].value,
        Value::Expr(Expr::Ident("pair.k_both".into()))
    );
    let t = eval_param_table(&m, &[]).unwrap();
    assert_eq!(t["pad.k_half"], 5e4);
    assert_eq!(t["pad.m_pad"], 0.3);
    assert_eq!(t["pair.inner.k_half"], 4e4);
    assert_eq!(t["pair.outer.k_half"], 2.5e4);
    let t = eval_param_table(&m, &[("pair.k_both".into(), 1e3)]).unwrap();
    assert_eq!(t["pair.inner.k_half"], 500.0);

    // connections through ports, inner ones included, direct flat refs allowed
    let conns: Vec<String> = m
        .connections
        .iter()
        .map(|c| {
            c.ports
                .iter()
                .map(|p| p.to_string())
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect();
    assert_eq!(
        conns,
        [
            "pad.k.b pad.mass.a pad.damp.a",
            "pair.inner.k.b pair.inner.mass.a pair.inner.damp.a",
            "pair.outer.k.b pair.outer.mass.a pair.outer.damp.a",
            "pair.inner.k.a pair.outer.k.a",
            "wall.flange pad.k.a",
            "pad.mass.b disc.a pair.inner.k.a",
            "pair.inner.mass.b pad.k.b",
        ]
    );
    let outer = m
        .connections
        .iter()
        .find(|c| c.path == "connections[0]")
        .unwrap();
    assert_eq!(outer.ports[1].path, "connections[0][1]");
    let inner = &m.connections[0];
    assert_eq!(inner.path, format!("{pad_file}: connections[0]"));

    // one fluid (same values in the pad and the caliper)
    assert_eq!(m.fluids.len(), 1);
    assert_eq!(m.fluids["dot4"].path, "fluids.dot4");
    // inner outputs and experiment are ignored
    assert!(m.outputs.is_none());
    assert!(m.experiment.t_end.is_none());
}

#[test]
fn super_component_override_checks() {
    let e = err(&with(
        r#""components": {"p": {"type": "parts/pad.json", "params": {"k_pad": "5 mm"}}}"#,
    ));
    assert_eq!(e.path(), "components.p.params.k_pad");
    assert_eq!(
        e.message(),
        "unit `mm` has dimension m, expected N/m (e.g. `N/m`, `kN/m`, `lbf/in`)"
    );

    let e = err(&with(
        r#""components": {"p": {"type": "parts/pad.json", "params": {"k_nom": 1}}}"#,
    ));
    assert!(matches!(e, NetlistError::UnknownSuperParam { .. }));
    assert_eq!(e.path(), "components.p.params.k_nom");
    assert!(e.message().contains("`k_pad`, `k_half`, `m_pad`"), "{e}");

    let e = err(&with(
        r#""components": {"p": {"type": "parts/pad.json", "init": {"nothing.x": 1}}}"#,
    ));
    assert_eq!(e.path(), "components.p.init.nothing.x");

    let e = err(&with(
        r#""components": {"p": {"type": "parts/pad.json"}, "m": {"type": "translational.Mass"}},
           "connections": [["p.side", "m.a"]]"#,
    ));
    assert_eq!(e.path(), "connections[0][0]");
    assert_eq!(
        e.message(),
        "super-component `p` has no port `side` (its ports: `back`, `face`)"
    );
}

#[test]
fn super_component_file_errors() {
    let e = err(&with(r#""components": {"p": {"type": "parts/nope.json"}}"#));
    match &e {
        NetlistError::MissingFile { path, file, .. } => {
            assert_eq!(path, "components.p.type");
            assert_eq!(file, &fixture("parts/nope.json"));
        }
        e => panic!("{e:?}"),
    }

    let e = err(&with(
        r#""components": {"p": {"type": "parts/loop_a.json"}}"#,
    ));
    match &e {
        NetlistError::FileCycle { path, chain } => {
            assert_eq!(
                path,
                &format!("{}: components.a.type", label("parts/loop_b.json"))
            );
            let names: Vec<String> = chain
                .iter()
                .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
                .collect();
            assert_eq!(names, ["loop_a.json", "loop_b.json", "loop_a.json"]);
        }
        e => panic!("{e:?}"),
    }
    assert!(e.to_string().contains("cycle"), "{e}");

    let e = err(&with(
        r#""components": {"p": {"type": "parts/no_ports.json"}}"#,
    ));
    assert!(matches!(e, NetlistError::NoPorts { .. }));
    assert_eq!(e.path(), "components.p.type");

    let e = err(&with(
        r#""components": {"p": {"type": "parts/pad.json"}, "q": {"type": "parts/other_oil.json"}}"#,
    ));
    assert!(matches!(e, NetlistError::FluidClash { .. }), "{e}");
    assert_eq!(
        e.path(),
        format!("{}: fluids.dot4", label("parts/other_oil.json"))
    );

    // a super-component file is a netlist of its own
    let m = load("parts/two_pads.json");
    let ports: Vec<String> = m.ports.iter().map(|(k, p)| format!("{k}={p}")).collect();
    assert_eq!(ports, ["a=inner.mass.b", "b=outer.mass.b", "mid=inner.k.a"]);
    assert_eq!(m.ports["a"].path, "ports.a");

    // an error inside a super-component file is reported in that file
    let e = err(&with(
        r#""components": {"p": {"type": "parts/pad.json", "params": {"k_pad": "=kk"}}}"#,
    ));
    assert_eq!(e.path(), "components.p.params.k_pad");
}

#[test]
fn extends_file_errors() {
    let e = err(&with(r#""extends": "missing.json""#));
    match &e {
        NetlistError::MissingFile { path, file, .. } => {
            assert_eq!(path, "extends");
            assert_eq!(file, &fixture("missing.json"));
        }
        e => panic!("{e:?}"),
    }
    assert!(e.to_string().starts_with("extends: cannot read `"), "{e}");

    let e = load_file(&fixture("cycle_a.json")).unwrap_err();
    match &e {
        NetlistError::FileCycle { path, chain } => {
            assert_eq!(path, &format!("{}: extends", label("cycle_b.json")));
            assert_eq!(chain.len(), 3);
        }
        e => panic!("{e:?}"),
    }

    let e = err(&with(
        r#""extends": "base.json", "remove": ["mass", "ghost"]"#,
    ));
    assert_eq!(e.path(), "remove[1]");
    assert!(matches!(e, NetlistError::RemoveUnknown { .. }));
}

#[test]
fn file_errors() {
    let e = load_file(&fixture("nothing_here.json")).unwrap_err();
    assert!(matches!(e, NetlistError::Io { .. }));
    assert_eq!(e.path(), fixture("nothing_here.json").display().to_string());

    let e = err("{\n  \"format\": \"kirchhoff/1\",\n  \"components\": {,}\n}");
    match e {
        NetlistError::InvalidJson {
            file, line, column, ..
        } => {
            assert_eq!(file, fixture("inline.json"));
            assert_eq!((line, column), (3, 18));
        }
        e => panic!("{e:?}"),
    }
}

#[test]
fn structure_errors_name_paths() {
    let cases: &[(&str, &str, &str)] = &[
        (
            r#""components": {"a": {"type": "x"}, "a": {"type": "y"}}"#,
            "components.a",
            "duplicate instance name `a`",
        ),
        (
            r#""components": {"a": {"type": "x", "prams": {}}}"#,
            "components.a.prams",
            "unknown key `prams`",
        ),
        (
            r#""components": {"a-b": {"type": "x"}}"#,
            "components.a-b",
            "invalid instance name",
        ),
        (r#""parameters": {"pi": 3}"#, "parameters.pi", "reserved"),
        (
            r#""parameters": {"2k": 3}"#,
            "parameters.2k",
            "invalid parameter name",
        ),
        (
            r#""components": {"mass": {"type": "translational.Mass"}},
               "connections": [["mass.a", "mas.b"]]"#,
            "connections[0][1]",
            "no component `mas` (in `mas.b`) (did you mean `mass`?)",
        ),
        (
            r#""components": {"m": {"type": "translational.Mass"}},
               "connections": [["m.a"]]"#,
            "connections[0]",
            "at least 2 ports, found 1",
        ),
        (
            r#""components": {"m": {"type": "translational.Mass"}},
               "connections": [["m.a", "m"]]"#,
            "connections[0][1]",
            "expected `<instance>.<port>`",
        ),
        (
            r#""components": {"m": {"type": "translational.Mass"}},
               "ports": {"a": "q.a"}"#,
            "ports.a",
            "no component `q`",
        ),
        (
            r#""experiment": {"rtol": -1}"#,
            "experiment.rtol",
            "a positive number",
        ),
        (
            r#""experiment": {"t_end": "1 m"}"#,
            "experiment.t_end",
            "has dimension m, expected s",
        ),
        (r#""p_atm": "1 kg""#, "p_atm", "expected Pa"),
        (
            r#""fluids": {"oil": {"density": 850, "bulk_modulus": "1 GPa", "viscosity": "10 cSt"}}"#,
            "fluids.oil.viscosity",
            "unit `cSt` has dimension m^2/s, expected Pa*s",
        ),
        (
            r#""initial": "steady""#,
            "initial",
            "expected one of `given`, `equilibrium`",
        ),
    ];
    for (body, path, msg) in cases {
        let e = err(&with(body));
        assert_eq!(e.path(), *path, "{body}: {e}");
        assert!(e.to_string().contains(msg), "{body}: {e}");
    }
    let e = err(r#"{"components": {}}"#);
    assert_eq!(e.path(), "format");
}

#[test]
fn value_errors_name_paths() {
    let cases: &[(&str, &str, &str)] = &[
        (
            r#""components": {"m": {"type": "translational.Mass", "params": {"m": "5 mmx"}}}"#,
            "components.m.params.m",
            "unknown unit `mmx` in `5 mmx`",
        ),
        (
            r#""components": {"m": {"type": "translational.Mass", "params": {"m": "10 kpa"}}}"#,
            "components.m.params.m",
            "did you mean `kPa`?",
        ),
        (
            r#""components": {"m": {"type": "translational.Mass", "params": {"m": ["1 kg", "2 Kg"]}}}"#,
            "components.m.params.m[1]",
            "unknown unit `Kg`",
        ),
        (
            r#""components": {"m": {"type": "translational.Mass", "params": {"m": "=(1 + k"}}}"#,
            "components.m.params.m",
            "invalid expression `=(1 + k`: at column 7: expected `)`",
        ),
        (
            r#""parameters": {"k": 1},
               "components": {"m": {"type": "translational.Mass", "params": {"m": "=2*kk"}}}"#,
            "components.m.params.m",
            "unknown name `kk` in `=2*kk`: neither a model parameter nor `<instance>.<parameter>` (did you mean `k`?)",
        ),
        (
            r#""parameters": {"k": "=2*t"}"#,
            "parameters.k",
            "the time `t` may appear only in component parameters",
        ),
        (
            r#""parameters": {"a": "=b + 1", "b": "=2*c", "c": "=a"}"#,
            "parameters.a",
            "cycle: a -> b -> c -> a",
        ),
        (
            r#""parameters": {"a": "=m.m"},
               "components": {"m": {"type": "translational.Mass", "params": {"m": "=a"}}}"#,
            "parameters.a",
            "cycle: a -> m.m -> a",
        ),
        (
            r#""parameters": {"law": "coulomb"}"#,
            "parameters.law",
            "found text",
        ),
        (
            r#""parameters": {"v": [1, 2]}"#,
            "parameters.v",
            "found a list",
        ),
        (
            r#""components": {"m": {"type": "translational.Mass", "params": {"m": "=x.m"}}}"#,
            "components.m.params.m",
            "unknown name `x.m`",
        ),
    ];
    for (body, path, msg) in cases {
        let e = err(&with(body));
        assert_eq!(e.path(), *path, "{body}: {e}");
        assert!(e.to_string().contains(msg), "{body}: {e}");
    }
}

#[test]
fn values_are_classified() {
    let m = inline(&with(
        r#""parameters": {"T": "0.1 s", "P0": "100 bar", "flag": true, "n": "3"},
           "components": {
             "src": {"type": "signal.Expression",
                     "params": {"expr": "=if(t < T, P0*(1 - cos(pi*t/T))/2, P0)"}},
             "f": {"type": "translational.Friction",
                   "params": {"law": "coulomb", "mu": "=0.3", "fluid": "dot4", "table": [[0, "1 mm"], ["=T", 2]],
                              "other": "=src.k + f.mu"}}
           }"#,
    ))
    .unwrap();
    assert_eq!(m.parameters["n"].value, Value::Number(3.0));
    assert_eq!(m.parameters["flag"].value, Value::Bool(true));
    let f = &m.components["f"].params;
    assert_eq!(f["law"].value, Value::Text("coulomb".into()));
    assert_eq!(f["fluid"].value, Value::Text("dot4".into()));
    assert_eq!(f["mu"].value, Value::Expr(Expr::Num(0.3)));
    match &f["table"].value {
        Value::List(rows) => {
            assert_eq!(rows.len(), 2);
            assert_eq!(
                rows[1],
                Value::List(vec![
                    Value::Expr(Expr::Ident("T".into())),
                    Value::Number(2.0)
                ])
            );
        }
        v => panic!("{v:?}"),
    }
    assert_eq!(
        m.components["src"].params["expr"].value.to_string(),
        "=if(t < T, P0*(1 - cos(pi*t/T))/2, P0)"
    );
    let t = eval_param_table(&m, &[]).unwrap();
    assert_eq!(t["flag"], 1.0);
    assert_eq!(t["P0"], 1e7);
}

#[test]
fn param_table_overrides_and_references() {
    let m = inline(&with(
        r#""parameters": {"k": "10 kN/m", "k2": "=2*k", "m_total": "=mass.m + 1", "d": "=spring.d"},
           "components": {"mass": {"type": "translational.Mass", "params": {"m": "=k2/1000"}},
                          "spring": {"type": "translational.Spring"}}"#,
    ))
    .unwrap();
    // `d` refers to a component parameter without a netlist value
    let e = eval_param_table(&m, &[]).unwrap_err();
    assert!(matches!(e, NetlistError::UnresolvedReference { ref name, .. } if name == "spring.d"));
    assert_eq!(e.path(), "parameters.d");

    let t = eval_param_table(&m, &[("spring.d".into(), 5.0), ("k".into(), 1e3)]).unwrap();
    assert_eq!(t["k2"], 2e3);
    assert_eq!(t["m_total"], 3.0);
    assert_eq!(t["d"], 5.0);
    assert!(!t.contains_key("spring.d"));

    let e = eval_param_table(&m, &[("kk".into(), 1.0)]).unwrap_err();
    assert_eq!(e.to_string(), "kk: no model parameter `kk` and no component parameter of that name to set (did you mean `k`?)");

    let m = inline(&with(r#""parameters": {"a": 0, "b": "=1/a"}"#)).unwrap();
    let e = eval_param_table(&m, &[]).unwrap_err();
    assert_eq!(e.to_string(), "parameters.b: evaluates to inf");
}

#[test]
fn dimension_helpers() {
    let m = inline(&with(
        r#""parameters": {"k": "10 kN/m", "x": "5 mm", "f": "=k*x", "n": 3, "q": "=n*x"},
           "components": {"s": {"type": "translational.Spring",
                                "params": {"k": "5 mm", "k2": "=f/x", "k3": "=f", "k4": "coulomb",
                                           "K": [["1 N/m", "2 N/m"], ["3 N/m", "4 mm"]], "k5": "=x + f"}}}"#,
    ))
    .unwrap();
    let dims = infer_param_dims(&m).unwrap();
    assert_eq!(dims["f"], DimOrAny::Dim(Dimension::FORCE));
    assert_eq!(dims["n"], DimOrAny::Any);
    assert_eq!(dims["q"], DimOrAny::Any);
    let mut lookup = |n: &str| dims.get(n).copied();
    let p = &m.components["s"].params;
    let e = check_dim(&p["k"], Dimension::STIFFNESS, &mut lookup).unwrap_err();
    assert_eq!(
        e.to_string(),
        "components.s.params.k: unit `mm` has dimension m, expected N/m (e.g. `N/m`, `kN/m`, `lbf/in`)"
    );
    check_dim(&p["k2"], Dimension::STIFFNESS, &mut lookup).unwrap();
    let e = check_dim(&p["k3"], Dimension::STIFFNESS, &mut lookup).unwrap_err();
    assert_eq!(
        e.to_string(),
        "components.s.params.k3: `=f` has dimension N, expected N/m (e.g. `N/m`, `kN/m`, `lbf/in`)"
    );
    let e = check_dim(&p["k4"], Dimension::STIFFNESS, &mut lookup).unwrap_err();
    assert!(e.to_string().contains("expected a quantity in N/m"), "{e}");
    let e = check_dim(&p["K"], Dimension::STIFFNESS, &mut lookup).unwrap_err();
    assert_eq!(e.path(), "components.s.params.K[1][1]");
    let e = check_dim(&p["k5"], Dimension::LENGTH, &mut lookup).unwrap_err();
    assert!(
        e.to_string()
            .contains("`+` needs operands of the same dimension, found m and N"),
        "{e}"
    );
    check_dim(
        &Located::new(Value::Number(3.0), "x"),
        Dimension::STIFFNESS,
        &mut lookup,
    )
    .unwrap();
}

#[test]
fn normalize_paths() {
    assert_eq!(
        normalize(Path::new("a/./b/../c.json")),
        PathBuf::from("a/c.json")
    );
    assert_eq!(normalize(Path::new("../x/../y")), PathBuf::from("../y"));
    assert!(is_netlist_type("parts/pad.json"));
    assert!(is_netlist_type("pad.json"));
    assert!(!is_netlist_type("translational.Spring"));
    assert_eq!(
        closest("kk", ["k".to_string(), "zzz".to_string()].iter()),
        Some("k".into())
    );
    assert_eq!(closest("abc", ["xyz".to_string()].iter()), None);
}
