//! Netlist expressions (the language of `=expressions` and of definition
//! equations) to nodes of the symbolic pool: one operation of the core per
//! operator or function of the language.

use kirchhoff_netlist::expr::{BinOp as NBin, Expr, Func};
use kirchhoff_symbolic::{BinOp, ExprId, Pool, RelOp, UnOp};

/// Why an expression could not be lowered.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LowerError {
    /// A name the caller's resolver does not know.
    #[error("unknown name `{0}`")]
    UnknownName(String),
    /// `der()` of an expression that already holds a derivative.
    #[error("`der({0})` differentiates an expression that already holds a derivative")]
    NestedDerivative(String),
}

/// Convert a netlist expression to a symbolic one; `resolve` maps names to
/// leaves (or to whole expressions). `der(e)` is the total time derivative
/// of `e` (the pool's [`Pool::time_derivative`]).
pub fn to_symbolic(
    pool: &mut Pool,
    e: &Expr,
    resolve: &dyn Fn(&str) -> Option<ExprId>,
) -> Result<ExprId, LowerError> {
    Ok(match e {
        Expr::Num(v) => pool.num(*v),
        Expr::Ident(n) => resolve(n).ok_or_else(|| LowerError::UnknownName(n.clone()))?,
        Expr::Neg(a) => {
            let a = to_symbolic(pool, a, resolve)?;
            pool.neg(a)
        }
        Expr::Not(a) => {
            let a = to_symbolic(pool, a, resolve)?;
            pool.un(UnOp::Not, a)
        }
        Expr::Bin(op, a, b) => {
            let a = to_symbolic(pool, a, resolve)?;
            let b = to_symbolic(pool, b, resolve)?;
            match op {
                NBin::Add => pool.add(a, b),
                NBin::Sub => pool.sub(a, b),
                NBin::Mul => pool.mul(a, b),
                NBin::Div => pool.div(a, b),
                NBin::Pow => pool.pow(a, b),
                NBin::And => pool.bin(BinOp::And, a, b),
                NBin::Or => pool.bin(BinOp::Or, a, b),
                NBin::Lt => pool.rel(RelOp::Lt, a, b),
                NBin::Le => pool.rel(RelOp::Le, a, b),
                NBin::Gt => pool.rel(RelOp::Gt, a, b),
                NBin::Ge => pool.rel(RelOp::Ge, a, b),
                NBin::Eq => pool.rel(RelOp::Eq, a, b),
                NBin::Ne => pool.rel(RelOp::Ne, a, b),
            }
        }
        Expr::Call(f, args) => {
            let mut a = Vec::with_capacity(args.len());
            for x in args {
                a.push(to_symbolic(pool, x, resolve)?);
            }
            let un = |pool: &mut Pool, op| pool.un(op, a[0]);
            match f {
                Func::Sin => un(pool, UnOp::Sin),
                Func::Cos => un(pool, UnOp::Cos),
                Func::Tan => un(pool, UnOp::Tan),
                Func::Asin => un(pool, UnOp::Asin),
                Func::Acos => un(pool, UnOp::Acos),
                Func::Atan => un(pool, UnOp::Atan),
                Func::Exp => un(pool, UnOp::Exp),
                Func::Log => un(pool, UnOp::Log),
                Func::Log10 => un(pool, UnOp::Log10),
                Func::Sqrt => un(pool, UnOp::Sqrt),
                Func::Abs => un(pool, UnOp::Abs),
                Func::Sign => un(pool, UnOp::Sign),
                Func::Tanh => un(pool, UnOp::Tanh),
                Func::Atan2 => pool.bin(BinOp::Atan2, a[0], a[1]),
                // `min`/`max` of more than two arguments fold left
                Func::Min => a[1..].iter().fold(a[0], |m, &x| pool.bin(BinOp::Min, m, x)),
                Func::Max => a[1..].iter().fold(a[0], |m, &x| pool.bin(BinOp::Max, m, x)),
                Func::If => pool.if_else(a[0], a[1], a[2]),
                Func::Der => pool
                    .time_derivative(a[0])
                    .ok_or_else(|| LowerError::NestedDerivative(args[0].to_string()))?,
            }
        }
    })
}
