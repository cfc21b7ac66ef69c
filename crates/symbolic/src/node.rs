//! The expression DAG and its constructors (with constant folding).

use std::collections::HashMap;

/// Handle of a node in a [`Pool`].
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug, PartialOrd, Ord)]
pub struct ExprId(pub u32);

/// Unary operators.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum UnOp {
    Neg,
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Exp,
    Log,
    Log10,
    Sqrt,
    Abs,
    /// sign(x): −1, 0 or +1.
    Sign,
    /// Logical not of a 0/1 value.
    Not,
    /// tanh, used by smooth (regularised) friction laws.
    Tanh,
}

/// Binary operators.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Min,
    Max,
    Atan2,
    And,
    Or,
}

/// Relations: 0/1 valued. Relations over states or time become zero-crossing
/// functions (their value is frozen between events, Modelica semantics).
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum RelOp {
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
}

impl RelOp {
    pub fn apply(self, a: f64, b: f64) -> bool {
        match self {
            RelOp::Lt => a < b,
            RelOp::Le => a <= b,
            RelOp::Gt => a > b,
            RelOp::Ge => a >= b,
            RelOp::Eq => a == b,
            RelOp::Ne => a != b,
        }
    }
}

/// A leaf of the DAG: what an expression ultimately depends on.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug, PartialOrd, Ord)]
pub enum Leaf {
    Var(u32),
    Der(u32),
    Param(u32),
    Time,
}

/// One node of the DAG.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Node {
    /// A constant, stored by its bit pattern so nodes can be hashed.
    Const(u64),
    Leaf(Leaf),
    Un(UnOp, ExprId),
    Bin(BinOp, ExprId, ExprId),
    Rel(RelOp, ExprId, ExprId),
    /// if cond (≠ 0) then a else b.
    IfElse(ExprId, ExprId, ExprId),
}

/// Hash maps keyed by nodes and node ids: foldhash with a fixed seed (the
/// interning and memo tables are lookups only, never iterated, and SipHash's
/// DoS resistance buys nothing here; it was two thirds of the flattening time
/// of a 150-state brake model).
pub(crate) type FastMap<K, V> = HashMap<K, V, foldhash::fast::FixedState>;
pub(crate) type FastSet<K> = std::collections::HashSet<K, foldhash::fast::FixedState>;

/// A 64-bit summary of the leaves below a node: bit `leaf_bit(l)` is set for
/// every leaf `l` in the subtree. A substitution skips every subtree whose
/// summary misses all the leaves it replaces, instead of rebuilding it.
///
/// Unknowns (variables and derivatives) take bits 0–47, parameters 48–62 and
/// time bit 63, so that the parameters of a long expression (one stiffness
/// per spring of a chain) never make its summary look as if it held an
/// unknown that is being substituted or differentiated (issue 18.13).
pub(crate) fn leaf_bit(l: Leaf) -> u64 {
    let (key, base, width): (u64, u64, u64) = match l {
        Leaf::Var(v) => (2 * u64::from(v), 0, 48),
        Leaf::Der(v) => (2 * u64::from(v) + 1, 0, 48),
        Leaf::Param(p) => (u64::from(p), 48, 15),
        Leaf::Time => return 1 << 63,
    };
    // Fibonacci hashing spreads consecutive ids; the top 32 bits of the
    // product scaled to the width pick the bit
    let h = key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 32;
    1u64 << (base + ((h * width) >> 32))
}

/// The summary bits of unknowns ([`leaf_bit`]).
const UNKNOWN_BITS: u64 = (1 << 48) - 1;

/// A hash-consed expression DAG.
#[derive(Default, Clone, Debug)]
pub struct Pool {
    nodes: Vec<Node>,
    /// Per node, the summary of the leaves below it (see [`leaf_bit`]).
    leaf_masks: Vec<u64>,
    index: FastMap<Node, ExprId>,
    /// Nodes entered by substitutions and derivatives ([`Pool::rebuilt`]).
    rebuilt: u64,
}

