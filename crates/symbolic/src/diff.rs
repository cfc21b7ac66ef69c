//! Symbolic differentiation.

use crate::node::{leaf_bit, BinOp, ExprId, FastMap, Leaf, Node, Pool, UnOp};

impl Pool {
    /// ∂e/∂l, simplified as it is built. Relations are piecewise constant, so
    /// their derivative is 0; `if_else` differentiates branch by branch; `min`
    /// and `max` pick the active branch's derivative.
    pub fn diff(&mut self, e: ExprId, l: Leaf) -> ExprId {
        let mut memo = FastMap::default();
        let bit = leaf_bit(l);
        // a subtree whose leaf summary misses l does not depend on l, so its
        // derivative is 0 and it is not walked (a Jacobian entry of a long
        // balanced sum costs a path, not the sum). With finite constants the
        // rules below give exactly 0 there too; with an infinite or NaN
        // constant they gave 0·∞ = NaN (∂(∞·x)/∂z), which was wrong
        self.diff_where(e, l, &mut memo, |p, n| p.may_depend(n, bit))
    }

    /// The partial derivatives of `e` with respect to several leaves, one
    /// [`Partials::of`] at a time: the same expressions as [`Pool::diff`]
    /// (and built in the same order when called in the same order), at a
    /// cost linear in the nodes on a path from `e` to each leaf instead of in
    /// the nodes whose 64-bit leaf summary collides with it. Above about a
    /// hundred distinct leaves every summary is full, so `diff` walked the
    /// whole expression per leaf and a row of n leaves cost n² (issue 18.13:
    /// a modal pipe of 30 000 modes, a connection of 5000 ports). Here the
    /// parents of every node within `e` are listed once, and the ancestors of
    /// a leaf (found by walking up from it) are the only nodes its
    /// derivative enters.
    pub fn partials(&self, e: ExprId) -> Partials {
        let order = self.topo_order(&[e]);
        let pos: FastMap<ExprId, usize> = order.iter().enumerate().map(|(i, &n)| (n, i)).collect();
        // parents along the operands the derivative follows (not conditions of
        // `if_else`, not operands of relations)
        let mut parents: Vec<Vec<u32>> = vec![Vec::new(); order.len()];
        for (i, &n) in order.iter().enumerate() {
            for c in self.diff_operands(n).into_iter().flatten() {
                parents[pos[&c]].push(i as u32);
            }
        }
        Partials {
            root: e,
            mark: vec![0; order.len()],
            pos,
            parents,
            generation: 0,
        }
    }

    /// The operands a derivative is taken through: `if_else` differentiates
    /// its branches, not its condition; relations are piecewise constant.
    fn diff_operands(&self, e: ExprId) -> [Option<ExprId>; 3] {
        match self.node(e) {
            Node::IfElse(_, a, b) => [Some(a), Some(b), None],
            Node::Rel(..) => [None; 3],
            _ => self.children(e),
        }
    }

    /// ∂e/∂l over the nodes for which `depends` holds (every other subtree
    /// has derivative 0 and is not walked); iterative ([`Pool::rebuild`]).
    fn diff_where(
        &mut self,
        e: ExprId,
        l: Leaf,
        memo: &mut FastMap<ExprId, ExprId>,
        depends: impl Fn(&Pool, ExprId) -> bool,
    ) -> ExprId {
        let zero = self.zero();
        let one = self.one();
        let done = |p: &Pool, n: ExprId| -> Option<ExprId> {
            if !depends(p, n) {
                return Some(zero);
            }
            match p.node(n) {
                Node::Const(_) | Node::Rel(..) => Some(zero),
                Node::Leaf(x) => Some(if x == l { one } else { zero }),
                _ => None,
            }
        };
        self.rebuild(e, memo, Pool::diff_operands, done, |p, n, d| {
            match p.node(n) {
                Node::Un(op, a) => {
                    if p.as_const(d[0]) == Some(0.0) {
                        p.zero()
                    } else {
                        let outer = p.un_derivative(op, a, n);
                        p.mul(outer, d[0])
                    }
                }
                Node::Bin(op, a, b) => p.bin_derivative(op, a, b, n, d[0], d[1]),
                Node::IfElse(c, ..) => p.if_else(c, d[0], d[1]),
                Node::Const(_) | Node::Leaf(_) | Node::Rel(..) => unreachable!("leaves are `done`"),
            }
        })
    }

