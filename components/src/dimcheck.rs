//! Dimension checking of equations as they stand in the symbolic pool: the
//! check a definition's equations get from their text, applied to what the
//! Rust components emit. Every equation's residual `lhs − rhs` is split
//! into its terms; each term must be dimensionally sound inside, and all
//! terms must have one dimension.

use kirchhoff_symbolic::{BinOp, ExprId, Leaf, Node, Pool, Printer, UnOp};

use crate::testing::Isolated;
use crate::{Component, Dimension};

/// A dimension with half-integer exponents, stored doubled: the square root
/// in `sqrt(2/ρ)` or `(dp² + c²)^0.25` is a whole dimension only once
/// multiplied out (an orifice's `q = cd·A·sqrt(2/ρ)·dp/(dp²+c²)^¼`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Dim2([i16; 4]);

impl Dim2 {
    const NONE: Dim2 = Dim2([0; 4]);
    fn of(d: Dimension) -> Dim2 {
        Dim2(d.0.map(|e| 2 * i16::from(e)))
    }
    fn mul(self, o: Dim2) -> Dim2 {
        Dim2([0, 1, 2, 3].map(|i| self.0[i] + o.0[i]))
    }
    fn div(self, o: Dim2) -> Dim2 {
        Dim2([0, 1, 2, 3].map(|i| self.0[i] - o.0[i]))
    }
    /// `self^n`, if the exponents stay multiples of 1/2.
    fn pow(self, n: f64) -> Option<Dim2> {
        let mut out = [0i16; 4];
        for (o, e) in out.iter_mut().zip(self.0) {
            let v = f64::from(e) * n;
            if (v - v.round()).abs() > 1e-9 || v.abs() > 1000.0 {
                return None;
            }
            *o = v.round() as i16;
        }
        Some(Dim2(out))
    }
    fn is_none(self) -> bool {
        self == Dim2::NONE
    }
}

impl std::fmt::Display for Dim2 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.0.iter().all(|e| e % 2 == 0) {
            write!(f, "{}", Dimension(self.0.map(|e| (e / 2) as i8)))
        } else {
            // half exponents: the square root of the doubled dimension
            write!(f, "({})^(1/2)", Dimension(self.0.map(|e| e as i8)))
        }
    }
}

/// A dimension, or a constant that adopts what its place needs (`Lit`), or
/// a leaf of no fixed dimension (a signal, `Any`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum D {
    Lit,
    Any,
    Dim(Dim2),
}

/// One dimensional inconsistency in a component's equations.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{type_name}: equation {index} `0 = {equation}`: {problem}")]
pub struct DimIssue {
    pub type_name: String,
    pub index: usize,
    pub equation: String,
    /// The offending term and both dimensions, in words.
    pub problem: String,
}

struct Ctx<'a> {
    pool: &'a Pool,
    var: &'a dyn Fn(u32) -> Option<Dimension>,
    param: &'a dyn Fn(u32) -> Option<Dimension>,
    print: &'a dyn Fn(ExprId) -> String,
}

fn unify(cx: &Ctx, what: &str, a: (D, ExprId), b: (D, ExprId)) -> Result<D, String> {
    Ok(match (a.0, b.0) {
        (D::Dim(x), D::Dim(y)) if x != y => {
            return Err(format!(
                "{what}: `{}` is in {x} but `{}` in {y}",
                (cx.print)(a.1),
                (cx.print)(b.1)
            ))
        }
        (D::Dim(x), _) | (_, D::Dim(x)) => D::Dim(x),
        (D::Any, _) | (_, D::Any) => D::Any,
        (D::Lit, D::Lit) => D::Lit,
    })
}

fn dimensionless(cx: &Ctx, what: &str, a: (D, ExprId)) -> Result<D, String> {
    match a.0 {
        D::Dim(x) if !x.is_none() => Err(format!(
            "the argument of {what} must be dimensionless, `{}` is in {x}",
            (cx.print)(a.1)
        )),
        D::Lit => Ok(D::Lit),
        _ => Ok(D::Dim(Dim2::NONE)),
    }
}

