//! Alias elimination: equations that tie one variable (or derivative) to
//! another by a constant-coefficient affine relation, or fix it to a
//! function of time, are removed and the variable is substituted everywhere.
//!
//! The relation is carried to derivatives: eliminating `x2 := x1 + c` also
//! gives `der(x2) := der(x1)`. That is what makes rigid connections work
//! without a structural index problem: two masses joined at a flange share
//! one position, so their velocities become aliases too (`v2 = der(x1) = v1`)
//! and the pair moves as one body; a prescribed position `x := g(t)` gives
//! `der(x) := g'(t)` symbolically, so a driven mass's reaction force is
//! `m·g''(t)`; inertias across an ideal gear become `phi1 := ratio·phi2`.
//! Coefficients must be free of variables and time (constants or
//! parameters), so the derivative of an alias is again an alias.

use std::collections::{HashMap, VecDeque};

use kirchhoff_symbolic::{ExprId, Leaf, Node, Pool, Printer};

use crate::instantiate::{Instantiated, Origin, VarKind};
use crate::FlattenError;

/// The model after alias elimination.
pub struct Reduced {
    /// Eliminated leaves and their expressions over surviving leaves.
    pub rep: HashMap<Leaf, ExprId>,
    /// Remaining equations, each with the index of the raw equation it came from.
    pub equations: Vec<(ExprId, usize)>,
    pub eliminated: usize,
}

/// Substitution is lazy on both sides, which keeps the pass linear in the
/// model (issue 18.13):
///
/// * an eliminated leaf's value (`rep`) is over the leaves that survived when
///   it was eliminated; later eliminations do not rewrite it. A chain of
///   aliases (a massless series of springs: f₁ := f₂, f₂ := f₃, …) is
///   followed when a value is needed and compressed on the way, like the
///   paths of a union-find, instead of rewriting every earlier value at each
///   step (n² for a chain of n);
/// * an equation whose leaf was eliminated is marked stale and rebuilt once,
///   with every value due, when it is next processed: a connection of n ports
///   is rebuilt a few times in all, not once per port (n² nodes, 1.9 GB for
///   5000 ports), and only the unknowns of the substituted values are added
///   to the occurrence lists.
struct Eliminator<'a> {
    inst: &'a mut Instantiated,
    values: Vec<f64>,
    eqs: Vec<Option<ExprId>>,
    origin: Vec<usize>,
    rep: HashMap<Leaf, ExprId>,
    /// the one unknown a value of `rep` may hold
    rep_unknown: HashMap<Leaf, Option<Leaf>>,
    /// the equations an unknown may appear in (stale entries are harmless)
    occ: HashMap<Leaf, Vec<usize>>,
    /// equations holding a leaf eliminated since they were last rebuilt
    stale: Vec<bool>,
    work: VecDeque<usize>,
    queued: Vec<bool>,
}

fn is_unknown(l: Leaf) -> bool {
    matches!(l, Leaf::Var(_) | Leaf::Der(_))
}

pub fn eliminate(inst: &mut Instantiated) -> Result<Reduced, FlattenError> {
    let values = inst.params.evaluate()?;
    let eqs: Vec<Option<ExprId>> = inst.equations.iter().map(|e| Some(e.residual)).collect();
    let n = eqs.len();
    let mut el = Eliminator {
        inst,
        values,
        eqs,
        origin: (0..n).collect(),
        rep: HashMap::new(),
        rep_unknown: HashMap::new(),
        occ: HashMap::new(),
        stale: vec![false; n],
        work: (0..n).collect(),
        queued: vec![true; n],
    };
    for i in 0..n {
        let e = el.eqs[i].expect("fresh equation");
        el.register(i, e);
    }
    while let Some(i) = el.work.pop_front() {
        el.queued[i] = false;
        let Some(e) = el.refresh(i) else { continue };
        el.process(i, e)?;
    }
    // every value over the surviving leaves
    let leaves: Vec<Leaf> = el.rep.keys().copied().collect();
    for l in leaves {
        el.resolve_leaf(l);
    }
    let eliminated = el.rep.len();
    let equations = el
        .eqs
        .iter()
        .enumerate()
        .filter_map(|(i, e)| e.map(|e| (e, el.origin[i])))
        .collect();
    Ok(Reduced {
        rep: el.rep,
        equations,
        eliminated,
    })
}