impl Pool {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// How many nodes substitutions and derivatives have entered since the
    /// pool was made: the symbolic work of flattening, counted the same on
    /// every machine, so that a test can assert how it scales with the
    /// model's size without timing anything (issue 18.13).
    pub fn rebuilt(&self) -> u64 {
        self.rebuilt
    }

    pub fn node(&self, e: ExprId) -> Node {
        self.nodes[e.0 as usize]
    }

    /// False when `e` certainly does not depend on the leaf of summary bit
    /// `bit` ([`leaf_bit`]); true when it may.
    pub(crate) fn may_depend(&self, e: ExprId, bit: u64) -> bool {
        self.leaf_masks[e.0 as usize] & bit != 0
    }

    /// The node's id if the pool holds it.
    pub(crate) fn lookup(&self, n: Node) -> Option<ExprId> {
        self.index.get(&n).copied()
    }

    fn intern(&mut self, n: Node) -> ExprId {
        if let Some(&id) = self.index.get(&n) {
            return id;
        }
        let id = ExprId(self.nodes.len() as u32);
        let m = |e: ExprId| self.leaf_masks[e.0 as usize];
        let mask = match n {
            Node::Const(_) => 0,
            Node::Leaf(l) => leaf_bit(l),
            Node::Un(_, a) => m(a),
            Node::Bin(_, a, b) | Node::Rel(_, a, b) => m(a) | m(b),
            Node::IfElse(c, a, b) => m(c) | m(a) | m(b),
        };
        self.nodes.push(n);
        self.leaf_masks.push(mask);
        self.index.insert(n, id);
        id
    }

    // ----- leaves and constants -----

    pub fn num(&mut self, v: f64) -> ExprId {
        // normalise −0 so that 0 and −0 share a node
        let v = if v == 0.0 { 0.0 } else { v };
        self.intern(Node::Const(v.to_bits()))
    }
    pub fn zero(&mut self) -> ExprId {
        self.num(0.0)
    }
    pub fn one(&mut self) -> ExprId {
        self.num(1.0)
    }
    pub fn leaf(&mut self, l: Leaf) -> ExprId {
        self.intern(Node::Leaf(l))
    }
    pub fn var(&mut self, v: u32) -> ExprId {
        self.leaf(Leaf::Var(v))
    }
    pub fn der(&mut self, v: u32) -> ExprId {
        self.leaf(Leaf::Der(v))
    }
    pub fn param(&mut self, p: u32) -> ExprId {
        self.leaf(Leaf::Param(p))
    }
    pub fn time(&mut self) -> ExprId {
        self.leaf(Leaf::Time)
    }

    /// The constant value of a node, if it is one.
    pub fn as_const(&self, e: ExprId) -> Option<f64> {
        match self.node(e) {
            Node::Const(b) => Some(f64::from_bits(b)),
            _ => None,
        }
    }
    fn is_const(&self, e: ExprId, v: f64) -> bool {
        self.as_const(e) == Some(v)
    }

    // ----- arithmetic with folding -----

    pub fn neg(&mut self, a: ExprId) -> ExprId {
        self.un(UnOp::Neg, a)
    }

    pub fn un(&mut self, op: UnOp, a: ExprId) -> ExprId {
        if let Some(x) = self.as_const(a) {
            return self.num(eval_un(op, x));
        }
        if op == UnOp::Neg {
            if let Node::Un(UnOp::Neg, inner) = self.node(a) {
                return inner;
            }
        }
        self.intern(Node::Un(op, a))
    }

