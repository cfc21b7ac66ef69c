//! The resolved model: `extends` merged, super-components expanded into one
//! flat scope, values parsed, names checked. Plus helpers for the later
//! stages: [`eval_param_table`], [`check_dim`], [`infer_param_dims`].

use std::collections::HashMap;
use std::fmt;
use std::path::PathBuf;

use indexmap::IndexMap;

use crate::error::NetlistError;
use crate::expr::{DimError, DimOrAny, Expr};
use crate::units::{split_quantity, Dimension};

/// A value with the place it was written, in the user's terms:
/// `components.hose.params.length`, `connections[3][1]`, and for content
/// from another file `models/parts/pad.json: components.k.params.k`.
#[derive(Clone, Debug, PartialEq)]
pub struct Located<T> {
    pub value: T,
    pub path: String,
}

impl<T> Located<T> {
    pub fn new(value: T, path: impl Into<String>) -> Self {
        Self {
            value,
            path: path.into(),
        }
    }
}

/// Prefix a JSON path with a file label (`file: path`), or not for the
/// top-level file (empty label).
pub(crate) fn locate(label: &str, path: &str) -> String {
    match (label.is_empty(), path.is_empty()) {
        // the document itself
        (true, true) => "(top level)".to_string(),
        (true, _) => path.to_string(),
        (false, true) => label.to_string(),
        (false, false) => format!("{label}: {path}"),
    }
}

/// A parameter or start value.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A plain JSON number (or a string holding only a number): SI.
    Number(f64),
    /// `"<number> <unit>"`: the SI value, the unit's dimension, the text as written.
    Quantity {
        si: f64,
        dim: Dimension,
        text: String,
    },
    /// `"=..."`: identifiers are already names in the flat model scope.
    Expr(Expr),
    /// Any other string: enumerated choices (`"coulomb"`), fluid names.
    Text(String),
    Bool(bool),
    /// Vectors and matrices (nested lists); elements are any values.
    List(Vec<Value>),
}

impl Value {
    /// What kind of value this is, for messages.
    pub fn kind(&self) -> &'static str {
        match self {
            Value::Number(_) => "a number",
            Value::Quantity { .. } => "a quantity",
            Value::Expr(_) => "an expression",
            Value::Text(_) => "text",
            Value::Bool(_) => "a boolean",
            Value::List(_) => "a list",
        }
    }

    /// The SI number of a plain number or quantity.
    pub fn as_number(&self) -> Option<f64> {
        match self {
            Value::Number(v) | Value::Quantity { si: v, .. } => Some(*v),
            _ => None,
        }
    }

    /// True for values that stand for one number (number, quantity,
    /// expression, boolean).
    pub fn is_scalar(&self) -> bool {
        !matches!(self, Value::Text(_) | Value::List(_))
    }

    /// Names used by expressions in this value (and in list elements).
    pub fn idents(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        self.each_expr(&mut |e| {
            for n in e.idents() {
                if !out.contains(&n) {
                    out.push(n);
                }
            }
        });
        out
    }

    fn each_expr(&self, f: &mut dyn FnMut(&Expr)) {
        match self {
            Value::Expr(e) => f(e),
            Value::List(items) => items.iter().for_each(|v| v.each_expr(f)),
            _ => {}
        }
    }

    /// Rename identifiers in expressions (see [`Expr::rename_idents`]).
    pub fn rename_idents(&mut self, f: &mut dyn FnMut(&str) -> Option<String>) {
        match self {
            Value::Expr(e) => e.rename_idents(f),
            Value::List(items) => items.iter_mut().for_each(|v| v.rename_idents(f)),
            _ => {}
        }
    }
}

impl fmt::Display for Value {
    /// The value as a user would write it in a netlist string.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Number(v) => write!(f, "{v}"),
            Value::Quantity { text, .. } => f.write_str(text),
            Value::Expr(e) => write!(f, "={e}"),
            Value::Text(s) => f.write_str(s),
            Value::Bool(b) => write!(f, "{b}"),
            Value::List(items) => {
                f.write_str("[")?;
                for (i, v) in items.iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{v}")?;
                }
                f.write_str("]")
            }
        }
    }
}

