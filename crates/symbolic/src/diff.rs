//! Symbolic differentiation.

use crate::node::{leaf_bit, BinOp, ExprId, FastMap, Leaf, Node, Pool, UnOp};

impl Pool {
    /// ∂e/∂l, simplified as it is built. Relations are piecewise constant, so
    /// their derivative is 0; `if_else` differentiates branch by branch; `min`
    /// and `max` pick the active branch's derivative.
    pub fn diff(&mut self, e: ExprId, l: Leaf) -> ExprId {
        let mut memo = FastMap::default();
        self.diff_memo(e, l, leaf_bit(l), &mut memo)
    }

    fn diff_memo(
        &mut self,
        e: ExprId,
        l: Leaf,
        bit: u64,
        memo: &mut FastMap<ExprId, ExprId>,
    ) -> ExprId {
        // a subtree whose leaf summary misses l does not depend on l, so its
        // derivative is 0 and it is not walked (a Jacobian entry of a long
        // balanced sum costs a path, not the sum). With finite constants the
        // rules below give exactly 0 there too; with an infinite or NaN
        // constant they gave 0·∞ = NaN (∂(∞·x)/∂z), which was wrong
        if !self.may_depend(e, bit) {
            return self.zero();
        }
        if let Some(&d) = memo.get(&e) {
            return d;
        }
        let d = match self.node(e) {
            Node::Const(_) | Node::Rel(..) => self.zero(),
            Node::Leaf(x) => {
                if x == l {
                    self.one()
                } else {
                    self.zero()
                }
            }
            Node::Un(op, a) => {
                let da = self.diff_memo(a, l, bit, memo);
                if self.as_const(da) == Some(0.0) {
                    self.zero()
                } else {
                    let outer = self.un_derivative(op, a, e);
                    self.mul(outer, da)
                }
            }
            Node::Bin(op, a, b) => {
                let da = self.diff_memo(a, l, bit, memo);
                let db = self.diff_memo(b, l, bit, memo);
                self.bin_derivative(op, a, b, e, da, db)
            }
            Node::IfElse(c, a, b) => {
                let da = self.diff_memo(a, l, bit, memo);
                let db = self.diff_memo(b, l, bit, memo);
                self.if_else(c, da, db)
            }
        };
        memo.insert(e, d);
        d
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
        let mut terms = Vec::new();
        for l in leaves {
            match l {
                Leaf::Der(_) => return None,
                Leaf::Param(_) => {}
                Leaf::Time => terms.push(self.diff(e, l)),
                Leaf::Var(v) => {
                    let d = self.diff(e, l);
                    let dv = self.der(v);
                    terms.push(self.mul(d, dv));
                }
            }
        }
        Some(self.sum(&terms))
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
