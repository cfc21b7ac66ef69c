//! Issue 14: one expression language. What `kirchhoff equations` prints is
//! equation text a definition can hold: every raw equation of the shipped
//! models reads back with `parse_equation` and lowers to the very same
//! expression of the pool (hash-consed, so equal nodes are the same id) —
//! or, where the pool's folding orders a sum differently, to one that takes
//! the same value at random points.

use crate::common;

use std::collections::HashMap;

use kirchhoff::components::to_symbolic;
use kirchhoff::netlist::{parse_equation, DefEquation};
use kirchhoff::symbolic::{ExprId, Leaf};

/// A reproducible value in [0.5, 2] for a name, so that both sides see the same numbers.
fn value_of(name: &str) -> f64 {
    let h = name.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    });
    0.5 + 1.5 * ((h >> 11) as f64 / (1u64 << 53) as f64)
}

#[test]
fn issue14_printed_equations_of_every_shipped_model_read_back() {
    let (mut lines, mut same_node, mut same_value) = (0usize, 0usize, 0usize);
    for path in common::shipped_models() {
        let Ok((_, dae)) = kirchhoff::cli::load(&path) else {
            continue;
        };
        let mut pool = dae.pool.clone();
        let mut leaves: HashMap<String, ExprId> = HashMap::new();
        for (i, n) in dae.raw_var_names().iter().enumerate() {
            leaves.insert(n.clone(), pool.var(i as u32));
        }
        for (i, n) in dae.params.names.iter().enumerate() {
            leaves.insert(n.clone(), pool.param(i as u32));
        }
        leaves.insert("time".into(), pool.time());
        let printed = dae.printed_raw();
        for ((_, residual), line) in dae.raw_equations().iter().zip(&printed) {
            let (_, text) = line.split_once(": 0 = ").expect("`origin: 0 = residual`");
            // array elements (`p[3]`), discrete variables (`pre(mode)`) and `initial()`
            // are names of the flat model, not of the equation language
            if text.contains('[') || text.contains("pre(") || text.contains("initial()") {
                continue;
            }
            let eq = parse_equation(&format!("0 = {text}"))
                .unwrap_or_else(|e| panic!("{}: `{text}` does not read back: {e}", path.display()));
            let DefEquation::Eq { rhs, .. } = eq else {
                panic!("not an equation")
            };
            let id = to_symbolic(&mut pool, &rhs, &|n| leaves.get(n).copied())
                .unwrap_or_else(|e| panic!("{}: `{text}`: {e}", path.display()));
            lines += 1;
            if id == *residual {
                same_node += 1;
                continue;
            }
            let names: HashMap<Leaf, String> = pool
                .leaves(*residual)
                .into_iter()
                .chain(pool.leaves(id))
                .map(|l| {
                    let n = match l {
                        Leaf::Var(v) | Leaf::Der(v) => dae.raw_var_names()[v as usize].clone(),
                        Leaf::Param(p) => dae.params.names[p as usize].clone(),
                        Leaf::Time => "time".into(),
                    };
                    let n = if matches!(l, Leaf::Der(_)) {
                        format!("der({n})")
                    } else {
                        n
                    };
                    (l, n)
                })
                .collect();
            let mut at = |l: Leaf| value_of(&names[&l]);
            let (a, b) = (pool.eval(*residual, &mut at), pool.eval(id, &mut at));
            assert!(
                (a - b).abs() <= 1e-12 * (1.0 + a.abs()) || (a.is_nan() && b.is_nan()),
                "{}: `{text}` reads back as another expression ({a} against {b})",
                path.display()
            );
            same_value += 1;
        }
    }
    assert!(lines > 1000, "only {lines} equations read back");
    eprintln!("{lines} equations: {same_node} the same node, {same_value} the same value");
}