    pub fn add(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.bin(BinOp::Add, a, b)
    }
    pub fn sub(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.bin(BinOp::Sub, a, b)
    }
    pub fn mul(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.bin(BinOp::Mul, a, b)
    }
    pub fn div(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.bin(BinOp::Div, a, b)
    }
    pub fn pow(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.bin(BinOp::Pow, a, b)
    }
    pub fn min(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.bin(BinOp::Min, a, b)
    }
    pub fn max(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.bin(BinOp::Max, a, b)
    }
    pub fn abs(&mut self, a: ExprId) -> ExprId {
        self.un(UnOp::Abs, a)
    }
    pub fn sign(&mut self, a: ExprId) -> ExprId {
        self.un(UnOp::Sign, a)
    }
    pub fn rel(&mut self, op: RelOp, a: ExprId, b: ExprId) -> ExprId {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            return self.num(op.apply(x, y) as u8 as f64);
        }
        self.intern(Node::Rel(op, a, b))
    }
    pub fn if_else(&mut self, c: ExprId, a: ExprId, b: ExprId) -> ExprId {
        if let Some(x) = self.as_const(c) {
            return if x != 0.0 { a } else { b };
        }
        if a == b {
            return a;
        }
        self.intern(Node::IfElse(c, a, b))
    }

    /// Sum of many terms (empty → 0).
    pub fn sum(&mut self, terms: &[ExprId]) -> ExprId {
        let mut acc = self.zero();
        for &t in terms {
            acc = self.add(acc, t);
        }
        acc
    }

    /// Sum of many terms as a balanced tree (empty → 0): neighbours are added
    /// pairwise, level by level. The additions of a level are independent, so
    /// compiled code overlaps them instead of waiting for each one in turn (a
    /// left fold of n terms is a chain of n dependent additions), and the
    /// derivative with respect to one term's leaf touches only the ⌈log₂ n⌉
    /// sums above it. Up to three terms this is the left fold of [`Pool::sum`].
    pub fn balanced_sum(&mut self, terms: &[ExprId]) -> ExprId {
        let mut level: Vec<ExprId> = terms.to_vec();
        if level.is_empty() {
            return self.zero();
        }
        while level.len() > 1 {
            let next = level
                .chunks(2)
                .map(|p| {
                    if p.len() == 2 {
                        self.add(p[0], p[1])
                    } else {
                        p[0]
                    }
                })
                .collect();
            level = next;
        }
        level[0]
    }

    pub fn bin(&mut self, op: BinOp, a: ExprId, b: ExprId) -> ExprId {
        use BinOp::*;
        let (ca, cb) = (self.as_const(a), self.as_const(b));
        if let (Some(x), Some(y)) = (ca, cb) {
            return self.num(eval_bin(op, x, y));
        }
        match op {
            Add => {
                if ca == Some(0.0) {
                    return b;
                }
                if cb == Some(0.0) {
                    return a;
                }
                // a + (−b) → a − b
                if let Node::Un(UnOp::Neg, nb) = self.node(b) {
                    return self.sub(a, nb);
                }
                if let Node::Un(UnOp::Neg, na) = self.node(a) {
                    return self.sub(b, na);
                }
            }
            Sub => {
                if cb == Some(0.0) {
                    return a;
                }
                if ca == Some(0.0) {
                    return self.neg(b);
                }
                if a == b {
                    return self.zero();
                }
                if let Node::Un(UnOp::Neg, nb) = self.node(b) {
                    return self.add(a, nb);
                }
            }
            Mul => {
                if ca == Some(0.0) || cb == Some(0.0) {
                    return self.zero();
                }
                if ca == Some(1.0) {
                    return b;
                }
                if cb == Some(1.0) {
                    return a;
                }
                if ca == Some(-1.0) {
                    return self.neg(b);
                }
                if cb == Some(-1.0) {
                    return self.neg(a);
                }
                // pull negations out so that −x·y and x·(−y) share a node
                if let Node::Un(UnOp::Neg, na) = self.node(a) {
                    let m = self.mul(na, b);
                    return self.neg(m);
                }
                if let Node::Un(UnOp::Neg, nb) = self.node(b) {
                    let m = self.mul(a, nb);
                    return self.neg(m);
                }
                // constants first
                if cb.is_some() {
                    return self.mul(b, a);
                }
            }
            Div => {
                if ca == Some(0.0) {
                    return self.zero();
                }
                if cb == Some(1.0) {
                    return a;
                }
                if cb == Some(-1.0) {
                    return self.neg(a);
                }
                if a == b {
                    return self.one();
                }
                if let Node::Un(UnOp::Neg, na) = self.node(a) {
                    let d = self.div(na, b);
                    return self.neg(d);
                }
            }
            Pow => {
                if cb == Some(0.0) {
                    return self.one();
                }
                if cb == Some(1.0) {
                    return a;
                }
            }
            Min | Max if a == b => return a,
            _ => {}
        }
        // canonical operand order for commutative operators improves sharing
        let (a, b) =
            if matches!(op, Add | Mul | Min | Max | And | Or) && a > b && !self.is_const(a, 0.0) {
                if op == Mul && ca.is_some() {
                    (a, b)
                } else {
                    (b, a)
                }
            } else {
                (a, b)
            };
        self.intern(Node::Bin(op, a, b))
    }

    /// Replace leaves according to `map` (leaves not in the map stay).
    pub fn substitute(&mut self, e: ExprId, map: &HashMap<Leaf, ExprId>) -> ExprId {
        self.substitute_all(&[e], map)[0]
    }

    /// Substitute several roots sharing one memo.
    pub fn substitute_all(&mut self, es: &[ExprId], map: &HashMap<Leaf, ExprId>) -> Vec<ExprId> {
        let mut memo = FastMap::default();
        // the summary of the replaced leaves; a large map saturates it after a
        // few hundred keys, so stop there (folding all keys of a map with 10⁵
        // entries on every call made flattening quadratic)
        // (once the unknowns' bits are full, the parameters' and time's are
        // taken as full too: an over-estimate only walks a little more)
        let mut wanted = 0u64;
        for &l in map.keys() {
            wanted |= leaf_bit(l);
            if wanted & UNKNOWN_BITS == UNKNOWN_BITS {
                wanted = u64::MAX;
                break;
            }
        }
        es.iter()
            .map(|&e| self.subst_memo(e, map, wanted, &mut memo))
            .collect()
    }

    fn subst_memo(
        &mut self,
        e: ExprId,
        map: &HashMap<Leaf, ExprId>,
        wanted: u64,
        memo: &mut FastMap<ExprId, ExprId>,
    ) -> ExprId {
        // a node is rebuilt only when a leaf of the map may lie below it; leaves
        // are looked up, everything else stays as it is
        let done = |p: &Pool, e: ExprId| -> Option<ExprId> {
            if p.leaf_masks[e.0 as usize] & wanted == 0 {
                return Some(e);
            }
            match p.node(e) {
                Node::Const(_) => Some(e),
                Node::Leaf(l) => Some(map.get(&l).copied().unwrap_or(e)),
                _ => None,
            }
        };
        self.rebuild(e, memo, Pool::children, done, |p, e, c| match p.node(e) {
            Node::Un(op, _) => p.un(op, c[0]),
            Node::Bin(op, ..) => p.bin(op, c[0], c[1]),
            Node::Rel(op, ..) => p.rel(op, c[0], c[1]),
            Node::IfElse(..) => p.if_else(c[0], c[1], c[2]),
            Node::Const(_) | Node::Leaf(_) => unreachable!("leaves are `done`"),
        })
    }

    /// Rebuild the DAG below `root` bottom-up, each node once (`memo`), with an
    /// explicit stack instead of recursion, so that the depth of an expression
    /// (a left fold of 10⁵ terms) is bounded by memory and not by the thread's
    /// stack (issue 18.10: a modal pipe of 10⁵ modes overflowed it).
    ///
    /// `kids(e)` lists the operands that are rebuilt (in order); `done(e)`
    /// gives the result of a node that is not entered (a leaf, or a subtree
    /// the rebuild leaves alone); `combine(e, results)` builds a node's result
    /// from its operands' results. Operands are finished left to right before
    /// their parent, the order of the recursive formulation, so nodes are
    /// created in the same order (operand order of commutative operators
    /// follows node ids, so this keeps the expressions it builds identical).
    pub(crate) fn rebuild(
        &mut self,
        root: ExprId,
        memo: &mut FastMap<ExprId, ExprId>,
        kids: impl Fn(&Pool, ExprId) -> [Option<ExprId>; 3],
        done: impl Fn(&Pool, ExprId) -> Option<ExprId>,
        mut combine: impl FnMut(&mut Pool, ExprId, [ExprId; 3]) -> ExprId,
    ) -> ExprId {
        if let Some(r) = done(self, root) {
            return r;
        }
        if let Some(&r) = memo.get(&root) {
            return r;
        }
        let mut stack: Vec<(ExprId, bool)> = vec![(root, false)];
        while let Some((e, expanded)) = stack.pop() {
            if expanded {
                let mut res = [e; 3];
                for (k, c) in kids(self, e).into_iter().enumerate() {
                    if let Some(c) = c {
                        res[k] = match done(self, c) {
                            Some(r) => r,
                            None => memo[&c],
                        };
                    }
                }
                let r = combine(self, e, res);
                memo.insert(e, r);
                continue;
            }
            if memo.contains_key(&e) {
                continue;
            }
            self.rebuilt += 1;
            stack.push((e, true));
            for c in kids(self, e).into_iter().rev().flatten() {
                if done(self, c).is_none() && !memo.contains_key(&c) {
                    stack.push((c, false));
                }
            }
        }
        memo[&root]
    }

    /// Visit every node reachable from `roots` once, children before parents.
    /// The visited set is sized to the expression, not to the pool, so small
    /// queries on a large pool stay cheap.
    pub fn topo_order(&self, roots: &[ExprId]) -> Vec<ExprId> {
        let mut seen: FastSet<u32> = FastSet::default();
        let mut order = Vec::new();
        let mut stack: Vec<(ExprId, bool)> = roots.iter().rev().map(|&r| (r, false)).collect();
        while let Some((e, expanded)) = stack.pop() {
            if expanded {
                order.push(e);
                continue;
            }
            if !seen.insert(e.0) {
                continue;
            }
            stack.push((e, true));
            for c in self.children(e).into_iter().rev().flatten() {
                if !seen.contains(&c.0) {
                    stack.push((c, false));
                }
            }
        }
        order
    }

    pub fn children(&self, e: ExprId) -> [Option<ExprId>; 3] {
        match self.node(e) {
            Node::Const(_) | Node::Leaf(_) => [None, None, None],
            Node::Un(_, a) => [Some(a), None, None],
            Node::Bin(_, a, b) | Node::Rel(_, a, b) => [Some(a), Some(b), None],
            Node::IfElse(c, a, b) => [Some(c), Some(a), Some(b)],
        }
    }

    /// The distinct leaves an expression depends on, sorted.
    pub fn leaves(&self, e: ExprId) -> Vec<Leaf> {
        let mut out: Vec<Leaf> = self
            .topo_order(&[e])
            .into_iter()
            .filter_map(|n| match self.node(n) {
                Node::Leaf(l) => Some(l),
                _ => None,
            })
            .collect();
        out.sort();
        out.dedup();
        out
    }

    /// The relation nodes reachable from `roots` (candidates for zero crossings).
    pub fn relations(&self, roots: &[ExprId]) -> Vec<ExprId> {
        self.topo_order(roots)
            .into_iter()
            .filter(|&n| matches!(self.node(n), Node::Rel(..)))
            .collect()
    }

    /// Evaluate directly (slow path, for tests and one-off values).
    pub fn eval(&self, e: ExprId, leaf: &mut dyn FnMut(Leaf) -> f64) -> f64 {
        let order = self.topo_order(&[e]);
        let mut val: HashMap<ExprId, f64> = HashMap::with_capacity(order.len());
        for n in order {
            let v = match self.node(n) {
                Node::Const(b) => f64::from_bits(b),
                Node::Leaf(l) => leaf(l),
                Node::Un(op, a) => eval_un(op, val[&a]),
                Node::Bin(op, a, b) => eval_bin(op, val[&a], val[&b]),
                Node::Rel(op, a, b) => op.apply(val[&a], val[&b]) as u8 as f64,
                Node::IfElse(c, a, b) => {
                    if val[&c] != 0.0 {
                        val[&a]
                    } else {
                        val[&b]
                    }
                }
            };
            val.insert(n, v);
        }
        val[&e]
    }

    /// If `e` is linear in leaf `l` with a coefficient free of `l`, return
    /// (coefficient, remainder) with e = coefficient·l + remainder.
    pub fn linear_in(&mut self, e: ExprId, l: Leaf) -> Option<(ExprId, ExprId)> {
        let c = self.diff(e, l);
        if self.leaves(c).contains(&l) {
            return None;
        }
        let mut map = HashMap::new();
        let z = self.zero();
        map.insert(l, z);
        let r = self.substitute(e, &map);
        Some((c, r))
    }
}

