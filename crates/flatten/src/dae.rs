//! The flattened system in solver form, `M·y' = F(t, y, p)` with `M =
//! diag(1…1, 0…0)`: rows of the differential states, then algebraic rows.
//! Rows, the exact sparse Jacobian and the zero-crossing functions are
//! compiled to tapes once; evaluation allocates nothing.

use std::collections::{HashMap, HashSet};

use indexmap::IndexMap;
use kirchhoff_components::Dimension;
use kirchhoff_symbolic::{ExprId, Leaf, Load, Node, Pool, Printer, Tape, TapeBuilder};

use crate::alias::{leaf_name, Reduced};
use crate::causalize::Causal;
use crate::instantiate::Instantiated;
use crate::params::ParamTable;
use crate::FlattenError;

/// Counts of the flattening stages (for `check --json` and reviews).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct FlattenInfo {
    pub components: usize,
    pub raw_variables: usize,
    pub raw_equations: usize,
    pub aliases_eliminated: usize,
    pub states: usize,
    pub algebraics: usize,
    pub equations: usize,
    pub blocks: usize,
    pub largest_block: usize,
    pub jacobian_nonzeros: usize,
    pub events: usize,
}

/// One entry of the solver vector.
#[derive(Clone, Debug)]
pub struct StateInfo {
    pub name: String,
    pub dim: Dimension,
    pub differential: bool,
    /// The start value with the parameters the model was flattened with.
    pub start: f64,
    /// The start value as an expression of parameters (a number, or `init`'s
    /// `=expression`), so that [`Dae::y0`] follows `--set` and sweep points.
    pub start_expr: ExprId,
    pub nominal: f64,
}

pub struct Dae {
    pub pool: Pool,
    pub states: Vec<StateInfo>,
    pub n_diff: usize,
    pub params: ParamTable,
    /// Parameter values in table order.
    pub p: Vec<f64>,
    pub rows: Vec<ExprId>,
    /// Jacobian entries (row, column, expression), row-major.
    pub jac: Vec<(usize, usize, ExprId)>,
    /// Relations whose value is frozen between events, and their zero-crossing functions.
    pub relations: Vec<ExprId>,
    pub root_fns: Vec<ExprId>,
    /// +1 when a relation is true on the side `lhs − rhs > 0` (>, >=), −1
    /// when true on the side `< 0` (<, <=), 0 for == and != (no crossing).
    pub relation_sense: Vec<i8>,
    /// Whether relation `k` selects between branches of the continuous
    /// equations themselves (a contact written `if δ > 0 then … else 0`),
    /// rather than feeding only discrete updates (a friction state machine,
    /// a `when` condition). The solver reports such a relation that turns
    /// back at once after its event as a sliding mode.
    pub relation_in_rhs: Vec<bool>,
    /// For relations that depend on time alone, linearly (`t < T`): the slope
    /// dg/dt of their function; they switch at known instants (time events).
    pub time_slope: Vec<Option<f64>>,
    /// Every named variable of the model and its expression over the solver vector.
    pub variables: IndexMap<String, ExprId>,
    pub units: IndexMap<String, Dimension>,
    /// Whether each entry of `variables` is a port's across or through variable.
    pub port_variable: Vec<bool>,
    pub info: FlattenInfo,
    events: HashMap<ExprId, u32>,
    state_of_var: HashMap<u32, u32>,
    rhs_tape: Tape,
    jac_tape: Tape,
    root_tape: Tape,
    relation_tape: Tape,
    update_tape: Tape,
    reinit_tape: Tape,
    /// `when … reinit`: (parameter holding the condition's previous value, state index).
    pub reinits: Vec<(u32, usize)>,
    /// Discrete variables with update rules: their parameter indices, in rule order.
    pub discrete: Vec<u32>,
    /// The parameter that is 1 while start values are resolved (Modelica `initial()`).
    pub initial_param: u32,
    /// The raw (instantiated) equations, (origin, residual), printed on
    /// demand by [`Dae::printed_raw`]: printing a large model's equations
    /// costs a sixth of its flattening, and only `kirchhoff equations`
    /// reads them.
    raw_equations: Vec<(String, ExprId)>,
    /// Names of the instantiated variables (the raw equations' leaves).
    raw_var_names: Vec<String>,
    /// Physical limits of the components (a liquid volume, an absolute pressure), each an
    /// expression over the solver vector that must stay ≥ 0 while the model runs.
    pub guards: Vec<GuardInfo>,
}

