//! Instantiating one component on its own, for unit tests and for printing
//! its equations in the reference docs. Ports are left as free variables.

use std::cell::RefCell;
use std::collections::HashMap;

use kirchhoff_symbolic::{ExprId, Leaf, Pool, Printer};

use crate::scope::PortVars;
use crate::{Component, ComponentError, DefaultValue, Domain, ParamKind, ParamValue, Scope};

/// One component instantiated alone.
pub struct Isolated {
    pub pool: Pool,
    /// Local variable names ("x", "a.f", "p[2]"), indexed by variable id.
    pub var_names: Vec<String>,
    pub param_names: Vec<String>,
    pub param_values: Vec<f64>,
    pub equations: Vec<ExprId>,
    /// The parameters whose numbers the equations were built from
    /// (`Scope::value`), by name: fixed once the component is instantiated.
    pub params_read: Vec<String>,
    /// The dimension of each variable, `None` where it adopts any (signals).
    pub var_dims: Vec<Option<crate::Dimension>>,
    /// The dimension of each parameter, `None` where it adopts any (signal
    /// blocks' values, untyped lists, discrete variables).
    pub param_dims: Vec<Option<crate::Dimension>>,
}

impl Isolated {
    /// Instantiate with the given real parameters; others take their
    /// defaults, and required ones not given are an error.
    pub fn new(comp: &dyn Component, reals: &[(&str, f64)]) -> Result<Self, ComponentError> {
        Self::build(comp, reals, &[], &[], &|_| true, false)
    }

    /// Instantiate with list parameters given as rows of numbers (a vector
    /// is one row), e.g. the matrices of translational.ModalDamping, and the
    /// optional ports for which `connected(name)` is false (others are connected).
    pub fn with_lists(
        comp: &dyn Component,
        reals: &[(&str, f64)],
        lists: &[(&str, &[Vec<f64>])],
        connected: &dyn Fn(&str) -> bool,
    ) -> Result<Self, ComponentError> {
        Self::build(comp, reals, &[], lists, connected, false)
    }

    /// Instantiate with text (choice) parameters as well.
    pub fn with_text(
        comp: &dyn Component,
        reals: &[(&str, f64)],
        texts: &[(&str, &str)],
    ) -> Result<Self, ComponentError> {
        Self::build(comp, reals, texts, &[], &|_| true, false)
    }

    /// Instantiate with every real parameter symbolic (value 1), for printing.
    pub fn symbolic(comp: &dyn Component) -> Result<Self, ComponentError> {
        Self::build(comp, &[], &[], &[], &|_| true, true)
    }

