//! Component definitions: a component type written as equations, in a file
//! of its own (`{"format": "kirchhoff/1", "component": {...}}`) or inline
//! in a netlist's `"definitions"`. This module reads them (JSON checked key
//! by key, units and values parsed, equations parsed) into [`Definition`];
//! the component library lowers them into the symbolic pool (it also merges
//! `extends`, whose base may be a definition built into the library).

use std::path::Path;

use indexmap::IndexMap;
use schemars::JsonSchema;
use serde::Serialize;

use crate::error::NetlistError;
use crate::expr::{parse_expr, Expr, ExprError};
use crate::load::convert;
use crate::model::{locate, Located, Value};
use crate::raw::{get, map, object, opt, string, strings, value, At, Node, RawMap, RawValue};
use crate::units::{parse_unit, Dimension};
use crate::FORMAT;

/// A component definition file.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(
    title = "Kirchhoff component definition",
    description = "A component type written as equations. Reference: docs/netlist.md, section \"Component definitions\"."
)]
pub struct RawDefinitionFile {
    /// Optional path or URL of this JSON Schema, for editors. Ignored.
    #[serde(rename = "$schema", default, skip_serializing_if = "Option::is_none")]
    pub schema: Option<String>,
    /// Format version; must be "kirchhoff/1".
    #[schemars(extend("const" = "kirchhoff/1"))]
    pub format: String,
    /// The component type.
    pub component: RawDefinition,
}

/// A component type: its ports, parameters, variables and equations.
#[derive(Clone, Debug, Default, PartialEq, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawDefinition {
    /// Type name `domain.Name` (e.g. `user.CubicSpring`); in a netlist's `definitions` the key gives it.
    #[serde(rename = "type", default, skip_serializing_if = "Option::is_none")]
    pub type_name: Option<String>,
    /// One line for listings.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub summary: String,
    /// The physics in words and formulas, with sources (markdown).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub doc: String,
    /// A partial model to build on: a library type (`translational.Compliant`) or a definition file path.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extends: Option<String>,
    /// A partial model is only a base for `extends`: it cannot be instantiated.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub partial: bool,
    /// Ports by name.
    #[serde(default, skip_serializing_if = "RawMap::is_empty")]
    pub ports: RawMap<RawPortDef>,
    /// Parameters by name.
    #[serde(default, skip_serializing_if = "RawMap::is_empty")]
    pub params: RawMap<RawParamDef>,
    /// Internal variables by name.
    #[serde(default, skip_serializing_if = "RawMap::is_empty")]
    pub vars: RawMap<RawVarDef>,
    /// Equations `lhs = rhs` over ports (`a.x`, `a.f`, `port.p`, `port.q`, a signal port by its name),
    /// parameters, variables, time `t` and `der()`; or `when <condition> then reinit(<variable>, <value>)`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub equations: Vec<String>,
}

/// A port's domain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PortDomain {
    /// Position `x` [m] and force `f` [N].
    Translational,
    /// Angle `phi` [rad] and torque `tau` [N*m].
    Rotational,
    /// Pressure `p` [Pa] and volume flow `q` [m^3/s].
    Hydraulic,
    /// A generalized coordinate `q` and force `Q`, joinable with translational or rotational ports.
    Mechanical,
    /// A real signal read by the component.
    SignalInput,
    /// A real signal the component computes.
    SignalOutput,
}

impl PortDomain {
    pub const ALL: [PortDomain; 6] = [
        PortDomain::Translational,
        PortDomain::Rotational,
        PortDomain::Hydraulic,
        PortDomain::Mechanical,
        PortDomain::SignalInput,
        PortDomain::SignalOutput,
    ];

    pub fn name(self) -> &'static str {
        match self {
            PortDomain::Translational => "translational",
            PortDomain::Rotational => "rotational",
            PortDomain::Hydraulic => "hydraulic",
            PortDomain::Mechanical => "mechanical",
            PortDomain::SignalInput => "signal_input",
            PortDomain::SignalOutput => "signal_output",
        }
    }
}

