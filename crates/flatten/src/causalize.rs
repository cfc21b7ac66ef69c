//! Structure: match equations to unknowns, order them in blocks (BLT, the
//! strongly connected components of the dependency graph), solve every
//! block of one equation that is linear in its unknown explicitly, and keep
//! the rest as the algebraic part of a semi-explicit index-1 DAE.

use std::collections::{HashMap, HashSet};

use kirchhoff_symbolic::{ExprId, Leaf};
use petgraph::graph::DiGraph;

use crate::alias::{leaf_name, Reduced};
use crate::instantiate::Instantiated;
use crate::FlattenError;

/// The causalized system, before layout into a solver vector.
pub struct Causal {
    /// Differential states (variable ids), in variable order.
    pub states: Vec<u32>,
    /// Algebraic unknowns kept in the DAE: (leaf, variable id standing for it).
    pub algebraic: Vec<(Leaf, u32)>,
    /// Explicit solutions of leaves, over states, kept algebraics, parameters and time.
    pub solved: HashMap<Leaf, ExprId>,
    /// Residuals of the algebraic rows, in the order of `algebraic`'s blocks.
    pub residuals: Vec<ExprId>,
    pub blocks: usize,
    pub largest_block: usize,
}

pub fn causalize(inst: &mut Instantiated, red: &Reduced) -> Result<Causal, FlattenError> {
    let mut equations = red.equations.clone();
    let dummies = reduce_index(inst, red, &mut equations)?;
    let red_eqs = &equations;

    // states: surviving variables whose derivative is used (in an equation or an alias), less dummies
    let mut der_used: HashSet<u32> = HashSet::new();
    for l in red.rep.keys() {
        if let Leaf::Der(x) = l {
            der_used.insert(*x);
        }
    }
    let eq_leaves: Vec<Vec<Leaf>> = red_eqs.iter().map(|(e, _)| inst.pool.leaves(*e)).collect();
    for ls in &eq_leaves {
        for l in ls {
            if let Leaf::Der(x) = *l {
                der_used.insert(x);
            }
        }
    }
    let mut states: Vec<u32> = der_used
        .iter()
        .copied()
        .filter(|x| !red.rep.contains_key(&Leaf::Var(*x)) && !dummies.contains(x))
        .collect();
    states.sort();
    let state_set: HashSet<u32> = states.iter().copied().collect();

    // unknowns: derivatives of states not defined by an alias, and non-state variables
    let mut unknown_index: HashMap<Leaf, usize> = HashMap::new();
    let mut unknowns: Vec<Leaf> = Vec::new();
    let mut add = |l: Leaf, unknowns: &mut Vec<Leaf>| {
        unknown_index.entry(l).or_insert_with(|| {
            unknowns.push(l);
            unknowns.len() - 1
        });
    };
    for &x in &states {
        if !red.rep.contains_key(&Leaf::Der(x)) {
            add(Leaf::Der(x), &mut unknowns);
        }
    }
    for ls in &eq_leaves {
        for &l in ls {
            match l {
                Leaf::Var(v) if !state_set.contains(&v) => add(l, &mut unknowns),
                // the derivative of a dummy state is an algebraic unknown
                Leaf::Der(x) if !state_set.contains(&x) => add(l, &mut unknowns),
                _ => {}
            }
        }
    }
    // variables that appear nowhere and are not states are undetermined
    let mut undetermined: Vec<String> = Vec::new();
    let mut undetermined_vars: Vec<u32> = Vec::new();
    for (v, _) in inst.vars.iter().enumerate() {
        let v = v as u32;
        let l = Leaf::Var(v);
        if !red.rep.contains_key(&l) && !state_set.contains(&v) && !unknown_index.contains_key(&l) {
            undetermined.push(leaf_name(inst, l));
            undetermined_vars.push(v);
        }
    }

    let n_eq = red_eqs.len();
    let adj: Vec<Vec<usize>> = eq_leaves
        .iter()
        .map(|ls| {
            ls.iter()
                .filter_map(|l| unknown_index.get(l).copied())
                .collect()
        })
        .collect();
    let matching = max_matching(&adj, unknowns.len());
    let eq_name = |inst: &Instantiated, i: usize| {
        let (e, o) = red_eqs[i];
        let names = |l: Leaf| leaf_name(inst, l);
        let pr = kirchhoff_symbolic::Printer {
            pool: &inst.pool,
            name: &names,
        };
        format!(
            "{}: 0 = {}",
            inst.origin_name(&inst.equations[o].origin),
            pr.print(e)
        )
    };
    let unmatched_eqs: Vec<usize> = (0..n_eq)
        .filter(|&i| matching.eq_to_unknown[i].is_none())
        .collect();
    let unmatched_unknowns: Vec<usize> = (0..unknowns.len())
        .filter(|&u| matching.unknown_to_eq[u].is_none())
        .collect();
    if n_eq != unknowns.len() || !undetermined.is_empty() {
        let mut und = undetermined.clone();
        und.extend(
            unmatched_unknowns
                .iter()
                .map(|&u| leaf_name(inst, unknowns[u])),
        );
        let path = model_location(
            inst,
            red_eqs,
            &unmatched_eqs,
            &undetermined_vars,
            &unmatched_unknowns,
            &unknowns,
        );
        return Err(FlattenError::Unbalanced {
            path,
            equations: n_eq,
            unknowns: unknowns.len() + undetermined.len(),
            excess: unmatched_eqs.iter().map(|&i| eq_name(inst, i)).collect(),
            undetermined: und,
        });
    }
    if !unmatched_eqs.is_empty() {
        let path = model_location(
            inst,
            red_eqs,
            &unmatched_eqs,
            &undetermined_vars,
            &unmatched_unknowns,
            &unknowns,
        );
        return Err(FlattenError::Singular {
            path,
            equations: unmatched_eqs.iter().map(|&i| eq_name(inst, i)).collect(),
            variables: unmatched_unknowns.iter().map(|&u| leaf_name(inst, unknowns[u])).collect(),
            hint: "a rigid constraint ties states that cannot move independently (e.g. a mass forced both by a \
                   position source and a rigid link); insert a compliance (a spring or a volume) between the parts named above"
                .into(),
        });
    }

    // BLT: equation i depends on the equation that solves each of its other unknowns
    let mut g = DiGraph::<usize, ()>::with_capacity(n_eq, n_eq * 3);
    let nodes: Vec<_> = (0..n_eq).map(|i| g.add_node(i)).collect();
    for (i, a) in adj.iter().enumerate() {
        for &u in a {
            let j = matching.unknown_to_eq[u].expect("perfect matching");
            if j != i {
                g.add_edge(nodes[i], nodes[j], ());
            }
        }
    }
    let sccs = petgraph::algo::tarjan_scc(&g);

    let mut solved: HashMap<Leaf, ExprId> = HashMap::new();
    let mut algebraic: Vec<(Leaf, u32)> = Vec::new();
    let mut kept_eqs: Vec<usize> = Vec::new();
    let mut largest = 0;
    for scc in &sccs {
        largest = largest.max(scc.len());
        if scc.len() == 1 {
            let i = g[scc[0]];
            let u = unknowns[matching.eq_to_unknown[i].expect("matched")];
            let e = inst.pool.substitute(red_eqs[i].0, &solved);
            if let Some((c, r)) = inst.pool.linear_in(e, u) {
                // BLT order guarantees c holds no unknown of a later block; a coefficient
                // that can vanish (mode switches, signs) is left to the Newton solve
                if safe_divisor(&inst.pool, c) {
                    let nr = inst.pool.neg(r);
                    let val = inst.pool.div(nr, c);
                    solved.insert(u, val);
                    continue;
                }
            }
        }
        for &n in scc {
            let i = g[n];
            let u = unknowns[matching.eq_to_unknown[i].expect("matched")];
            let var = match u {
                Leaf::Var(v) => v,
                Leaf::Der(x) => {
                    // an implicit derivative becomes an algebraic variable `der(x)`
                    let name = format!("$der({})", inst.vars[x as usize].name);
                    let dim = inst.vars[x as usize]
                        .dim
                        .div(kirchhoff_components::Dimension::TIME);
                    inst.vars.push(crate::instantiate::VarInfo {
                        name,
                        dim,
                        owner: inst.vars[x as usize].owner,
                        kind: crate::instantiate::VarKind::Internal,
                        state_hint: false,
                        start: None,
                        start_param: None,
                        nominal: None,
                    });
                    let id = (inst.vars.len() - 1) as u32;
                    let leaf = inst.pool.var(id);
                    solved.insert(u, leaf);
                    id
                }
                _ => unreachable!("unknowns are variables or derivatives"),
            };
            algebraic.push((u, var));
            kept_eqs.push(i);
        }
    }
    let residuals = kept_eqs
        .iter()
        .map(|&i| inst.pool.substitute(red_eqs[i].0, &solved))
        .collect();
    Ok(Causal {
        states,
        algebraic,
        solved,
        residuals,
        blocks: sccs.len(),
        largest_block: largest,
    })
}

