//! The instantiation context a component writes its equations into, and
//! [`Ex`], an expression handle with arithmetic operators so that equations
//! read as they are written on paper: `s.eq(m * s.der(v), fa + fb)`.

use std::cell::RefCell;
use std::collections::HashMap;
use std::ops::{Add, Div, Mul, Neg, Sub};

use kirchhoff_symbolic::{BinOp, ExprId, Pool, RelOp, UnOp};

use crate::{ComponentError, Dimension, ParamValue};

/// An expression of the pool being built, with operators.
#[derive(Clone, Copy)]
pub struct Ex<'a> {
    pub id: ExprId,
    pool: &'a RefCell<Pool>,
}

impl<'a> Ex<'a> {
    pub fn new(id: ExprId, pool: &'a RefCell<Pool>) -> Self {
        Self { id, pool }
    }
    fn wrap(&self, id: ExprId) -> Ex<'a> {
        Ex {
            id,
            pool: self.pool,
        }
    }
    fn un(self, op: UnOp) -> Ex<'a> {
        let id = self.pool.borrow_mut().un(op, self.id);
        self.wrap(id)
    }
    fn bin(self, op: BinOp, o: Ex<'a>) -> Ex<'a> {
        let id = self.pool.borrow_mut().bin(op, self.id, o.id);
        self.wrap(id)
    }
    fn rel(self, op: RelOp, o: impl Into<Operand<'a>>) -> Ex<'a> {
        let o = o.into().ex(self);
        let id = self.pool.borrow_mut().rel(op, self.id, o.id);
        self.wrap(id)
    }
    pub fn num(&self, v: f64) -> Ex<'a> {
        let id = self.pool.borrow_mut().num(v);
        self.wrap(id)
    }
    pub fn sin(self) -> Self {
        self.un(UnOp::Sin)
    }
    pub fn cos(self) -> Self {
        self.un(UnOp::Cos)
    }
    pub fn exp(self) -> Self {
        self.un(UnOp::Exp)
    }
    pub fn sqrt(self) -> Self {
        self.un(UnOp::Sqrt)
    }
    /// Natural logarithm.
    pub fn ln(self) -> Self {
        self.un(UnOp::Log)
    }
    pub fn tan(self) -> Self {
        self.un(UnOp::Tan)
    }
    pub fn atan(self) -> Self {
        self.un(UnOp::Atan)
    }
    pub fn atan2(self, x: impl Into<Operand<'a>>) -> Self {
        let x = x.into().ex(self);
        self.bin(BinOp::Atan2, x)
    }
    pub fn abs(self) -> Self {
        self.un(UnOp::Abs)
    }
    pub fn sign(self) -> Self {
        self.un(UnOp::Sign)
    }
    pub fn tanh(self) -> Self {
        self.un(UnOp::Tanh)
    }
    pub fn powf(self, e: impl Into<Operand<'a>>) -> Self {
        let e = e.into().ex(self);
        self.bin(BinOp::Pow, e)
    }
    pub fn min(self, o: impl Into<Operand<'a>>) -> Self {
        let o = o.into().ex(self);
        self.bin(BinOp::Min, o)
    }
    pub fn max(self, o: impl Into<Operand<'a>>) -> Self {
        let o = o.into().ex(self);
        self.bin(BinOp::Max, o)
    }
    pub fn lt(self, o: impl Into<Operand<'a>>) -> Self {
        self.rel(RelOp::Lt, o)
    }
    pub fn le(self, o: impl Into<Operand<'a>>) -> Self {
        self.rel(RelOp::Le, o)
    }
    pub fn gt(self, o: impl Into<Operand<'a>>) -> Self {
        self.rel(RelOp::Gt, o)
    }
    pub fn ge(self, o: impl Into<Operand<'a>>) -> Self {
        self.rel(RelOp::Ge, o)
    }
    pub fn and(self, o: Ex<'a>) -> Self {
        self.bin(BinOp::And, o)
    }
    pub fn or(self, o: Ex<'a>) -> Self {
        self.bin(BinOp::Or, o)
    }
    pub fn eq_to(self, o: impl Into<Operand<'a>>) -> Self {
        self.rel(RelOp::Eq, o)
    }
    /// `if self then a else b`.
    pub fn select(self, a: impl Into<Operand<'a>>, b: impl Into<Operand<'a>>) -> Self {
        let a = a.into().ex(self);
        let b = b.into().ex(self);
        let id = self.pool.borrow_mut().if_else(self.id, a.id, b.id);
        self.wrap(id)
    }
}

