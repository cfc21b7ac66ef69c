//! Instantiation: each netlist component emits its equations over its own
//! variables; connections add the Kirchhoff equations (across equal, through
//! sum to zero); unconnected physical ports are free ends (zero through).

use std::cell::RefCell;
use std::collections::HashMap;

use kirchhoff_components::{
    Causality, Component, ComponentSpec, DefaultValue, Dimension, Domain, Library, ParamKind,
    ParamValue, PortVars, Scope,
};
use kirchhoff_netlist::expr::DimOrAny;
use kirchhoff_netlist::{check_dim, Located, Model, Value};
use kirchhoff_symbolic::{ExprId, Pool};

use crate::params::{ParamSource, ParamTable};
use crate::FlattenError;

/// What a variable is, for naming, elimination priority and messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarKind {
    Across,
    Through,
    Signal,
    Internal,
}

#[derive(Clone, Debug)]
pub struct VarInfo {
    /// Full name as the user writes it: `mass.x`, `spring.a.f`, `sine.y`, `hose.p[3]`.
    pub name: String,
    pub dim: Dimension,
    /// Index of the owning component.
    pub owner: usize,
    pub kind: VarKind,
    /// Declared as a preferred state.
    pub state_hint: bool,
    /// Start value from `init`, with its JSON location.
    pub start: Option<(f64, String)>,
    /// The parameter holding the start value when `init` gives it as an expression of
    /// parameters (`"x": "=x0"`): the start value follows `--set x0=…` and sweep points.
    pub start_param: Option<u32>,
    /// Typical magnitude declared by the component (a definition's `nominal`);
    /// otherwise one by dimension.
    pub nominal: Option<f64>,
}