/// The JSON location of a structural problem: the component of the first
/// variable left undetermined, else of the first equation left over.
fn model_location(
    inst: &Instantiated,
    eqs: &[(ExprId, usize)],
    unmatched_eqs: &[usize],
    undetermined: &[u32],
    unmatched_unknowns: &[usize],
    unknowns: &[Leaf],
) -> String {
    use crate::instantiate::Origin;
    let var_owner = undetermined.first().copied().or_else(|| {
        unmatched_unknowns.first().and_then(|&u| match unknowns[u] {
            Leaf::Var(v) | Leaf::Der(v) => Some(v),
            _ => None,
        })
    });
    if let Some(v) = var_owner {
        if let Some(info) = inst.vars.get(v as usize) {
            return inst.components[info.owner].path.clone();
        }
    }
    if let Some(&i) = unmatched_eqs.first() {
        match &inst.equations[eqs[i].1].origin {
            Origin::Component(c) | Origin::FreeEnd(c, _) => {
                return inst.components[*c].path.clone()
            }
            Origin::Connection(p) => return p.clone(),
        }
    }
    "components".into()
}

/// A coefficient that cannot be zero by construction: no constant 0, no
/// branches or relations (whose other branch may vanish), no sign or abs.
fn safe_divisor(pool: &kirchhoff_symbolic::Pool, c: ExprId) -> bool {
    use kirchhoff_symbolic::{BinOp, Node, UnOp};
    if pool.as_const(c) == Some(0.0) {
        return false;
    }
    pool.topo_order(&[c]).into_iter().all(|n| {
        !matches!(
            pool.node(n),
            Node::IfElse(..)
                | Node::Rel(..)
                | Node::Un(UnOp::Sign | UnOp::Abs | UnOp::Not, _)
                | Node::Bin(BinOp::Min | BinOp::Max | BinOp::And | BinOp::Or, ..)
        )
    })
}