/// Either an expression or a plain number, so operators accept both.
#[derive(Clone, Copy)]
pub enum Operand<'a> {
    E(Ex<'a>),
    N(f64),
}
impl<'a> Operand<'a> {
    fn ex(self, like: Ex<'a>) -> Ex<'a> {
        match self {
            Operand::E(e) => e,
            Operand::N(v) => like.num(v),
        }
    }
}
impl<'a> From<Ex<'a>> for Operand<'a> {
    fn from(e: Ex<'a>) -> Self {
        Operand::E(e)
    }
}
impl From<f64> for Operand<'_> {
    fn from(v: f64) -> Self {
        Operand::N(v)
    }
}

macro_rules! ops {
    ($tr:ident, $f:ident, $op:expr) => {
        impl<'a> $tr<Ex<'a>> for Ex<'a> {
            type Output = Ex<'a>;
            fn $f(self, o: Ex<'a>) -> Ex<'a> {
                self.bin($op, o)
            }
        }
        impl<'a> $tr<f64> for Ex<'a> {
            type Output = Ex<'a>;
            fn $f(self, o: f64) -> Ex<'a> {
                let o = self.num(o);
                self.bin($op, o)
            }
        }
        impl<'a> $tr<Ex<'a>> for f64 {
            type Output = Ex<'a>;
            fn $f(self, o: Ex<'a>) -> Ex<'a> {
                let s = o.num(self);
                s.bin($op, o)
            }
        }
    };
}
ops!(Add, add, BinOp::Add);
ops!(Sub, sub, BinOp::Sub);
ops!(Mul, mul, BinOp::Mul);
ops!(Div, div, BinOp::Div);

/// Logical not of a 0/1 condition.
impl<'a> std::ops::Not for Ex<'a> {
    type Output = Ex<'a>;
    fn not(self) -> Ex<'a> {
        self.un(UnOp::Not)
    }
}

impl<'a> Neg for Ex<'a> {
    type Output = Ex<'a>;
    fn neg(self) -> Ex<'a> {
        self.un(UnOp::Neg)
    }
}

/// The variables of one port as the component sees them.
#[derive(Clone, Copy, Debug, Default)]
pub struct PortVars {
    /// across variable id (physical ports) or the value (signal ports)
    pub across: u32,
    /// through variable id (physical ports only)
    pub through: Option<u32>,
    pub connected: bool,
}

/// A new variable a component asks for while writing its equations (array
/// variables such as a pipe's segment pressures).
pub type VarAllocator<'s> = dyn FnMut(&str, Dimension, bool) -> u32 + 's;

/// Allocates a discrete variable (its current value is a parameter-like leaf
/// that changes only at events): name, start value → the leaf.
pub type DiscreteAllocator<'s> = dyn FnMut(&str, f64) -> ExprId + 's;

/// A discrete variable's update rule: at every event its new value is
/// `rule`, evaluated with the current (pre) values of all discrete variables.
#[derive(Clone, Copy, Debug)]
pub struct Update {
    pub discrete: ExprId,
    pub rule: ExprId,
}

/// Modelica's `when cond then reinit(target, value)`: when `cond` becomes
/// true at an event, the state `target` jumps to `value`. `pre` is the
/// discrete variable holding the condition's previous value.
#[derive(Clone, Copy, Debug)]
pub struct Reinit {
    pub pre: ExprId,
    pub target: ExprId,
    pub value: ExprId,
}

