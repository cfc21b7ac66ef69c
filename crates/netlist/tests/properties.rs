//! Property tests of the unit parser and the expression parser.
//!
//! Each property is an algebraic law the parsers must obey for every input
//! (prefix scaling, dimension algebra, number round trips, print/parse round
//! trips, agreement with an independent evaluator), or the robustness
//! promise that no input string makes them panic. `proptest` shrinks any
//! counter-example to a minimal one.

use kirchhoff_netlist::units::{parse_quantity, parse_unit, Dimension};
use kirchhoff_netlist::{parse_expr, BinOp, DimOrAny, Func};
use proptest::prelude::*;

/// Relative closeness for values computed through differently ordered
/// products (each product rounds once, so a few ulps).
fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 8.0 * f64::EPSILON * a.abs().max(b.abs())
}

/// Units that accept an SI prefix, with their SI factor and dimension
/// (from the unit table in units.rs, restated here as the specification).
const PREFIXABLE: &[(&str, f64, Dimension)] = &[
    ("m", 1.0, Dimension::LENGTH),
    ("g", 1e-3, Dimension::MASS),
    ("s", 1.0, Dimension::TIME),
    ("N", 1.0, Dimension::FORCE),
    ("Pa", 1.0, Dimension::PRESSURE),
    ("bar", 1e5, Dimension::PRESSURE),
    ("L", 1e-3, Dimension::VOLUME),
    ("Hz", 1.0, Dimension::FREQUENCY),
    ("W", 1.0, Dimension::POWER),
    ("J", 1.0, Dimension::ENERGY),
    ("K", 1.0, Dimension::TEMPERATURE),
    ("St", 1e-4, Dimension::KINEMATIC_VISCOSITY),
];

/// SI prefixes and their factors.
const PREFIXES: &[(&str, f64)] = &[
    ("p", 1e-12),
    ("n", 1e-9),
    ("u", 1e-6),
    ("µ", 1e-6),
    ("m", 1e-3),
    ("c", 1e-2),
    ("d", 1e-1),
    ("k", 1e3),
    ("M", 1e6),
    ("G", 1e9),
];

/// Unit expressions (simple and compound) used as operands of products.
const UNITS: &[&str] = &[
    "m", "mm", "kg", "g", "s", "ms", "min", "h", "N", "kN", "Pa", "bar", "MPa", "L", "mL", "Hz",
    "rad", "deg", "rev", "rpm", "W", "J", "K", "cSt", "in", "ft", "lb", "lbm", "psi", "N/m",
    "N*s/m", "kg*m^2", "m^3/s", "mm^3/bar", "L/min", "1/s",
];

fn unit() -> impl Strategy<Value = &'static str> {
    proptest::sample::select(UNITS)
}

