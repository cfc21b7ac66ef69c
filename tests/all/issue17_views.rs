//! Issue 17: the netlist diagram, the HTML report and plots an engineer keeps
//! (units on the value axes, display units, overlays, pages instead of a
//! silent cap, tick labels without `-0.0`).

use crate::common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use common::binary::kirchhoff;

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("issue17");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    let _ = std::fs::remove_file(&p);
    p
}

/// The text of every `<text>` element of an SVG, in document order.
fn svg_texts(svg: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(i) = rest.find("<text") {
        rest = &rest[i..];
        let Some(open_end) = rest.find('>') else {
            break;
        };
        let Some(close) = rest.find("</text>") else {
            break;
        };
        out.push(rest[open_end + 1..close].trim().to_string());
        rest = &rest[close..];
    }
    out
}

/// Every shipped model draws, with one block per top-level component (a
/// super-component is one block) and, with --expand, one per library
/// component. The top-level names are counted from the JSON file itself
/// where it neither extends another file nor uses a part (then the flat
/// model's first name segments are what the file declares).
#[test]
fn issue17_every_shipped_model_draws_one_node_per_component() {
    let models = common::shipped_models();
    assert!(models.len() > 40, "found only {} models", models.len());
    for path in models {
        let model = kirchhoff::netlist::load_file(&path).unwrap();
        let svg = kirchhoff::cli::diagram::scene(&model, false).to_svg();
        let nodes = svg.matches("<g class=\"node\"").count();
        let top: BTreeSet<&str> = model
            .components
            .keys()
            .map(|n| n.split('.').next().unwrap())
            .collect();
        assert_eq!(nodes, top.len(), "{}", path.display());
        let raw: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let uses_files = raw.get("extends").is_some()
            || raw["components"]
                .as_object()
                .unwrap()
                .values()
                .any(|c| c["type"].as_str().unwrap().ends_with(".json"));
        if !uses_files {
            assert_eq!(
                nodes,
                raw["components"].as_object().unwrap().len(),
                "{}",
                path.display()
            );
        }
        let expanded = kirchhoff::cli::diagram::scene(&model, true).to_svg();
        assert_eq!(
            expanded.matches("<g class=\"node\"").count(),
            model.components.len(),
            "{} --expand",
            path.display()
        );
        // every connection set that leaves a block is one wire
        assert!(svg.matches("<g class=\"wire\"").count() <= model.connections.len());
        assert!(svg.ends_with("</svg>\n"));
    }
}

/// A part inside a model is one block, whose ports are named by the inner
/// component they reach; --expand opens it.
#[test]
fn issue17_a_super_component_is_one_block_unless_expanded() {
    let path = common::workspace_path("models/brakes/liu_squeal_pair.json");
    let model = kirchhoff::netlist::load_file(&path).unwrap();
    let svg = kirchhoff::cli::diagram::scene(&model, false).to_svg();
    assert!(svg.contains("data-kind=\"super-component\""));
    let expanded = kirchhoff::cli::diagram::scene(&model, true).to_svg();
    assert!(!expanded.contains("data-kind=\"super-component\""));
}

