//! Checks of a (merged) definition before any instance is made: every name
//! known, no `der()` of a constant, as many equations as unknowns, and the
//! dimensions of both sides and of every term of every equation.

use indexmap::IndexMap;
use kirchhoff_netlist::expr::{BinOp, Expr, Func};
use kirchhoff_netlist::{DefEquation, Definition, DimOrAny, Dimension, PortDomain};

use super::DefinitionError;

/// What a name in a definition's equations stands for.
#[derive(Clone, Debug, PartialEq)]
pub enum Name {
    /// A real parameter of this dimension.
    Param(Dimension),
    /// A choice parameter (its value is the 1-based index of the chosen word).
    Choice,
    /// `param.word`: the index of one word of a choice parameter.
    ChoiceWord(f64),
    Var(Dimension),
    /// The across variable of a physical port.
    Across(String),
    /// The through variable of a physical port.
    Through(String),
    /// The value of a signal port.
    Signal(String),
    Time,
}

/// The (across, through) names and dimensions of a physical port domain;
/// `None` dimensions are those that adopt any (a mechanical coordinate).
pub fn port_variables(
    d: PortDomain,
) -> Option<(
    &'static str,
    Option<Dimension>,
    &'static str,
    Option<Dimension>,
)> {
    match d {
        PortDomain::Translational => {
            Some(("x", Some(Dimension::LENGTH), "f", Some(Dimension::FORCE)))
        }
        PortDomain::Rotational => {
            Some(("phi", Some(Dimension::NONE), "tau", Some(Dimension::TORQUE)))
        }
        PortDomain::Hydraulic => Some(("p", Some(Dimension::PRESSURE), "q", Some(Dimension::FLOW))),
        PortDomain::Mechanical => Some(("q", None, "Q", None)),
        PortDomain::SignalInput | PortDomain::SignalOutput => None,
    }
}

/// Every name the equations of `def` may use.
pub fn names(def: &Definition) -> IndexMap<String, Name> {
    let mut out = IndexMap::new();
    out.insert("t".to_string(), Name::Time);
    // as `kirchhoff equations` prints it, so that printed equations read back
    out.insert("time".to_string(), Name::Time);
    for (n, p) in &def.params {
        if p.value.choices.is_empty() {
            out.insert(n.clone(), Name::Param(p.value.dim));
        } else {
            out.insert(n.clone(), Name::Choice);
            for (i, w) in p.value.choices.iter().enumerate() {
                out.insert(format!("{n}.{w}"), Name::ChoiceWord((i + 1) as f64));
            }
        }
    }
    for (n, v) in &def.vars {
        out.insert(n.clone(), Name::Var(v.value.dim));
    }
    for (n, p) in &def.ports {
        match port_variables(p.value.domain) {
            Some((a, _, t, _)) => {
                out.insert(format!("{n}.{a}"), Name::Across(n.clone()));
                out.insert(format!("{n}.{t}"), Name::Through(n.clone()));
            }
            None => {
                out.insert(n.clone(), Name::Signal(n.clone()));
            }
        }
    }
    out
}

fn dim_of(def: &Definition, name: &Name) -> DimOrAny {
    let port_dim = |p: &str, across: bool| {
        def.ports
            .get(p)
            .and_then(|p| port_variables(p.value.domain))
            .and_then(|(_, ad, _, td)| if across { ad } else { td })
            .map_or(DimOrAny::Any, DimOrAny::Dim)
    };
    match name {
        Name::Param(d) | Name::Var(d) => DimOrAny::Dim(*d),
        Name::Choice | Name::ChoiceWord(_) => DimOrAny::Dim(Dimension::NONE),
        Name::Across(p) => port_dim(p, true),
        Name::Through(p) => port_dim(p, false),
        // a signal carries whatever its user means
        Name::Signal(_) => DimOrAny::Any,
        Name::Time => DimOrAny::Dim(Dimension::TIME),
    }
}

/// Closest name by edit distance (at most 2), for "did you mean".
pub fn closest<'a>(name: &str, candidates: impl Iterator<Item = &'a String>) -> Option<String> {
    let mut best: Option<(usize, &String)> = None;
    for c in candidates {
        let d = edit_distance(&name.to_lowercase(), &c.to_lowercase());
        if d <= 2 && d < name.len() && best.is_none_or(|(b, _)| d < b) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c.clone())
}

fn edit_distance(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != cb))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The expressions of one equation (both sides, or condition and value).
fn parts(eq: &DefEquation) -> Vec<&Expr> {
    match eq {
        DefEquation::Eq { lhs, rhs } => vec![lhs, rhs],
        DefEquation::Reinit { cond, value, .. } => vec![cond, value],
    }
}

/// Every `der(arg)` in `e`.
fn derivatives<'e>(e: &'e Expr, out: &mut Vec<&'e Expr>) {
    match e {
        Expr::Num(_) | Expr::Ident(_) => {}
        Expr::Neg(a) | Expr::Not(a) => derivatives(a, out),
        Expr::Bin(_, a, b) => {
            derivatives(a, out);
            derivatives(b, out);
        }
        Expr::Call(f, args) => {
            if *f == Func::Der {
                out.extend(args.first());
            }
            args.iter().for_each(|a| derivatives(a, out));
        }
    }
}

