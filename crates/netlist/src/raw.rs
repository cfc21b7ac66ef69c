//! The netlist JSON exactly as written: serde + JSON Schema types.
//!
//! Parsing goes through a small JSON tree that keeps repeated keys, so that
//! duplicate instance names and unknown keys are reported with their JSON
//! path and the allowed keys ([`parse_raw`]); `Deserialize` for
//! [`RawNetlist`] uses the same route.

use std::borrow::Cow;
use std::fmt;
use std::path::Path;

use indexmap::IndexMap;
use schemars::{json_schema, JsonSchema, Schema, SchemaGenerator};
use serde::de::{self, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};

use crate::error::NetlistError;

/// The only netlist format this crate reads.
pub const FORMAT: &str = "kirchhoff/1";

/// A netlist file.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(
    title = "Kirchhoff netlist",
    description = "A Kirchhoff model: components from the library (or super-component netlists) wired port to port. Reference: docs/netlist.md."
)]
pub struct RawNetlist {
    /// Optional path or URL of this JSON Schema, for editors. Ignored.
    #[serde(rename = "$schema", default, skip_serializing_if = "Option::is_none")]
    pub schema: Option<String>,
    /// Format version; must be "kirchhoff/1". Required in every netlist file.
    #[schemars(extend("const" = "kirchhoff/1"))]
    pub format: String,
    /// Model name (default: the base netlist's name, else the file name without extension).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Path of a base netlist (relative to this file) that this one modifies.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extends: Option<String>,
    /// Components of the base netlist to delete, with their connections.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub remove: Vec<String>,
    /// Model parameters: numbers (SI), quantities ("10 kN/m"), booleans or expressions ("=2*k").
    #[serde(default, skip_serializing_if = "RawMap::is_empty")]
    pub parameters: RawMap<RawValue>,
    /// Named fluid property sets.
    #[serde(default, skip_serializing_if = "RawMap::is_empty")]
    pub fluids: RawMap<RawFluid>,
    /// Component instances by name (letters, digits, `_`).
    #[serde(default, skip_serializing_if = "RawMap::is_empty")]
    pub components: RawMap<RawComponent>,
    /// Connections: arrays of two or more "instance.port" references.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    #[schemars(extend("items" = {"type": "array", "items": {"type": "string"}, "minItems": 2}))]
    pub connections: Vec<Vec<String>>,
    /// Variables written to results (default: every state and named variable).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outputs: Option<Vec<String>>,
    /// How the initial state is found (default "given").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<RawInitial>,
    /// Simulation settings.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub experiment: Option<RawExperiment>,
    /// Makes this netlist usable as a super-component: outer port name -> "inner_instance.port".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ports: Option<RawMap<String>>,
    /// Atmospheric pressure for components that need absolute pressure (default 101325 Pa).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub p_atm: Option<RawValue>,
    /// Component definition files (relative to this file) whose types the components may name.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub library: Vec<String>,
    /// Component types written as equations, by type name (`user.CubicSpring`).
    #[serde(default, skip_serializing_if = "RawMap::is_empty")]
    pub definitions: RawMap<crate::definition::RawDefinition>,
}

/// A component instance.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawComponent {
    /// Library type `domain.Name`, or the path of a netlist file (ending in `.json`) used as a super-component.
    #[serde(rename = "type")]
    pub type_name: String,
    /// Parameter values (of a super-component: overrides of its model parameters).
    #[serde(default, skip_serializing_if = "RawMap::is_empty")]
    pub params: RawMap<RawValue>,
    /// Start values of states (of a super-component: keys "inner_instance.state").
    #[serde(default, skip_serializing_if = "RawMap::is_empty")]
    pub init: RawMap<RawValue>,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
}

/// A fluid property set. Further keys (e.g. `air_fraction`) are kept for the components.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
pub struct RawFluid {
    /// Density, e.g. "1050 kg/m^3".
    pub density: RawValue,
    /// Bulk modulus, e.g. "1.5 GPa".
    pub bulk_modulus: RawValue,
    /// Dynamic viscosity, e.g. "10 mPa*s".
    pub viscosity: RawValue,
    /// Further properties.
    #[serde(flatten)]
    pub extra: RawMap<RawValue>,
}

