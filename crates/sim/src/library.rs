//! The component library as JSON (`kirchhoff library --json`, `kirchhoff.library()`): one
//! object per component type with its ports, parameters (SI defaults, units, kinds,
//! domains, choices) and variables, and where its definition lives.

use kirchhoff_components::{Component, DefaultValue, Library, ParamKind};

/// Every component type of `lib` (built in, then the user's definitions), as
/// [`component_json`] describes them.
pub fn library_json(lib: &Library) -> Vec<serde_json::Value> {
    lib.components()
        .iter()
        .map(|c| component_json(*c, lib))
        .collect()
}

/// A parameter's default as JSON: its SI number, its word, or `null`.
fn default_json(d: DefaultValue) -> serde_json::Value {
    match d {
        DefaultValue::Number(v) => serde_json::json!(v),
        DefaultValue::Text(t) => serde_json::json!(t),
        DefaultValue::Required | DefaultValue::Optional => serde_json::Value::Null,
    }
}

fn kind_word(k: ParamKind) -> &'static str {
    match k {
        ParamKind::Real => "real",
        ParamKind::Integer => "integer",
        ParamKind::Choice(_) => "choice",
        ParamKind::TimeExpr => "expression of t",
        ParamKind::Vector => "vector",
        ParamKind::Matrix => "matrix",
        ParamKind::Fluid => "fluid name",
    }
}

/// One component type as JSON: real values, units, domains and choices.
pub fn component_json(c: &dyn Component, lib: &Library) -> serde_json::Value {
    let s = c.spec();
    let params: Vec<_> = s
        .params
        .iter()
        .map(|p| {
            let mut o = serde_json::json!({
                "name": p.name,
                "kind": kind_word(p.kind),
                "unit": p.dim.to_string(),
                "default": default_json(p.default),
                "required": p.default == DefaultValue::Required,
                "doc": p.doc,
            });
            if let ParamKind::Choice(words) = p.kind {
                o["choices"] = serde_json::json!(words);
            }
            if !p.bounds.is_any() {
                o["domain"] = serde_json::json!({
                    "min": p.bounds.min, "max": p.bounds.max,
                    "exclusive_min": p.bounds.exclusive_min, "exclusive_max": p.bounds.exclusive_max,
                    "text": p.bounds.to_string(),
                });
            }
            o
        })
        .collect();
    let (source, file) = match c.definition() {
        Some(d) if lib.is_user(s.type_name) => ("definition", Some(d.path.clone())),
        Some(d) => ("built-in definition", Some(d.path.clone())),
        None => ("rust", None),
    };
    serde_json::json!({
        "type": s.type_name,
        "summary": s.summary,
        "source": source,
        "file": file,
        "ports": s.ports.iter().map(|p| serde_json::json!({"name": p.name, "domain": p.domain.name(), "optional": p.optional, "doc": p.doc})).collect::<Vec<_>>(),
        "params": params,
        "variables": s.vars.iter().map(|v| serde_json::json!({"name": v.name, "unit": v.dim.to_string(), "state": v.state, "start": v.start, "doc": v.doc})).collect::<Vec<_>>(),
    })
}
