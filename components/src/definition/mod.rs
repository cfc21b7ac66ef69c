//! Components written as equations ([`kirchhoff_netlist::Definition`]),
//! lowered into the same symbolic pool through the same [`Scope`] as the
//! Rust components: `port.x` → the port's across variable, `port.f` → its
//! through variable, a variable → [`Scope::v`], a parameter → [`Scope::p`],
//! `t` → time, `der(e)` → the total time derivative. The equations are then
//! flattened, differentiated (exact sparse Jacobian) and compiled exactly as
//! a Rust component's are.
//!
//! The [`Library`] is a value: the built-in types (Rust components and the
//! definition files under components/definitions/, built into the binary)
//! plus the user's definitions of one model.

mod check;
mod error;
mod lower;

use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

use indexmap::IndexMap;
use kirchhoff_netlist::{DefEquation, Definition, Dimension, Located, PortDomain};
use kirchhoff_symbolic::ExprId;

pub use check::{names as definition_names, port_variables, Name};
pub use error::DefinitionError;
pub use lower::{to_symbolic, LowerError};

use crate::spec::{
    Causality, Component, ComponentError, ComponentSpec, DefaultValue, Domain, ParamKind,
    ParamSpec, PortSpec, VarSpec,
};
use crate::Scope;

/// A component type written as equations.
pub struct DefinedComponent {
    spec: &'static ComponentSpec,
    def: Definition,
    names: IndexMap<String, Name>,
}

impl DefinedComponent {
    /// The merged definition (its base's declarations and equations first).
    pub fn definition(&self) -> &Definition {
        &self.def
    }
}

fn leak(s: &str) -> &'static str {
    Box::leak(s.to_string().into_boxed_str())
}

fn domain(d: PortDomain) -> Domain {
    match d {
        PortDomain::Translational => Domain::Translational,
        PortDomain::Rotational => Domain::Rotational,
        PortDomain::Hydraulic => Domain::Hydraulic,
        PortDomain::Mechanical => Domain::Mechanical,
        PortDomain::SignalInput => Domain::Signal(Causality::Input),
        PortDomain::SignalOutput => Domain::Signal(Causality::Output),
    }
}

/// Whether `e` holds `der(<name>)` somewhere.
fn differentiates(e: &kirchhoff_netlist::Expr, name: &str) -> bool {
    use kirchhoff_netlist::expr::{Expr, Func};
    match e {
        Expr::Num(_) | Expr::Ident(_) => false,
        Expr::Neg(a) | Expr::Not(a) => differentiates(a, name),
        Expr::Bin(_, a, b) => differentiates(a, name) || differentiates(b, name),
        Expr::Call(f, args) => {
            (*f == Func::Der
                && args
                    .first()
                    .is_some_and(|a| a.idents().iter().any(|n| n == name)))
                || args.iter().any(|a| differentiates(a, name))
        }
    }
}

/// The declaration of a merged definition, made `'static` (definitions live
/// as long as the process: they are interned, so loading the same one again
/// reuses it).
fn spec_of(def: &Definition) -> &'static ComponentSpec {
    let ports: Vec<PortSpec> = def
        .ports
        .iter()
        .map(|(n, p)| PortSpec {
            name: leak(n),
            domain: domain(p.value.domain),
            optional: false,
            doc: leak(&p.value.doc),
        })
        .collect();
    let params: Vec<ParamSpec> = def
        .params
        .iter()
        .map(|(n, p)| {
            let p = &p.value;
            let (kind, default) = if p.choices.is_empty() {
                let d = p
                    .default
                    .map_or(DefaultValue::Required, DefaultValue::Number);
                (ParamKind::Real, d)
            } else {
                let words: Vec<&'static str> = p.choices.iter().map(|c| leak(c)).collect();
                let d = p
                    .default_choice
                    .as_deref()
                    .map_or(DefaultValue::Required, |c| DefaultValue::Text(leak(c)));
                (ParamKind::Choice(Box::leak(words.into_boxed_slice())), d)
            };
            ParamSpec {
                name: leak(n),
                kind,
                dim: p.dim,
                default,
                doc: leak(&p.doc),
                bounds: p.bounds,
            }
        })
        .collect();
    let vars: Vec<VarSpec> = def
        .vars
        .iter()
        .map(|(n, v)| VarSpec {
            name: leak(n),
            dim: v.value.dim,
            state: def.equations.iter().any(|e| match &e.value.1 {
                DefEquation::Eq { lhs, rhs } => differentiates(lhs, n) || differentiates(rhs, n),
                DefEquation::Reinit { .. } => false,
            }),
            doc: leak(&v.value.doc),
            start: v.value.start,
            nominal: v.value.nominal,
        })
        .collect();
    Box::leak(Box::new(ComponentSpec {
        type_name: leak(&def.type_name),
        summary: leak(&def.summary),
        doc: leak(&def.doc),
        ports: Box::leak(ports.into_boxed_slice()),
        params: Box::leak(params.into_boxed_slice()),
        vars: Box::leak(vars.into_boxed_slice()),
    }))
}

