//! `modelDescription.xml` for FMI 2.0.
//!
//! Written by hand rather than through an XML crate: the document is flat, its element order
//! is fixed by the standard's schema, and the only text that needs care is attribute values
//! (escaped by [`attr`]).

use std::fmt::Write;

use kirchhoff_netlist::Dimension;

use crate::variables::Exposed;
use crate::FmuKind;

/// What the description says besides the variables.
pub struct Header<'a> {
    pub model_name: &'a str,
    pub description: Option<&'a str>,
    pub identifier: &'a str,
    pub guid: &'a str,
    pub kind: FmuKind,
    pub event_indicators: usize,
    pub stop_time: Option<f64>,
    pub step_size: Option<f64>,
    pub tolerance: f64,
}

/// An attribute value with `&`, `<`, `>` and `"` escaped.
fn attr(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            c if (c as u32) < 0x20 => o.push(' '),
            c => o.push(c),
        }
    }
    o
}

/// A number as XML's xs:double reads it back exactly (Rust's shortest round-trip form).
fn num(v: f64) -> String {
    format!("{v:e}")
}

/// The unit attribute of a dimension: none for a dimensionless quantity.
fn unit_attr(dim: Option<Dimension>) -> String {
    match dim {
        Some(d) if d != Dimension::NONE => format!(" unit=\"{}\"", attr(&d.to_string())),
        _ => String::new(),
    }
}

/// The dimension of a quantity's time derivative.
fn per_second(dim: Option<Dimension>) -> Option<Dimension> {
    dim.map(|d| Dimension([d.0[0], d.0[1], d.0[2] - 1, d.0[3]]))
}

/// The dimension of each state's derivative, in state order.
fn derivative_dims(ex: &Exposed) -> impl Iterator<Item = Option<Dimension>> + '_ {
    ex.state_vr
        .iter()
        .map(|&vr| per_second(ex.vars[vr as usize - ex.n_params()].dim))
}

/// `<UnitDefinitions>`: each SI unit used, with its exponents of kg, m, s and K.
fn units(out: &mut String, ex: &Exposed) {
    let mut dims: Vec<Dimension> = Vec::new();
    let all = ex
        .params
        .iter()
        .map(|p| p.dim)
        .chain(ex.vars.iter().map(|v| v.dim))
        .chain(derivative_dims(ex));
    for d in all.flatten() {
        if d != Dimension::NONE && !dims.contains(&d) {
            dims.push(d);
        }
    }
    if dims.is_empty() {
        return;
    }
    out.push_str("  <UnitDefinitions>\n");
    for d in dims {
        let [l, m, t, k] = d.0;
        let mut base = String::new();
        for (sym, e) in [("kg", m), ("m", l), ("s", t), ("K", k)] {
            if e != 0 {
                let _ = write!(base, " {sym}=\"{e}\"");
            }
        }
        let _ = writeln!(
            out,
            "    <Unit name=\"{}\"><BaseUnit{base}/></Unit>",
            attr(&d.to_string())
        );
    }
    out.push_str("  </UnitDefinitions>\n");
}

/// The whole document.
pub fn model_description(h: &Header, ex: &Exposed, state_starts: &[f64]) -> String {
    let mut o = String::new();
    o.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = write!(
        o,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{}\" guid=\"{}\"",
        attr(h.model_name),
        attr(h.guid)
    );
    if let Some(d) = h.description {
        let _ = write!(o, " description=\"{}\"", attr(d));
    }
    let _ = writeln!(
        o,
        " generationTool=\"Kirchhoff {}\" variableNamingConvention=\"flat\" numberOfEventIndicators=\"{}\">",
        env!("CARGO_PKG_VERSION"),
        h.event_indicators
    );
    if h.kind.model_exchange() {
        let _ = writeln!(
            o,
            "  <ModelExchange modelIdentifier=\"{}\" canNotUseMemoryManagementFunctions=\"true\"/>",
            attr(h.identifier)
        );
    }
    if h.kind.co_simulation() {
        let _ = writeln!(
            o,
            "  <CoSimulation modelIdentifier=\"{}\" canHandleVariableCommunicationStepSize=\"true\" canNotUseMemoryManagementFunctions=\"true\"/>",
            attr(h.identifier)
        );
    }
    units(&mut o, ex);
    let _ = write!(
        o,
        "  <DefaultExperiment startTime=\"0\" tolerance=\"{}\"",
        num(h.tolerance)
    );
    if let Some(t) = h.stop_time {
        let _ = write!(o, " stopTime=\"{}\"", num(t));
    }
    if let Some(dt) = h.step_size {
        let _ = write!(o, " stepSize=\"{}\"", num(dt));
    }
    o.push_str("/>\n  <ModelVariables>\n");
    variables(&mut o, ex, state_starts);
    o.push_str("  </ModelVariables>\n");
    structure(&mut o, ex, h.kind);
    o.push_str("</fmiModelDescription>\n");
    o
}