/// A port of a definition.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawPortDef {
    pub domain: PortDomain,
    /// What the port is; an unconnected physical port is a free end (zero force or flow).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub doc: String,
}

/// A parameter of a definition.
#[derive(Clone, Debug, Default, PartialEq, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawParamDef {
    /// Unit whose dimension the parameter has ("N/m", "kg", "1"); default dimensionless.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    /// Default value (SI number or quantity); without one the parameter is required.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub default: Option<RawValue>,
    /// Smallest allowed value (SI number or quantity).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<RawValue>,
    /// Largest allowed value (SI number or quantity).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<RawValue>,
    /// `min` itself is not allowed (e.g. a mass > 0).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub exclusive_min: bool,
    /// `max` itself is not allowed.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub exclusive_max: bool,
    /// For a choice parameter: the allowed words (the default must be one of them).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub choices: Vec<String>,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub doc: String,
}

/// An internal variable of a definition.
#[derive(Clone, Debug, Default, PartialEq, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawVarDef {
    /// Unit whose dimension the variable has; default dimensionless.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    /// Typical magnitude (SI number or quantity), for error control of a state.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nominal: Option<RawValue>,
    /// Start value (SI number or quantity); an instance's `init` overrides it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<RawValue>,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub doc: String,
}

// ------------------------------------------------------------ resolved form

/// A parameter's physical domain: `min < value` or `min <= value`, and so on.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Bounds {
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub exclusive_min: bool,
    pub exclusive_max: bool,
}

impl Bounds {
    pub const ANY: Bounds = Bounds {
        min: None,
        max: None,
        exclusive_min: false,
        exclusive_max: false,
    };

    /// Whether `v` lies in the domain.
    pub fn contains(&self, v: f64) -> bool {
        let lo = self
            .min
            .is_none_or(|m| if self.exclusive_min { v > m } else { v >= m });
        let hi = self
            .max
            .is_none_or(|m| if self.exclusive_max { v < m } else { v <= m });
        lo && hi
    }

    pub fn is_any(&self) -> bool {
        self.min.is_none() && self.max.is_none()
    }
}