impl Component for DefinedComponent {
    fn spec(&self) -> &'static ComponentSpec {
        self.spec
    }

    fn definition(&self) -> Option<&Definition> {
        Some(&self.def)
    }

    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let mut leaves: HashMap<&str, ExprId> = HashMap::with_capacity(self.names.len());
        for (n, k) in &self.names {
            let id = match k {
                Name::Param(_) => s.p(n).id,
                Name::Choice => {
                    let chosen = s.text(n).to_string();
                    let i = self.def.params[n.as_str()]
                        .value
                        .choices
                        .iter()
                        .position(|c| *c == chosen)
                        .map_or(0.0, |i| (i + 1) as f64);
                    s.num(i).id
                }
                Name::ChoiceWord(i) => s.num(*i).id,
                Name::Var(_) => s.v(n).id,
                Name::Across(p) => s.across(p).id,
                Name::Through(p) => s.through(p).id,
                Name::Signal(p) => s.signal(p).id,
                Name::Time => s.time().id,
            };
            leaves.insert(n.as_str(), id);
        }
        let resolve = |n: &str| leaves.get(n).copied();
        for eq in &self.def.equations {
            match &eq.value.1 {
                DefEquation::Eq { lhs, rhs } => {
                    let l = lowered(s, lhs, &resolve, &eq.path)?;
                    let r = lowered(s, rhs, &resolve, &eq.path)?;
                    s.eq(l, r);
                }
                DefEquation::Reinit {
                    cond,
                    target,
                    value,
                } => {
                    let c = lowered(s, cond, &resolve, &eq.path)?;
                    let v = lowered(s, value, &resolve, &eq.path)?;
                    let x = s.v(target);
                    s.when_reinit(c, x, v);
                }
            }
        }
        Ok(())
    }
}

/// One side of an equation in the pool; a failure names the equation's location.
fn lowered<'a>(
    s: &Scope<'a>,
    e: &kirchhoff_netlist::Expr,
    resolve: &dyn Fn(&str) -> Option<ExprId>,
    path: &str,
) -> Result<crate::Ex<'a>, ComponentError> {
    s.lower(e, resolve).map_err(|why| ComponentError {
        param: path.to_string(),
        expected: why.to_string(),
    })
}

// ------------------------------------------------------------ built-ins

/// The definition files built into the library (partial models and
/// components written as equations), as (file name, text).
pub const BUILTIN_FILES: &[(&str, &str)] = &[
    (
        "translational/Compliant.json",
        include_str!("../../definitions/translational/Compliant.json"),
    ),
    (
        "hydraulic/TwoPort.json",
        include_str!("../../definitions/hydraulic/TwoPort.json"),
    ),
    (
        "hydraulic/CheckValve.json",
        include_str!("../../definitions/hydraulic/CheckValve.json"),
    ),
    (
        "hydraulic/ReliefValve.json",
        include_str!("../../definitions/hydraulic/ReliefValve.json"),
    ),
    (
        "brake/PedalLever.json",
        include_str!("../../definitions/brake/PedalLever.json"),
    ),
    (
        "brake/VacuumBooster.json",
        include_str!("../../definitions/brake/VacuumBooster.json"),
    ),
    (
        "brake/MasterCylinder.json",
        include_str!("../../definitions/brake/MasterCylinder.json"),
    ),
    (
        "brake/TableSpring.json",
        include_str!("../../definitions/brake/TableSpring.json"),
    ),
];