/// `kirchhoff diagram` writes SVG and, with --png, a PNG beside it.
#[test]
fn issue17_diagram_command_writes_svg_and_png() {
    let out = scratch("caliper.svg");
    let png = out.with_extension("png");
    let _ = std::fs::remove_file(&png);
    let r = kirchhoff(&[
        "diagram",
        "models/brakes/liette_caliper.json",
        "--out",
        out.to_str().unwrap(),
        "--png",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let svg = std::fs::read_to_string(&out).unwrap();
    assert_eq!(svg.matches("<g class=\"node\"").count(), 20);
    // the fluid wires are hydraulic, the rotor's rotational, the pedal's a signal
    for d in ["hydraulic", "rotational", "translational", "signal"] {
        assert!(svg.contains(&format!("data-domain=\"{d}\"")), "{d}");
    }
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    let bad = kirchhoff(&[
        "diagram",
        "models/brakes/liette_caliper.json",
        "--out",
        "x.pdf",
    ]);
    assert_eq!(bad.code, 1);
    assert!(
        bad.stderr.contains("--out") && bad.stderr.contains(".svg"),
        "{}",
        bad.stderr
    );
}

/// The value axis of every panel names the variable and its display unit:
/// `mass.x [mm]` after `--units mm`, `spring.f [kN]` after `kN`, and SI
/// where no unit was asked for (`mass.v [m/s]`).
#[test]
fn issue17_plot_svg_names_the_y_axis_units() {
    let plot = scratch("mass_spring.svg");
    let r = kirchhoff(&[
        "simulate",
        "models/examples/mass_spring.json",
        "--out",
        scratch("mass_spring.csv").to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
        "--units",
        "mm,kN",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let texts = svg_texts(&std::fs::read_to_string(&plot).unwrap());
    for label in ["mass.x [mm]", "mass.v [m/s]", "spring.f [kN]"] {
        assert!(
            texts.iter().any(|t| t == label),
            "no axis label `{label}` in {texts:?}"
        );
    }
    // x(t) = 5 mm cos(100 t): the axis in mm reaches ±5 (the ticks of ±4 are drawn)
    assert!(texts.iter().any(|t| t == "4" || t == "4.0"), "{texts:?}");
    assert!(texts.iter().any(|t| t == "-4" || t == "-4.0"), "{texts:?}");
}

/// Overlays share a panel and its legend; a group mixing units is refused.
#[test]
fn issue17_plot_group_overlays_and_refuses_mixed_units() {
    let plot = scratch("group.svg");
    let r = kirchhoff(&[
        "simulate",
        "models/examples/mass_spring.json",
        "--out",
        scratch("group.csv").to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
        "--vars",
        "mass.x,spring.a.x,mass.v",
        "--units",
        "mm",
        "--plot-group",
        "mass.x,spring.a.x",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let texts = svg_texts(&std::fs::read_to_string(&plot).unwrap());
    assert!(texts.iter().any(|t| t == "[mm]"), "{texts:?}");
    assert!(texts.iter().any(|t| t == "mass.x, spring.a.x"), "{texts:?}");
    let bad = kirchhoff(&[
        "simulate",
        "models/examples/mass_spring.json",
        "--out",
        scratch("group2.csv").to_str().unwrap(),
        "--plot",
        scratch("group2.svg").to_str().unwrap(),
        "--plot-group",
        "mass.x,mass.v",
    ]);
    assert_eq!(bad.code, 1);
    assert!(
        bad.stderr.contains("--plot-group") && bad.stderr.contains("m/s"),
        "{}",
        bad.stderr
    );
}

/// Ten outputs are ten panels: eight on the first page, two on a second
/// (`plot-2.svg`), and standard error says so.
#[test]
fn issue17_more_panels_than_a_page_go_on_more_pages() {
    let plot = scratch("caliper_outputs.svg");
    let second = plot.with_file_name("caliper_outputs-2.svg");
    let _ = std::fs::remove_file(&second);
    let r = kirchhoff(&[
        "simulate",
        "models/brakes/liette_caliper.json",
        "--t-end",
        "60 ms",
        "--out",
        scratch("caliper_outputs.csv").to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stderr.contains("caliper_outputs-2.svg"), "{}", r.stderr);
    let captions = |p: &Path| {
        let texts = svg_texts(&std::fs::read_to_string(p).unwrap());
        [
            "rotor.w",
            "contact_in.tau",
            "contact_out.tau",
            "contact_in.N",
            "contact_out.N",
            "chamber.p",
            "caliper.x",
            "piston.x",
            "pad_in.x",
            "pad_out.x",
        ]
        .iter()
        .filter(|n| texts.iter().any(|t| t == *n))
        .count()
    };
    assert_eq!((captions(&plot), captions(&second)), (8, 2));
}

/// Regression: a signal of ±10⁻⁵ was labelled `0.0, -0.0, 0.0` (one decimal
/// for ticks a few 10⁻⁶ apart). The mass's 5 mm swing shown in km is
/// ±5·10⁻⁶: every value-axis label must be distinct, none a negative zero,
/// and zero itself written `0`.
#[test]
fn issue17_tick_labels_have_no_negative_zero() {
    let plot = scratch("small.svg");
    let r = kirchhoff(&[
        "simulate",
        "models/examples/mass_spring.json",
        "--vars",
        "mass.x",
        "--out",
        scratch("small.csv").to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
        "--units",
        "km",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let texts = svg_texts(&std::fs::read_to_string(&plot).unwrap());
    assert!(texts.iter().any(|t| t == "mass.x [km]"), "{texts:?}");
    let numeric: Vec<&String> = texts.iter().filter(|t| t.parse::<f64>().is_ok()).collect();
    for t in &numeric {
        let v: f64 = t.parse().unwrap();
        assert!(
            !(v == 0.0 && t.as_str() != "0"),
            "zero written `{t}` in {numeric:?}"
        );
    }
    // the time axis' labels (0.02 …) have no exponent; the value axis' (4e-6 …) do
    let y_ticks: Vec<&str> = numeric
        .iter()
        .filter(|t| t.contains('e'))
        .map(|t| t.as_str())
        .collect();
    assert!(y_ticks.len() >= 4, "{numeric:?}");
    let distinct: BTreeSet<&str> = y_ticks.iter().copied().collect();
    assert_eq!(
        distinct.len(),
        y_ticks.len(),
        "repeated tick labels {y_ticks:?}"
    );
    // the labels are the values: the largest is below the 5e-6 km amplitude (plus 5 % padding)
    let top = y_ticks
        .iter()
        .map(|t| t.parse::<f64>().unwrap())
        .fold(0.0, f64::max);
    assert!(top > 1e-6 && top <= 5.25e-6, "{y_ticks:?}");
}

/// The FFT of a JSON result (which carries units) labels its amplitude axis
/// with the variable's unit: the amplitude of `x` is in the unit of `x`.
#[test]
fn issue17_fft_plot_of_a_json_result_names_the_unit() {
    let json = scratch("ms.json");
    let r = kirchhoff(&[
        "simulate",
        "models/examples/mass_spring.json",
        "--out",
        json.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let plot = scratch("ms_fft.svg");
    let r = kirchhoff(&[
        "spectrum",
        json.to_str().unwrap(),
        "--var",
        "mass.x",
        "--out",
        scratch("ms_fft.csv").to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let texts = svg_texts(&std::fs::read_to_string(&plot).unwrap());
    assert!(
        texts.iter().any(|t| t == "mass.x amplitude [m]"),
        "{texts:?}"
    );
}