/// Where an equation came from.
#[derive(Clone, Debug)]
pub enum Origin {
    Component(usize),
    Connection(String),
    FreeEnd(usize, &'static str),
}

#[derive(Clone, Debug)]
pub struct RawEquation {
    pub residual: ExprId,
    pub origin: Origin,
}

#[derive(Clone, Debug)]
pub struct ComponentInfo {
    pub name: String,
    pub type_name: &'static str,
    pub path: String,
}

/// The model after instantiation: every variable and equation, before any simplification.
pub struct Instantiated {
    /// `when … reinit`: (pre-condition parameter, target variable leaf, value, owner).
    pub reinits: Vec<(u32, ExprId, ExprId, usize)>,
    /// Discrete variables' update rules: (parameter index, rule, owner).
    pub updates: Vec<(u32, ExprId, usize)>,
    /// Physical limits: (value that must stay ≥ 0, what it is, owner).
    pub guards: Vec<(ExprId, String, usize)>,
    /// The parameter that is 1 during initialisation (Modelica `initial()`).
    pub initial_param: u32,
    pub pool: Pool,
    pub vars: Vec<VarInfo>,
    pub equations: Vec<RawEquation>,
    pub params: ParamTable,
    pub components: Vec<ComponentInfo>,
}

impl Instantiated {
    pub fn origin_name(&self, o: &Origin) -> String {
        match o {
            Origin::Component(c) => self.components[*c].name.clone(),
            Origin::Connection(p) => p.clone(),
            Origin::FreeEnd(c, port) => format!("{}.{port} (free end)", self.components[*c].name),
        }
    }
}

fn suggest<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> String {
    let close: Vec<&str> = candidates.filter(|c| similar(name, c)).take(3).collect();
    if close.is_empty() {
        String::new()
    } else {
        format!(
            " (did you mean {}?)",
            close
                .iter()
                .map(|c| format!("`{c}`"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}

/// Case-insensitive match, or a small edit distance relative to the length.
fn similar(a: &str, b: &str) -> bool {
    let (a, b) = (a.to_lowercase(), b.to_lowercase());
    if a == b || b.ends_with(&format!(".{a}")) || a.ends_with(&format!(".{b}")) {
        return true;
    }
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for i in 1..=a.len() {
        let mut cur = vec![i; b.len() + 1];
        for j in 1..=b.len() {
            let c = if a[i - 1] == b[j - 1] { 0 } else { 1 };
            cur[j] = (prev[j] + 1).min(cur[j - 1] + 1).min(prev[j - 1] + c);
        }
        prev = cur;
    }
    prev[b.len()] <= (a.len().max(b.len()) / 4).max(1)
}

fn list(names: impl Iterator<Item = String>) -> String {
    let v: Vec<String> = names.map(|n| format!("`{n}`")).collect();
    if v.is_empty() {
        "(none)".into()
    } else {
        v.join(", ")
    }
}

pub use kirchhoff_components::to_symbolic;

struct Ctx<'m> {
    model: &'m Model,
    fluids: HashMap<String, kirchhoff_components::FluidParams>,
    reinits: Vec<(u32, ExprId, ExprId, usize)>,
    updates: Vec<(u32, ExprId, usize)>,
    guards: Vec<(ExprId, String, usize)>,
    initial_param: u32,
    pool: Pool,
    params: ParamTable,
    param_dims: HashMap<String, DimOrAny>,
    vars: Vec<VarInfo>,
    equations: Vec<RawEquation>,
    components: Vec<ComponentInfo>,
}

/// Instantiate every component and connection of a model.
pub fn instantiate(model: &Model) -> Result<Instantiated, FlattenError> {
    let mut cx = Ctx {
        model,
        fluids: HashMap::new(),
        reinits: Vec::new(),
        updates: Vec::new(),
        guards: Vec::new(),
        initial_param: 0,
        pool: Pool::new(),
        params: ParamTable::default(),
        param_dims: HashMap::new(),
        vars: Vec::new(),
        equations: Vec::new(),
        components: Vec::new(),
    };
    cx.model_parameters();
    cx.initial_param = cx
        .params
        .add_discrete("initial()".into(), 0.0, "initial()".into());

    // component types first, so connections can be checked against the declarations
    let library = Library::with_definitions(&model.definitions)?;
    let mut comps: Vec<&'static dyn Component> = Vec::new();
    for (name, inst) in &model.components {
        if library.is_partial(&inst.type_name.value) {
            return Err(FlattenError::PartialType {
                path: inst.type_name.path.clone(),
                type_name: inst.type_name.value.clone(),
            });
        }
        let c = library
            .lookup(&inst.type_name.value)
            .ok_or_else(|| FlattenError::UnknownType {
                path: inst.type_name.path.clone(),
                type_name: inst.type_name.value.clone(),
                suggestion: suggest(
                    &inst.type_name.value,
                    library.components().iter().map(|c| c.spec().type_name),
                ),
            })?;
        cx.components.push(ComponentInfo {
            name: name.clone(),
            type_name: c.spec().type_name,
            path: inst.path.clone(),
        });
        comps.push(c);
    }
    let index: HashMap<&str, usize> = model
        .components
        .keys()
        .enumerate()
        .map(|(i, n)| (n.as_str(), i))
        .collect();

    // connection sets over (component, port)
    let mut uf = PortSets::default();
    let mut set_paths: Vec<(usize, usize, String)> = Vec::new();
    for conn in &model.connections {
        let mut first: Option<(usize, usize, String)> = None;
        for pr in &conn.ports {
            let &ci = index
                .get(pr.instance.as_str())
                .ok_or_else(|| FlattenError::UnknownPort {
                    path: pr.path.clone(),
                    component: pr.instance.clone(),
                    type_name: "?".into(),
                    port: pr.port.clone(),
                    available: String::new(),
                })?;
            let spec = comps[ci].spec();
            let pi = spec
                .ports
                .iter()
                .position(|p| p.name == pr.port)
                .ok_or_else(|| FlattenError::UnknownPort {
                    path: pr.path.clone(),
                    component: pr.instance.clone(),
                    type_name: spec.type_name.into(),
                    port: pr.port.clone(),
                    available: list(spec.ports.iter().map(|p| p.name.to_string())),
                })?;
            let dom = spec.ports[pi].domain;
            if let Some((c0, p0, _)) = &first {
                let d0 = comps[*c0].spec().ports[*p0].domain;
                if !d0.compatible(dom) {
                    return Err(FlattenError::MixedDomains {
                        path: conn.path.clone(),
                        port_a: format!(
                            "{}.{}",
                            cx.components[*c0].name,
                            comps[*c0].spec().ports[*p0].name
                        ),
                        domain_a: domain_word(d0).into(),
                        port_b: format!("{}.{}", pr.instance, pr.port),
                        domain_b: domain_word(dom).into(),
                    });
                }
                uf.union((*c0, *p0), (ci, pi));
            } else {
                uf.add((ci, pi));
                first = Some((ci, pi, pr.path.clone()));
            }
        }
        if let Some(f) = first {
            set_paths.push((f.0, f.1, conn.path.clone()));
        }
    }

    // variables and equations of each component
    let mut port_vars: HashMap<(usize, usize), PortVars> = HashMap::new();
    for (ci, comp) in comps.iter().enumerate() {
        cx.instantiate_component(ci, *comp, &uf, &mut port_vars)?;
    }

    // connection equations, one connection set at a time
    let mut members: HashMap<(usize, usize), Vec<(usize, usize)>> = HashMap::new();
    for &key in uf.parent.keys() {
        members.entry(uf.find(key)).or_default().push(key);
    }
    let mut roots: Vec<_> = members.keys().copied().collect();
    roots.sort();
    // the first connection that formed each set names it
    let mut path_of: HashMap<(usize, usize), String> = HashMap::new();
    for (c, p, path) in &set_paths {
        path_of
            .entry(uf.find((*c, *p)))
            .or_insert_with(|| path.clone());
    }
    for root in roots {
        let mut ports = members.remove(&root).unwrap_or_default();
        ports.sort();
        let path = path_of.get(&root).cloned().unwrap_or_default();
        cx.connect(&comps, &ports, &port_vars, &path)?;
    }

    // unconnected ports: free ends (zero through) or unconnected signal inputs (error)
    for (ci, comp) in comps.iter().enumerate() {
        for (pi, p) in comp.spec().ports.iter().enumerate() {
            if uf.parent.contains_key(&(ci, pi)) || p.optional {
                continue;
            }
            match p.domain {
                Domain::Signal(Causality::Input) => {
                    return Err(FlattenError::UnconnectedInput {
                        path: cx.components[ci].path.clone(),
                        component: cx.components[ci].name.clone(),
                        port: p.name.into(),
                        hint: String::new(),
                    })
                }
                Domain::Signal(Causality::Output) => {}
                _ => {
                    let through = port_vars[&(ci, pi)]
                        .through
                        .expect("physical port has a through variable");
                    let e = cx.pool.var(through);
                    cx.equations.push(RawEquation {
                        residual: e,
                        origin: Origin::FreeEnd(ci, p.name),
                    });
                }
            }
        }
    }

    cx.initial_values()?;
    Ok(Instantiated {
        reinits: cx.reinits,
        updates: cx.updates,
        guards: cx.guards,
        initial_param: cx.initial_param,
        pool: cx.pool,
        vars: cx.vars,
        equations: cx.equations,
        params: cx.params,
        components: cx.components,
    })
}

fn domain_word(d: Domain) -> &'static str {
    d.name()
}

/// Union-find over (component, port).
#[derive(Default)]
struct PortSets {
    parent: HashMap<(usize, usize), (usize, usize)>,
}
impl PortSets {
    fn add(&mut self, k: (usize, usize)) {
        self.parent.entry(k).or_insert(k);
    }
    fn find(&self, mut k: (usize, usize)) -> (usize, usize) {
        while let Some(&p) = self.parent.get(&k) {
            if p == k {
                break;
            }
            k = p;
        }
        k
    }
    fn union(&mut self, a: (usize, usize), b: (usize, usize)) {
        self.add(a);
        self.add(b);
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
            self.parent.insert(hi, lo);
        }
    }
}

impl Ctx<'_> {
    fn model_parameters(&mut self) {
        for (name, v) in &self.model.parameters {
            let (src, dim) = match &v.value {
                Value::Number(x) => (ParamSource::Value(*x), DimOrAny::Any),
                Value::Quantity { si, dim, .. } => (ParamSource::Value(*si), DimOrAny::Dim(*dim)),
                Value::Expr(e) => (ParamSource::Expr(e.clone()), DimOrAny::Any),
                Value::Text(t) => (ParamSource::Text(t.clone()), DimOrAny::Any),
                Value::Bool(b) => (ParamSource::Value(*b as u8 as f64), DimOrAny::Any),
                Value::List(_) => (ParamSource::Text("a list".into()), DimOrAny::Any),
            };
            let id = self.params.add(name.clone(), src, v.path.clone());
            if let DimOrAny::Dim(d) = dim {
                self.params.dims[id as usize] = Some(d);
            }
            self.param_dims.insert(name.clone(), dim);
        }
        // dimensions of expression-valued model parameters, inferred in order
        for (name, v) in &self.model.parameters {
            if let Value::Expr(e) = &v.value {
                let dims = &self.param_dims;
                if let Ok(d) = e.infer_dim(&mut |n: &str| dims.get(n).copied()) {
                    self.param_dims.insert(name.clone(), d);
                }
            }
        }
    }

    fn check_dim(&self, v: &Located<Value>, dim: Dimension) -> Result<(), FlattenError> {
        let dims = &self.param_dims;
        let table = &self.params;
        check_dim(v, dim, &mut |n: &str| {
            dims.get(n).copied().or_else(|| {
                // `component.param`: its declared dimension if already known, else checked when evaluated
                match table.by_name.get(n) {
                    Some(&i) => Some(
                        table.dims[i as usize]
                            .map(DimOrAny::Dim)
                            .unwrap_or(DimOrAny::Any),
                    ),
                    None if n.contains('.') => Some(DimOrAny::Any),
                    None => None,
                }
            })
        })
        .map_err(FlattenError::from)
    }

    /// A real parameter value as a parameter-table entry and its leaf.
    fn real_param(
        &mut self,
        name: String,
        v: &Located<Value>,
        dim: Option<Dimension>,
    ) -> Result<ExprId, FlattenError> {
        let src = match &v.value {
            Value::Number(x) => ParamSource::Value(*x),
            Value::Quantity { si, .. } => {
                if let Some(d) = dim {
                    self.check_dim(v, d)?;
                }
                ParamSource::Value(*si)
            }
            Value::Expr(e) => {
                if let Some(d) = dim {
                    self.check_dim(v, d)?;
                }
                ParamSource::Expr(e.clone())
            }
            other => {
                return Err(FlattenError::ParamValue {
                    path: v.path.clone(),
                    expected: "a number, a quantity with a unit, or an `=expression`".into(),
                    found: describe(other),
                })
            }
        };
        let id = self.params.add(name, src, v.path.clone());
        self.params.dims[id as usize] = dim;
        Ok(self.pool.param(id))
    }

    fn instantiate_component(
        &mut self,
        ci: usize,
        comp: &'static dyn Component,
        uf: &PortSets,
        port_vars: &mut HashMap<(usize, usize), PortVars>,
    ) -> Result<(), FlattenError> {
        let spec: &'static ComponentSpec = comp.spec();
        let (name, inst) = self
            .model
            .components
            .get_index(ci)
            .expect("component index");
        let name = name.clone();
        let any_unit = spec.type_name.starts_with("signal.");

        // parameters
        for key in inst.params.keys() {
            if !spec.params.iter().any(|p| p.name == key) {
                return Err(FlattenError::UnknownParam {
                    path: inst.params[key].path.clone(),
                    component: name.clone(),
                    type_name: spec.type_name.into(),
                    param: key.clone(),
                    available: list(spec.params.iter().map(|p| p.name.to_string())),
                });
            }
        }
        let mut params: HashMap<&'static str, ParamValue> = HashMap::new();
        for ps in spec.params {
            let full = format!("{name}.{}", ps.name);
            let given = inst.params.get(ps.name);
            // signal blocks, and lists declared without a dimension (matrices over mixed
            // coordinates, tables), take values in any unit, in SI
            let untyped_list = matches!(ps.kind, ParamKind::Vector | ParamKind::Matrix)
                && ps.dim == Dimension::NONE;
            let dim = if any_unit || untyped_list {
                None
            } else {
                Some(ps.dim)
            };
            let value = match (ps.kind, given) {
                (ParamKind::Real, Some(v)) => {
                    let leaf = self.real_param(full, v, dim)?;
                    let id = self.params.len() - 1;
                    self.params.bounds[id] = ps.bounds;
                    ParamValue::Real(leaf)
                }
                (ParamKind::Real, None) => match ps.default {
                    DefaultValue::Number(d) => {
                        let id = self.params.add(
                            full,
                            ParamSource::Value(d),
                            format!("{}.params.{} (default)", inst.path, ps.name),
                        );
                        self.params.bounds[id as usize] = ps.bounds;
                        ParamValue::Real(self.pool.param(id))
                    }
                    DefaultValue::Required => {
                        return Err(FlattenError::MissingParam {
                            path: format!("{}.params", inst.path),
                            component: name.clone(),
                            type_name: spec.type_name.into(),
                            param: ps.name.into(),
                            doc: format!("{} [{}]", ps.doc, ps.dim),
                        })
                    }
                    _ => ParamValue::Absent,
                },
                (ParamKind::Integer, Some(v)) => match &v.value {
                    Value::Number(x) if x.fract() == 0.0 => ParamValue::Integer(*x as i64),
                    other => {
                        return Err(FlattenError::ParamValue {
                            path: v.path.clone(),
                            expected: "an integer".into(),
                            found: describe(other),
                        })
                    }
                },
                (ParamKind::Choice(opts), Some(v)) => match &v.value {
                    Value::Text(t) if opts.contains(&t.as_str()) => ParamValue::Text(t.clone()),
                    other => {
                        return Err(FlattenError::ParamValue {
                            path: v.path.clone(),
                            expected: format!(
                                "one of {}",
                                list(opts.iter().map(|o| o.to_string()))
                            ),
                            found: describe(other),
                        })
                    }
                },
                (ParamKind::TimeExpr, Some(v)) => match &v.value {
                    Value::Expr(e) => {
                        let by_name = &self.params.by_name;
                        let mut pool = std::mem::take(&mut self.pool);
                        let t = pool.time();
                        let leaves: HashMap<&str, ExprId> = by_name
                            .iter()
                            .map(|(n, &i)| (n.as_str(), i))
                            .map(|(n, i)| (n, pool.param(i)))
                            .collect();
                        let r = to_symbolic(&mut pool, e, &|n| {
                            if n == "t" {
                                Some(t)
                            } else {
                                leaves.get(n).copied()
                            }
                        });
                        self.pool = pool;
                        match r {
                            Ok(id) => ParamValue::Real(id),
                            Err(why) => {
                                return Err(FlattenError::ParamValue {
                                    path: v.path.clone(),
                                    expected:
                                        "an expression of `t` and model or component parameters"
                                            .into(),
                                    found: format!("the {why}"),
                                })
                            }
                        }
                    }
                    Value::Number(x) => ParamValue::Real(self.pool.num(*x)),
                    other => {
                        return Err(FlattenError::ParamValue {
                            path: v.path.clone(),
                            expected: "an `=expression` of time `t`".into(),
                            found: describe(other),
                        })
                    }
                },
                (ParamKind::Vector, Some(v)) => match &v.value {
                    Value::List(items) => {
                        let mut ids = Vec::new();
                        for (k, it) in items.iter().enumerate() {
                            let loc = Located {
                                value: it.clone(),
                                path: format!("{}[{k}]", v.path),
                            };
                            ids.push(self.real_param(format!("{full}[{}]", k + 1), &loc, dim)?);
                        }
                        ParamValue::Vector(ids)
                    }
                    other => {
                        return Err(FlattenError::ParamValue {
                            path: v.path.clone(),
                            expected: "a list of numbers".into(),
                            found: describe(other),
                        })
                    }
                },
                (ParamKind::Matrix, Some(v)) => match &v.value {
                    Value::List(rows) => {
                        let mut m = Vec::new();
                        for (r, row) in rows.iter().enumerate() {
                            let Value::List(items) = row else {
                                return Err(FlattenError::ParamValue {
                                    path: format!("{}[{r}]", v.path),
                                    expected: "a row: a list of numbers".into(),
                                    found: describe(row),
                                });
                            };
                            let mut ids = Vec::new();
                            for (k, it) in items.iter().enumerate() {
                                let loc = Located {
                                    value: it.clone(),
                                    path: format!("{}[{r}][{k}]", v.path),
                                };
                                ids.push(self.real_param(
                                    format!("{full}[{},{}]", r + 1, k + 1),
                                    &loc,
                                    dim,
                                )?);
                            }
                            m.push(ids);
                        }
                        ParamValue::Matrix(m)
                    }
                    other => {
                        return Err(FlattenError::ParamValue {
                            path: v.path.clone(),
                            expected: "a matrix: a list of rows".into(),
                            found: describe(other),
                        })
                    }
                },
                (ParamKind::Fluid, given) => {
                    let fluid_name = match given {
                        Some(v) => match &v.value {
                            Value::Text(t) if self.model.fluids.contains_key(t) => t.clone(),
                            other => {
                                return Err(FlattenError::ParamValue {
                                    path: v.path.clone(),
                                    expected: format!(
                                        "the name of a fluid of the model ({})",
                                        list(self.model.fluids.keys().cloned())
                                    ),
                                    found: describe(other),
                                })
                            }
                        },
                        None if self.model.fluids.len() == 1 => {
                            self.model.fluids.keys().next().cloned().unwrap_or_default()
                        }
                        None => {
                            return Err(FlattenError::MissingParam {
                                path: format!("{}.params", inst.path),
                                component: name.clone(),
                                type_name: spec.type_name.into(),
                                param: ps.name.into(),
                                doc: format!(
                                    "the model defines {} fluids ({}); name one",
                                    self.model.fluids.len(),
                                    list(self.model.fluids.keys().cloned())
                                ),
                            })
                        }
                    };
                    ParamValue::Fluid(self.fluid(&fluid_name)?)
                }
                (ParamKind::Choice(_), None) => match ps.default {
                    DefaultValue::Text(t) => ParamValue::Text(t.into()),
                    DefaultValue::Optional => ParamValue::Absent,
                    _ => {
                        return Err(FlattenError::MissingParam {
                            path: format!("{}.params", inst.path),
                            component: name.clone(),
                            type_name: spec.type_name.into(),
                            param: ps.name.into(),
                            doc: ps.doc.into(),
                        })
                    }
                },
                (_, None) => match ps.default {
                    DefaultValue::Number(d) if ps.kind == ParamKind::Integer => {
                        ParamValue::Integer(d as i64)
                    }
                    DefaultValue::Required => {
                        return Err(FlattenError::MissingParam {
                            path: format!("{}.params", inst.path),
                            component: name.clone(),
                            type_name: spec.type_name.into(),
                            param: ps.name.into(),
                            doc: ps.doc.into(),
                        })
                    }
                    _ => ParamValue::Absent,
                },
            };
            params.insert(ps.name, value);
        }

        // port and internal variables
        let mut ports = HashMap::new();
        for (pi, p) in spec.ports.iter().enumerate() {
            let connected = uf.parent.contains_key(&(ci, pi));
            if p.optional && !connected {
                ports.insert(
                    p.name,
                    PortVars {
                        across: u32::MAX,
                        through: None,
                        connected: false,
                    },
                );
                continue;
            }
            let pv = match p.domain.variables() {
                Some((a, ad, t, td)) => {
                    let across = self.new_var(
                        format!("{name}.{}.{a}", p.name),
                        ad,
                        ci,
                        VarKind::Across,
                        false,
                    );
                    let through = self.new_var(
                        format!("{name}.{}.{t}", p.name),
                        td,
                        ci,
                        VarKind::Through,
                        false,
                    );
                    PortVars {
                        across,
                        through: Some(through),
                        connected,
                    }
                }
                None => {
                    let v = self.new_var(
                        format!("{name}.{}", p.name),
                        Dimension::NONE,
                        ci,
                        VarKind::Signal,
                        false,
                    );
                    PortVars {
                        across: v,
                        through: None,
                        connected,
                    }
                }
            };
            port_vars.insert((ci, pi), pv);
            ports.insert(p.name, pv);
        }
        let mut internal = HashMap::new();
        for v in spec.vars {
            let id = self.new_var(
                format!("{name}.{}", v.name),
                v.dim,
                ci,
                VarKind::Internal,
                v.state,
            );
            self.vars[id as usize].nominal = v.nominal;
            if let Some(x) = v.start {
                let at = format!(
                    "{} (start of `{}` in {})",
                    inst.path, v.name, spec.type_name
                );
                self.vars[id as usize].start = Some((x, at));
            }
            internal.insert(v.name, id);
        }

        // the component's equations
        let pool = RefCell::new(std::mem::take(&mut self.pool));
        let new_vars: RefCell<Vec<(String, Dimension, bool)>> = RefCell::new(Vec::new());
        let first_new = self.vars.len() as u32;
        let table = RefCell::new(std::mem::take(&mut self.params));
        let initial = pool.borrow_mut().param(self.initial_param);
        let path = inst.path.clone();
        let result = {
            let mut alloc = |n: &str, d: Dimension, st: bool| {
                let mut nv = new_vars.borrow_mut();
                nv.push((format!("{name}.{n}"), d, st));
                first_new + nv.len() as u32 - 1
            };
            let mut dalloc = |n: &str, start: f64| {
                let id = table.borrow_mut().add_discrete(
                    format!("pre({name}.{n})"),
                    start,
                    format!("{path} (discrete {n})"),
                );
                pool.borrow_mut().param(id)
            };
            // numeric parameter values for components that need numbers (ModalDamping)
            let memo = RefCell::new(Vec::new());
            let values = |i: u32| {
                table
                    .borrow()
                    .value_cached(i as usize, &mut memo.borrow_mut())
            };
            let s = Scope::new(&pool, &name, &ports, &internal, &params, &mut alloc);
            let mut s = s
                .with_discrete(&mut dalloc, initial)
                .with_param_values(&values);
            comp.equations(&mut s)
                .map(|_| (s.params_read(), s.into_parts()))
        };
        self.params = table.into_inner();
        self.pool = pool.into_inner();
        for (n, d, st) in new_vars.into_inner() {
            self.new_var(n, d, ci, VarKind::Internal, st);
        }
        let (read, (eqs, updates, reinits, guards)) =
            result.map_err(|source| FlattenError::Component {
                path: format!("{}.params.{}", inst.path, source.param),
                component: name.clone(),
                source,
            })?;
        // what the component turned into numbers is fixed from here on
        for i in read {
            self.params.mark_structural(i);
        }
        for r in reinits {
            if let kirchhoff_symbolic::Node::Leaf(kirchhoff_symbolic::Leaf::Param(p)) =
                self.pool.node(r.pre)
            {
                self.reinits.push((p, r.target, r.value, ci));
            }
        }
        for u in updates {
            match self.pool.node(u.discrete) {
                kirchhoff_symbolic::Node::Leaf(kirchhoff_symbolic::Leaf::Param(p)) => {
                    self.updates.push((p, u.rule, ci))
                }
                _ => unreachable!("update targets are discrete leaves"),
            }
        }
        for e in eqs {
            self.equations.push(RawEquation {
                residual: e.residual,
                origin: Origin::Component(ci),
            });
        }
        for g in guards {
            self.guards.push((g.value, g.quantity, ci));
        }
        Ok(())
    }

    /// A fluid's properties as parameters `fluids.<name>.<property>` (registered once).
    fn fluid(
        &mut self,
        fluid_name: &str,
    ) -> Result<kirchhoff_components::FluidParams, FlattenError> {
        if let Some(f) = self.fluids.get(fluid_name) {
            return Ok(f.clone());
        }
        let fl = self.model.fluids[fluid_name].clone();
        let base = format!("fluids.{fluid_name}");
        let density = self.real_param(
            format!("{base}.density"),
            &fl.value.density,
            Some(Dimension::DENSITY),
        )?;
        let bulk_modulus = self.real_param(
            format!("{base}.bulk_modulus"),
            &fl.value.bulk_modulus,
            Some(Dimension::PRESSURE),
        )?;
        let viscosity = self.real_param(
            format!("{base}.viscosity"),
            &fl.value.viscosity,
            Some(Dimension::VISCOSITY),
        )?;
        // density, bulk modulus and viscosity of a liquid are positive
        let positive = kirchhoff_netlist::Bounds {
            min: Some(0.0),
            exclusive_min: true,
            ..kirchhoff_netlist::Bounds::ANY
        };
        for id in [density, bulk_modulus, viscosity] {
            if let kirchhoff_symbolic::Node::Leaf(kirchhoff_symbolic::Leaf::Param(i)) =
                self.pool.node(id)
            {
                self.params.bounds[i as usize] = positive;
            }
        }
        let mut extra = Vec::new();
        for (k, v) in &fl.value.extra {
            extra.push((k.clone(), self.real_param(format!("{base}.{k}"), v, None)?));
        }
        let p_atm = self.p_atm()?;
        let f = kirchhoff_components::FluidParams {
            name: fluid_name.to_string(),
            density,
            bulk_modulus,
            viscosity,
            extra,
            p_atm,
        };
        self.fluids.insert(fluid_name.to_string(), f.clone());
        Ok(f)
    }

    /// The model's atmospheric pressure (absolute), default 101325 Pa.
    fn p_atm(&mut self) -> Result<ExprId, FlattenError> {
        if let Some(&i) = self.params.by_name.get("p_atm") {
            return Ok(self.pool.param(i));
        }
        match self.model.p_atm.clone() {
            Some(v) => {
                let leaf = self.real_param("p_atm".into(), &v, Some(Dimension::PRESSURE))?;
                // an absolute pressure
                let id = self.params.len() - 1;
                self.params.bounds[id].min = Some(0.0);
                Ok(leaf)
            }
            None => {
                let id = self.params.add(
                    "p_atm".into(),
                    ParamSource::Value(101_325.0),
                    "p_atm (default 101325 Pa)".into(),
                );
                Ok(self.pool.param(id))
            }
        }
    }

    fn new_var(
        &mut self,
        name: String,
        dim: Dimension,
        owner: usize,
        kind: VarKind,
        state_hint: bool,
    ) -> u32 {
        self.vars.push(VarInfo {
            name,
            dim,
            owner,
            kind,
            state_hint,
            start: None,
            start_param: None,
            nominal: None,
        });
        (self.vars.len() - 1) as u32
    }

    fn connect(
        &mut self,
        comps: &[&'static dyn Component],
        ports: &[(usize, usize)],
        port_vars: &HashMap<(usize, usize), PortVars>,
        path: &str,
    ) -> Result<(), FlattenError> {
        let dom = comps[ports[0].0].spec().ports[ports[0].1].domain;
        let origin = Origin::Connection(path.to_string());
        let pname = |(c, p): (usize, usize)| {
            format!(
                "{}.{}",
                self.components[c].name,
                comps[c].spec().ports[p].name
            )
        };
        if let Domain::Signal(_) = dom {
            let (outs, ins): (Vec<_>, Vec<_>) = ports.iter().partition(|&&(c, p)| {
                comps[c].spec().ports[p].domain == Domain::Signal(Causality::Output)
            });
            if outs.len() > 1 {
                return Err(FlattenError::SignalDrivers {
                    path: path.into(),
                    outputs: list(outs.iter().map(|&&k| pname(k))),
                });
            }
            let Some(&&src) = outs.first() else {
                return Err(FlattenError::NoSignalDriver {
                    path: path.into(),
                    inputs: list(ins.iter().map(|&&k| pname(k))),
                });
            };
            let y = self.pool.var(port_vars[&src].across);
            for &&k in &ins {
                let u = self.pool.var(port_vars[&k].across);
                let r = self.pool.sub(u, y);
                self.equations.push(RawEquation {
                    residual: r,
                    origin: origin.clone(),
                });
            }
            return Ok(());
        }
        let first = self.pool.var(port_vars[&ports[0]].across);
        let mut flows = Vec::new();
        for &k in ports {
            let pv = port_vars[&k];
            if k != ports[0] {
                let a = self.pool.var(pv.across);
                let r = self.pool.sub(a, first);
                self.equations.push(RawEquation {
                    residual: r,
                    origin: origin.clone(),
                });
            }
            flows.push(self.pool.var(pv.through.expect("physical port")));
        }
        let sum = self.pool.sum(&flows);
        self.equations.push(RawEquation {
            residual: sum,
            origin,
        });
        Ok(())
    }

    fn initial_values(&mut self) -> Result<(), FlattenError> {
        let by_name: HashMap<String, u32> = self
            .vars
            .iter()
            .enumerate()
            .map(|(i, v)| (v.name.clone(), i as u32))
            .collect();
        let values = self.params.evaluate()?;
        for (ci, (name, inst)) in self.model.components.iter().enumerate() {
            for (var, v) in &inst.init {
                let full = format!("{name}.{var}");
                let Some(&id) = by_name.get(&full) else {
                    let prefix = format!("{name}.");
                    return Err(FlattenError::UnknownInitVar {
                        path: v.path.clone(),
                        component: name.clone(),
                        type_name: self.components[ci].type_name.into(),
                        var: var.clone(),
                        available: list(
                            self.vars
                                .iter()
                                .filter_map(|x| x.name.strip_prefix(&prefix).map(String::from)),
                        ),
                    });
                };
                let dim = self.vars[id as usize].dim;
                let x = match &v.value {
                    Value::Number(x) => *x,
                    Value::Quantity { si, .. } => {
                        self.check_dim(v, dim)?;
                        *si
                    }
                    Value::Expr(e) => {
                        self.check_dim(v, dim)?;
                        let table = &self.params;
                        let x = e
                            .eval(&mut |n: &str| table.by_name.get(n).map(|&i| values[i as usize]))
                            .map_err(|err| FlattenError::ParamValue {
                                path: v.path.clone(),
                                expected: "a computable start value".into(),
                                found: err.to_string(),
                            })?;
                        // kept as a derived parameter, evaluated again whenever parameters change
                        let pid = self.params.add(
                            format!("start({full})"),
                            ParamSource::Expr(e.clone()),
                            v.path.clone(),
                        );
                        self.params.dims[pid as usize] = Some(dim);
                        self.vars[id as usize].start_param = Some(pid);
                        x
                    }
                    other => {
                        return Err(FlattenError::ParamValue {
                            path: v.path.clone(),
                            expected: "a number or a quantity with a unit".into(),
                            found: describe(other),
                        })
                    }
                };
                self.vars[id as usize].start = Some((x, v.path.clone()));
            }
        }
        Ok(())
    }
}

fn describe(v: &Value) -> String {
    match v {
        Value::Number(x) => format!("the number {x}"),
        Value::Quantity { text, .. } => format!("the quantity `{text}`"),
        Value::Expr(e) => format!("the expression `={e}`"),
        Value::Text(t) => format!("the text `{t}`"),
        Value::Bool(b) => format!("the boolean {b}"),
        Value::List(l) => format!("a list of {} items", l.len()),
    }
}