/// Run every check on a merged, instantiable definition.
pub fn check(def: &Definition) -> Result<(), DefinitionError> {
    let names = names(def);
    for eq in &def.equations {
        let (text, e) = &eq.value;
        for part in parts(e) {
            for n in part.idents() {
                if !names.contains_key(&n) {
                    return Err(DefinitionError::UnknownName {
                        path: eq.path.clone(),
                        type_name: def.type_name.clone(),
                        equation: text.clone(),
                        suggestion: closest(&n, names.keys()),
                        name: n,
                    });
                }
            }
            let mut ders = Vec::new();
            derivatives(part, &mut ders);
            for d in ders {
                let varying = d.idents().iter().any(|n| {
                    !matches!(
                        names.get(n),
                        Some(Name::Param(_) | Name::Choice | Name::ChoiceWord(_))
                    )
                });
                if !varying {
                    return Err(DefinitionError::DerOfParameter {
                        path: eq.path.clone(),
                        equation: text.clone(),
                        argument: d.to_string(),
                    });
                }
            }
        }
        if let DefEquation::Reinit { target, .. } = e {
            if !def.vars.contains_key(target) {
                return Err(DefinitionError::ReinitTarget {
                    path: eq.path.clone(),
                    type_name: def.type_name.clone(),
                    equation: text.clone(),
                    target: target.clone(),
                });
            }
        }
        check_dimensions(def, &names, eq)?;
    }
    balance(def)
}

fn balance(def: &Definition) -> Result<(), DefinitionError> {
    let mut unknowns: Vec<String> = def.vars.keys().cloned().collect();
    for (n, p) in &def.ports {
        match port_variables(p.value.domain) {
            Some((_, _, t, _)) => unknowns.push(format!("{n}.{t}")),
            None if p.value.domain == PortDomain::SignalOutput => unknowns.push(n.clone()),
            None => {}
        }
    }
    let equations = def
        .equations
        .iter()
        .filter(|e| matches!(e.value.1, DefEquation::Eq { .. }))
        .count();
    if equations == unknowns.len() {
        return Ok(());
    }
    Err(DefinitionError::Unbalanced {
        path: format!("{}.equations", def.path),
        type_name: def.type_name.clone(),
        equations,
        unknowns: unknowns.len(),
        names: unknowns
            .iter()
            .map(|n| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(", "),
    })
}

/// The terms of a sum: `a - b + c` → `a`, `-b`, `c` (signs dropped: they
/// do not change a dimension).
fn terms<'e>(e: &'e Expr, out: &mut Vec<&'e Expr>) {
    match e {
        Expr::Bin(BinOp::Add | BinOp::Sub, a, b) => {
            terms(a, out);
            terms(b, out);
        }
        Expr::Neg(a) => terms(a, out),
        other => out.push(other),
    }
}

/// Both sides and every term of an equation (the value of a reinit and its
/// target; a condition on its own) must agree in dimension. Literal numbers
/// and signals adopt the dimension their place needs.
fn check_dimensions(
    def: &Definition,
    names: &IndexMap<String, Name>,
    eq: &kirchhoff_netlist::Located<(String, DefEquation)>,
) -> Result<(), DefinitionError> {
    let (text, e) = &eq.value;
    let mut lookup = |n: &str| names.get(n).map(|k| dim_of(def, k));
    let mut all = Vec::new();
    let mut target_dim = None;
    match e {
        DefEquation::Eq { lhs, rhs } => {
            terms(lhs, &mut all);
            terms(rhs, &mut all);
        }
        DefEquation::Reinit {
            cond,
            target,
            value,
        } => {
            cond.infer_dim(&mut lookup)
                .map_err(|source| DefinitionError::TermDimension {
                    path: eq.path.clone(),
                    equation: text.clone(),
                    term: cond.to_string(),
                    source,
                })?;
            target_dim = def.vars.get(target).map(|v| (target.clone(), v.value.dim));
            terms(value, &mut all);
        }
    }
    let mut reference: Option<(String, Dimension)> = target_dim;
    for term in all {
        let d = term
            .infer_dim(&mut lookup)
            .map_err(|source| DefinitionError::TermDimension {
                path: eq.path.clone(),
                equation: text.clone(),
                term: term.to_string(),
                source,
            })?;
        let DimOrAny::Dim(d) = d else { continue };
        match &reference {
            None => reference = Some((term.to_string(), d)),
            Some((r, rd)) if *rd != d => {
                return Err(DefinitionError::DimensionMismatch {
                    path: eq.path.clone(),
                    equation: text.clone(),
                    term: term.to_string(),
                    found: d,
                    reference: r.clone(),
                    expected: *rd,
                })
            }
            Some(_) => {}
        }
    }
    Ok(())
}