/// `initial`: "given" or "equilibrium".
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum RawInitial {
    /// Given start values, zero elsewhere, algebraic part solved.
    Given,
    /// Static equilibrium at t = 0, given values as the Newton start.
    Equilibrium,
}

/// `experiment`: simulation settings.
#[derive(Clone, Debug, Default, PartialEq, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawExperiment {
    /// End time (s), e.g. 1.0 or "500 ms".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t_end: Option<RawValue>,
    /// Time between output points (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_interval: Option<RawValue>,
    /// Relative tolerance (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub rtol: Option<f64>,
    /// Absolute tolerance (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub atol: Option<f64>,
    /// Solver name (see `kirchhoff simulate --solver`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solver: Option<String>,
}

/// A value: number (SI), string (quantity "5 mm", expression "=2*k", or text
/// such as an enumerated choice), boolean, or array (vectors, matrices).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum RawValue {
    Number(f64),
    String(String),
    Bool(bool),
    List(Vec<RawValue>),
}

impl JsonSchema for RawValue {
    fn schema_name() -> Cow<'static, str> {
        "Value".into()
    }

    fn json_schema(generator: &mut SchemaGenerator) -> Schema {
        let item = generator.subschema_for::<RawValue>();
        json_schema!({
            "description": "A number in SI units; a string: a quantity \"<number> <unit>\" (\"5 mm\", \"10 kN/m\"), an expression \"=<expr>\" (\"=2*k_nom\"), or text (an enumerated choice, a fluid name); a boolean; or an array of values (vectors, matrices, tables).",
            "anyOf": [
                {"type": "number"},
                {"type": "string"},
                {"type": "boolean"},
                {"type": "array", "items": item}
            ]
        })
    }
}

/// An ordered string-keyed map whose JSON form must not repeat a key.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(transparent)]
pub struct RawMap<V>(pub IndexMap<String, V>);

impl<V> Default for RawMap<V> {
    fn default() -> Self {
        Self(IndexMap::new())
    }
}

impl<V> RawMap<V> {
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

impl<V> std::ops::Deref for RawMap<V> {
    type Target = IndexMap<String, V>;
    fn deref(&self) -> &Self::Target {
        &self.0
    }
}

impl<V> std::ops::DerefMut for RawMap<V> {
    fn deref_mut(&mut self) -> &mut Self::Target {
        &mut self.0
    }
}

impl<V: JsonSchema> JsonSchema for RawMap<V> {
    fn inline_schema() -> bool {
        true
    }

    fn schema_name() -> Cow<'static, str> {
        format!("Map_of_{}", V::schema_name()).into()
    }

    fn json_schema(generator: &mut SchemaGenerator) -> Schema {
        let v = generator.subschema_for::<V>();
        json_schema!({"type": "object", "additionalProperties": v})
    }
}

impl<'de> Deserialize<'de> for RawNetlist {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let node = Node::deserialize(d)?;
        RawNetlist::from_node(&node, "").map_err(de::Error::custom)
    }
}

/// Parse netlist JSON text into its raw form (syntax, keys, types, `format`).
/// `origin` names the file in messages; `label` prefixes JSON paths (empty
/// for the top-level file).
pub fn parse_raw(json: &str, origin: &Path) -> Result<RawNetlist, NetlistError> {
    parse_raw_labeled(json, origin, "")
}

pub(crate) fn parse_raw_labeled(
    json: &str,
    origin: &Path,
    label: &str,
) -> Result<RawNetlist, NetlistError> {
    RawNetlist::from_node(&parse_node(json, origin)?, label)
}

/// Parse JSON text into the tree that keeps repeated keys.
pub(crate) fn parse_node(json: &str, origin: &Path) -> Result<Node, NetlistError> {
    serde_json::from_str(json).map_err(|e| {
        let msg = e.to_string();
        let suffix = format!(" at line {} column {}", e.line(), e.column());
        NetlistError::InvalidJson {
            file: origin.to_path_buf(),
            line: e.line(),
            column: e.column(),
            path: crate::json_path::json_path_at(json, e.line(), e.column()),
            message: msg.strip_suffix(&suffix).unwrap_or(&msg).to_string(),
        }
    })
}

// ------------------------------------------------------------ the JSON tree

/// JSON with objects as ordered lists of entries, repeated keys kept.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Node {
    Null,
    Bool(bool),
    Num(f64),
    Str(String),
    Arr(Vec<Node>),
    Obj(Vec<(String, Node)>),
}