fn variables(o: &mut String, ex: &Exposed, state_starts: &[f64]) {
    let mut vr = 0u32;
    for p in &ex.params {
        let what = if p.structural {
            " description=\"structural: fixed when the model is flattened, cannot be changed\""
        } else {
            ""
        };
        let _ = writeln!(
            o,
            "    <ScalarVariable name=\"{}\" valueReference=\"{vr}\" causality=\"parameter\" variability=\"fixed\" initial=\"exact\"{what}><Real start=\"{}\"{}/></ScalarVariable>",
            attr(&p.name),
            num(p.start),
            unit_attr(p.dim)
        );
        vr += 1;
    }
    for v in &ex.vars {
        let causality = if v.output { "output" } else { "local" };
        // a state's start value is where the run starts (the model's start values);
        // every other variable is calculated from the states
        let init = match v.state {
            Some(k) => format!(
                " initial=\"exact\"><Real start=\"{}\"",
                num(state_starts[k])
            ),
            None => " initial=\"calculated\"><Real".to_string(),
        };
        let _ = writeln!(
            o,
            "    <ScalarVariable name=\"{}\" valueReference=\"{vr}\" causality=\"{causality}\" variability=\"continuous\"{init}{}/></ScalarVariable>",
            attr(&v.name),
            unit_attr(v.dim)
        );
        vr += 1;
    }
    for (&svr, ddim) in ex.state_vr.iter().zip(derivative_dims(ex)) {
        let v = &ex.vars[svr as usize - ex.n_params()];
        let _ = writeln!(
            o,
            "    <ScalarVariable name=\"der({})\" valueReference=\"{vr}\" causality=\"local\" variability=\"continuous\" initial=\"calculated\"><Real derivative=\"{}\"{}/></ScalarVariable>",
            attr(&v.name),
            svr + 1,
            unit_attr(ddim)
        );
        vr += 1;
    }
}

/// `<ModelStructure>`: indices are 1-based positions in `<ModelVariables>`, which are the
/// value references plus one. Dependencies are not declared (every unknown may depend on
/// every known), which the standard allows.
fn structure(o: &mut String, ex: &Exposed, kind: FmuKind) {
    let np = ex.n_params();
    o.push_str("  <ModelStructure>\n");
    let outputs: Vec<usize> = (0..ex.vars.len())
        .filter(|&k| ex.vars[k].output)
        .map(|k| np + k + 1)
        .collect();
    let derivatives: Vec<usize> = (0..ex.state_vr.len())
        .map(|k| ex.first_derivative_vr() as usize + k + 1)
        .collect();
    let list = |o: &mut String, tag: &str, idx: &[usize]| {
        if idx.is_empty() {
            return;
        }
        let _ = writeln!(o, "    <{tag}>");
        for i in idx {
            let _ = writeln!(o, "      <Unknown index=\"{i}\"/>");
        }
        let _ = writeln!(o, "    </{tag}>");
    };
    list(o, "Outputs", &outputs);
    list(o, "Derivatives", &derivatives);
    // outputs that are calculated (states have exact start values), and with Model
    // Exchange the derivatives
    let mut initial: Vec<usize> = (0..ex.vars.len())
        .filter(|&k| ex.vars[k].output && ex.vars[k].state.is_none())
        .map(|k| np + k + 1)
        .collect();
    if kind.model_exchange() {
        initial.extend(&derivatives);
    }
    initial.sort_unstable();
    list(o, "InitialUnknowns", &initial);
    o.push_str("  </ModelStructure>\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Attribute text cannot break out of its quotes.
    #[test]
    fn issue16_attribute_values_are_escaped() {
        assert_eq!(attr("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
    }

    /// Numbers are written so that they read back to the same double.
    #[test]
    fn issue16_numbers_round_trip() {
        for v in [0.1, 1e-300, 15.9155, -2.5e7, 0.0] {
            assert_eq!(num(v).parse::<f64>().unwrap(), v);
        }
    }
}