/// A component's physical limit, resolved over the solver vector (see
/// [`kirchhoff_components::Guard`]).
#[derive(Clone, Debug)]
pub struct GuardInfo {
    /// The component instance (`mc.chamber`).
    pub component: String,
    /// What must stay ≥ 0, in words with its formula.
    pub quantity: String,
    pub value: ExprId,
}

/// A nominal magnitude per dimension, so that one absolute tolerance serves
/// pressures in MPa and volumes in mm³ alike.
fn nominal_of(d: Dimension) -> f64 {
    if d == Dimension::PRESSURE {
        1e5
    } else if d == Dimension::VOLUME {
        1e-6
    } else if d == Dimension::FLOW {
        1e-5
    } else {
        1.0
    }
}

impl Dae {
    pub(crate) fn build(
        mut inst: Instantiated,
        red: Reduced,
        causal: Causal,
    ) -> Result<Dae, FlattenError> {
        let raw_equations: Vec<(String, ExprId)> = inst
            .equations
            .iter()
            .map(|e| (inst.origin_name(&e.origin), e.residual))
            .collect();
        let raw_var_names: Vec<String> = inst.vars.iter().map(|v| v.name.clone()).collect();
        let mut solved = causal.solved.clone();
        // full resolution of a leaf: alias first, then the causal solution
        let resolve =
            |inst: &mut Instantiated, solved: &HashMap<Leaf, ExprId>, l: Leaf| -> ExprId {
                let e = red
                    .rep
                    .get(&l)
                    .copied()
                    .unwrap_or_else(|| inst.pool.leaf(l));
                inst.pool.substitute(e, solved)
            };

        // solver vector layout: differential states then algebraics
        let mut state_of_var: HashMap<u32, u32> = HashMap::new();
        let mut states = Vec::new();
        for &x in &causal.states {
            state_of_var.insert(x, states.len() as u32);
            let v = &inst.vars[x as usize];
            states.push(StateInfo {
                name: v.name.clone(),
                dim: v.dim,
                differential: true,
                start: 0.0,
                start_expr: inst.pool.zero(),
                nominal: v.nominal.unwrap_or_else(|| nominal_of(v.dim)),
            });
        }
        let n_diff = states.len();
        for &(_, var) in &causal.algebraic {
            state_of_var.insert(var, states.len() as u32);
            let v = &inst.vars[var as usize];
            states.push(StateInfo {
                name: v.name.clone(),
                dim: v.dim,
                differential: false,
                start: 0.0,
                start_expr: inst.pool.zero(),
                nominal: v.nominal.unwrap_or_else(|| nominal_of(v.dim)),
            });
        }

        let mut rows = Vec::with_capacity(states.len());
        for &x in &causal.states {
            rows.push(resolve(&mut inst, &solved, Leaf::Der(x)));
        }
        rows.extend(causal.residuals.iter().copied());

        // every named variable, resolved over the solver vector
        let mut variables = IndexMap::new();
        let mut units = IndexMap::new();
        let mut port_variable = Vec::new();
        for v in 0..inst.vars.len() {
            use crate::instantiate::VarKind;
            port_variable.push(matches!(
                inst.vars[v].kind,
                VarKind::Across | VarKind::Through
            ));
            let l = Leaf::Var(v as u32);
            let e = if state_of_var.contains_key(&(v as u32)) {
                inst.pool.leaf(l)
            } else {
                resolve(&mut inst, &solved, l)
            };
            variables.insert(inst.vars[v].name.clone(), e);
            units.insert(inst.vars[v].name.clone(), inst.vars[v].dim);
        }

        // the components' physical limits, over the solver vector like the named variables
        let guards = {
            let mut map = HashMap::new();
            for (value, _, _) in &inst.guards {
                for l in inst.pool.leaves(*value) {
                    if let Leaf::Var(v) = l {
                        map.insert(l, variables[v as usize]);
                    }
                }
            }
            let values: Vec<ExprId> = inst.guards.iter().map(|g| g.0).collect();
            let values = inst.pool.substitute_all(&values, &map);
            values
                .into_iter()
                .zip(&inst.guards)
                .map(|(value, (_, quantity, ci))| GuardInfo {
                    component: inst.components[*ci].name.clone(),
                    quantity: quantity.clone(),
                    value,
                })
                .collect::<Vec<_>>()
        };

        // Jacobian entries over the solver vector
        let mut jac = Vec::new();
        for (i, &r) in rows.iter().enumerate() {
            // one derivative structure per row: a row of n leaves costs the paths
            // to its leaves, not n walks of the row
            let mut partials = inst.pool.partials(r);
            for l in inst.pool.leaves(r) {
                match l {
                    Leaf::Var(v) => {
                        let Some(&j) = state_of_var.get(&v) else {
                            return Err(internal(&inst, r, l));
                        };
                        let d = partials.of(&mut inst.pool, l);
                        if inst.pool.as_const(d) != Some(0.0) {
                            jac.push((i, j as usize, d));
                        }
                    }
                    Leaf::Der(_) => return Err(internal(&inst, r, l)),
                    _ => {}
                }
            }
        }
        jac.sort_by_key(|&(i, j, _)| (i, j));

        // relations over states or time are frozen between events
        let mut roots_of: Vec<ExprId> = rows.clone();
        roots_of.extend(variables.values().copied());
        // discrete update rules are evaluated over the solver vector too
        let rules: Vec<ExprId> = inst.updates.iter().map(|&(_, rule, _)| rule).collect();
        let update_rules: Vec<ExprId> = rules
            .into_iter()
            .map(|rule| {
                let l = inst.pool.leaves(rule);
                let map: HashMap<Leaf, ExprId> = l
                    .into_iter()
                    .filter(|l| matches!(l, Leaf::Var(_)))
                    .filter(|l| !matches!(l, Leaf::Var(v) if state_of_var.contains_key(v)))
                    .map(|l| (l, resolve(&mut inst, &solved, l)))
                    .collect();
                inst.pool.substitute(rule, &map)
            })
            .collect();
        roots_of.extend(update_rules.iter().copied());
        let mut reinits = Vec::new();
        let mut reinit_values = Vec::new();
        let reinit_specs = inst.reinits.clone();
        for (pre, target, value, owner) in reinit_specs {
            let target_var = match inst.pool.node(target) {
                Node::Leaf(Leaf::Var(v)) => v,
                _ => unreachable!("reinit targets are variables"),
            };
            let Some(&k) = state_of_var
                .get(&target_var)
                .filter(|&&k| (k as usize) < n_diff)
            else {
                return Err(FlattenError::InitNotState {
                    path: inst.components[owner].path.clone(),
                    var: inst.vars[target_var as usize].name.clone(),
                    reason: "the component re-initialises it at events, so it must remain a state; connect the part through a compliance instead of rigidly".into(),
                });
            };
            let lv = inst.pool.leaves(value);
            let map: HashMap<Leaf, ExprId> = lv
                .into_iter()
                .filter(|l| matches!(l, Leaf::Var(v) if !state_of_var.contains_key(v)))
                .map(|l| (l, resolve(&mut inst, &solved, l)))
                .collect();
            reinit_values.push(inst.pool.substitute(value, &map));
            reinits.push((pre, k as usize));
        }
        let mut relations = Vec::new();
        let mut events = HashMap::new();
        for rel in inst.pool.relations(&roots_of) {
            let dynamic = inst
                .pool
                .leaves(rel)
                .iter()
                .any(|l| matches!(l, Leaf::Var(_) | Leaf::Time));
            if dynamic {
                events.insert(rel, relations.len() as u32);
                relations.push(rel);
            }
        }
        let root_fns: Vec<ExprId> = relations
            .iter()
            .map(|&r| match inst.pool.node(r) {
                Node::Rel(_, a, b) => inst.pool.sub(a, b),
                _ => unreachable!("relations are Rel nodes"),
            })
            .collect();

        let relation_sense: Vec<i8> = relations
            .iter()
            .map(|&r| match inst.pool.node(r) {
                Node::Rel(kirchhoff_symbolic::RelOp::Gt | kirchhoff_symbolic::RelOp::Ge, ..) => 1,
                Node::Rel(kirchhoff_symbolic::RelOp::Lt | kirchhoff_symbolic::RelOp::Le, ..) => -1,
                _ => 0,
            })
            .collect();
        let in_rows: HashSet<ExprId> = inst.pool.relations(&rows).into_iter().collect();
        let relation_in_rhs: Vec<bool> = relations.iter().map(|r| in_rows.contains(r)).collect();
        let time_slope: Vec<Option<f64>> = root_fns
            .iter()
            .map(|&g| {
                let discrete = &inst.params.discrete;
                let only_time = inst.pool.leaves(g).iter().all(|l| match l {
                    Leaf::Time => true,
                    Leaf::Param(p) => !discrete[*p as usize],
                    _ => false,
                });
                if !only_time {
                    return None;
                }
                let d = inst.pool.diff(g, Leaf::Time);
                inst.pool.as_const(d).filter(|k| *k != 0.0)
            })
            .collect();
        solved.clear();
        let p = inst.params.evaluate()?;
        let pool = inst.pool;
        let load = |l: Leaf| load_of(&state_of_var, l);
        let varying = inst.params.discrete.clone();
        let tb = TapeBuilder::new(&pool, &load, &events).with_varying_params(&varying);
        let fail = |l: Leaf| FlattenError::ParamEval {
            name: format!("{l:?}"),
            message: "internal: unresolved leaf".into(),
        };
        let rhs_tape = tb.compile(&rows).map_err(fail)?;
        let jac_exprs: Vec<ExprId> = jac.iter().map(|&(_, _, e)| e).collect();
        let jac_tape = tb.compile(&jac_exprs).map_err(fail)?;
        let root_tape = tb.compile(&root_fns).map_err(fail)?;
        let no_events = HashMap::new();
        let relation_tape = TapeBuilder::new(&pool, &load, &no_events)
            .compile(&relations)
            .map_err(fail)?;
        let update_tape = tb.compile(&update_rules).map_err(fail)?;
        let reinit_tape = tb.compile(&reinit_values).map_err(fail)?;
        let discrete: Vec<u32> = inst.updates.iter().map(|&(p, _, _)| p).collect();
        let initial_param = inst.initial_param;

        let info = FlattenInfo {
            components: inst.components.len(),
            raw_variables: inst.vars.len(),
            raw_equations: inst.equations.len(),
            aliases_eliminated: red.eliminated,
            states: n_diff,
            algebraics: states.len() - n_diff,
            equations: rows.len(),
            blocks: causal.blocks,
            largest_block: causal.largest_block,
            jacobian_nonzeros: jac.len(),
            events: relations.len(),
        };
        let mut dae = Dae {
            pool,
            states,
            n_diff,
            params: inst.params,
            p,
            rows,
            jac,
            relations,
            root_fns,
            relation_sense,
            relation_in_rhs,
            time_slope,
            variables,
            units,
            port_variable,
            info,
            events,
            state_of_var,
            rhs_tape,
            jac_tape,
            root_tape,
            relation_tape,
            update_tape,
            reinit_tape,
            reinits,
            discrete,
            initial_param,
            raw_equations,
            raw_var_names,
            guards,
        };
        dae.start_values(&inst.vars, &red)?;
        Ok(dae)
    }