/// Index reduction by dummy derivatives (Pantelides' idea on the structure
/// the alias stage leaves): an equation that involves only states (no
/// derivative, no algebraic unknown) is a constraint among them — a rigid
/// link the alias stage could not absorb, such as a clutch's relative speed
/// `w_rel = w_b − w_a`. It is differentiated, `d/dt g = 0` joins the system,
/// and one of its states becomes a dummy: an algebraic unknown solved by the
/// original constraint, its derivative an algebraic unknown solved with the
/// differentiated one. Repeated until no such constraint is left (a position
/// constraint yields a velocity constraint, which yields an acceleration one).
/// Returns the dummy states.
fn reduce_index(
    inst: &mut Instantiated,
    red: &Reduced,
    equations: &mut Vec<(ExprId, usize)>,
) -> Result<HashSet<u32>, FlattenError> {
    use crate::instantiate::VarKind;
    let mut dummies: HashSet<u32> = HashSet::new();
    let mut done: HashSet<usize> = HashSet::new();
    for _round in 0..(4 * equations.len() + 8) {
        let mut der_used: HashSet<u32> = red
            .rep
            .keys()
            .filter_map(|l| if let Leaf::Der(x) = l { Some(*x) } else { None })
            .collect();
        let leaves: Vec<Vec<Leaf>> = equations
            .iter()
            .map(|(e, _)| inst.pool.leaves(*e))
            .collect();
        for ls in &leaves {
            der_used.extend(ls.iter().filter_map(|l| {
                if let Leaf::Der(x) = l {
                    Some(*x)
                } else {
                    None
                }
            }));
        }
        let is_state = |v: u32| {
            der_used.contains(&v) && !red.rep.contains_key(&Leaf::Var(v)) && !dummies.contains(&v)
        };
        let found = leaves.iter().enumerate().find(|(i, ls)| {
            !done.contains(i)
                && ls.iter().any(|l| matches!(l, Leaf::Var(_)))
                && ls.iter().all(|l| match l {
                    Leaf::Var(v) => is_state(*v),
                    Leaf::Der(_) => false,
                    _ => true,
                })
        });
        let Some((i, ls)) = found else {
            return Ok(dummies);
        };
        // the dummy: the least important state of the constraint
        let score = |v: u32| {
            let info = &inst.vars[v as usize];
            let k = match info.kind {
                VarKind::Internal if info.state_hint => 4,
                VarKind::Internal => 3,
                VarKind::Signal => 2,
                VarKind::Across => 1,
                VarKind::Through => 0,
            };
            (k, -(v as i64))
        };
        let d = ls
            .iter()
            .filter_map(|l| if let Leaf::Var(v) = l { Some(*v) } else { None })
            .min_by_key(|&v| score(v))
            .expect("a constraint has a state");
        dummies.insert(d);
        done.insert(i);
        let (g, origin) = equations[i];
        let dg = inst
            .pool
            .time_derivative(g)
            .expect("constraints hold no derivatives");
        let map: HashMap<Leaf, ExprId> = inst
            .pool
            .leaves(dg)
            .into_iter()
            .filter_map(|l| red.rep.get(&l).map(|&r| (l, r)))
            .collect();
        let dg = inst.pool.substitute(dg, &map);
        equations.push((dg, origin));
    }
    Err(FlattenError::Singular {
        path: "components".into(),
        equations: vec!["index reduction did not terminate".into()],
        variables: dummies
            .iter()
            .map(|&v| leaf_name(inst, Leaf::Var(v)))
            .collect(),
        hint: "the constraints among states keep producing new constraints; insert a compliance"
            .into(),
    })
}

