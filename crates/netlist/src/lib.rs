//! `kirchhoff-netlist`: the first stage of the Kirchhoff pipeline.
//!
//! It turns a netlist file (`netlist.json`, the JSON format of
//! docs/netlist.md) into a typed, resolved [`Model`]: JSON checked key by
//! key, `extends` variants merged onto their base, super-components
//! (netlists used as components) expanded into one flat scope of instances
//! named `outer.inner`, values parsed (SI numbers, quantities with units,
//! `=` expressions), names in expressions resolved, and every problem
//! reported with its JSON location.
//!
//! This crate depends on nothing else in the workspace and must never
//! depend on the component library or the solver. It knows nothing about
//! component types: port names, parameter names and parameter dimensions
//! are validated later, in flattening, against the component specs (the
//! helpers [`check_dim`], [`infer_param_dims`] and [`eval_param_table`] are
//! here for that stage to use).
//!
//! Modules: [`units`] (dimensions, unit strings), [`expr`] (parameter
//! expressions), [`raw`] (the JSON as written; serde and JSON Schema),
//! [`model`] (the resolved model), [`load`] (file loading and resolution).

pub mod definition;
pub mod error;
pub mod expr;
mod json_path;
pub mod load;
pub mod model;
pub mod raw;
pub mod units;

pub use definition::{
    definition_schema, parse_definition, parse_equation, Bounds, DefEquation, Definition, ParamDef,
    PortDef, PortDomain, VarDef,
};
pub use error::NetlistError;
pub use expr::{parse_expr, BinOp, DimError, DimOrAny, EvalError, Expr, ExprError, Func};
pub use load::{is_netlist_type, load_file, load_str, MAX_FILE_DEPTH};
pub use model::{
    check_dim, eval_param_table, eval_scalar, infer_param_dims, Connection, Experiment, Fluid,
    Initial, Instance, Located, Model, PortRef, Value,
};
pub use raw::{parse_raw, RawNetlist, FORMAT};
pub use units::{parse_quantity, parse_unit, Dimension, UnitError};

/// The JSON Schema of the netlist format (pretty-printed), generated from
/// the [`raw`] types. Committed as docs/netlist.schema.json.
///
/// Optional keys are simply optional: `null` is not accepted for them (the
/// loader rejects it), so the `null` alternatives schemars adds for
/// `Option` fields are removed.
pub fn json_schema() -> String {
    let schema = schemars::schema_for!(RawNetlist);
    let mut v = serde_json::to_value(&schema).unwrap_or_default();
    strip_null(&mut v);
    let mut s = serde_json::to_string_pretty(&v).unwrap_or_default();
    s.push('\n');
    s
}

pub(crate) fn strip_null(v: &mut serde_json::Value) {
    use serde_json::Value as J;
    let J::Object(obj) = v else {
        if let J::Array(items) = v {
            items.iter_mut().for_each(strip_null);
        }
        return;
    };
    if let Some(J::Array(types)) = obj.get_mut("type") {
        types.retain(|t| t != "null");
        if types.len() == 1 {
            let only = types[0].clone();
            obj.insert("type".into(), only);
        }
    }
    if let Some(J::Array(alts)) = obj.get_mut("anyOf") {
        alts.retain(|a| a.get("type").is_none_or(|t| t != "null"));
        if alts.len() == 1 {
            if let Some(J::Object(only)) = alts.pop() {
                obj.remove("anyOf");
                for (k, x) in only {
                    obj.entry(k).or_insert(x);
                }
            }
        }
    }
    obj.values_mut().for_each(strip_null);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `docs/<file>` must hold `now`; `KIRCHHOFF_BLESS=1` writes it instead.
    pub(crate) fn assert_committed(file: &str, now: &str) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../docs")
            .join(file);
        if std::env::var_os("KIRCHHOFF_BLESS").is_some() {
            std::fs::write(&path, now).unwrap();
            return;
        }
        let committed = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            committed == now,
            "docs/{file} is out of date with the raw types; regenerate it with \
             `KIRCHHOFF_BLESS=1 cargo test -p kirchhoff-netlist schema` and commit it"
        );
    }

    /// docs/netlist.schema.json must match [`json_schema`]. To regenerate:
    /// `KIRCHHOFF_BLESS=1 cargo test -p kirchhoff-netlist schema`.
    #[test]
    fn schema_is_committed() {
        assert_committed("netlist.schema.json", &json_schema());
    }
}