    /// d op(a) / da, given the node `e = op(a)` for reuse.
    fn un_derivative(&mut self, op: UnOp, a: ExprId, e: ExprId) -> ExprId {
        match op {
            UnOp::Neg => self.num(-1.0),
            UnOp::Sin => self.un(UnOp::Cos, a),
            UnOp::Cos => {
                let s = self.un(UnOp::Sin, a);
                self.neg(s)
            }
            UnOp::Tan => {
                // 1 + tan²
                let t2 = self.mul(e, e);
                let one = self.one();
                self.add(one, t2)
            }
            UnOp::Asin | UnOp::Acos => {
                // ±1/sqrt(1 − a²)
                let a2 = self.mul(a, a);
                let one = self.one();
                let r = self.sub(one, a2);
                let s = self.un(UnOp::Sqrt, r);
                let inv = self.div(one, s);
                if op == UnOp::Asin {
                    inv
                } else {
                    self.neg(inv)
                }
            }
            UnOp::Atan => {
                let a2 = self.mul(a, a);
                let one = self.one();
                let r = self.add(one, a2);
                self.div(one, r)
            }
            UnOp::Exp => e,
            UnOp::Log => {
                let one = self.one();
                self.div(one, a)
            }
            UnOp::Log10 => {
                let k = self.num(std::f64::consts::LN_10);
                let ka = self.mul(k, a);
                let one = self.one();
                self.div(one, ka)
            }
            UnOp::Sqrt => {
                let two = self.num(2.0);
                let d = self.mul(two, e);
                let one = self.one();
                self.div(one, d)
            }
            UnOp::Abs => self.sign(a),
            UnOp::Sign | UnOp::Not => self.zero(),
            UnOp::Tanh => {
                let t2 = self.mul(e, e);
                let one = self.one();
                self.sub(one, t2)
            }
        }
    }

    fn bin_derivative(
        &mut self,
        op: BinOp,
        a: ExprId,
        b: ExprId,
        e: ExprId,
        da: ExprId,
        db: ExprId,
    ) -> ExprId {
        match op {
            BinOp::Add => self.add(da, db),
            BinOp::Sub => self.sub(da, db),
            BinOp::Mul => {
                let t1 = self.mul(da, b);
                let t2 = self.mul(a, db);
                self.add(t1, t2)
            }
            BinOp::Div => {
                // da/b − a·db/b²
                let t1 = self.div(da, b);
                if self.as_const(db) == Some(0.0) {
                    return t1;
                }
                let adb = self.mul(a, db);
                let b2 = self.mul(b, b);
                let t2 = self.div(adb, b2);
                self.sub(t1, t2)
            }
            BinOp::Pow => {
                if self.as_const(db) == Some(0.0) {
                    // b·a^(b−1)·da
                    if self.as_const(da) == Some(0.0) {
                        return self.zero();
                    }
                    let one = self.one();
                    let bm1 = self.sub(b, one);
                    let p = self.pow(a, bm1);
                    let bp = self.mul(b, p);
                    self.mul(bp, da)
                } else {
                    // a^b · (db·ln a + b·da/a)
                    let ln = self.un(UnOp::Log, a);
                    let t1 = self.mul(db, ln);
                    let bda = self.mul(b, da);
                    let t2 = self.div(bda, a);
                    let s = self.add(t1, t2);
                    self.mul(e, s)
                }
            }
            BinOp::Min | BinOp::Max => {
                let rel = if op == BinOp::Min {
                    crate::RelOp::Le
                } else {
                    crate::RelOp::Ge
                };
                let c = self.rel(rel, a, b);
                self.if_else(c, da, db)
            }
            BinOp::Atan2 => {
                // d atan2(a, b) = (b·da − a·db)/(a² + b²)
                let t1 = self.mul(b, da);
                let t2 = self.mul(a, db);
                let n = self.sub(t1, t2);
                let a2 = self.mul(a, a);
                let b2 = self.mul(b, b);
                let d = self.add(a2, b2);
                self.div(n, d)
            }
            BinOp::And | BinOp::Or => self.zero(),
        }
    }

    /// Total time derivative d/dt e = ∂e/∂t + Σ ∂e/∂x · der(x), for the index
    /// reduction of constraints and prescribed motions. Returns `None` when e
    /// already contains a derivative (higher derivatives are not represented).
    pub fn time_derivative(&mut self, e: ExprId) -> Option<ExprId> {
        let leaves = self.leaves(e);
        if leaves.iter().any(|l| matches!(l, Leaf::Der(_))) {
            return None;
        }
        let wrt: Vec<Leaf> = leaves
            .into_iter()
            .filter(|l| !matches!(l, Leaf::Param(_)))
            .collect();
        let mut partials = self.partials(e);
        let mut terms = Vec::with_capacity(wrt.len());
        for l in wrt {
            let d = partials.of(self, l);
            match l {
                Leaf::Var(v) => {
                    let dv = self.der(v);
                    terms.push(self.mul(d, dv));
                }
                _ => terms.push(d),
            }
        }
        Some(self.sum(&terms))
    }
}

/// The derivative structure of one expression ([`Pool::partials`]).
pub struct Partials {
    root: ExprId,
    pos: FastMap<ExprId, usize>,
    parents: Vec<Vec<u32>>,
    /// `mark[i] == generation`: node `i` of the expression is an ancestor of
    /// the leaf of the current call
    mark: Vec<u32>,
    generation: u32,
}