impl Node {
    fn kind(&self) -> &'static str {
        match self {
            Node::Null => "null",
            Node::Bool(_) => "a boolean",
            Node::Num(_) => "a number",
            Node::Str(_) => "a string",
            Node::Arr(_) => "an array",
            Node::Obj(_) => "an object",
        }
    }
}

impl<'de> Deserialize<'de> for Node {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Node;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("JSON")
            }
            fn visit_unit<E>(self) -> Result<Node, E> {
                Ok(Node::Null)
            }
            fn visit_none<E>(self) -> Result<Node, E> {
                Ok(Node::Null)
            }
            fn visit_bool<E>(self, v: bool) -> Result<Node, E> {
                Ok(Node::Bool(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<Node, E> {
                Ok(Node::Num(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<Node, E> {
                Ok(Node::Num(v as f64))
            }
            fn visit_f64<E>(self, v: f64) -> Result<Node, E> {
                Ok(Node::Num(v))
            }
            fn visit_str<E>(self, v: &str) -> Result<Node, E> {
                Ok(Node::Str(v.to_string()))
            }
            fn visit_string<E>(self, v: String) -> Result<Node, E> {
                Ok(Node::Str(v))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<Node, A::Error> {
                let mut v = Vec::new();
                while let Some(n) = a.next_element()? {
                    v.push(n);
                }
                Ok(Node::Arr(v))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut a: A) -> Result<Node, A::Error> {
                let mut v = Vec::new();
                while let Some((k, n)) = a.next_entry::<String, Node>()? {
                    v.push((k, n));
                }
                Ok(Node::Obj(v))
            }
        }
        d.deserialize_any(V)
    }
}

// ------------------------------------------------------ tree -> raw types

/// Location context: a file label and a JSON path inside it.
#[derive(Clone)]
pub(crate) struct At<'a> {
    pub(crate) label: &'a str,
    pub(crate) path: String,
}

impl At<'_> {
    pub(crate) fn loc(&self) -> String {
        crate::model::locate(self.label, &self.path)
    }

    pub(crate) fn key(&self, k: &str) -> Self {
        At {
            label: self.label,
            path: if self.path.is_empty() {
                k.to_string()
            } else {
                format!("{}.{k}", self.path)
            },
        }
    }

    pub(crate) fn index(&self, i: usize) -> Self {
        At {
            label: self.label,
            path: format!("{}[{i}]", self.path),
        }
    }

    pub(crate) fn wrong(&self, expected: &'static str, n: &Node) -> NetlistError {
        NetlistError::WrongType {
            path: self.loc(),
            expected,
            found: n.kind(),
        }
    }
}

const TOP_KEYS: &[&str] = &[
    "$schema",
    "format",
    "name",
    "description",
    "extends",
    "remove",
    "parameters",
    "fluids",
    "components",
    "connections",
    "outputs",
    "initial",
    "experiment",
    "ports",
    "p_atm",
    "library",
    "definitions",
];
const COMPONENT_KEYS: &[&str] = &["type", "params", "init", "description"];
const EXPERIMENT_KEYS: &[&str] = &["t_end", "output_interval", "rtol", "atol", "solver"];

/// An object's entries after checking for repeated and (if `allowed` is
/// given) unknown keys.
pub(crate) fn object<'n>(
    n: &'n Node,
    at: &At<'_>,
    what: &'static str,
    allowed: Option<&[&str]>,
) -> Result<&'n [(String, Node)], NetlistError> {
    let Node::Obj(entries) = n else {
        return Err(at.wrong("an object", n));
    };
    let mut seen = std::collections::HashSet::with_capacity(entries.len());
    for (k, _) in entries.iter() {
        if !seen.insert(k.as_str()) {
            return Err(NetlistError::DuplicateKey {
                path: at.key(k).loc(),
                what,
                name: k.clone(),
            });
        }
        if let Some(allowed) = allowed {
            if !allowed.contains(&k.as_str()) {
                return Err(NetlistError::UnknownKey {
                    path: at.key(k).loc(),
                    key: k.clone(),
                    allowed: allowed.iter().map(|s| (*s).to_string()).collect(),
                });
            }
        }
    }
    Ok(entries)
}

pub(crate) fn get<'n>(entries: &'n [(String, Node)], key: &str) -> Option<&'n Node> {
    entries.iter().find(|(k, _)| k == key).map(|(_, n)| n)
}

