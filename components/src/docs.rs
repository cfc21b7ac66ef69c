//! Reference pages generated from the library itself: the declarations and
//! the equations the component really emits (printed from its expressions).

use crate::testing::Isolated;
use crate::{registry, Component, DefaultValue, Domain, ParamKind};

/// The markdown reference page of one component.
pub fn page(c: &dyn Component) -> String {
    let s = c.spec();
    let mut md = format!(
        "# `{}`\n\n{}\n\n{}\n\n## Ports\n\n",
        s.type_name, s.summary, s.doc
    );
    md.push_str("| port | domain | variables | description |\n|---|---|---|---|\n");
    for p in s.ports {
        let vars = match p.domain.variables() {
            Some((a, ad, t, td)) => {
                format!("`{a}` [{ad}], `{t}` [{td}] (positive into the component)")
            }
            None => "value".to_string(),
        };
        let opt = if p.optional { " (optional)" } else { "" };
        md.push_str(&format!(
            "| `{}` | {}{opt} | {vars} | {} |\n",
            p.name,
            p.domain.name(),
            p.doc
        ));
    }
    if !s.params.is_empty() {
        md.push_str(
            "\n## Parameters\n\n| name | unit | default | domain | description |\n|---|---|---|---|---|\n",
        );
        for p in s.params {
            let unit = match p.kind {
                ParamKind::Real | ParamKind::Vector | ParamKind::Matrix => p.dim.to_string(),
                ParamKind::Integer => "integer".into(),
                ParamKind::Choice(opts) => opts
                    .iter()
                    .map(|o| format!("`{o}`"))
                    .collect::<Vec<_>>()
                    .join(" \\| "),
                ParamKind::TimeExpr => "expression".into(),
                ParamKind::Fluid => "fluid name".into(),
            };
            let default = match p.default {
                DefaultValue::Required => "required".to_string(),
                DefaultValue::Number(v) if v != 0.0 && (v.abs() >= 1e5 || v.abs() < 1e-3) => {
                    format!("{v:e}")
                }
                DefaultValue::Number(v) => format!("{v}"),
                DefaultValue::Text(t) => format!("`{t}`"),
                DefaultValue::Optional => "optional".to_string(),
            };
            let domain = if p.bounds.is_any() {
                String::new()
            } else {
                p.bounds.to_string()
            };
            md.push_str(&format!(
                "| `{}` | {unit} | {default} | {domain} | {} |\n",
                p.name, p.doc
            ));
        }
    }
    if !s.vars.is_empty() {
        md.push_str("\n## Variables\n\n| name | unit | description |\n|---|---|---|\n");
        for v in s.vars {
            let st = if v.state { " (state)" } else { "" };
            md.push_str(&format!("| `{}` | {} | {}{st} |\n", v.name, v.dim, v.doc));
        }
    }
    if let Some(d) = c.definition() {
        md.push_str("\n## Equations\n\nAs written in its definition");
        if let Some(b) = &d.extends {
            md.push_str(&format!(", the first ones from its base `{}`", b.value));
        }
        md.push_str(":\n\n```\n");
        for e in &d.equations {
            md.push_str(&e.value.0);
            md.push('\n');
        }
        md.push_str("```\n");
    } else if let Ok(iso) = Isolated::symbolic(c) {
        md.push_str("\n## Equations\n\nAs emitted by the component (ports as `port.var`, parameters by name):\n\n```\n");
        for e in iso.printed() {
            md.push_str(&e);
            md.push('\n');
        }
        md.push_str("```\n");
    }
    md
}

/// The index page listing every component by domain.
pub fn index() -> String {
    let mut md = String::from(
        "# Component reference\n\nGenerated from the library (`kirchhoff library --markdown`); do not edit by hand.\n\n\
         Sign convention: through variables (force, torque, flow) are positive into the component at that port.\n\n",
    );
    let mut domain = "";
    for c in registry() {
        let s = c.spec();
        let d = s.type_name.split('.').next().unwrap_or("");
        if d != domain {
            md.push_str(&format!("\n## {d}\n\n"));
            domain = d;
        }
        md.push_str(&format!(
            "- [`{}`]({}.md): {}\n",
            s.type_name, s.type_name, s.summary
        ));
    }
    md
}

/// Whether a port is a signal port.
pub fn is_signal(d: Domain) -> bool {
    matches!(d, Domain::Signal(_))
}