    /// Start values: `init` of states directly; `init` of a variable that is
    /// an alias of one state sets that state through the alias relation.
    fn start_values(
        &mut self,
        vars: &[crate::instantiate::VarInfo],
        red: &Reduced,
    ) -> Result<(), FlattenError> {
        let mut given: Vec<Option<(f64, ExprId, String)>> = vec![None; self.states.len()];
        for (v, info) in vars.iter().enumerate() {
            let Some((value, path)) = &info.start else {
                continue;
            };
            let v = v as u32;
            let value_expr = match info.start_param {
                Some(pid) => self.pool.param(pid),
                None => self.pool.num(*value),
            };
            if let Some(&i) = self.state_of_var.get(&v) {
                given[i as usize] = Some((*value, value_expr, path.clone()));
                continue;
            }
            let e = self.variables[&info.name];
            let ys: Vec<u32> = self
                .pool
                .leaves(e)
                .into_iter()
                .filter_map(|l| match l {
                    Leaf::Var(k) => Some(k),
                    _ => None,
                })
                .collect();
            let reason = |why: String| FlattenError::InitNotState {
                path: path.clone(),
                var: info.name.clone(),
                reason: why,
            };
            if !red.rep.contains_key(&Leaf::Var(v)) {
                return Err(reason(
                    "it is computed from other variables at every instant; give start values to states (see `kirchhoff check`)".into(),
                ));
            }
            // the solver-vector index of the one variable it is made of, if a differential state
            // (a variable id is not a state index: compare through `state_of_var`)
            let state = match ys.as_slice() {
                [k] => self
                    .state_of_var
                    .get(k)
                    .map(|&i| i as usize)
                    .filter(|&i| i < self.n_diff),
                _ => None,
            };
            match (ys.as_slice(), state) {
                ([k], Some(i)) => {
                    // value = c·y_k + r, linear with a parameter-only coefficient
                    let Some((c, r)) = self.pool.linear_in(e, Leaf::Var(*k)) else {
                        return Err(reason("it depends nonlinearly on a state".into()));
                    };
                    let (cv, rv) = (self.eval_static(c), self.eval_static(r));
                    let x = (value - rv) / cv;
                    let x_expr = {
                        let shifted = self.pool.sub(value_expr, r);
                        self.pool.div(shifted, c)
                    };
                    let k = i;
                    if let Some((prev, _, ppath)) = &given[k] {
                        if (prev - x).abs() > 1e-9 * (1.0 + prev.abs()) {
                            return Err(reason(format!(
                                "it is rigidly tied to `{}`, whose start value ({ppath}) implies {}",
                                self.states[k].name,
                                cv * prev + rv
                            )));
                        }
                    }
                    given[k] = Some((x, x_expr, path.clone()));
                }
                ([], _) => {
                    let fixed = self.eval_static(e);
                    if (fixed - value).abs() > 1e-9 * (1.0 + fixed.abs()) {
                        return Err(reason(format!(
                            "it is fixed by the model to {fixed} at the start"
                        )));
                    }
                }
                ([_], None) => {
                    return Err(reason(
                        "it is tied to an algebraic unknown, not to a state".into(),
                    ))
                }
                _ => return Err(reason("it is a combination of several states".into())),
            }
        }
        for (i, g) in given.into_iter().enumerate() {
            if let Some((x, x_expr, _)) = g {
                self.states[i].start = x;
                self.states[i].start_expr = x_expr;
            }
        }
        for s in &mut self.states {
            s.nominal = s.nominal.max(s.start.abs());
        }
        Ok(())
    }