/// The built-in definitions, parsed (a broken built-in file is a bug of the
/// library, caught by its tests).
fn builtin_definitions() -> &'static IndexMap<String, Definition> {
    static DEFS: OnceLock<IndexMap<String, Definition>> = OnceLock::new();
    DEFS.get_or_init(|| {
        let mut out = IndexMap::new();
        for (file, text) in BUILTIN_FILES {
            let origin = std::path::Path::new("components/definitions").join(file);
            match kirchhoff_netlist::parse_definition(text, &origin) {
                Ok(d) => {
                    out.insert(d.type_name.clone(), d);
                }
                Err(e) => panic!("built-in definition {file}: {e}"),
            }
        }
        out
    })
}

/// Merge `extends` chains: the base's ports, parameters, variables and
/// equations first; the derived definition may give a base parameter a new
/// default or domain, but not redeclare a port or variable.
fn merged(
    name: &str,
    pool: &IndexMap<String, Definition>,
    stack: &mut Vec<String>,
) -> Result<Definition, DefinitionError> {
    let d = &pool[name];
    let Some(ext) = &d.extends else {
        return Ok(d.clone());
    };
    if let Some(i) = stack.iter().position(|s| *s == ext.value) {
        let mut chain = stack[i..].to_vec();
        chain.push(ext.value.clone());
        return Err(DefinitionError::ExtendsCycle {
            path: ext.path.clone(),
            chain,
        });
    }
    if !pool.contains_key(&ext.value) {
        return Err(DefinitionError::UnknownBase {
            path: ext.path.clone(),
            base: ext.value.clone(),
            suggestion: check::closest(&ext.value, pool.keys()),
        });
    }
    stack.push(ext.value.clone());
    let base = merged(&ext.value, pool, stack);
    stack.pop();
    let mut out = base?;
    for (k, p) in &d.ports {
        if out.ports.insert(k.clone(), p.clone()).is_some() {
            return Err(redeclared(p, "port", k, &ext.value));
        }
    }
    for (k, v) in &d.vars {
        if out.vars.insert(k.clone(), v.clone()).is_some() {
            return Err(redeclared(v, "variable", k, &ext.value));
        }
    }
    for (k, p) in &d.params {
        out.params.insert(k.clone(), p.clone());
    }
    out.equations.extend(d.equations.iter().cloned());
    out.type_name = d.type_name.clone();
    out.summary = d.summary.clone();
    out.doc = d.doc.clone();
    out.extends = d.extends.clone();
    out.partial = d.partial;
    out.path = d.path.clone();
    Ok(out)
}

fn redeclared<T>(at: &Located<T>, what: &'static str, name: &str, base: &str) -> DefinitionError {
    DefinitionError::Redeclared {
        path: at.path.clone(),
        what,
        name: name.to_string(),
        base: base.to_string(),
    }
}

/// A checked definition as a component, interned: the same merged
/// definition yields the same `'static` component.
fn intern(def: Definition) -> Result<&'static DefinedComponent, DefinitionError> {
    static INTERNED: OnceLock<Mutex<HashMap<String, &'static DefinedComponent>>> = OnceLock::new();
    let key = format!("{def:?}");
    let table = INTERNED.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(c) = table.lock().ok().and_then(|t| t.get(&key).copied()) {
        return Ok(c);
    }
    check::check(&def)?;
    let c: &'static DefinedComponent = Box::leak(Box::new(DefinedComponent {
        spec: spec_of(&def),
        names: check::names(&def),
        def,
    }));
    if let Ok(mut t) = table.lock() {
        t.insert(key, c);
    }
    Ok(c)
}