/// A physical limit of the component's variables: `value` must stay ≥ 0 during a run (a
/// liquid volume, an absolute pressure). A run that crosses it stops with a numerical
/// failure (exit 3) naming the component and `quantity`, instead of going on with
/// impossible values (Modelica's `assert`).
#[derive(Clone, Debug)]
pub struct Guard {
    pub value: ExprId,
    /// What `value` is, in words with its formula: `absolute pressure p + p_atm`.
    pub quantity: String,
}

/// One equation `residual = 0`, with the component that wrote it.
#[derive(Clone, Copy, Debug)]
pub struct Equation {
    pub residual: ExprId,
}

/// The context a component's `equations` writes into.
pub struct Scope<'a> {
    pool: &'a RefCell<Pool>,
    instance: &'a str,
    ports: &'a HashMap<&'static str, PortVars>,
    vars: &'a HashMap<&'static str, u32>,
    params: &'a HashMap<&'static str, ParamValue>,
    alloc: &'a mut VarAllocator<'a>,
    discrete: Option<&'a mut DiscreteAllocator<'a>>,
    initial: Option<ExprId>,
    values: Option<&'a dyn Fn(u32) -> Option<f64>>,
    /// The parameter leaves [`Scope::value`] has turned into numbers.
    read: RefCell<Vec<u32>>,
    equations: Vec<Equation>,
    updates: Vec<Update>,
    reinits: Vec<Reinit>,
    guards: Vec<Guard>,
}

impl<'a> Scope<'a> {
    pub fn new(
        pool: &'a RefCell<Pool>,
        instance: &'a str,
        ports: &'a HashMap<&'static str, PortVars>,
        vars: &'a HashMap<&'static str, u32>,
        params: &'a HashMap<&'static str, ParamValue>,
        alloc: &'a mut VarAllocator<'a>,
    ) -> Self {
        Self {
            pool,
            instance,
            ports,
            vars,
            params,
            alloc,
            discrete: None,
            initial: None,
            values: None,
            read: RefCell::new(Vec::new()),
            equations: Vec::new(),
            updates: Vec::new(),
            reinits: Vec::new(),
            guards: Vec::new(),
        }
    }

    /// Enable discrete variables: `alloc` creates them, `initial` is the leaf
    /// that is 1 during initialisation and 0 afterwards (Modelica `initial()`).
    pub fn with_discrete(mut self, alloc: &'a mut DiscreteAllocator<'a>, initial: ExprId) -> Self {
        self.discrete = Some(alloc);
        self.initial = Some(initial);
        self
    }

    /// Make the numeric values of parameters available to [`Scope::value`]
    /// (`values(i)` is the value of the parameter leaf `Param(i)`).
    pub fn with_param_values(mut self, values: &'a dyn Fn(u32) -> Option<f64>) -> Self {
        self.values = Some(values);
        self
    }

    /// The number an expression stands for when the equations are generated:
    /// a constant, or an expression of parameters whose values are known.
    /// For components that need numbers to build their equations (an
    /// eigen-decomposition, translational.ModalDamping); what they compute
    /// from it is fixed at flattening and does not follow a later `--set`,
    /// so every parameter leaf of an expression whose number is given is
    /// recorded ([`Scope::params_read`]) and the flattener refuses overrides
    /// of those parameters.
    pub fn value(&self, e: Ex<'a>) -> Option<f64> {
        let pool = self.pool.borrow();
        let mut known = true;
        let mut leaves = Vec::new();
        let v = pool.eval(e.id, &mut |l| match l {
            kirchhoff_symbolic::Leaf::Param(i) => match self.values.and_then(|f| f(i)) {
                Some(x) => {
                    leaves.push(i);
                    x
                }
                None => {
                    known = false;
                    f64::NAN
                }
            },
            _ => {
                known = false;
                f64::NAN
            }
        });
        let v = (known && v.is_finite()).then_some(v);
        if v.is_some() {
            self.read.borrow_mut().extend(leaves);
        }
        v
    }