/// A fluid property set.
#[derive(Clone, Debug, PartialEq)]
pub struct Fluid {
    pub density: Located<Value>,
    pub bulk_modulus: Located<Value>,
    pub viscosity: Located<Value>,
    /// Further properties (e.g. `air_fraction`), for the components to read.
    pub extra: IndexMap<String, Located<Value>>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Initial {
    #[default]
    Given,
    Equilibrium,
}

#[derive(Clone, Debug, PartialEq, Default)]
pub struct Experiment {
    pub t_end: Option<Located<Value>>,
    pub output_interval: Option<Located<Value>>,
    pub rtol: Option<Located<f64>>,
    pub atol: Option<Located<f64>>,
    pub solver: Option<Located<String>>,
}

/// A library component instance (super-components are already expanded).
#[derive(Clone, Debug, PartialEq)]
pub struct Instance {
    /// Flat name: `spring`, or `caliper.pad` for a component inside super-component `caliper`.
    pub name: String,
    pub type_name: Located<String>,
    pub params: IndexMap<String, Located<Value>>,
    pub init: IndexMap<String, Located<Value>>,
    /// `components.spring` (with a file prefix for inner components).
    pub path: String,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Connection {
    pub ports: Vec<PortRef>,
    /// `connections[2]`
    pub path: String,
}

#[derive(Clone, Debug, PartialEq)]
pub struct PortRef {
    /// Flat instance name.
    pub instance: String,
    pub port: String,
    /// Where the reference was written: `connections[2][0]`, `ports.a`.
    pub path: String,
}

impl fmt::Display for PortRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.instance, self.port)
    }
}

/// A loaded, resolved netlist.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    pub name: String,
    pub description: Option<String>,
    /// Model parameters, including those of expanded super-components as
    /// `inst.param` (with the outer `params` overrides applied).
    pub parameters: IndexMap<String, Located<Value>>,
    pub fluids: IndexMap<String, Located<Fluid>>,
    /// Library instances by flat name; inner ones are `outer.inner`.
    pub components: IndexMap<String, Instance>,
    pub connections: Vec<Connection>,
    pub outputs: Option<Vec<Located<String>>>,
    pub initial: Located<Initial>,
    pub experiment: Experiment,
    pub p_atm: Option<Located<Value>>,
    /// The netlist's own `ports` (outer name → flat inner port), empty
    /// unless it declares them; used when it is a super-component.
    pub ports: IndexMap<String, PortRef>,
    /// Component types written as equations that this model (or one of its
    /// super-components) defines inline, lists in `library`, or names by
    /// file in a `type`, by type name. Instances name them by that type.
    pub definitions: IndexMap<String, crate::Definition>,
    /// The files the model was read from: its own first, then every `extends` base,
    /// super-component and definition file, as named (resolved against the folder of the
    /// file naming them). A command must never write over one of them.
    pub sources: Vec<PathBuf>,
}

// ------------------------------------------------------------- evaluation

/// Evaluate one scalar value with `lookup` for the names in expressions.
pub fn eval_scalar(
    value: &Located<Value>,
    lookup: &mut dyn FnMut(&str) -> Option<f64>,
) -> Result<f64, NetlistError> {
    let v = match &value.value {
        Value::Number(v) | Value::Quantity { si: v, .. } => *v,
        Value::Bool(b) => f64::from(u8::from(*b)),
        Value::Expr(e) => e.eval(lookup).map_err(|source| NetlistError::Eval {
            path: value.path.clone(),
            text: e.to_string(),
            source,
        })?,
        other => {
            return Err(NetlistError::NonScalarParameter {
                path: value.path.clone(),
                found: other.kind(),
            })
        }
    };
    if v.is_finite() {
        Ok(v)
    } else {
        Err(NetlistError::NonFinite {
            path: value.path.clone(),
            value: v,
        })
    }
}