/// A finite number spanning many decades, either sign.
fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1e6..1e6f64,
        (-12i32..12, 1.0..10.0f64).prop_map(|(e, m)| m * 10f64.powi(e)),
        (-1000i64..1000).prop_map(|i| i as f64),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// `"{x} {p}{u}"` is `factor(p)` times `"{x} {u}"`, with the same dimension.
    #[test]
    fn prefix_scales_the_value(x in number(), u in proptest::sample::select(PREFIXABLE),
                               p in proptest::sample::select(PREFIXES)) {
        let (name, factor, dim) = u;
        let (plain, d0) = parse_quantity(&format!("{x} {name}")).expect("a plain unit parses");
        let (scaled, d1) = parse_quantity(&format!("{x} {}{name}", p.0)).expect("a prefixed unit parses");
        prop_assert_eq!(d0, dim, "`{}` has the tabulated dimension", name);
        prop_assert_eq!(d1, dim, "a prefix does not change the dimension");
        prop_assert!(close(plain, x * factor), "`{x} {name}` is x times the SI factor: {plain}");
        prop_assert!(close(scaled, p.1 * plain), "`{x} {}{name}` = {} × `{x} {name}`: {scaled} vs {plain}", p.0, p.1);
    }

    /// The number of a quantity is read back exactly as Rust printed it
    /// (shortest round-trip form, plain or scientific).
    #[test]
    fn printed_numbers_parse_back_exactly(x in proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL | proptest::num::f64::ZERO) {
        for text in [format!("{x}"), format!("{x:e}"), format!("{x:E}"), format!("{x:?}"), format!("{x} m")] {
            let (v, d) = parse_quantity(&text).expect("a printed finite number is a quantity");
            prop_assert_eq!(v.to_bits() == x.to_bits() || v == x, true, "`{}` reads back as {} (got {})", text, x, v);
            let expect = if text.ends_with(" m") { Dimension::LENGTH } else { Dimension::NONE };
            prop_assert_eq!(d, expect, "a bare number is dimensionless, `m` a length");
        }
    }

    /// Products and quotients of units multiply and divide both the SI
    /// factors and the dimensions; integer powers raise them.
    #[test]
    fn unit_algebra(a in unit(), b in unit(), n in -3i32..=3) {
        let (fa, da) = parse_unit(a).expect("listed unit");
        let (fb, db) = parse_unit(b).expect("listed unit");
        let (fp, dp) = parse_unit(&format!("({a})*({b})")).expect("a product of units parses");
        prop_assert_eq!(dp, da * db, "dimension of ({})*({}) is the product", a, b);
        prop_assert!(close(fp, fa * fb), "factor of ({a})*({b}): {fp} vs {}", fa * fb);
        let (fq, dq) = parse_unit(&format!("({a})/({b})")).expect("a quotient of units parses");
        prop_assert_eq!(dq, da / db, "dimension of ({})/({}) is the quotient", a, b);
        prop_assert!(close(fq, fa / fb), "factor of ({a})/({b}): {fq} vs {}", fa / fb);
        let (fn_, dn) = parse_unit(&format!("({a})^{n}")).expect("an integer power parses");
        prop_assert_eq!(dn, da.powi(n as i8), "dimension of ({})^{} multiplies exponents", a, n);
        prop_assert!(close(fn_, fa.powi(n)), "factor of ({a})^{n}: {fn_} vs {}", fa.powi(n));
        // a quotient is a product with the inverse
        let (fi, di) = parse_unit(&format!("({a})*({b})^-1")).expect("a negative power parses");
        prop_assert_eq!(di, dq, "a/b has the dimension of a*b^-1");
        prop_assert!(close(fi, fq), "a/b has the factor of a*b^-1");
    }

    /// No string makes the unit or quantity parser panic, and every error
    /// carries the offending text.
    #[test]
    fn unit_parser_never_panics(s in "\\PC{0,40}", t in "[0-9eE.+\\- ]{0,6}[a-zA-Zµμ%*/^()0-9²³ .-]{0,24}") {
        for text in [&s, &t] {
            if let Err(e) = parse_unit(text) {
                prop_assert!(text.contains(e.text().trim()), "the error names text from the input");
            }
            if let Err(e) = parse_quantity(text) {
                prop_assert!(text.contains(e.text().trim()), "the error names text from the input");
            }
        }
    }

    /// Any string over the expression alphabet: the parser returns (never
    /// panics); whatever parses prints to text that parses to the same tree,
    /// and evaluation and dimension inference return without panicking.
    #[test]
    fn expression_parser_never_panics(s in "[-+*/^()<>=!&|,. 0-9a-z_]{0,80}", u in "\\PC{0,40}") {
        for text in [&s, &u] {
            match parse_expr(text) {
                Ok(e) => {
                    let printed = e.to_string();
                    let again = parse_expr(&printed);
                    prop_assert!(again.is_ok(), "printed form `{}` of `{}` parses: {:?}", printed, text, again);
                    prop_assert_eq!(again.unwrap().to_string(), printed.clone(), "printing is a fixed point");
                    let _ = e.eval(&mut |_| Some(1.0));
                    let _ = e.infer_dim(&mut |_| Some(DimOrAny::Dim(Dimension::LENGTH)));
                }
                Err(err) => prop_assert!(err.offset <= text.chars().count(), "the error column lies within the text"),
            }
        }
    }

    /// Random trees: the parser's evaluation of the tree's fully
    /// parenthesised text, and of its `Display` form, equal an independent
    /// evaluation of the tree (bit for bit: the same IEEE operations).
    #[test]
    fn tree_evaluates_as_built(t in tree()) {
        let direct = reference(&t);
        let text = parenthesised(&t);
        let parsed = parse_expr(&text).map_err(|e| TestCaseError::fail(format!("`{text}`: {e}")))?;
        let v = parsed.eval(&mut lookup).expect("every name is known");
        prop_assert!(same(v, direct), "`{}` evaluates to {} (direct {})", text, v, direct);
        let shown = parsed.to_string();
        let reparsed = parse_expr(&shown).map_err(|e| TestCaseError::fail(format!("`{shown}`: {e}")))?;
        let w = reparsed.eval(&mut lookup).expect("every name is known");
        prop_assert!(same(w, direct), "printed `{}` evaluates to {} (direct {})", shown, w, direct);
    }

    /// Dimension inference of random products and quotients of named
    /// quantities follows the dimension algebra, and a sum of two different
    /// dimensions is refused.
    #[test]
    fn inferred_dimensions_follow_the_algebra(factors in proptest::collection::vec((any::<bool>(), 0usize..NAMED_DIMS.len()), 1..8)) {
        let mut text = String::from("1");
        let mut expect = Dimension::NONE;
        for (divide, i) in &factors {
            let (name, d) = NAMED_DIMS[*i];
            text.push_str(if *divide { " / " } else { " * " });
            text.push_str(name);
            expect = if *divide { expect / d } else { expect * d };
        }
        let e = parse_expr(&text).expect("a product of names parses");
        let got = e.infer_dim(&mut dim_of).expect("products have a dimension");
        if expect.is_none() {
            // a dimensionless product may also come back as "any"
            prop_assert!(matches!(got, DimOrAny::Dim(d) if d.is_none()) || got == DimOrAny::Any, "`{}` is dimensionless: {:?}", text, got);
        } else {
            prop_assert_eq!(got, DimOrAny::Dim(expect), "dimension of `{}`", text);
        }
        let (first, d0) = NAMED_DIMS[factors[0].1];
        let other = NAMED_DIMS.iter().find(|(_, d)| *d != d0).expect("the table has several dimensions");
        let sum = parse_expr(&format!("{first} + {}", other.0)).expect("a sum parses");
        prop_assert!(sum.infer_dim(&mut dim_of).is_err(), "{} + {} mixes dimensions", first, other.0);
    }
}