fn infer(cx: &Ctx, e: ExprId) -> Result<D, String> {
    let of = |x: ExprId| infer(cx, x).map(|d| (d, x));
    Ok(match cx.pool.node(e) {
        Node::Const(_) => D::Lit,
        Node::Leaf(Leaf::Var(v)) => (cx.var)(v).map_or(D::Any, |d| D::Dim(Dim2::of(d))),
        Node::Leaf(Leaf::Der(v)) => (cx.var)(v).map_or(D::Any, |d| {
            D::Dim(Dim2::of(d).div(Dim2::of(Dimension::TIME)))
        }),
        Node::Leaf(Leaf::Param(p)) => (cx.param)(p).map_or(D::Any, |d| D::Dim(Dim2::of(d))),
        Node::Leaf(Leaf::Time) => D::Dim(Dim2::of(Dimension::TIME)),
        Node::Un(op, a) => {
            let x = of(a)?;
            match op {
                UnOp::Neg | UnOp::Abs => x.0,
                UnOp::Sqrt => match x.0 {
                    D::Dim(d) => D::Dim(d.pow(0.5).ok_or_else(|| {
                        format!("sqrt of `{}` in {d} has quarter exponents", (cx.print)(a))
                    })?),
                    other => other,
                },
                UnOp::Sign | UnOp::Not => match x.0 {
                    D::Lit => D::Lit,
                    _ => D::Dim(Dim2::NONE),
                },
                other => dimensionless(cx, &format!("{other:?}").to_lowercase(), x)?,
            }
        }
        Node::Bin(op, a, b) => {
            let (x, y) = (of(a)?, of(b)?);
            match op {
                BinOp::Add | BinOp::Sub | BinOp::Min | BinOp::Max => {
                    unify(cx, &format!("{op:?}").to_lowercase(), x, y)?
                }
                BinOp::Mul | BinOp::Div => match (x.0, y.0) {
                    (D::Lit, z) if op == BinOp::Mul => z,
                    (z, D::Lit) => z,
                    (D::Lit, D::Dim(q)) => D::Dim(Dim2::NONE.div(q)),
                    (D::Any, _) | (_, D::Any) => D::Any,
                    (D::Dim(p), D::Dim(q)) if op == BinOp::Mul => D::Dim(p.mul(q)),
                    (D::Dim(p), D::Dim(q)) => D::Dim(p.div(q)),
                },
                BinOp::Pow => {
                    dimensionless(cx, "an exponent", y)?;
                    match x.0 {
                        D::Dim(d) if !d.is_none() => match cx.pool.node(b) {
                            Node::Const(bits) => {
                                let n = f64::from_bits(bits);
                                D::Dim(d.pow(n).ok_or_else(|| {
                                    format!("`{}`^{n} of {d} has quarter exponents", (cx.print)(a))
                                })?)
                            }
                            // a parameter exponent (a contact law's `n`, its stiffness
                            // in N/m^n given in SI): the dimension is not fixed, unchecked
                            _ => D::Any,
                        },
                        other => other,
                    }
                }
                BinOp::Atan2 => {
                    unify(cx, "atan2", x, y)?;
                    D::Dim(Dim2::NONE)
                }
                BinOp::And | BinOp::Or => D::Dim(Dim2::NONE),
            }
        }
        Node::Rel(_, a, b) => {
            unify(cx, "a comparison", of(a)?, of(b)?)?;
            D::Dim(Dim2::NONE)
        }
        Node::IfElse(c, a, b) => {
            infer(cx, c)?;
            unify(cx, "the branches of if", of(a)?, of(b)?)?
        }
    })
}

/// The terms of a sum (signs dropped).
fn terms(pool: &Pool, e: ExprId, out: &mut Vec<ExprId>) {
    match pool.node(e) {
        Node::Bin(BinOp::Add | BinOp::Sub, a, b) => {
            terms(pool, a, out);
            terms(pool, b, out);
        }
        Node::Un(UnOp::Neg, a) => terms(pool, a, out),
        _ => out.push(e),
    }
}