enum Mark {
    Busy,
    Done(f64),
}

struct Evaluator<'m> {
    model: &'m Model,
    overrides: HashMap<&'m str, f64>,
    marks: HashMap<String, Mark>,
    stack: Vec<String>,
}

impl Evaluator<'_> {
    /// The value a name stands for, and where it is defined.
    fn definition(&self, name: &str) -> Option<&Located<Value>> {
        if let Some(v) = self.model.parameters.get(name) {
            return Some(v);
        }
        let (inst, p) = name.rsplit_once('.')?;
        self.model.components.get(inst)?.params.get(p)
    }

    fn eval(&mut self, name: &str, from: &str) -> Result<f64, NetlistError> {
        if let Some(v) = self.overrides.get(name) {
            return Ok(*v);
        }
        if name == "t" {
            return Err(NetlistError::TimeNotAllowed {
                path: from.to_string(),
            });
        }
        match self.marks.get(name) {
            Some(Mark::Done(v)) => return Ok(*v),
            Some(Mark::Busy) => {
                let start = self.stack.iter().position(|s| s == name).unwrap_or(0);
                let mut chain = self.stack[start..].to_vec();
                chain.push(name.to_string());
                return Err(NetlistError::ParameterCycle {
                    path: self
                        .definition(name)
                        .map_or_else(|| from.to_string(), |d| d.path.clone()),
                    chain,
                });
            }
            None => {}
        }
        let Some(def) = self.definition(name).cloned() else {
            return Err(NetlistError::UnresolvedReference {
                path: from.to_string(),
                name: name.to_string(),
            });
        };
        self.marks.insert(name.to_string(), Mark::Busy);
        self.stack.push(name.to_string());
        let mut inner_err = None;
        let r = eval_scalar(&def, &mut |n| match self.eval(n, &def.path) {
            Ok(v) => Some(v),
            Err(e) => {
                inner_err.get_or_insert(e);
                None
            }
        });
        self.stack.pop();
        let v = match (r, inner_err) {
            (_, Some(e)) => return Err(e),
            (r, None) => r?,
        };
        self.marks.insert(name.to_string(), Mark::Done(v));
        Ok(v)
    }
}

/// Evaluate every model parameter numerically, in dependency order.
///
/// `overrides` replace values by name (SI numbers). A name may be a model
/// parameter or `<instance>.<parameter>` of an existing instance (used where
/// a parameter expression refers to it); anything else is an error.
/// References to component parameters resolve to their explicit values in
/// the netlist; a reference to one that is not given (its default lives in
/// the component library) is an error.
pub fn eval_param_table(
    model: &Model,
    overrides: &[(String, f64)],
) -> Result<IndexMap<String, f64>, NetlistError> {
    let mut ov = HashMap::new();
    for (name, v) in overrides {
        let known = model.parameters.contains_key(name)
            || name
                .rsplit_once('.')
                .is_some_and(|(i, _)| model.components.contains_key(i));
        if !known {
            return Err(NetlistError::UnknownOverride {
                name: name.clone(),
                suggestion: crate::load::closest(name, model.parameters.keys()),
            });
        }
        ov.insert(name.as_str(), *v);
    }
    let mut ev = Evaluator {
        model,
        overrides: ov,
        marks: HashMap::new(),
        stack: Vec::new(),
    };
    let mut out = IndexMap::with_capacity(model.parameters.len());
    for (name, def) in &model.parameters {
        let v = ev.eval(name, &def.path)?;
        out.insert(name.clone(), v);
    }
    Ok(out)
}

// ------------------------------------------------------------- dimensions