    fn build(
        comp: &dyn Component,
        reals: &[(&str, f64)],
        texts: &[(&str, &str)],
        lists: &[(&str, &[Vec<f64>])],
        connected: &dyn Fn(&str) -> bool,
        any: bool,
    ) -> Result<Self, ComponentError> {
        let spec = comp.spec();
        let pool = RefCell::new(Pool::new());
        let mut var_names: Vec<String> = Vec::new();
        let mut var_dims: Vec<Option<crate::Dimension>> = Vec::new();
        let mut ports = HashMap::new();
        for p in spec.ports {
            if p.optional && !connected(p.name) {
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
            let mut pv = PortVars {
                connected: true,
                ..Default::default()
            };
            match p.domain.variables() {
                Some((a, ad, t, td)) => {
                    // a mechanical port's generalized coordinate adopts any dimension
                    let mech = p.domain == Domain::Mechanical;
                    pv.across = var_names.len() as u32;
                    var_names.push(format!("{}.{a}", p.name));
                    var_dims.push((!mech).then_some(ad));
                    pv.through = Some(var_names.len() as u32);
                    var_names.push(format!("{}.{t}", p.name));
                    var_dims.push((!mech).then_some(td));
                }
                None => {
                    pv.across = var_names.len() as u32;
                    var_names.push(p.name.to_string());
                    var_dims.push(None);
                }
            }
            ports.insert(p.name, pv);
        }
        let mut vars = HashMap::new();
        for v in spec.vars {
            vars.insert(v.name, var_names.len() as u32);
            var_names.push(v.name.to_string());
            var_dims.push(Some(v.dim));
        }
        let mut param_names = Vec::new();
        let mut param_values = Vec::new();
        let mut params = HashMap::new();
        for ps in spec.params {
            let given = reals.iter().find(|(n, _)| *n == ps.name).map(|(_, v)| *v);
            let text = texts
                .iter()
                .find(|(n, _)| *n == ps.name)
                .map(|(_, v)| v.to_string());
            let value = match ps.kind {
                ParamKind::Real => {
                    let v = match (given, ps.default) {
                        (Some(v), _) => Some(v),
                        (None, DefaultValue::Number(d)) => Some(d),
                        (None, _) if any => Some(1.0),
                        (None, DefaultValue::Required) => {
                            return Err(ComponentError {
                                param: ps.name.into(),
                                expected: "a value (required)".into(),
                            })
                        }
                        (None, _) => None,
                    };
                    match v {
                        Some(v) => {
                            let id = pool.borrow_mut().param(param_names.len() as u32);
                            param_names.push(ps.name.to_string());
                            param_values.push(v);
                            ParamValue::Real(id)
                        }
                        None => ParamValue::Absent,
                    }
                }
                ParamKind::Integer => {
                    ParamValue::Integer(given.map(|v| v as i64).unwrap_or(match ps.default {
                        DefaultValue::Number(d) => d as i64,
                        _ => 1,
                    }))
                }
                ParamKind::Choice(options) => {
                    ParamValue::Text(text.unwrap_or_else(|| match ps.default {
                        DefaultValue::Text(t) => t.to_string(),
                        _ => options[0].to_string(),
                    }))
                }
                ParamKind::Vector | ParamKind::Matrix
                    if lists.iter().any(|(n, _)| *n == ps.name) =>
                {
                    let rows = lists.iter().find(|(n, _)| *n == ps.name).map(|(_, r)| *r);
                    let rows = rows.unwrap_or_default();
                    let mut leaf = |n: String, v: f64| {
                        let id = pool.borrow_mut().param(param_names.len() as u32);
                        param_names.push(n);
                        param_values.push(v);
                        id
                    };
                    if ps.kind == ParamKind::Vector {
                        let row = rows.first().cloned().unwrap_or_default();
                        ParamValue::Vector(
                            row.iter()
                                .enumerate()
                                .map(|(i, &v)| leaf(format!("{}[{}]", ps.name, i + 1), v))
                                .collect(),
                        )
                    } else {
                        ParamValue::Matrix(
                            rows.iter()
                                .enumerate()
                                .map(|(r, row)| {
                                    row.iter()
                                        .enumerate()
                                        .map(|(c, &v)| {
                                            leaf(format!("{}[{},{}]", ps.name, r + 1, c + 1), v)
                                        })
                                        .collect()
                                })
                                .collect(),
                        )
                    }
                }
                // lists and expressions get symbolic placeholders so that every page prints
                ParamKind::Vector | ParamKind::Matrix | ParamKind::TimeExpr
                    if any || given.is_some() =>
                {
                    let mut leaf = |n: String, v: f64| {
                        let id = pool.borrow_mut().param(param_names.len() as u32);
                        param_names.push(n);
                        param_values.push(v);
                        id
                    };
                    match ps.kind {
                        ParamKind::Vector => ParamValue::Vector(
                            (1..=2)
                                .map(|i| leaf(format!("{}[{i}]", ps.name), i as f64 - 1.0))
                                .collect(),
                        ),
                        ParamKind::Matrix => ParamValue::Matrix(
                            (1..=2)
                                .map(|r| {
                                    (1..=2)
                                        .map(|c| {
                                            leaf(format!("{}[{r},{c}]", ps.name), (r + c) as f64)
                                        })
                                        .collect()
                                })
                                .collect(),
                        ),
                        _ => ParamValue::Real(leaf(ps.name.to_string(), given.unwrap_or(1.0))),
                    }
                }
                ParamKind::Fluid => {
                    let mut leaf = |n: &str, v: f64| {
                        let id = pool.borrow_mut().param(param_names.len() as u32);
                        param_names.push(format!("{}.{n}", ps.name));
                        param_values.push(v);
                        id
                    };
                    ParamValue::Fluid(crate::FluidParams {
                        name: "test_fluid".into(),
                        density: leaf("density", 850.0),
                        bulk_modulus: leaf("bulk_modulus", 1.5e9),
                        viscosity: leaf("viscosity", 0.01),
                        extra: Vec::new(),
                        p_atm: leaf("p_atm", 101325.0),
                    })
                }
                _ => ParamValue::Absent,
            };
            params.insert(ps.name, value);
        }
        let extra: RefCell<Vec<(String, crate::Dimension)>> = RefCell::new(Vec::new());
        let first_extra = var_names.len();
        let mut alloc = |name: &str, d: crate::Dimension, _s: bool| {
            let mut e = extra.borrow_mut();
            e.push((name.to_string(), d));
            (first_extra + e.len() - 1) as u32
        };
        // discrete variables and initial() become parameters of their start values
        let discrete: RefCell<Vec<(String, f64)>> = RefCell::new(Vec::new());
        let first_discrete = param_names.len();
        let initial = pool.borrow_mut().param(first_discrete as u32);
        discrete.borrow_mut().push(("initial()".into(), 0.0));
        let mut dalloc = |name: &str, start: f64| {
            let mut d = discrete.borrow_mut();
            d.push((name.to_string(), start));
            let id = (first_discrete + d.len() - 1) as u32;
            pool.borrow_mut().param(id)
        };
        let (equations, read) = {
            let known = param_values.clone();
            let values = move |i: u32| known.get(i as usize).copied();
            let s = Scope::new(&pool, spec.type_name, &ports, &vars, &params, &mut alloc);
            let mut s = s
                .with_discrete(&mut dalloc, initial)
                .with_param_values(&values);
            comp.equations(&mut s)?;
            let read = s.params_read();
            let eqs: Vec<ExprId> = s.into_parts().0.into_iter().map(|e| e.residual).collect();
            (eqs, read)
        };
        for (n, v) in discrete.into_inner() {
            param_names.push(n);
            param_values.push(v);
        }
        for (n, d) in extra.into_inner() {
            var_names.push(n);
            var_dims.push(Some(d));
        }
        let param_dims = param_dims_of(spec, &param_names);
        let params_read = read
            .iter()
            .map(|&i| param_names[i as usize].clone())
            .collect();
        Ok(Self {
            pool: pool.into_inner(),
            var_names,
            param_names,
            param_values,
            equations,
            params_read,
            var_dims,
            param_dims,
        })
    }

    fn leaf_name(&self, l: Leaf) -> String {
        match l {
            Leaf::Var(i) => self.var_names[i as usize].clone(),
            Leaf::Der(i) => format!("der({})", self.var_names[i as usize]),
            Leaf::Param(i) => self.param_names[i as usize].clone(),
            Leaf::Time => "time".into(),
        }
    }

    /// Evaluate every residual; leaves are looked up by name ("x",
    /// "der(v)", "time"), absent names are 0, parameters take their values.
    pub fn residuals(&self, values: &[(&str, f64)]) -> Vec<f64> {
        self.equations
            .iter()
            .map(|&e| self.eval(e, &|l| lookup(values, &self.leaf_name(l))))
            .collect()
    }

    /// Residuals with some discrete variables (parameters by name) set.
    pub fn residuals_with_discrete(
        &self,
        values: &[(&str, f64)],
        discrete: &[(&str, f64)],
    ) -> Vec<f64> {
        let pv: Vec<f64> = self
            .param_names
            .iter()
            .zip(&self.param_values)
            .map(|(n, v)| {
                discrete
                    .iter()
                    .find(|(d, _)| d == n)
                    .map(|(_, x)| *x)
                    .unwrap_or(*v)
            })
            .collect();
        self.equations
            .iter()
            .map(|&e| {
                self.pool.eval(e, &mut |l| match l {
                    Leaf::Param(i) => pv[i as usize],
                    other => lookup(values, &self.leaf_name(other)),
                })
            })
            .collect()
    }

    fn eval(&self, e: ExprId, values: &dyn Fn(Leaf) -> f64) -> f64 {
        self.pool.eval(e, &mut |l| match l {
            Leaf::Param(i) => self.param_values[i as usize],
            other => values(other),
        })
    }

    /// The equations as a person writes them, `lhs − rhs = 0` form printed as `0 = ...`.
    pub fn printed(&self) -> Vec<String> {
        let name = |l: Leaf| self.leaf_name(l);
        let pr = Printer {
            pool: &self.pool,
            name: &name,
        };
        self.equations
            .iter()
            .map(|&e| format!("0 = {}", pr.print(e)))
            .collect()
    }

    /// The component's domain of ports, for docs.
    pub fn port_domain(comp: &dyn Component, port: &str) -> Option<Domain> {
        comp.spec()
            .ports
            .iter()
            .find(|p| p.name == port)
            .map(|p| p.domain)
    }
}

/// The dimension of each parameter leaf of an isolated instance, from its
/// name (`k`, `M[1,2]`, `fluid.density`): a real parameter's declared
/// dimension; fluid properties theirs; anything that adopts a dimension
/// (signal blocks' values, lists declared dimensionless, discrete
/// variables, expressions) `None`.
fn param_dims_of(spec: &crate::ComponentSpec, names: &[String]) -> Vec<Option<crate::Dimension>> {
    use crate::Dimension as D;
    let any_unit = spec.type_name.starts_with("signal.");
    names
        .iter()
        .map(|n| {
            let base = n.split(['[', '.']).next().unwrap_or(n);
            let ps = spec.params.iter().find(|p| p.name == base)?;
            match ps.kind {
                ParamKind::Fluid => match n.rsplit('.').next() {
                    Some("density") => Some(D::DENSITY),
                    Some("bulk_modulus") | Some("p_atm") => Some(D::PRESSURE),
                    Some("viscosity") => Some(D::VISCOSITY),
                    _ => None,
                },
                ParamKind::Real if !any_unit => Some(ps.dim),
                ParamKind::Vector | ParamKind::Matrix if !any_unit && ps.dim != D::NONE => {
                    Some(ps.dim)
                }
                _ => None,
            }
        })
        .collect()
}

fn lookup(values: &[(&str, f64)], name: &str) -> f64 {
    values
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, v)| *v)
        .unwrap_or(0.0)
}