pub(crate) fn string(n: &Node, at: &At<'_>) -> Result<String, NetlistError> {
    match n {
        Node::Str(s) => Ok(s.clone()),
        other => Err(at.wrong("a string", other)),
    }
}

pub(crate) fn strings(n: &Node, at: &At<'_>) -> Result<Vec<String>, NetlistError> {
    let Node::Arr(items) = n else {
        return Err(at.wrong("an array of strings", n));
    };
    items
        .iter()
        .enumerate()
        .map(|(i, x)| string(x, &at.index(i)))
        .collect()
}

pub(crate) fn number(n: &Node, at: &At<'_>) -> Result<f64, NetlistError> {
    match n {
        Node::Num(v) => Ok(*v),
        other => Err(at.wrong("a number", other)),
    }
}

pub(crate) fn value(n: &Node, at: &At<'_>) -> Result<RawValue, NetlistError> {
    Ok(match n {
        Node::Num(v) => RawValue::Number(*v),
        Node::Str(s) => RawValue::String(s.clone()),
        Node::Bool(b) => RawValue::Bool(*b),
        Node::Arr(items) => RawValue::List(
            items
                .iter()
                .enumerate()
                .map(|(i, x)| value(x, &at.index(i)))
                .collect::<Result<_, _>>()?,
        ),
        other => return Err(at.wrong("a value (a number, a string, a boolean or an array)", other)),
    })
}