/// Check that a value fits a parameter of dimension `expected`.
///
/// Plain numbers are SI and fit anything; quantities must have the
/// dimension; expressions must infer to it (or to "any"); lists are
/// checked element by element; text and booleans are not quantities
/// (booleans fit a dimensionless parameter). `param_dims` gives the
/// dimension of names in expressions (see [`infer_param_dims`]).
pub fn check_dim(
    value: &Located<Value>,
    expected: Dimension,
    param_dims: &mut dyn FnMut(&str) -> Option<DimOrAny>,
) -> Result<(), NetlistError> {
    check_value_dim(&value.value, &value.path, expected, param_dims)
}

fn check_value_dim(
    value: &Value,
    path: &str,
    expected: Dimension,
    param_dims: &mut dyn FnMut(&str) -> Option<DimOrAny>,
) -> Result<(), NetlistError> {
    match value {
        Value::Number(_) => Ok(()),
        Value::Bool(_) if expected.is_none() => Ok(()),
        Value::Quantity { dim, text, .. } => {
            if *dim == expected {
                Ok(())
            } else {
                Err(NetlistError::DimensionMismatch {
                    path: path.to_string(),
                    unit: split_quantity(text)
                        .map_or(text.as_str(), |(_, u)| u)
                        .to_string(),
                    found: *dim,
                    expected,
                })
            }
        }
        Value::Expr(e) => match e.infer_dim(param_dims) {
            Ok(DimOrAny::Any) => Ok(()),
            Ok(DimOrAny::Dim(d)) if d == expected => Ok(()),
            Ok(DimOrAny::Dim(d)) => Err(NetlistError::ExprDimensionMismatch {
                path: path.to_string(),
                text: e.to_string(),
                found: d,
                expected,
            }),
            Err(source) => Err(NetlistError::ExprDimension {
                path: path.to_string(),
                text: e.to_string(),
                source,
            }),
        },
        Value::List(items) => {
            for (i, v) in items.iter().enumerate() {
                check_value_dim(v, &format!("{path}[{i}]"), expected, param_dims)?;
            }
            Ok(())
        }
        Value::Text(s) => Err(NetlistError::NotAQuantity {
            path: path.to_string(),
            found: format!("text `{s}`"),
            expected,
        }),
        Value::Bool(b) => Err(NetlistError::NotAQuantity {
            path: path.to_string(),
            found: format!("the boolean `{b}`"),
            expected,
        }),
    }
}

/// The dimension of every model parameter: quantities have their unit's,
/// plain numbers and booleans are "any", expressions are inferred (names
/// that are not model parameters, i.e. `<instance>.<parameter>`, count as
/// "any" here).
pub fn infer_param_dims(model: &Model) -> Result<IndexMap<String, DimOrAny>, NetlistError> {
    fn go(
        model: &Model,
        name: &str,
        memo: &mut HashMap<String, Option<DimOrAny>>,
    ) -> Result<DimOrAny, NetlistError> {
        match memo.get(name) {
            Some(Some(d)) => return Ok(*d),
            // a cycle: reported by loading; treat as any here
            Some(None) => return Ok(DimOrAny::Any),
            None => {}
        }
        let Some(def) = model.parameters.get(name) else {
            return Ok(DimOrAny::Any);
        };
        memo.insert(name.to_string(), None);
        let d = match &def.value {
            Value::Quantity { dim, .. } => DimOrAny::Dim(*dim),
            Value::Expr(e) => {
                let mut err = None;
                let r = e.infer_dim(&mut |n| match go(model, n, memo) {
                    Ok(d) => Some(d),
                    Err(x) => {
                        err.get_or_insert(x);
                        None
                    }
                });
                if let Some(x) = err {
                    return Err(x);
                }
                r.map_err(|source: DimError| NetlistError::ExprDimension {
                    path: def.path.clone(),
                    text: e.to_string(),
                    source,
                })?
            }
            _ => DimOrAny::Any,
        };
        memo.insert(name.to_string(), Some(d));
        Ok(d)
    }
    let mut memo = HashMap::new();
    let mut out = IndexMap::new();
    for name in model.parameters.keys() {
        out.insert(name.clone(), go(model, name, &mut memo)?);
    }
    Ok(out)
}