// ------------------------------------------------------------ the library

/// Component types by name: the built-in library and a model's own definitions.
pub struct Library {
    /// Instantiable types written as equations (built-in and user), by name.
    defined: IndexMap<String, &'static DefinedComponent>,
    /// Partial definitions (bases for `extends` only), by name.
    partial: IndexMap<String, Definition>,
    /// Names of the user's definitions (the others are built in).
    user: Vec<String>,
}

impl Library {
    /// The built-in library alone.
    pub fn builtin() -> &'static Library {
        static LIB: OnceLock<Library> = OnceLock::new();
        LIB.get_or_init(|| match Library::build(&IndexMap::new()) {
            Ok(l) => l,
            Err(e) => panic!("built-in definitions: {e}"),
        })
    }

    /// The built-in library and `user` definitions (a model's `definitions`).
    pub fn with_definitions(
        user: &IndexMap<String, Definition>,
    ) -> Result<Library, DefinitionError> {
        if user.is_empty() {
            let b = Library::builtin();
            return Ok(Library {
                defined: b.defined.clone(),
                partial: b.partial.clone(),
                user: Vec::new(),
            });
        }
        Library::build(user)
    }

    fn build(user: &IndexMap<String, Definition>) -> Result<Library, DefinitionError> {
        let mut pool = builtin_definitions().clone();
        for (name, d) in user {
            if pool.contains_key(name) || crate::registry::rust_lookup(name).is_some() {
                return Err(DefinitionError::ShadowsLibrary {
                    path: format!("{}.type", d.path),
                    type_name: name.clone(),
                });
            }
            pool.insert(name.clone(), d.clone());
        }
        let mut defined = IndexMap::new();
        let mut partial = IndexMap::new();
        for name in pool.keys() {
            let mut stack = vec![name.clone()];
            let d = merged(name, &pool, &mut stack)?;
            if d.partial {
                partial.insert(name.clone(), d);
            } else {
                defined.insert(name.clone(), intern(d)?);
            }
        }
        Ok(Library {
            defined,
            partial,
            user: user.keys().cloned().collect(),
        })
    }

    /// The component of a type name.
    pub fn lookup(&self, type_name: &str) -> Option<&'static dyn Component> {
        match self.defined.get(type_name) {
            Some(c) => Some(*c as &'static dyn Component),
            None => crate::registry::rust_lookup(type_name),
        }
    }

    /// The definition behind a type written as equations (merged with its base).
    pub fn definition(&self, type_name: &str) -> Option<&Definition> {
        self.defined
            .get(type_name)
            .map(|c| &c.def)
            .or_else(|| self.partial.get(type_name))
    }

    /// Whether `type_name` is a partial model (for `extends` only).
    pub fn is_partial(&self, type_name: &str) -> bool {
        self.partial.contains_key(type_name)
    }

    /// Whether `type_name` is one of the user's definitions.
    pub fn is_user(&self, type_name: &str) -> bool {
        self.user.iter().any(|u| u == type_name)
    }

    /// Every instantiable type: the Rust components, then the built-in
    /// definitions, then the user's.
    pub fn components(&self) -> Vec<&'static dyn Component> {
        let mut v: Vec<&'static dyn Component> = crate::registry::rust_registry().to_vec();
        v.extend(self.defined.values().map(|c| *c as &'static dyn Component));
        v
    }

    /// The partial models, for listings.
    pub fn partials(&self) -> impl Iterator<Item = &Definition> {
        self.partial.values()
    }
}

/// The dimension of the across and through variables of a port domain as
/// the Rust library declares them (for messages and pages).
pub fn domain_dims(d: PortDomain) -> Option<(Dimension, Dimension)> {
    domain(d).variables().map(|(_, a, _, t)| (a, t))
}

#[cfg(test)]
mod tests;