/// Names with fixed dimensions for the inference property.
const NAMED_DIMS: &[(&str, Dimension)] = &[
    ("len", Dimension::LENGTH),
    ("mass", Dimension::MASS),
    ("time", Dimension::TIME),
    ("force", Dimension::FORCE),
    ("press", Dimension::PRESSURE),
    ("area", Dimension::AREA),
    ("stiff", Dimension::STIFFNESS),
];

fn dim_of(name: &str) -> Option<DimOrAny> {
    NAMED_DIMS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, d)| DimOrAny::Dim(*d))
}

/// Values of the names a random tree may use.
fn lookup(name: &str) -> Option<f64> {
    match name {
        "a" => Some(1.5),
        "b" => Some(-2.25),
        "c" => Some(1e3),
        "node.x" => Some(0.125),
        _ => None,
    }
}

fn same(a: f64, b: f64) -> bool {
    (a.is_nan() && b.is_nan()) || a.to_bits() == b.to_bits() || a == b
}

/// The independent (test-side) expression tree.
#[derive(Clone, Debug)]
enum T {
    Num(f64),
    Name(&'static str),
    Neg(Box<T>),
    Not(Box<T>),
    Bin(BinOp, Box<T>, Box<T>),
    Call(Func, Vec<T>),
}

const OPS: &[BinOp] = &[
    BinOp::Add,
    BinOp::Sub,
    BinOp::Mul,
    BinOp::Div,
    BinOp::Pow,
    BinOp::Lt,
    BinOp::Le,
    BinOp::Gt,
    BinOp::Ge,
    BinOp::Eq,
    BinOp::Ne,
    BinOp::And,
    BinOp::Or,
];

fn tree() -> impl Strategy<Value = T> {
    let leaf = prop_oneof![
        (0u32..20).prop_map(|i| T::Num(f64::from(i))),
        (1e-3..1e3f64).prop_map(T::Num),
        proptest::sample::select(&["a", "b", "c", "node.x"][..]).prop_map(T::Name),
    ];
    leaf.prop_recursive(6, 64, 4, |inner| {
        prop_oneof![
            inner.clone().prop_map(|t| T::Neg(Box::new(t))),
            inner.clone().prop_map(|t| T::Not(Box::new(t))),
            (proptest::sample::select(OPS), inner.clone(), inner.clone())
                .prop_map(|(op, a, b)| T::Bin(op, Box::new(a), Box::new(b))),
            (
                proptest::sample::select(&Func::ALL[..]),
                proptest::collection::vec(inner, 3)
            )
                .prop_map(|(f, mut args)| {
                    let n = match f {
                        Func::Atan2 | Func::Min | Func::Max => 2,
                        Func::If => 3,
                        _ => 1,
                    };
                    args.truncate(n);
                    T::Call(f, args)
                }),
        ]
    })
}

/// Fully parenthesised source text of a tree.
fn parenthesised(t: &T) -> String {
    match t {
        T::Num(v) => format!("{v:?}"),
        T::Name(n) => (*n).to_string(),
        T::Neg(a) => format!("(-{})", parenthesised(a)),
        T::Not(a) => format!("(!{})", parenthesised(a)),
        T::Bin(op, a, b) => format!(
            "({} {} {})",
            parenthesised(a),
            op.symbol(),
            parenthesised(b)
        ),
        T::Call(f, args) => {
            let a: Vec<String> = args.iter().map(parenthesised).collect();
            format!("{}({})", f.name(), a.join(", "))
        }
    }
}

fn truth(v: f64) -> f64 {
    if v != 0.0 {
        1.0
    } else {
        0.0
    }
}

/// Direct evaluation of a tree with the language's documented semantics:
/// IEEE arithmetic, relations and logic give 1 or 0, non-zero is true.
fn reference(t: &T) -> f64 {
    match t {
        T::Num(v) => *v,
        T::Name(n) => lookup(n).expect("known name"),
        T::Neg(a) => -reference(a),
        T::Not(a) => 1.0 - truth(reference(a)),
        T::Bin(op, a, b) => {
            let (x, y) = (reference(a), reference(b));
            let r = |c: bool| if c { 1.0 } else { 0.0 };
            match op {
                BinOp::Add => x + y,
                BinOp::Sub => x - y,
                BinOp::Mul => x * y,
                BinOp::Div => x / y,
                BinOp::Pow => x.powf(y),
                BinOp::Lt => r(x < y),
                BinOp::Le => r(x <= y),
                BinOp::Gt => r(x > y),
                BinOp::Ge => r(x >= y),
                BinOp::Eq => r(x == y),
                BinOp::Ne => r(x != y),
                BinOp::And => r(x != 0.0 && y != 0.0),
                BinOp::Or => r(x != 0.0 || y != 0.0),
            }
        }
        T::Call(f, args) => {
            let v: Vec<f64> = args.iter().map(reference).collect();
            match f {
                Func::Sin => v[0].sin(),
                Func::Cos => v[0].cos(),
                Func::Tan => v[0].tan(),
                Func::Asin => v[0].asin(),
                Func::Acos => v[0].acos(),
                Func::Atan => v[0].atan(),
                Func::Atan2 => v[0].atan2(v[1]),
                Func::Exp => v[0].exp(),
                Func::Log => v[0].ln(),
                Func::Log10 => v[0].log10(),
                Func::Sqrt => v[0].sqrt(),
                Func::Abs => v[0].abs(),
                Func::Sign => {
                    if v[0] > 0.0 {
                        1.0
                    } else if v[0] < 0.0 {
                        -1.0
                    } else {
                        0.0
                    }
                }
                Func::Min => v[0].min(v[1]),
                Func::Max => v[0].max(v[1]),
                Func::Tanh => v[0].tanh(),
                // not in `Func::ALL`: never generated
                Func::Der => f64::NAN,
                Func::If => {
                    if v[0] != 0.0 {
                        v[1]
                    } else {
                        v[2]
                    }
                }
            }
        }
    }
}

/// Pathological shapes a fuzzer with short inputs cannot reach: very long
/// flat chains and deep nesting must end in a value or an error, not a
/// stack overflow.
#[test]
fn long_flat_sum_does_not_overflow() {
    let chain = vec!["1"; 900].join(" + ");
    let e = parse_expr(&chain).expect("a flat sum of 900 terms parses");
    assert_eq!(
        e.eval(&mut |_| None).expect("constants only"),
        900.0,
        "the sum of 900 ones is 900"
    );
    for op in [" + ", " * ", " && ", " || ", " - ", " / "] {
        let chain = vec!["1"; 20_000].join(op);
        let err = parse_expr(&chain).expect_err("20000 chained operands exceed the height bound");
        assert!(
            err.message.contains("too long"),
            "the error says why: {}",
            err.message
        );
    }
    // chains inside parentheses inside chains add up to the bound too
    let inner = format!("({})", vec!["a"; 600].join(" + "));
    assert!(
        parse_expr(&vec![inner.as_str(); 600].join(" * ")).is_err(),
        "600 × 600 nested chain operands exceed the height bound"
    );
}

#[test]
fn deep_parentheses_are_refused() {
    let deep = format!("{}1{}", "(".repeat(100_000), ")".repeat(100_000));
    assert!(
        parse_expr(&deep).is_err(),
        "nesting beyond the depth limit is an error, not a stack overflow"
    );
}

#[test]
fn long_unary_and_power_chains_do_not_overflow() {
    let negs = format!("{}1", "-".repeat(100_000));
    let _ = parse_expr(&negs);
    let pows = vec!["1"; 100_000].join("^");
    let _ = parse_expr(&pows);
}