pub(crate) fn map<V>(
    n: &Node,
    at: &At<'_>,
    what: &'static str,
    f: impl Fn(&Node, &At<'_>) -> Result<V, NetlistError>,
) -> Result<RawMap<V>, NetlistError> {
    let entries = object(n, at, what, None)?;
    let mut m = IndexMap::with_capacity(entries.len());
    for (k, v) in entries {
        m.insert(k.clone(), f(v, &at.key(k))?);
    }
    Ok(RawMap(m))
}

pub(crate) fn opt<T>(
    entries: &[(String, Node)],
    key: &str,
    at: &At<'_>,
    f: impl Fn(&Node, &At<'_>) -> Result<T, NetlistError>,
) -> Result<Option<T>, NetlistError> {
    get(entries, key).map(|n| f(n, &at.key(key))).transpose()
}

impl RawNetlist {
    pub(crate) fn from_node(n: &Node, label: &str) -> Result<Self, NetlistError> {
        let at = At {
            label,
            path: String::new(),
        };
        let e = object(n, &at, "key", Some(TOP_KEYS))?;
        let format = match get(e, "format") {
            None => {
                return Err(NetlistError::Format {
                    path: at.key("format").loc(),
                    found: None,
                })
            }
            Some(f) => string(f, &at.key("format"))?,
        };
        if format != FORMAT {
            return Err(NetlistError::Format {
                path: at.key("format").loc(),
                found: Some(format),
            });
        }
        let values = |n: &Node, at: &At<'_>| map(n, at, "parameter", value);
        Ok(RawNetlist {
            schema: opt(e, "$schema", &at, string)?,
            format,
            name: opt(e, "name", &at, string)?,
            description: opt(e, "description", &at, string)?,
            extends: opt(e, "extends", &at, string)?,
            remove: opt(e, "remove", &at, strings)?.unwrap_or_default(),
            parameters: opt(e, "parameters", &at, values)?.unwrap_or_default(),
            fluids: opt(e, "fluids", &at, |n, at| map(n, at, "fluid", fluid))?.unwrap_or_default(),
            components: opt(e, "components", &at, |n, at| {
                map(n, at, "instance name", component)
            })?
            .unwrap_or_default(),
            connections: opt(e, "connections", &at, |n, at| {
                let Node::Arr(items) = n else {
                    return Err(at.wrong("an array of connections", n));
                };
                items
                    .iter()
                    .enumerate()
                    .map(|(i, c)| {
                        let at = at.index(i);
                        match c {
                            Node::Arr(_) => strings(c, &at),
                            other => Err(at.wrong(
                                "a connection: an array of \"instance.port\" strings",
                                other,
                            )),
                        }
                    })
                    .collect()
            })?
            .unwrap_or_default(),
            outputs: opt(e, "outputs", &at, strings)?,
            initial: opt(e, "initial", &at, |n, at| {
                let s = string(n, at)?;
                match s.as_str() {
                    "given" => Ok(RawInitial::Given),
                    "equilibrium" => Ok(RawInitial::Equilibrium),
                    _ => Err(NetlistError::InvalidChoice {
                        path: at.loc(),
                        found: s,
                        allowed: vec!["given".into(), "equilibrium".into()],
                    }),
                }
            })?,
            experiment: opt(e, "experiment", &at, experiment)?,
            ports: opt(e, "ports", &at, |n, at| map(n, at, "port", string))?,
            p_atm: opt(e, "p_atm", &at, value)?,
            library: opt(e, "library", &at, strings)?.unwrap_or_default(),
            definitions: opt(e, "definitions", &at, |n, at| {
                map(n, at, "definition", crate::definition::raw_definition)
            })?
            .unwrap_or_default(),
        })
    }
}

fn component(n: &Node, at: &At<'_>) -> Result<RawComponent, NetlistError> {
    let e = object(n, at, "key", Some(COMPONENT_KEYS))?;
    let Some(t) = get(e, "type") else {
        return Err(NetlistError::MissingKey {
            path: at.loc(),
            key: "type".into(),
        });
    };
    Ok(RawComponent {
        type_name: string(t, &at.key("type"))?,
        params: opt(e, "params", at, |n, at| map(n, at, "parameter", value))?.unwrap_or_default(),
        init: opt(e, "init", at, |n, at| map(n, at, "start value", value))?.unwrap_or_default(),
        description: opt(e, "description", at, string)?,
    })
}

fn fluid(n: &Node, at: &At<'_>) -> Result<RawFluid, NetlistError> {
    let e = object(n, at, "property", None)?;
    let req = |k: &str| -> Result<RawValue, NetlistError> {
        match get(e, k) {
            Some(v) => value(v, &at.key(k)),
            None => Err(NetlistError::MissingKey {
                path: at.loc(),
                key: k.into(),
            }),
        }
    };
    let mut extra = IndexMap::new();
    for (k, v) in e {
        if !matches!(k.as_str(), "density" | "bulk_modulus" | "viscosity") {
            extra.insert(k.clone(), value(v, &at.key(k))?);
        }
    }
    Ok(RawFluid {
        density: req("density")?,
        bulk_modulus: req("bulk_modulus")?,
        viscosity: req("viscosity")?,
        extra: RawMap(extra),
    })
}

fn experiment(n: &Node, at: &At<'_>) -> Result<RawExperiment, NetlistError> {
    let e = object(n, at, "key", Some(EXPERIMENT_KEYS))?;
    Ok(RawExperiment {
        t_end: opt(e, "t_end", at, value)?,
        output_interval: opt(e, "output_interval", at, value)?,
        rtol: opt(e, "rtol", at, number)?,
        atol: opt(e, "atol", at, number)?,
        solver: opt(e, "solver", at, string)?,
    })
}

/// The keys allowed at each level, for tests against the schema.
#[cfg(test)]
pub(crate) fn allowed_keys() -> [(&'static str, &'static [&'static str]); 3] {
    [
        ("RawNetlist", TOP_KEYS),
        ("RawComponent", COMPONENT_KEYS),
        ("RawExperiment", EXPERIMENT_KEYS),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn raw(s: &str) -> Result<RawNetlist, NetlistError> {
        parse_raw(s, Path::new("t.json"))
    }

    #[test]
    fn minimal_and_serde_agree() {
        let text = r#"{"format": "kirchhoff/1", "name": "x",
            "components": {"m": {"type": "translational.Mass", "params": {"m": 1, "v": [1, "2 mm", true]}}},
            "fluids": {"oil": {"density": 850, "bulk_modulus": "1.5 GPa", "viscosity": "10 mPa*s", "air_fraction": 0.01}},
            "experiment": {"t_end": "1 s", "rtol": 1e-6}}"#;
        let a = raw(text).unwrap();
        let b: RawNetlist = serde_json::from_str(text).unwrap();
        assert_eq!(a, b);
        assert_eq!(
            a.fluids["oil"].extra["air_fraction"],
            RawValue::Number(0.01)
        );
        assert_eq!(
            a.components["m"].params["v"],
            RawValue::List(vec![
                RawValue::Number(1.0),
                RawValue::String("2 mm".into()),
                RawValue::Bool(true)
            ])
        );
        // serialising and reading back gives the same
        let again: RawNetlist = serde_json::from_str(&serde_json::to_string(&a).unwrap()).unwrap();
        assert_eq!(a, again);
    }

    #[test]
    fn errors_name_paths() {
        let e = raw(
            r#"{"format": "kirchhoff/1", "components": {"a": {"type": "x"}, "a": {"type": "y"}}}"#,
        )
        .unwrap_err();
        assert_eq!(e.path(), "components.a");
        assert!(e.to_string().contains("duplicate instance name `a`"), "{e}");

        let e =
            raw(r#"{"format": "kirchhoff/1", "components": {"a": {"type": "x", "parms": {}}}}"#)
                .unwrap_err();
        assert_eq!(
            e.to_string(),
            "components.a.parms: unknown key `parms` (allowed here: `type`, `params`, `init`, `description`)"
        );

        let e = raw(r#"{"format": "kirchhoff/1", "componets": {}}"#).unwrap_err();
        assert!(matches!(e, NetlistError::UnknownKey { ref key, .. } if key == "componets"));

        let e = raw(r#"{"format": "kirchhoff/1", "components": {"a": {"type": "x", "params": {"k": 1, "k": 2}}}}"#)
            .unwrap_err();
        assert_eq!(e.path(), "components.a.params.k");

        let e = raw(r#"{"format": "kirchhoff/1", "connections": [["a.b", 3]]}"#).unwrap_err();
        assert_eq!(
            e.to_string(),
            "connections[0][1]: expected a string, found a number"
        );

        let e =
            raw(r#"{"format": "kirchhoff/1", "components": {"a": {"params": {}}}}"#).unwrap_err();
        assert_eq!(e.to_string(), "components.a: missing required key `type`");

        let e = raw(r#"{"format": "kirchhoff/2"}"#).unwrap_err();
        assert_eq!(
            e.to_string(),
            "format: expected \"kirchhoff/1\", found \"kirchhoff/2\""
        );
        let e = raw(r#"{"name": "x"}"#).unwrap_err();
        assert!(matches!(e, NetlistError::Format { found: None, .. }));

        let e = raw(r#"{"format": "kirchhoff/1", "initial": "steady"}"#).unwrap_err();
        assert_eq!(e.path(), "initial");

        let e = raw(r#"{"format": "kirchhoff/1", "experiment": {"tend": 1}}"#).unwrap_err();
        assert_eq!(e.path(), "experiment.tend");

        let e = raw(r#"{"format": "kirchhoff/1", "parameters": {"k": null}}"#).unwrap_err();
        assert_eq!(e.path(), "parameters.k");

        let e = raw(r#"{"format": "kirchhoff/1", "fluids": {"oil": {"density": 1}}}"#).unwrap_err();
        assert_eq!(
            e.to_string(),
            "fluids.oil: missing required key `bulk_modulus`"
        );

        let e = raw("{\"format\": \"kirchhoff/1\",\n \"name\": }").unwrap_err();
        match e {
            NetlistError::InvalidJson {
                line,
                column,
                ref message,
                ..
            } => {
                assert_eq!((line, column), (2, 10));
                assert_eq!(message, "expected value");
            }
            e => panic!("{e:?}"),
        }
        let e = raw("{\"format\": \"kirchhoff/1\",\n \"name\": }").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.json: invalid JSON at line 2, column 10 (in `name`): expected value"
        );

        let e =
            serde_json::from_str::<RawNetlist>(r#"{"format": "kirchhoff/1", "x": 1}"#).unwrap_err();
        assert!(e.to_string().contains("unknown key `x`"), "{e}");
    }

    #[test]
    fn allowed_keys_match_the_schema() {
        let schema: serde_json::Value = serde_json::from_str(&crate::json_schema()).unwrap();
        for (name, keys) in allowed_keys() {
            let props = if name == "RawNetlist" {
                &schema["properties"]
            } else {
                &schema["$defs"][name]["properties"]
            };
            let mut from_schema: Vec<&str> = props
                .as_object()
                .unwrap()
                .keys()
                .map(|k| k.as_str())
                .collect();
            let mut ours: Vec<&str> = keys.to_vec();
            from_schema.sort_unstable();
            ours.sort_unstable();
            assert_eq!(from_schema, ours, "{name}");
        }
    }
}