/// Every equation's symbolic derivative with respect to every variable and
/// derivative it contains equals a central finite difference, at a generic
/// point (values chosen away from the kinks of piecewise laws).
pub fn check_jacobian(c: &Isolated) {
    let point = |l: Leaf| match l {
        Leaf::Var(i) => 0.137 + 0.291 * ((i * 7 % 11) as f64) - 1.3,
        Leaf::Der(i) => -0.71 + 0.173 * ((i * 5 % 13) as f64),
        Leaf::Time => 0.423,
        Leaf::Param(_) => unreachable!(),
    };
    let mut pool = c.pool.clone();
    for (k, &e) in c.equations.iter().enumerate() {
        for l in c.pool.leaves(e) {
            if matches!(l, Leaf::Param(_)) {
                continue;
            }
            let d = pool.diff(e, l);
            let exact = c.eval_with(&pool, d, &point);
            let h = 1e-6;
            let fp = c.eval_with(&pool, e, &|x| if x == l { point(x) + h } else { point(x) });
            let fm = c.eval_with(&pool, e, &|x| if x == l { point(x) - h } else { point(x) });
            let fd = (fp - fm) / (2.0 * h);
            assert!(
                // round-off of the difference quotient grows with |f|/h
                (exact - fd).abs() <= 1e-5 * (1.0 + fd.abs()) + 1e-9 * fp.abs().max(fm.abs()) / h,
                "equation {k} ({}) d/d{}: symbolic {exact} vs finite difference {fd}",
                c.printed()[k],
                c.leaf_name(l)
            );
        }
    }
}

impl Isolated {
    fn eval_with(&self, pool: &Pool, e: ExprId, values: &dyn Fn(Leaf) -> f64) -> f64 {
        pool.eval(e, &mut |l| match l {
            Leaf::Param(i) => self.param_values[i as usize],
            other => values(other),
        })
    }
}