pub(crate) fn eval_un(op: UnOp, x: f64) -> f64 {
    match op {
        UnOp::Neg => -x,
        UnOp::Sin => x.sin(),
        UnOp::Cos => x.cos(),
        UnOp::Tan => x.tan(),
        UnOp::Asin => x.asin(),
        UnOp::Acos => x.acos(),
        UnOp::Atan => x.atan(),
        UnOp::Exp => x.exp(),
        UnOp::Log => x.ln(),
        UnOp::Log10 => x.log10(),
        UnOp::Sqrt => x.sqrt(),
        UnOp::Abs => x.abs(),
        UnOp::Sign => {
            if x > 0.0 {
                1.0
            } else if x < 0.0 {
                -1.0
            } else {
                0.0
            }
        }
        UnOp::Not => (x == 0.0) as u8 as f64,
        UnOp::Tanh => x.tanh(),
    }
}

pub(crate) fn eval_bin(op: BinOp, a: f64, b: f64) -> f64 {
    match op {
        BinOp::Add => a + b,
        BinOp::Sub => a - b,
        BinOp::Mul => a * b,
        BinOp::Div => a / b,
        BinOp::Pow => {
            if b == 2.0 {
                a * a
            } else if b == b.trunc() && b.abs() < 32.0 {
                a.powi(b as i32)
            } else {
                a.powf(b)
            }
        }
        BinOp::Min => a.min(b),
        BinOp::Max => a.max(b),
        BinOp::Atan2 => a.atan2(b),
        BinOp::And => (a != 0.0 && b != 0.0) as u8 as f64,
        BinOp::Or => (a != 0.0 || b != 0.0) as u8 as f64,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_expressions_share_one_node() {
        let mut p = Pool::new();
        let x = p.var(0);
        let y = p.var(1);
        let a = p.add(x, y);
        let b = p.add(y, x);
        assert_eq!(a, b, "x+y and y+x are the same sum");
        let n = p.len();
        let _ = p.mul(a, b);
        let _ = p.mul(b, a);
        assert_eq!(p.len(), n + 1, "one product node for both orders");
    }

    #[test]
    fn constants_fold_as_nodes_are_built() {
        let mut p = Pool::new();
        let two = p.num(2.0);
        let three = p.num(3.0);
        let s = p.mul(two, three);
        assert_eq!(p.as_const(s), Some(6.0));
        let x = p.var(0);
        let z = p.zero();
        assert_eq!(p.mul(x, z), z, "x·0 = 0");
        assert_eq!(p.add(x, z), x, "x+0 = x");
        assert_eq!(p.sub(x, x), z, "x−x = 0");
    }

    #[test]
    fn linear_split_recovers_coefficient_and_remainder() {
        let mut p = Pool::new();
        let m = p.param(0);
        let dv = p.der(1);
        let f = p.var(2);
        let lhs = p.mul(m, dv);
        let e = p.sub(lhs, f);
        let (c, r) = p.linear_in(e, Leaf::Der(1)).unwrap();
        assert_eq!(c, m);
        let nf = p.neg(f);
        assert_eq!(r, nf);
        // nonlinear: der appears squared
        let sq = p.mul(dv, dv);
        assert!(p.linear_in(sq, Leaf::Der(1)).is_none());
    }
}
