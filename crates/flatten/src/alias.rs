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

#[derive(Clone, Copy)]
enum Site {
    Eq(usize),
    Rep(Leaf),
}

struct Eliminator<'a> {
    inst: &'a mut Instantiated,
    values: Vec<f64>,
    eqs: Vec<Option<ExprId>>,
    origin: Vec<usize>,
    rep: HashMap<Leaf, ExprId>,
    occ: HashMap<Leaf, Vec<Site>>,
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
        occ: HashMap::new(),
        work: (0..n).collect(),
        queued: vec![true; n],
    };
    for i in 0..n {
        let e = el.eqs[i].expect("fresh equation");
        el.register(Site::Eq(i), e);
    }
    while let Some(i) = el.work.pop_front() {
        el.queued[i] = false;
        let Some(e) = el.eqs[i] else { continue };
        el.process(i, e)?;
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

    fn register(&mut self, site: Site, e: ExprId) {
        for l in self.inst.pool.leaves(e) {
            if is_unknown(l) {
                self.occ.entry(l).or_default().push(site);
            }
        }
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
                self.eliminate(l, value, i);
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
                self.eliminate(victim, value, i);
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

    /// Substitute `leaf := value` everywhere (value is over surviving leaves).
    fn eliminate(&mut self, leaf: Leaf, value: ExprId, from_eq: usize) {
        self.rep.insert(leaf, value);
        self.register(Site::Rep(leaf), value);
        self.substitute_sites(leaf, value);
        if let Leaf::Var(x) = leaf {
            // carry the relation to the derivative: der(x) := d/dt value
            let dv = self
                .pool()
                .time_derivative(value)
                .expect("alias values hold no derivatives");
            let dv = self.resolve(dv);
            match self.rep.get(&Leaf::Der(x)).copied() {
                Some(old) => {
                    // der(x) was already defined (der(x) := v): the two definitions must agree
                    let r = self.pool().sub(old, dv);
                    let j = self.eqs.len();
                    self.eqs.push(Some(r));
                    self.origin.push(self.origin[from_eq]);
                    self.queued.push(true);
                    self.work.push_back(j);
                    self.register(Site::Eq(j), r);
                    self.rep.insert(Leaf::Der(x), dv);
                    self.register(Site::Rep(Leaf::Der(x)), dv);
                }
                None => {
                    self.rep.insert(Leaf::Der(x), dv);
                    self.register(Site::Rep(Leaf::Der(x)), dv);
                    self.substitute_sites(Leaf::Der(x), dv);
                }
            }
        }
    }

    fn resolve(&mut self, e: ExprId) -> ExprId {
        let map: HashMap<Leaf, ExprId> = self
            .inst
            .pool
            .leaves(e)
            .into_iter()
            .filter_map(|l| self.rep.get(&l).map(|&r| (l, r)))
            .collect();
        if map.is_empty() {
            e
        } else {
            self.inst.pool.substitute(e, &map)
        }
    }

    fn substitute_sites(&mut self, leaf: Leaf, value: ExprId) {
        let Some(sites) = self.occ.remove(&leaf) else {
            return;
        };
        let mut map = HashMap::new();
        map.insert(leaf, value);
        // all sites of the leaf in one pass: shared subexpressions are rebuilt once
        let roots: Vec<ExprId> = sites
            .iter()
            .filter_map(|site| match *site {
                Site::Eq(j) => self.eqs[j],
                Site::Rep(k) => self.rep.get(&k).copied(),
            })
            .collect();
        let substituted = self.inst.pool.substitute_all(&roots, &map);
        let mut replaced: HashMap<ExprId, ExprId> = roots.into_iter().zip(substituted).collect();
        for site in sites {
            match site {
                Site::Eq(j) => {
                    let Some(e) = self.eqs[j] else { continue };
                    let ne = replaced.get(&e).copied().unwrap_or_else(|| {
                        let ne = self.inst.pool.substitute(e, &map);
                        replaced.insert(e, ne);
                        ne
                    });
                    if ne != e {
                        self.eqs[j] = Some(ne);
                        self.register(Site::Eq(j), ne);
                        if !self.queued[j] {
                            self.queued[j] = true;
                            self.work.push_back(j);
                        }
                    }
                }
                Site::Rep(k) => {
                    let Some(&e) = self.rep.get(&k) else { continue };
                    let ne = replaced.get(&e).copied().unwrap_or_else(|| {
                        let ne = self.inst.pool.substitute(e, &map);
                        replaced.insert(e, ne);
                        ne
                    });
                    if ne != e {
                        self.rep.insert(k, ne);
                        self.register(Site::Rep(k), ne);
                    }
                }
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