    /// The number an expression stands for with the parameters the model is flattened with,
    /// for a check of the input only (a table's times increasing): unlike [`Scope::value`]
    /// the equations are not built from it, so the parameters stay overridable.
    pub fn peek(&self, e: Ex<'a>) -> Option<f64> {
        let pool = self.pool.borrow();
        let v = pool.eval(e.id, &mut |l| match l {
            kirchhoff_symbolic::Leaf::Param(i) => {
                self.values.and_then(|f| f(i)).unwrap_or(f64::NAN)
            }
            _ => f64::NAN,
        });
        v.is_finite().then_some(v)
    }

    /// The parameters (indices of their `Param` leaves, ascending, each once)
    /// whose numbers [`Scope::value`] has given so far: what the equations
    /// were built from and a later parameter change cannot reach.
    pub fn params_read(&self) -> Vec<u32> {
        let mut r = self.read.borrow().clone();
        r.sort_unstable();
        r.dedup();
        r
    }

    pub fn into_equations(self) -> Vec<Equation> {
        self.equations
    }

    pub fn into_parts(self) -> (Vec<Equation>, Vec<Update>, Vec<Reinit>, Vec<Guard>) {
        (self.equations, self.updates, self.reinits, self.guards)
    }

    /// A physical limit: `value` (an expression of the component's variables and
    /// parameters) must stay ≥ 0 while the model runs; see [`Guard`].
    pub fn guard_nonnegative(&mut self, value: Ex<'a>, quantity: impl Into<String>) {
        self.guards.push(Guard {
            value: value.id,
            quantity: quantity.into(),
        });
    }

    /// `when cond then reinit(target, value)`: `target` must be a variable
    /// that ends up a state (a mass's position or velocity).
    pub fn when_reinit(&mut self, cond: Ex<'a>, target: Ex<'a>, value: Ex<'a>) {
        let k = self.reinits.len();
        let pre = self.discrete(&format!("when{k}"), 0.0);
        self.update(pre, cond);
        self.reinits.push(Reinit {
            pre: pre.id,
            target: target.id,
            value: value.id,
        });
    }