    /// Evaluate an expression of parameters and time at t = 0.
    fn eval_static(&self, e: ExprId) -> f64 {
        let p = &self.p;
        self.pool.eval(e, &mut |l| match l {
            Leaf::Param(i) => p[i as usize],
            _ => 0.0,
        })
    }

    pub fn size(&self) -> usize {
        self.states.len()
    }
    /// The start vector with the current parameters [`Dae::p`].
    pub fn y0(&self) -> Vec<f64> {
        self.y0_with(&self.p)
    }

    /// The start vector with parameters `p` (a sweep point): start values given as
    /// expressions of parameters follow them.
    pub fn y0_with(&self, p: &[f64]) -> Vec<f64> {
        self.states
            .iter()
            .map(|s| {
                self.pool.eval(s.start_expr, &mut |l| match l {
                    Leaf::Param(i) => p[i as usize],
                    _ => 0.0,
                })
            })
            .collect()
    }
    /// Registers needed by the evaluation functions.
    pub fn scratch_len(&self) -> usize {
        [
            &self.rhs_tape,
            &self.jac_tape,
            &self.root_tape,
            &self.relation_tape,
            &self.update_tape,
            &self.reinit_tape,
        ]
        .iter()
        .map(|t| t.n_registers())
        .max()
        .unwrap_or(0)
    }
    /// Compile the residual and Jacobian tapes to native code now (otherwise
    /// they are compiled once enough interpreted calls have paid for it);
    /// false when they stay interpreted (`KIRCHHOFF_NO_JIT=1`, no `jit`
    /// feature, a host Cranelift does not support, or a tape too short).
    pub fn compile_native(&self) -> bool {
        let rhs = self.rhs_tape.compile_native();
        let jac = self.jac_tape.compile_native();
        rhs && jac
    }
    /// The rows F(t, y, p); `p` is [`Dae::p`] or a copy whose discrete entries an event changed.
    pub fn rhs(
        &self,
        t: f64,
        y: &[f64],
        p: &[f64],
        modes: Option<&[bool]>,
        regs: &mut [f64],
        out: &mut [f64],
    ) {
        self.rhs_tape.eval(t, y, p, modes, regs, out);
    }
    pub fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        self.jac.iter().map(|&(i, j, _)| (i, j)).collect()
    }
    pub fn jacobian(
        &self,
        t: f64,
        y: &[f64],
        p: &[f64],
        modes: Option<&[bool]>,
        regs: &mut [f64],
        out: &mut [f64],
    ) {
        self.jac_tape.eval(t, y, p, modes, regs, out);
    }
    /// Zero-crossing functions (lhs − rhs of each event relation).
    pub fn roots(
        &self,
        t: f64,
        y: &[f64],
        p: &[f64],
        modes: Option<&[bool]>,
        regs: &mut [f64],
        out: &mut [f64],
    ) {
        self.root_tape.eval(t, y, p, modes, regs, out);
    }
    /// The relations evaluated as they stand (to set modes at the start and after events).
    pub fn relations_now(&self, t: f64, y: &[f64], p: &[f64], regs: &mut [f64]) -> Vec<bool> {
        let mut out = vec![0.0; self.relations.len()];
        self.relation_tape.eval(t, y, p, None, regs, &mut out);
        out.into_iter().map(|v| v != 0.0).collect()
    }
    /// Values the `reinit`s would give their states now (in the order of [`Dae::reinits`]).
    pub fn reinit_values(
        &self,
        t: f64,
        y: &[f64],
        p: &[f64],
        modes: &[bool],
        regs: &mut [f64],
        out: &mut [f64],
    ) {
        self.reinit_tape.eval(t, y, p, Some(modes), regs, out);
    }
    /// New values of the discrete variables (in the order of [`Dae::discrete`]).
    pub fn updates(
        &self,
        t: f64,
        y: &[f64],
        p: &[f64],
        modes: &[bool],
        regs: &mut [f64],
        out: &mut [f64],
    ) {
        self.update_tape.eval(t, y, p, Some(modes), regs, out);
    }

    /// Fast path for repeated evaluation with one parameter set: `prepare_*`
    /// fills a tape's own register buffer with its parameter-only part (call it
    /// again when non-discrete parameters change), `*_prepared` evaluates the rest.
    pub fn prepare_rhs(&self, p: &[f64], regs: &mut [f64]) {
        self.rhs_tape.prepare(p, regs);
    }
    pub fn rhs_prepared(
        &self,
        t: f64,
        y: &[f64],
        p: &[f64],
        modes: Option<&[bool]>,
        regs: &mut [f64],
        out: &mut [f64],
    ) {
        self.rhs_tape.eval_prepared(t, y, p, modes, regs, out);
    }
    pub fn prepare_jacobian(&self, p: &[f64], regs: &mut [f64]) {
        self.jac_tape.prepare(p, regs);
    }
    pub fn jacobian_prepared(
        &self,
        t: f64,
        y: &[f64],
        p: &[f64],
        modes: Option<&[bool]>,
        regs: &mut [f64],
        out: &mut [f64],
    ) {
        self.jac_tape.eval_prepared(t, y, p, modes, regs, out);
    }
    pub fn prepare_roots(&self, p: &[f64], regs: &mut [f64]) {
        self.root_tape.prepare(p, regs);
    }
    pub fn roots_prepared(
        &self,
        t: f64,
        y: &[f64],
        p: &[f64],
        modes: Option<&[bool]>,
        regs: &mut [f64],
        out: &mut [f64],
    ) {
        self.root_tape.eval_prepared(t, y, p, modes, regs, out);
    }

    /// Compile the given variables (by name) for output.
    pub fn output_tape(&self, names: &[String]) -> Result<Tape, String> {
        let mut exprs = Vec::new();
        for n in names {
            exprs.push(*self.variables.get(n).ok_or_else(|| n.clone())?);
        }
        let load = |l: Leaf| load_of(&self.state_of_var, l);
        TapeBuilder::new(&self.pool, &load, &self.events)
            .compile(&exprs)
            .map_err(|l| format!("{l:?}"))
    }

    /// The components' physical limits compiled for evaluation at output rows, in the order
    /// of [`Dae::guards`] (each value must be ≥ 0).
    pub fn guard_tape(&self) -> Result<Tape, String> {
        let exprs: Vec<ExprId> = self.guards.iter().map(|g| g.value).collect();
        let load = |l: Leaf| load_of(&self.state_of_var, l);
        TapeBuilder::new(&self.pool, &load, &self.events)
            .compile(&exprs)
            .map_err(|l| format!("{l:?}"))
    }

    /// Evaluate any expression of this system's pool (or of a clone of it
    /// extended with derivatives) at (t, y, p); relations are evaluated as they stand.
    pub fn eval_expr(&self, pool: &Pool, e: ExprId, t: f64, y: &[f64], p: &[f64]) -> f64 {
        pool.eval(e, &mut |l| match l {
            Leaf::Var(v) => self
                .state_of_var
                .get(&v)
                .map(|&i| y[i as usize])
                .unwrap_or(f64::NAN),
            Leaf::Param(i) => p[i as usize],
            Leaf::Time => t,
            Leaf::Der(_) => f64::NAN,
        })
    }

    /// The leaf standing for solver-vector entry `i`.
    pub fn state_leaf(&self, i: usize) -> Leaf {
        let v = self
            .state_of_var
            .iter()
            .find(|(_, &k)| k as usize == i)
            .map(|(&v, _)| v)
            .expect("every entry has a variable");
        Leaf::Var(v)
    }

    /// Change parameters by name and recompute all values.
    pub fn set_params(&mut self, overrides: &[(String, f64)]) -> Result<(), FlattenError> {
        for (n, v) in overrides {
            self.params.set(n, *v)?;
        }
        self.p = self.params.evaluate()?;
        Ok(())
    }

    fn leaf_name(&self, l: Leaf) -> String {
        match l {
            Leaf::Var(v) => match self.state_of_var.get(&v) {
                Some(&i) => self.states[i as usize].name.clone(),
                None => format!("v{v}"),
            },
            Leaf::Der(v) => format!("der(v{v})"),
            Leaf::Param(p) => self.params.names[p as usize].clone(),
            Leaf::Time => "time".into(),
        }
    }

    /// The magnitude of root function `k`: the largest nominal magnitude, by dimension
    /// (not inflated by start values), of the states it reads; 1 when it reads none. A
    /// zero-crossing hysteresis relative to it is equally small for a contact gap in metres
    /// and an accumulator's liquid volume in m³.
    pub fn root_scale(&self, k: usize) -> f64 {
        self.pool
            .leaves(self.root_fns[k])
            .iter()
            .filter_map(|l| match l {
                Leaf::Var(v) => self.state_of_var.get(v),
                _ => None,
            })
            .map(|&i| nominal_of(self.states[i as usize].dim))
            .reduce(f64::max)
            .unwrap_or(1.0)
    }

    /// Relation `k` as the user would write it, for messages.
    pub fn relation_text(&self, k: usize) -> String {
        let name = |l: Leaf| self.leaf_name(l);
        let pr = Printer {
            pool: &self.pool,
            name: &name,
        };
        pr.print(self.relations[k])
    }

    /// The raw (instantiated) equations, `(origin, residual)`, in the order
    /// [`Dae::printed_raw`] prints them.
    pub fn raw_equations(&self) -> &[(String, ExprId)] {
        &self.raw_equations
    }

    /// The name of every instantiated variable, by variable id.
    pub fn raw_var_names(&self) -> &[String] {
        &self.raw_var_names
    }

    /// The raw (instantiated) equations as the components and connections
    /// emit them, `origin: 0 = residual`, for `kirchhoff equations`.
    pub fn printed_raw(&self) -> Vec<String> {
        let name = |l: Leaf| match l {
            Leaf::Var(v) => self
                .raw_var_names
                .get(v as usize)
                .cloned()
                .unwrap_or_else(|| format!("v{v}")),
            Leaf::Der(v) => format!(
                "der({})",
                self.raw_var_names
                    .get(v as usize)
                    .map_or("?", |x| x.as_str())
            ),
            Leaf::Param(p) => self.params.names[p as usize].clone(),
            Leaf::Time => "time".into(),
        };
        let pr = Printer {
            pool: &self.pool,
            name: &name,
        };
        self.raw_equations
            .iter()
            .map(|(origin, r)| format!("{origin}: 0 = {}", pr.print(*r)))
            .collect()
    }

    /// The simplified system, one line per row and event, for `kirchhoff equations`.
    pub fn printed(&self) -> Vec<String> {
        let name = |l: Leaf| self.leaf_name(l);
        let pr = Printer {
            pool: &self.pool,
            name: &name,
        };
        let mut out = Vec::new();
        for (i, &r) in self.rows.iter().enumerate() {
            if i < self.n_diff {
                out.push(format!("der({}) = {}", self.states[i].name, pr.print(r)));
            } else {
                out.push(format!("0 = {}", pr.print(r)));
            }
        }
        for k in 0..self.relations.len() {
            out.push(format!("event {k}: {}", self.relation_text(k)));
        }
        out
    }
}

/// Where a leaf of the flattened system is read from at evaluation time.
fn load_of(state_of_var: &HashMap<u32, u32>, l: Leaf) -> Option<Load> {
    match l {
        Leaf::Var(v) => state_of_var.get(&v).map(|&i| Load::Y(i)),
        Leaf::Param(i) => Some(Load::P(i)),
        Leaf::Time => Some(Load::Time),
        Leaf::Der(_) => None,
    }
}

fn internal(inst: &Instantiated, _r: ExprId, l: Leaf) -> FlattenError {
    FlattenError::ParamEval {
        name: leaf_name(inst, l),
        message: "internal error: a row of the flattened system still refers to this unknown"
            .into(),
    }
}