impl Eliminator<'_> {
    fn pool(&mut self) -> &mut Pool {
        &mut self.inst.pool
    }

    fn register(&mut self, eq: usize, e: ExprId) {
        for l in self.inst.pool.leaves(e) {
            if is_unknown(l) {
                self.occ.entry(l).or_default().push(eq);
            }
        }
    }

    /// Equation `i` over the surviving leaves (rebuilt if stale).
    fn refresh(&mut self, i: usize) -> Option<ExprId> {
        let e = self.eqs[i]?;
        if !self.stale[i] {
            return Some(e);
        }
        self.stale[i] = false;
        let (ne, values) = self.resolve_with(e);
        // the leaves of e that survive are registered already; what is new are
        // the unknowns of the values substituted
        for v in values {
            self.register(i, v);
        }
        self.eqs[i] = Some(ne);
        Some(ne)
    }

    /// The value of an eliminated leaf over the surviving leaves, following
    /// chains of values iteratively (a chain can be as long as the model) and
    /// storing each resolved value back (path compression).
    fn resolve_leaf(&mut self, leaf: Leaf) -> Option<ExprId> {
        self.rep.get(&leaf)?;
        // a value holds at most one unknown (an alias `a·other + b`, or none
        // for `x := g(t)`), so the values to follow form a chain
        let mut chain = vec![leaf];
        while let Some(u) = self.rep_unknown[chain.last().expect("non-empty")] {
            if !self.rep.contains_key(&u) {
                break;
            }
            chain.push(u);
        }
        for k in (0..chain.len() - 1).rev() {
            let (l, u) = (chain[k], chain[k + 1]);
            let mut map = HashMap::new();
            map.insert(u, self.rep[&u]);
            let nv = self.inst.pool.substitute(self.rep[&l], &map);
            self.rep.insert(l, nv);
            let nu = self.rep_unknown[&u];
            self.rep_unknown.insert(l, nu);
        }
        self.rep.get(&leaf).copied()
    }

    /// `e` with every eliminated leaf replaced by its resolved value, and
    /// those values.
    fn resolve_with(&mut self, e: ExprId) -> (ExprId, Vec<ExprId>) {
        let due: Vec<Leaf> = self
            .inst
            .pool
            .leaves(e)
            .into_iter()
            .filter(|l| self.rep.contains_key(l))
            .collect();
        if due.is_empty() {
            return (e, Vec::new());
        }
        let mut map = HashMap::with_capacity(due.len());
        for l in due {
            let v = self
                .resolve_leaf(l)
                .expect("an eliminated leaf has a value");
            map.insert(l, v);
        }
        let ne = self.inst.pool.substitute(e, &map);
        (ne, map.into_values().collect())
    }

    /// Variables are kept by importance: declared states, then named
    /// internals, then signals, then port variables.
    fn score(&self, l: Leaf) -> (u8, i64) {
        let v = match l {
            Leaf::Var(v) | Leaf::Der(v) => v,
            _ => return (0, 0),
        };
        let info = &self.inst.vars[v as usize];
        let s = match info.kind {
            VarKind::Internal if info.state_hint => 4,
            VarKind::Internal => 3,
            VarKind::Signal => 2,
            VarKind::Across => 1,
            VarKind::Through => 0,
        };
        (s, -(v as i64))
    }

    fn is_state_hint(&self, l: Leaf) -> bool {
        match l {
            Leaf::Var(v) | Leaf::Der(v) => self.inst.vars[v as usize].state_hint,
            _ => false,
        }
    }

    /// Free of variables, time and discrete values: constant for the whole run.
    fn param_only(&self, e: ExprId) -> bool {
        let d = &self.inst.params.discrete;
        self.inst
            .pool
            .leaves(e)
            .iter()
            .all(|l| matches!(l, Leaf::Param(p) if !d[*p as usize]))
    }

    fn process(&mut self, i: usize, e: ExprId) -> Result<(), FlattenError> {
        let unknowns: Vec<Leaf> = self
            .inst
            .pool
            .leaves(e)
            .into_iter()
            .filter(|&l| is_unknown(l))
            .collect();
        match unknowns.len() {
            0 => self.check_trivial(i, e),
            1 => {
                let l = unknowns[0];
                let Some((c, r)) = self.pool().linear_in(e, l) else {
                    return Ok(());
                };
                if !self.param_only(c) || self.inst.pool.as_const(c) == Some(0.0) {
                    return Ok(());
                }
                let nr = self.pool().neg(r);
                let value = self.pool().div(nr, c);
                self.eqs[i] = None;
                self.eliminate(l, value, None, i);
                Ok(())
            }
            2 => {
                let (l1, l2) = (unknowns[0], unknowns[1]);
                let Some((c1, r1)) = self.pool().linear_in(e, l1) else {
                    return Ok(());
                };
                if !self.param_only(c1) {
                    return Ok(());
                }
                let Some((c2, k)) = self.pool().linear_in(r1, l2) else {
                    return Ok(());
                };
                if !self.param_only(c2) || self.inst.pool.leaves(k).iter().any(|&l| is_unknown(l)) {
                    return Ok(());
                }
                let nonzero_const = |p: &Pool, c: ExprId| p.as_const(c).is_some_and(|v| v != 0.0);
                let victim_first = match (l1, l2) {
                    (Leaf::Der(_), Leaf::Var(_)) => true,
                    (Leaf::Var(_), Leaf::Der(_)) => false,
                    _ => {
                        // a declared state survives whatever the coefficients; otherwise
                        // prefer dividing by a constant, then keep the more important variable
                        let (h1, h2) = (self.is_state_hint(l1), self.is_state_hint(l2));
                        let (k1, k2) = (
                            nonzero_const(&self.inst.pool, c1),
                            nonzero_const(&self.inst.pool, c2),
                        );
                        if h1 != h2 {
                            h2
                        } else if k1 != k2 {
                            k1
                        } else {
                            self.score(l1) < self.score(l2)
                        }
                    }
                };
                let (victim, cv, other, co) = if victim_first {
                    (l1, c1, l2, c2)
                } else {
                    (l2, c2, l1, c1)
                };
                if self.inst.pool.as_const(cv) == Some(0.0) {
                    return Ok(());
                }
                // victim = −(co·other + k)/cv
                let p = self.pool();
                let o = p.leaf(other);
                let t = p.mul(co, o);
                let s = p.add(t, k);
                let ns = p.neg(s);
                let value = p.div(ns, cv);
                self.eqs[i] = None;
                self.eliminate(victim, value, Some(other), i);
                Ok(())
            }
            _ => Ok(()),
        }
    }

    /// An equation left with no unknowns is redundant if it holds, else the
    /// model is over-constrained.
    fn check_trivial(&mut self, i: usize, e: ExprId) -> Result<(), FlattenError> {
        let pool = &self.inst.pool;
        let has_time = pool.leaves(e).contains(&Leaf::Time);
        let values = &self.values;
        let v = pool.eval(e, &mut |l| match l {
            Leaf::Param(p) => values[p as usize],
            _ => 0.0,
        });
        if !has_time && v.abs() <= 1e-12 * (1.0 + scale_of(pool, e, values)) {
            self.eqs[i] = None;
            return Ok(());
        }
        let raw = &self.inst.equations[self.origin[i]];
        let names = |l: Leaf| leaf_name(self.inst, l);
        let pr = Printer { pool, name: &names };
        let has_params = pool.leaves(e).iter().any(|l| matches!(l, Leaf::Param(_)));
        let why = if has_time {
            "cannot hold at every instant"
        } else if has_params {
            "does not hold for the given parameter values"
        } else {
            "holds for no value"
        };
        let (path, origin, hint) = match &raw.origin {
            Origin::Component(c) => (
                self.inst.components[*c].path.clone(),
                format!("component `{}`", self.inst.components[*c].name),
                "two parts prescribe the same quantity; remove one, or put a compliance between them",
            ),
            Origin::Connection(p) => (
                p.clone(),
                "connection".to_string(),
                "the ports joined here are already fixed to different values; remove one of the sources, or put a compliance between them",
            ),
            Origin::FreeEnd(c, port) => (
                self.inst.components[*c].path.clone(),
                format!("unconnected port `{}.{port}` (a free end carries no force or flow)", self.inst.components[*c].name),
                "something drives this part but nothing takes the reaction at this port; connect it (to a mass, a Fixed, a volume…)",
            ),
        };
        let reduced = pr.print(e);
        Err(FlattenError::Contradiction {
            path,
            origin,
            equation: format!("0 = {}", pr.print(raw.residual)),
            reduced,
            why: why.into(),
            hint: hint.into(),
        })
    }

    /// Eliminate `leaf := value` (value is over surviving leaves): the
    /// equations holding the leaf are marked stale and queued.
    fn eliminate(&mut self, leaf: Leaf, value: ExprId, unknown: Option<Leaf>, from_eq: usize) {
        self.rep.insert(leaf, value);
        self.rep_unknown.insert(leaf, unknown);
        self.mark_stale(leaf);
        if let Leaf::Var(x) = leaf {
            // carry the relation to the derivative: der(x) := d/dt value
            let dv = self
                .pool()
                .time_derivative(value)
                .expect("alias values hold no derivatives");
            // its unknown: der(other), or what der(other) was eliminated for
            let d_unknown = match unknown {
                Some(Leaf::Var(o)) => match self.resolve_leaf(Leaf::Der(o)) {
                    Some(_) => self.rep_unknown[&Leaf::Der(o)],
                    None => Some(Leaf::Der(o)),
                },
                _ => None,
            };
            let dv = self.resolve_with(dv).0;
            if let Some(old) = self.resolve_leaf(Leaf::Der(x)) {
                // der(x) was already defined (der(x) := v): the two definitions must agree
                let r = self.pool().sub(old, dv);
                let j = self.eqs.len();
                self.eqs.push(Some(r));
                self.origin.push(self.origin[from_eq]);
                self.stale.push(false);
                self.queued.push(true);
                self.work.push_back(j);
                self.register(j, r);
            }
            self.rep.insert(Leaf::Der(x), dv);
            self.rep_unknown.insert(Leaf::Der(x), d_unknown);
            self.mark_stale(Leaf::Der(x));
        }
    }

    fn mark_stale(&mut self, leaf: Leaf) {
        let Some(sites) = self.occ.remove(&leaf) else {
            return;
        };
        for j in sites {
            if self.eqs[j].is_none() {
                continue;
            }
            self.stale[j] = true;
            if !self.queued[j] {
                self.queued[j] = true;
                self.work.push_back(j);
            }
        }
    }
}

/// The magnitude of the constants and parameters in an expression, to judge
/// "zero" relative to it.
fn scale_of(pool: &Pool, e: ExprId, values: &[f64]) -> f64 {
    pool.topo_order(&[e])
        .into_iter()
        .map(|n| match pool.node(n) {
            Node::Const(b) => f64::from_bits(b).abs(),
            Node::Leaf(Leaf::Param(p)) => values[p as usize].abs(),
            _ => 0.0,
        })
        .fold(0.0, f64::max)
}

/// The user's name of a leaf.
pub fn leaf_name(inst: &Instantiated, l: Leaf) -> String {
    match l {
        Leaf::Var(v) => inst
            .vars
            .get(v as usize)
            .map(|x| x.name.clone())
            .unwrap_or_else(|| format!("v{v}")),
        Leaf::Der(v) => format!(
            "der({})",
            inst.vars
                .get(v as usize)
                .map(|x| x.name.as_str())
                .unwrap_or("?")
        ),
        Leaf::Param(p) => inst.params.names[p as usize].clone(),
        Leaf::Time => "time".into(),
    }
}