    /// A discrete variable `<instance>.<name>` with a start value; the
    /// returned expression is its current value (`pre(name)` in Modelica
    /// terms while an event is being resolved).
    pub fn discrete(&mut self, name: &str, start: f64) -> Ex<'a> {
        let alloc = match self.discrete.as_mut() {
            Some(a) => a,
            None => panic!(
                "component {} declares a discrete variable where none are supported",
                self.instance
            ),
        };
        let id = alloc(name, start);
        self.ex(id)
    }

    /// Modelica's `initial()`: 1 while the start values are being resolved, else 0.
    pub fn initial(&self) -> Ex<'a> {
        match self.initial {
            Some(id) => self.ex(id),
            None => self.num(0.0),
        }
    }

    /// At every event, `discrete` takes the value of `rule`.
    pub fn update(&mut self, discrete: Ex<'a>, rule: Ex<'a>) {
        self.updates.push(Update {
            discrete: discrete.id,
            rule: rule.id,
        });
    }

    pub fn instance(&self) -> &str {
        self.instance
    }

    fn ex(&self, id: ExprId) -> Ex<'a> {
        Ex::new(id, self.pool)
    }
    fn var_ex(&self, v: u32) -> Ex<'a> {
        let id = self.pool.borrow_mut().var(v);
        self.ex(id)
    }

    /// A constant.
    pub fn num(&self, v: f64) -> Ex<'a> {
        let id = self.pool.borrow_mut().num(v);
        self.ex(id)
    }
    /// Sum of many terms, as a balanced tree ([`Pool::balanced_sum`]): for
    /// long sums (a dense matrix row, a quadrature) it evaluates and
    /// differentiates faster than a chain of `+`.
    pub fn sum(&self, terms: &[Ex<'a>]) -> Ex<'a> {
        let ids: Vec<ExprId> = terms.iter().map(|t| t.id).collect();
        let id = self.pool.borrow_mut().balanced_sum(&ids);
        self.ex(id)
    }
    /// Simulation time.
    pub fn time(&self) -> Ex<'a> {
        let id = self.pool.borrow_mut().time();
        self.ex(id)
    }

    fn port(&self, name: &str) -> PortVars {
        match self.ports.get(name) {
            Some(p) => *p,
            None => panic!("component {} uses undeclared port `{name}`", self.instance),
        }
    }
    /// The across variable of a physical port (x, phi or p).
    pub fn across(&self, port: &str) -> Ex<'a> {
        self.var_ex(self.port(port).across)
    }
    /// The through variable of a physical port (f, tau or q), positive into the component.
    pub fn through(&self, port: &str) -> Ex<'a> {
        match self.port(port).through {
            Some(v) => self.var_ex(v),
            None => panic!(
                "port {}.{port} is a signal port and has no through variable",
                self.instance
            ),
        }
    }
    /// The value of a signal port.
    pub fn signal(&self, port: &str) -> Ex<'a> {
        self.var_ex(self.port(port).across)
    }
    pub fn connected(&self, port: &str) -> bool {
        self.port(port).connected
    }

    /// A declared internal variable.
    pub fn v(&self, name: &str) -> Ex<'a> {
        match self.vars.get(name) {
            Some(&v) => self.var_ex(v),
            None => panic!(
                "component {} uses undeclared variable `{name}`",
                self.instance
            ),
        }
    }
    /// A new variable named `<instance>.<name>` (for arrays: `p[3]`).
    pub fn new_var(&mut self, name: &str, dim: Dimension, state: bool) -> Ex<'a> {
        let v = (self.alloc)(name, dim, state);
        self.var_ex(v)
    }

    /// der(e) of a variable, or of an expression linear in variables with
    /// constant coefficients (der(b.x − a.x) = der(b.x) − der(a.x)).
    pub fn der(&self, e: Ex<'a>) -> Ex<'a> {
        let d = self.pool.borrow_mut().time_derivative(e.id);
        match d {
            Some(d) => self.ex(d),
            None => panic!(
                "component {}: der() of an expression that already holds a derivative",
                self.instance
            ),
        }
    }

    fn param_value(&self, name: &str) -> &ParamValue {
        match self.params.get(name) {
            Some(p) => p,
            None => panic!(
                "component {} uses undeclared parameter `{name}`",
                self.instance
            ),
        }
    }
    /// A real parameter (required or defaulted).
    pub fn p(&self, name: &str) -> Ex<'a> {
        match self.param_value(name) {
            ParamValue::Real(e) => self.ex(*e),
            other => panic!(
                "parameter {}.{name} is not a present real but {other:?}",
                self.instance
            ),
        }
    }
    /// A real parameter that may be absent.
    pub fn p_opt(&self, name: &str) -> Option<Ex<'a>> {
        match self.param_value(name) {
            ParamValue::Real(e) => Some(self.ex(*e)),
            _ => None,
        }
    }
    pub fn given(&self, name: &str) -> bool {
        !matches!(self.param_value(name), ParamValue::Absent)
    }
    pub fn text(&self, name: &str) -> &str {
        match self.param_value(name) {
            ParamValue::Text(t) => t,
            other => panic!(
                "parameter {}.{name} is not text but {other:?}",
                self.instance
            ),
        }
    }
    pub fn int(&self, name: &str) -> i64 {
        match self.param_value(name) {
            ParamValue::Integer(i) => *i,
            other => panic!(
                "parameter {}.{name} is not an integer but {other:?}",
                self.instance
            ),
        }
    }
    /// The fluid named by a `Fluid` parameter.
    pub fn fluid(&self, name: &str) -> crate::FluidParams {
        match self.param_value(name) {
            ParamValue::Fluid(f) => f.clone(),
            other => panic!(
                "parameter {}.{name} is not a fluid but {other:?}",
                self.instance
            ),
        }
    }
    /// An expression handle for a leaf (e.g. a fluid property).
    pub fn leaf(&self, id: ExprId) -> Ex<'a> {
        self.ex(id)
    }
    pub fn vector(&self, name: &str) -> Vec<Ex<'a>> {
        match self.param_value(name) {
            ParamValue::Vector(v) => v.iter().map(|&e| self.ex(e)).collect(),
            other => panic!(
                "parameter {}.{name} is not a vector but {other:?}",
                self.instance
            ),
        }
    }
    pub fn matrix(&self, name: &str) -> Vec<Vec<Ex<'a>>> {
        match self.param_value(name) {
            ParamValue::Matrix(m) => m
                .iter()
                .map(|r| r.iter().map(|&e| self.ex(e)).collect())
                .collect(),
            other => panic!(
                "parameter {}.{name} is not a matrix but {other:?}",
                self.instance
            ),
        }
    }

    /// A netlist expression (a definition's equation side) as an expression
    /// of the pool; `resolve` gives the leaf of each name.
    pub fn lower(
        &self,
        e: &kirchhoff_netlist::Expr,
        resolve: &dyn Fn(&str) -> Option<ExprId>,
    ) -> Result<Ex<'a>, crate::LowerError> {
        let id = crate::to_symbolic(&mut self.pool.borrow_mut(), e, resolve)?;
        Ok(self.ex(id))
    }

    /// The equation `lhs = rhs`.
    pub fn eq(&mut self, lhs: impl Into<Operand<'a>>, rhs: impl Into<Operand<'a>>) {
        let like = self.num(0.0);
        let (l, r) = (lhs.into().ex(like), rhs.into().ex(like));
        let residual = self.pool.borrow_mut().sub(l.id, r.id);
        self.equations.push(Equation { residual });
    }

    /// An error about a parameter's value.
    pub fn bad_param(&self, param: &str, expected: impl Into<String>) -> ComponentError {
        ComponentError {
            param: param.to_string(),
            expected: expected.into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_records_the_parameters_it_turns_into_numbers() {
        let pool = RefCell::new(Pool::new());
        let (ports, vars, params) = (HashMap::new(), HashMap::new(), HashMap::new());
        let mut alloc = |_: &str, _: Dimension, _: bool| 0u32;
        // parameters 0, 1 and 3 have values; 2 has none (not known at flattening)
        let known = |i: u32| [Some(2.0), Some(3.0), None, Some(5.0)][i as usize];
        let s =
            Scope::new(&pool, "c", &ports, &vars, &params, &mut alloc).with_param_values(&known);
        let p = |i: u32| {
            let id = pool.borrow_mut().param(i);
            s.leaf(id)
        };
        assert!(s.params_read().is_empty());
        assert_eq!(s.value(s.num(4.0)), Some(4.0));
        assert!(s.params_read().is_empty(), "a constant reads no parameter");
        assert_eq!(s.value(p(1) * p(0) + 1.0), Some(7.0));
        assert_eq!(s.value(p(0) * p(0)), Some(4.0));
        assert_eq!(s.params_read(), [0, 1], "each once, in index order");
        // an expression with an unknown leaf gives no number and fixes nothing
        assert_eq!(s.value(p(3) + p(2)), None);
        assert_eq!(s.value(p(3) + s.time()), None);
        assert_eq!(s.params_read(), [0, 1]);
        // a non-finite result is no number either
        assert_eq!(s.value(p(3) / (p(0) - 2.0)), None);
        assert_eq!(s.params_read(), [0, 1]);
        assert_eq!(s.value(p(3)), Some(5.0));
        assert_eq!(s.params_read(), [0, 1, 3]);
    }

    #[test]
    fn without_parameter_values_nothing_is_read() {
        let pool = RefCell::new(Pool::new());
        let (ports, vars, params) = (HashMap::new(), HashMap::new(), HashMap::new());
        let mut alloc = |_: &str, _: Dimension, _: bool| 0u32;
        let s = Scope::new(&pool, "c", &ports, &vars, &params, &mut alloc);
        let id = pool.borrow_mut().param(0);
        assert_eq!(s.value(s.leaf(id)), None);
        assert!(s.params_read().is_empty());
    }
}