impl Partials {
    /// ∂e/∂l, equal to `pool.diff(e, l)`.
    pub fn of(&mut self, pool: &mut Pool, l: Leaf) -> ExprId {
        let Some(&start) = pool.lookup(Node::Leaf(l)).and_then(|id| self.pos.get(&id)) else {
            return pool.zero();
        };
        self.generation += 1;
        let g = self.generation;
        let mut up = vec![start];
        self.mark[start] = g;
        while let Some(x) = up.pop() {
            for &q in &self.parents[x] {
                if self.mark[q as usize] != g {
                    self.mark[q as usize] = g;
                    up.push(q as usize);
                }
            }
        }
        let mut memo = FastMap::default();
        let (pos, mark) = (&self.pos, &self.mark);
        pool.diff_where(self.root, l, &mut memo, |_, n| {
            pos.get(&n).is_some_and(|&i| mark[i] == g)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central finite difference of e in leaf l at the point given by `at`.
    fn fd(p: &Pool, e: ExprId, l: Leaf, at: &dyn Fn(Leaf) -> f64) -> f64 {
        let h = 1e-6;
        let mut plus = |x: Leaf| if x == l { at(x) + h } else { at(x) };
        let fp = p.eval(e, &mut plus);
        let mut minus = |x: Leaf| if x == l { at(x) - h } else { at(x) };
        let fm = p.eval(e, &mut minus);
        (fp - fm) / (2.0 * h)
    }

    /// Found by review (fifth session): the derivative with respect to a
    /// variable an expression does not contain is 0, even when the
    /// expression holds an infinite constant (the rules had given 0·∞ = NaN).
    #[test]
    fn issue6_a_subtree_without_the_variable_has_derivative_zero_even_with_infinite_constants() {
        let mut p = Pool::new();
        let (x, z) = (p.var(0), p.var(1));
        let inf = p.num(f64::INFINITY);
        let zero = p.zero();
        let inf_x = p.mul(inf, x);
        let x_over_0 = p.div(x, zero);
        let sum = p.add(inf_x, z);
        for (what, e, want) in [
            ("∞·x", inf_x, 0.0),
            ("x/0", x_over_0, 0.0),
            ("∞·x + z", sum, 1.0),
        ] {
            let d = p.diff(e, Leaf::Var(1));
            assert_eq!(p.as_const(d), Some(want), "∂({what})/∂z");
        }
    }

    #[test]
    fn derivatives_of_every_operator_match_finite_differences() {
        let mut p = Pool::new();
        let x = p.var(0);
        let y = p.var(1);
        let at = |l: Leaf| match l {
            Leaf::Var(0) => 0.37,
            Leaf::Var(1) => 1.9,
            _ => 0.0,
        };
        let mut exprs = Vec::new();
        for op in [
            UnOp::Neg,
            UnOp::Sin,
            UnOp::Cos,
            UnOp::Tan,
            UnOp::Asin,
            UnOp::Acos,
            UnOp::Atan,
            UnOp::Exp,
            UnOp::Log,
            UnOp::Log10,
            UnOp::Sqrt,
            UnOp::Abs,
            UnOp::Tanh,
        ] {
            let xy = p.mul(x, y);
            let arg = if matches!(op, UnOp::Asin | UnOp::Acos) {
                x
            } else {
                xy
            };
            exprs.push(p.un(op, arg));
        }
        for op in [
            BinOp::Add,
            BinOp::Sub,
            BinOp::Mul,
            BinOp::Div,
            BinOp::Pow,
            BinOp::Min,
            BinOp::Max,
            BinOp::Atan2,
        ] {
            exprs.push(p.bin(op, x, y));
        }
        let three = p.num(3.0);
        exprs.push(p.pow(y, three));
        let c = p.rel(crate::RelOp::Lt, x, y);
        let xx = p.mul(x, x);
        exprs.push(p.if_else(c, xx, y));
        for e in exprs {
            for l in [Leaf::Var(0), Leaf::Var(1)] {
                let d = p.diff(e, l);
                let exact = p.eval(d, &mut |l| at(l));
                let approx = fd(&p, e, l, &at);
                assert!(
                    (exact - approx).abs() <= 1e-6 * (1.0 + approx.abs()),
                    "d/d{l:?} of {:?}: symbolic {exact} vs finite difference {approx}",
                    p.node(e)
                );
            }
        }
    }

    #[test]
    fn time_derivative_of_a_prescribed_motion() {
        // x(t) = A·sin(ω t): dx/dt = A ω cos(ω t)
        let mut p = Pool::new();
        let a = p.num(0.2);
        let w = p.num(3.0);
        let t = p.time();
        let wt = p.mul(w, t);
        let s = p.un(UnOp::Sin, wt);
        let x = p.mul(a, s);
        let dx = p.time_derivative(x).unwrap();
        let v = p.eval(dx, &mut |_| 0.5);
        assert!((v - 0.2 * 3.0 * (1.5f64).cos()).abs() < 1e-14);
    }
}