pub struct Matching {
    pub eq_to_unknown: Vec<Option<usize>>,
    pub unknown_to_eq: Vec<Option<usize>>,
}

/// Maximum bipartite matching by augmenting paths (iterative DFS, so deep
/// chains such as long pipes do not overflow the stack).
pub fn max_matching(adj: &[Vec<usize>], n_unknowns: usize) -> Matching {
    let n = adj.len();
    let mut eq_to = vec![None; n];
    let mut un_to: Vec<Option<usize>> = vec![None; n_unknowns];
    // cheap greedy start
    for i in 0..n {
        for &u in &adj[i] {
            if un_to[u].is_none() {
                un_to[u] = Some(i);
                eq_to[i] = Some(u);
                break;
            }
        }
    }
    let mut visited = vec![usize::MAX; n_unknowns];
    for root in 0..n {
        if eq_to[root].is_some() {
            continue;
        }
        // stack of (equation, next adjacency index); parent links to flip the path
        let mut stack: Vec<(usize, usize)> = vec![(root, 0)];
        let mut via: Vec<usize> = Vec::new(); // unknown taken at each level
        let mut found = None;
        while let Some(&mut (i, ref mut k)) = stack.last_mut() {
            if *k >= adj[i].len() {
                stack.pop();
                via.pop();
                continue;
            }
            let u = adj[i][*k];
            *k += 1;
            if visited[u] == root {
                continue;
            }
            visited[u] = root;
            match un_to[u] {
                None => {
                    via.push(u);
                    found = Some(());
                    break;
                }
                Some(j) => {
                    via.push(u);
                    stack.push((j, 0));
                }
            }
        }
        if found.is_some() {
            for (level, &(i, _)) in stack.iter().enumerate() {
                let u = via[level];
                eq_to[i] = Some(u);
                un_to[u] = Some(i);
            }
        }
    }
    Matching {
        eq_to_unknown: eq_to,
        unknown_to_eq: un_to,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn augmenting_paths_find_a_perfect_matching_greedy_misses() {
        // e0: {u0, u1}, e1: {u0}: greedy gives e0–u0, then e1 must take u0 by re-routing e0 to u1
        let m = max_matching(&[vec![0, 1], vec![0]], 2);
        assert_eq!(m.eq_to_unknown, vec![Some(1), Some(0)]);
    }

    #[test]
    fn an_overdetermined_pair_leaves_one_equation_unmatched() {
        let m = max_matching(&[vec![0], vec![0]], 1);
        assert_eq!(m.eq_to_unknown.iter().filter(|x| x.is_none()).count(), 1);
    }
}