impl std::fmt::Display for Bounds {
    /// `> 0`, `>= 0`, `in [0, 1]`, `in (0, 1]`...
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (self.min, self.max) {
            (None, None) => f.write_str("any value"),
            (Some(lo), None) => write!(f, "{} {lo}", if self.exclusive_min { ">" } else { ">=" }),
            (None, Some(hi)) => write!(f, "{} {hi}", if self.exclusive_max { "<" } else { "<=" }),
            (Some(lo), Some(hi)) => write!(
                f,
                "in {}{lo}, {hi}{}",
                if self.exclusive_min { "(" } else { "[" },
                if self.exclusive_max { ")" } else { "]" }
            ),
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct PortDef {
    pub domain: PortDomain,
    pub doc: String,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ParamDef {
    pub dim: Dimension,
    /// The unit as written (for reference pages), `1` when dimensionless.
    pub unit: String,
    /// SI default, or `None` when required.
    pub default: Option<f64>,
    pub bounds: Bounds,
    /// A choice parameter's words; empty for a real parameter.
    pub choices: Vec<String>,
    /// The default word of a choice parameter.
    pub default_choice: Option<String>,
    pub doc: String,
}

#[derive(Clone, Debug, PartialEq)]
pub struct VarDef {
    pub dim: Dimension,
    pub unit: String,
    pub nominal: Option<f64>,
    pub start: Option<f64>,
    pub doc: String,
}

/// One equation of a definition.
#[derive(Clone, Debug, PartialEq)]
pub enum DefEquation {
    /// `lhs = rhs`.
    Eq { lhs: Expr, rhs: Expr },
    /// `when cond then reinit(target, value)`.
    Reinit {
        cond: Expr,
        target: String,
        value: Expr,
    },
}

/// A component definition as read (its `extends` not merged yet).
#[derive(Clone, Debug, PartialEq)]
pub struct Definition {
    pub type_name: String,
    pub summary: String,
    pub doc: String,
    pub extends: Option<Located<String>>,
    pub partial: bool,
    pub ports: IndexMap<String, Located<PortDef>>,
    pub params: IndexMap<String, Located<ParamDef>>,
    pub vars: IndexMap<String, Located<VarDef>>,
    /// Each with its text as written and its location (`equations[2]`).
    pub equations: Vec<Located<(String, DefEquation)>>,
    /// Where it was written: `parts/spring.json: component` or `definitions.user.X`.
    pub path: String,
}

const DEF_FILE_KEYS: &[&str] = &["$schema", "format", "component"];
const DEF_KEYS: &[&str] = &[
    "type",
    "summary",
    "doc",
    "extends",
    "partial",
    "ports",
    "params",
    "vars",
    "equations",
];
const PORT_KEYS: &[&str] = &["domain", "doc"];
const PARAM_KEYS: &[&str] = &[
    "unit",
    "default",
    "min",
    "max",
    "exclusive_min",
    "exclusive_max",
    "choices",
    "doc",
];
const VAR_KEYS: &[&str] = &["unit", "nominal", "start", "doc"];

/// The keys allowed at each level, for tests against the schema.
#[cfg(test)]
pub(crate) fn allowed_keys() -> [(&'static str, &'static [&'static str]); 5] {
    [
        ("RawDefinitionFile", DEF_FILE_KEYS),
        ("RawDefinition", DEF_KEYS),
        ("RawPortDef", PORT_KEYS),
        ("RawParamDef", PARAM_KEYS),
        ("RawVarDef", VAR_KEYS),
    ]
}

/// Whether parsed JSON is a definition file (it has a `component` key).
pub(crate) fn is_definition(n: &Node) -> bool {
    matches!(n, Node::Obj(e) if get(e, "component").is_some())
}

fn boolean(n: &Node, at: &At<'_>) -> Result<bool, NetlistError> {
    match n {
        Node::Bool(b) => Ok(*b),
        other => Err(at.wrong("a boolean", other)),
    }
}

pub(crate) fn raw_definition(n: &Node, at: &At<'_>) -> Result<RawDefinition, NetlistError> {
    let e = object(n, at, "key", Some(DEF_KEYS))?;
    let text = |n: &Node, at: &At<'_>| string(n, at);
    Ok(RawDefinition {
        type_name: opt(e, "type", at, text)?,
        summary: opt(e, "summary", at, text)?.unwrap_or_default(),
        doc: opt(e, "doc", at, text)?.unwrap_or_default(),
        extends: opt(e, "extends", at, text)?,
        partial: opt(e, "partial", at, boolean)?.unwrap_or(false),
        ports: opt(e, "ports", at, |n, at| map(n, at, "port", port))?.unwrap_or_default(),
        params: opt(e, "params", at, |n, at| map(n, at, "parameter", param))?.unwrap_or_default(),
        vars: opt(e, "vars", at, |n, at| map(n, at, "variable", var))?.unwrap_or_default(),
        equations: opt(e, "equations", at, strings)?.unwrap_or_default(),
    })
}

fn port(n: &Node, at: &At<'_>) -> Result<RawPortDef, NetlistError> {
    let e = object(n, at, "key", Some(PORT_KEYS))?;
    let Some(d) = get(e, "domain") else {
        return Err(NetlistError::MissingKey {
            path: at.loc(),
            key: "domain".into(),
        });
    };
    let dat = at.key("domain");
    let word = string(d, &dat)?;
    let domain = PortDomain::ALL
        .into_iter()
        .find(|p| p.name() == word)
        .ok_or_else(|| NetlistError::UnknownDomain {
            path: dat.loc(),
            found: word.clone(),
            allowed: PortDomain::ALL
                .iter()
                .map(|p| p.name().to_string())
                .collect(),
        })?;
    Ok(RawPortDef {
        domain,
        doc: opt(e, "doc", at, string)?.unwrap_or_default(),
    })
}

fn param(n: &Node, at: &At<'_>) -> Result<RawParamDef, NetlistError> {
    let e = object(n, at, "key", Some(PARAM_KEYS))?;
    Ok(RawParamDef {
        unit: opt(e, "unit", at, string)?,
        default: opt(e, "default", at, value)?,
        min: opt(e, "min", at, value)?,
        max: opt(e, "max", at, value)?,
        exclusive_min: opt(e, "exclusive_min", at, boolean)?.unwrap_or(false),
        exclusive_max: opt(e, "exclusive_max", at, boolean)?.unwrap_or(false),
        choices: opt(e, "choices", at, strings)?.unwrap_or_default(),
        doc: opt(e, "doc", at, string)?.unwrap_or_default(),
    })
}

fn var(n: &Node, at: &At<'_>) -> Result<RawVarDef, NetlistError> {
    let e = object(n, at, "key", Some(VAR_KEYS))?;
    Ok(RawVarDef {
        unit: opt(e, "unit", at, string)?,
        nominal: opt(e, "nominal", at, value)?,
        start: opt(e, "start", at, value)?,
        doc: opt(e, "doc", at, string)?.unwrap_or_default(),
    })
}

/// Read a definition file's JSON tree; `label` names the file in paths.
pub(crate) fn definition_file(n: &Node, label: &str) -> Result<Definition, NetlistError> {
    let at = At {
        label,
        path: String::new(),
    };
    let e = object(n, &at, "key", Some(DEF_FILE_KEYS))?;
    let format = match get(e, "format") {
        None => None,
        Some(f) => Some(string(f, &at.key("format"))?),
    };
    if format.as_deref() != Some(FORMAT) {
        return Err(NetlistError::Format {
            path: at.key("format").loc(),
            found: format,
        });
    }
    let cat = at.key("component");
    let raw = raw_definition(get(e, "component").unwrap_or(&Node::Null), &cat)?;
    let Some(t) = raw.type_name.clone() else {
        return Err(NetlistError::MissingKey {
            path: cat.loc(),
            key: "type".into(),
        });
    };
    resolve(&raw, &t, &cat.loc())
}

/// Parse a definition file's text.
pub fn parse_definition(json: &str, origin: &Path) -> Result<Definition, NetlistError> {
    let node = crate::raw::parse_node(json, origin)?;
    definition_file(&node, &origin.display().to_string())
}

/// The SI number of a raw value of dimension `dim` (a number, or a quantity of that dimension).
fn si(raw: &RawValue, path: &str, dim: Dimension) -> Result<f64, NetlistError> {
    let v = convert(raw, path)?;
    let loc = Located::new(v, path);
    crate::model::check_dim(&loc, dim, &mut |_| None)?;
    match loc.value {
        Value::Number(x) | Value::Quantity { si: x, .. } => Ok(x),
        Value::Bool(b) => Ok(f64::from(u8::from(b))),
        other => Err(NetlistError::InvalidValue {
            path: path.to_string(),
            found: other.to_string(),
            expected: "a number or a quantity",
        }),
    }
}

fn unit_dim(unit: &Option<String>, path: &str) -> Result<(Dimension, String), NetlistError> {
    match unit {
        None => Ok((Dimension::NONE, "1".into())),
        Some(u) => {
            let (_, d) = parse_unit(u).map_err(|source| NetlistError::UnparsableUnit {
                path: format!("{path}.unit"),
                source,
            })?;
            Ok((d, u.clone()))
        }
    }
}

/// Check names and convert a raw definition; `path` is where it was written.
pub(crate) fn resolve(
    raw: &RawDefinition,
    type_name: &str,
    path: &str,
) -> Result<Definition, NetlistError> {
    let valid_type = type_name
        .split_once('.')
        .is_some_and(|(d, n)| crate::expr::is_identifier(d) && crate::expr::is_identifier(n));
    if !valid_type {
        return Err(NetlistError::InvalidName {
            path: format!("{path}.type"),
            what: "component type",
            name: type_name.to_string(),
            rule: "write `domain.Name`: two identifiers joined by `.`",
        });
    }
    let name_ok = |what: &'static str, n: &str, at: &str| {
        if !crate::expr::is_identifier(n) {
            return Err(NetlistError::InvalidName {
                path: at.to_string(),
                what,
                name: n.to_string(),
                rule: "use a letter or `_` first, then letters, digits and `_`",
            });
        }
        if n == "t" || crate::expr::is_reserved_name(n) {
            return Err(NetlistError::ReservedName {
                path: at.to_string(),
                name: n.to_string(),
            });
        }
        Ok(())
    };
    let mut ports = IndexMap::new();
    for (n, p) in raw.ports.iter() {
        let at = format!("{path}.ports.{n}");
        name_ok("port", n, &at)?;
        let def = PortDef {
            domain: p.domain,
            doc: p.doc.clone(),
        };
        ports.insert(n.clone(), Located::new(def, at));
    }
    let mut params = IndexMap::new();
    for (n, p) in raw.params.iter() {
        let at = format!("{path}.params.{n}");
        name_ok("parameter", n, &at)?;
        params.insert(n.clone(), Located::new(param_def(p, &at)?, at));
    }
    let mut vars = IndexMap::new();
    for (n, v) in raw.vars.iter() {
        let at = format!("{path}.vars.{n}");
        name_ok("variable", n, &at)?;
        let (dim, unit) = unit_dim(&v.unit, &at)?;
        let num = |r: &Option<RawValue>, k: &str| {
            r.as_ref()
                .map(|r| si(r, &format!("{at}.{k}"), dim))
                .transpose()
        };
        let def = VarDef {
            dim,
            unit,
            nominal: num(&v.nominal, "nominal")?,
            start: num(&v.start, "start")?,
            doc: v.doc.clone(),
        };
        vars.insert(n.clone(), Located::new(def, at));
    }
    let mut equations = Vec::new();
    for (i, text) in raw.equations.iter().enumerate() {
        let at = format!("{path}.equations[{i}]");
        let eq = parse_equation(text).map_err(|source| NetlistError::EquationSyntax {
            path: at.clone(),
            text: text.clone(),
            source,
        })?;
        equations.push(Located::new((text.clone(), eq), at));
    }
    Ok(Definition {
        type_name: type_name.to_string(),
        summary: raw.summary.clone(),
        doc: raw.doc.clone(),
        extends: raw
            .extends
            .as_ref()
            .map(|e| Located::new(e.clone(), format!("{path}.extends"))),
        partial: raw.partial,
        ports,
        params,
        vars,
        equations,
        path: path.to_string(),
    })
}

fn param_def(p: &RawParamDef, at: &str) -> Result<ParamDef, NetlistError> {
    if !p.choices.is_empty() {
        let default_choice = match &p.default {
            None => None,
            Some(RawValue::String(s)) if p.choices.contains(s) => Some(s.clone()),
            Some(other) => {
                return Err(NetlistError::InvalidChoice {
                    path: format!("{at}.default"),
                    found: convert(other, at).map_or_else(|_| "?".into(), |v| v.to_string()),
                    allowed: p.choices.clone(),
                })
            }
        };
        return Ok(ParamDef {
            dim: Dimension::NONE,
            unit: "1".into(),
            default: None,
            bounds: Bounds::ANY,
            choices: p.choices.clone(),
            default_choice,
            doc: p.doc.clone(),
        });
    }
    let (dim, unit) = unit_dim(&p.unit, at)?;
    let num = |r: &Option<RawValue>, k: &str| {
        r.as_ref()
            .map(|r| si(r, &format!("{at}.{k}"), dim))
            .transpose()
    };
    let bounds = Bounds {
        min: num(&p.min, "min")?,
        max: num(&p.max, "max")?,
        exclusive_min: p.exclusive_min,
        exclusive_max: p.exclusive_max,
    };
    let default = num(&p.default, "default")?;
    if let Some(d) = default {
        if !bounds.contains(d) {
            return Err(NetlistError::OutOfDomain {
                path: format!("{at}.default"),
                value: d,
                bounds: bounds.to_string(),
            });
        }
    }
    Ok(ParamDef {
        dim,
        unit,
        default,
        bounds,
        choices: Vec::new(),
        default_choice: None,
        doc: p.doc.clone(),
    })
}

/// Parse one equation: `lhs = rhs`, or `when <cond> then reinit(<var>, <value>)`.
/// Offsets in errors count from the start of the text.
pub fn parse_equation(text: &str) -> Result<DefEquation, ExprError> {
    let trimmed = text.trim_start();
    let lead = text.len() - trimmed.len();
    if let Some(rest) = trimmed.strip_prefix("when ") {
        return parse_when(rest, lead + 5);
    }
    let Some(eq) = lone_equals(text) else {
        return Err(ExprError {
            offset: 0,
            message: "an equation needs one `=` between its two sides (`==` compares)".into(),
        });
    };
    let shift = |mut e: ExprError, by: usize| {
        e.offset += by;
        e
    };
    let lhs = parse_expr(&text[..eq]).map_err(|e| shift(e, 0))?;
    let rhs = parse_expr(&text[eq + 1..]).map_err(|e| shift(e, eq + 1))?;
    Ok(DefEquation::Eq { lhs, rhs })
}

/// Byte offset of the only `=` that is not part of `==`, `<=`, `>=` or `!=`.
fn lone_equals(text: &str) -> Option<usize> {
    let b = text.as_bytes();
    let mut found = None;
    for i in 0..b.len() {
        if b[i] != b'=' {
            continue;
        }
        let prev = i.checked_sub(1).map(|j| b[j]);
        let next = b.get(i + 1).copied();
        if matches!(prev, Some(b'=' | b'<' | b'>' | b'!')) || next == Some(b'=') {
            continue;
        }
        if found.is_some() {
            return None;
        }
        found = Some(i);
    }
    found
}

fn parse_when(rest: &str, offset: usize) -> Result<DefEquation, ExprError> {
    let err = |at: usize, m: &str| ExprError {
        offset: offset + at,
        message: m.to_string(),
    };
    let Some(then) = rest.find(" then ") else {
        return Err(err(
            0,
            "expected `when <condition> then reinit(<variable>, <value>)`",
        ));
    };
    let cond = parse_expr(&rest[..then]).map_err(|mut e| {
        e.offset += offset;
        e
    })?;
    let body_at = then + 6;
    let body = rest[body_at..].trim();
    let inner = body
        .strip_prefix("reinit(")
        .and_then(|b| b.strip_suffix(')'))
        .ok_or_else(|| {
            err(
                body_at,
                "expected `reinit(<variable>, <value>)` after `then`",
            )
        })?;
    let Some((target, value)) = inner.split_once(',') else {
        return Err(err(
            body_at,
            "`reinit` takes 2 arguments: the variable and its new value",
        ));
    };
    let target = target.trim();
    if !crate::expr::is_identifier(target) {
        return Err(err(
            body_at + 7,
            "the first argument of `reinit` must be a variable name",
        ));
    }
    let value = parse_expr(value).map_err(|mut e| {
        e.offset += offset + body_at;
        e
    })?;
    Ok(DefEquation::Reinit {
        cond,
        target: target.to_string(),
        value,
    })
}

/// Where a definition came from, for the [`crate::Model`]: by type name.
pub type Definitions = IndexMap<String, Definition>;

/// Location label of a definition inside a netlist file.
pub(crate) fn inline_path(label: &str, type_name: &str) -> String {
    locate(label, &format!("definitions.{type_name}"))
}

/// The JSON Schema of a definition file (pretty-printed). Committed as
/// docs/component.schema.json.
pub fn definition_schema() -> String {
    let schema = schemars::schema_for!(RawDefinitionFile);
    let mut v = serde_json::to_value(&schema).unwrap_or_default();
    crate::strip_null(&mut v);
    let mut s = serde_json::to_string_pretty(&v).unwrap_or_default();
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eq(s: &str) -> DefEquation {
        parse_equation(s).unwrap_or_else(|e| panic!("{s}: {e}"))
    }

    #[test]
    fn equations_split_at_the_lone_equals_sign() {
        let DefEquation::Eq { lhs, rhs } = eq("m*der(v) = a.f + b.f") else {
            panic!()
        };
        assert_eq!(lhs.to_string(), "m*der(v)");
        assert_eq!(rhs.to_string(), "a.f + b.f");
        // comparisons inside `if` do not split the equation
        let DefEquation::Eq { rhs, .. } = eq("f = if(s_rel <= 0, 0, k*s_rel)") else {
            panic!()
        };
        assert_eq!(rhs.to_string(), "if(s_rel <= 0, 0, k*s_rel)");
        let e = parse_equation("a == b").unwrap_err();
        assert!(e.message.contains("one `=`"), "{e}");
        let e = parse_equation("a = b = c").unwrap_err();
        assert!(e.message.contains("one `=`"), "{e}");
        // an error on the right names its column in the whole text
        let e = parse_equation("f = k*)").unwrap_err();
        assert_eq!(e.offset, 6, "{e}");
    }

    #[test]
    fn when_reinit_reads_condition_target_and_value() {
        let DefEquation::Reinit {
            cond,
            target,
            value,
        } = eq("when x < 0 then reinit(v, -e*v)")
        else {
            panic!()
        };
        assert_eq!(
            (cond.to_string(), target.as_str(), value.to_string()),
            ("x < 0".into(), "v", "-e*v".into())
        );
        assert!(parse_equation("when x < 0 then v = 0").is_err());
    }

    #[test]
    fn bounds_describe_and_contain() {
        let pos = Bounds {
            min: Some(0.0),
            exclusive_min: true,
            ..Bounds::ANY
        };
        assert!(!pos.contains(0.0) && pos.contains(1e-30) && !pos.contains(-1.0));
        assert_eq!(pos.to_string(), "> 0");
        let unit = Bounds {
            min: Some(0.0),
            max: Some(1.0),
            exclusive_min: false,
            exclusive_max: true,
        };
        assert!(unit.contains(0.0) && !unit.contains(1.0));
        assert_eq!(unit.to_string(), "in [0, 1)");
    }

    /// docs/component.schema.json must match [`definition_schema`]. To regenerate:
    /// `KIRCHHOFF_BLESS=1 cargo test -p kirchhoff-netlist schema`.
    #[test]
    fn definition_schema_is_committed() {
        crate::tests::assert_committed("component.schema.json", &definition_schema());
    }

    #[test]
    fn allowed_keys_match_the_schema() {
        let schema: serde_json::Value = serde_json::from_str(&definition_schema()).unwrap();
        for (name, keys) in allowed_keys() {
            let props = if name == "RawDefinitionFile" {
                &schema["properties"]
            } else {
                &schema["$defs"][name]["properties"]
            };
            let mut from_schema: Vec<&str> = props
                .as_object()
                .unwrap_or_else(|| panic!("{name}"))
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