/// Check one residual; `Err` says which term and both dimensions.
fn check_residual(cx: &Ctx, r: ExprId) -> Result<(), String> {
    let mut ts = Vec::new();
    terms(cx.pool, r, &mut ts);
    let mut reference: Option<(ExprId, Dim2)> = None;
    for t in ts {
        let d = infer(cx, t).map_err(|why| format!("in the term `{}`: {why}", (cx.print)(t)))?;
        let D::Dim(d) = d else { continue };
        match reference {
            None => reference = Some((t, d)),
            Some((rt, rd)) if rd != d => {
                return Err(format!(
                    "the term `{}` has dimension {d} but `{}` has {rd}",
                    (cx.print)(t),
                    (cx.print)(rt)
                ))
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// Check every equation of an isolated instance.
///
/// The equations of the friction state machine that read its path variable
/// `sa` (Modelica's `PartialFriction`) are not checked: `sa` stands for a
/// force in one branch and an acceleration in another, and the equations
/// subtract forces from it — Modelica writes them over `sa·unitForce`,
/// `sa·unitAcceleration` and `f/unitForce` (all unit constants 1), which the
/// Rust elements leave out. Elsewhere `sa` adopts the dimension of its place.
pub fn check_isolated(type_name: &str, iso: &Isolated) -> Vec<DimIssue> {
    let is_sa = |v: u32| iso.var_names.get(v as usize).is_some_and(|n| n == "sa");
    let var = |v: u32| {
        if is_sa(v) {
            return None;
        }
        iso.var_dims.get(v as usize).copied().flatten()
    };
    let param = |p: u32| iso.param_dims.get(p as usize).copied().flatten();
    let print = |e: ExprId| iso.print(e);
    let cx = Ctx {
        pool: &iso.pool,
        var: &var,
        param: &param,
        print: &print,
    };
    iso.equations
        .iter()
        .enumerate()
        .filter(|(_, &r)| {
            !iso.pool
                .leaves(r)
                .iter()
                .any(|l| matches!(l, Leaf::Var(v) if is_sa(*v)))
        })
        .filter_map(|(i, &r)| {
            check_residual(&cx, r).err().map(|problem| DimIssue {
                type_name: type_name.to_string(),
                index: i,
                equation: iso.print(r),
                problem,
            })
        })
        .collect()
}

/// Check a component's equations (instantiated with every real parameter
/// symbolic, as for its reference page).
pub fn check_component(c: &dyn Component) -> Vec<DimIssue> {
    match Isolated::symbolic(c) {
        Ok(iso) => check_isolated(c.spec().type_name, &iso),
        Err(_) => Vec::new(),
    }
}

/// The printer of a pool with the leaf names of an isolated instance.
impl Isolated {
    pub fn print(&self, e: ExprId) -> String {
        let name = |l: Leaf| match l {
            Leaf::Var(i) => self.var_names[i as usize].clone(),
            Leaf::Der(i) => format!("der({})", self.var_names[i as usize]),
            Leaf::Param(i) => self.param_names[i as usize].clone(),
            Leaf::Time => "time".into(),
        };
        Printer {
            pool: &self.pool,
            name: &name,
        }
        .print(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The checker over the whole library: every equation of every
    /// built-in component (Rust and definition files) is dimensionally sound.
    #[test]
    fn issue14_every_library_equation_is_dimensionally_consistent() {
        let mut issues = Vec::new();
        let mut checked = 0;
        for c in crate::registry() {
            checked += 1;
            issues.extend(check_component(*c));
        }
        assert!(checked > 50);
        let text: Vec<String> = issues.iter().map(|i| i.to_string()).collect();
        assert!(text.is_empty(), "{}", text.join("\n"));
    }

    /// A seeded error is caught, naming the term and both dimensions.
    #[test]
    fn a_seeded_error_in_a_rust_component_is_caught() {
        struct Bad;
        static SPEC: crate::ComponentSpec = crate::ComponentSpec {
            type_name: "test.Bad",
            summary: "",
            doc: "",
            ports: &[crate::port("a", crate::TRANS, "")],
            params: &[crate::real("k", Dimension::STIFFNESS, crate::Required, "")],
            vars: &[],
        };
        impl Component for Bad {
            fn spec(&self) -> &'static crate::ComponentSpec {
                &SPEC
            }
            fn equations(&self, s: &mut crate::Scope) -> Result<(), crate::ComponentError> {
                // k·x² is not a force
                s.eq(s.through("a"), s.p("k") * s.across("a") * s.across("a"));
                Ok(())
            }
        }
        let issues = check_component(&Bad);
        assert_eq!(issues.len(), 1);
        let msg = issues[0].to_string();
        assert!(
            msg.contains("the term `a.x*k*a.x` has dimension N*m but `a.f` has N"),
            "{msg}"
        );
    }
}
