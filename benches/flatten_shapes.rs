//! Flattening time by shape (issue 18.13): `cargo bench --bench flatten_shapes`.
//!
//! Each row loads and flattens a generated netlist (benches/shapes/netlists.rs)
//! at growing sizes n and prints the median wall time, the time per element
//! (spring, port or mode) and the growth exponent between consecutive sizes,
//! log(t₂/t₁)/log(n₂/n₁): 1 is linear, 2 quadratic. The shapes are a
//! chain of masses (every connection of 2–3 ports: the reference), one
//! connection of n + 1 ports, n parallel springs (two such connections), a
//! massless series of n springs, and a modal line of n modes.
//!
//! Arguments after `--`: `--quick` (smaller sizes, one run each).
//! This is a benchmark, not a test: nothing here asserts on time.

#[path = "shapes/netlists.rs"]
mod shapes;

use std::path::Path;
use std::time::{Duration, Instant};

use kirchhoff::flatten::flatten;
use kirchhoff::netlist::load_str;

type Shape = (
    &'static str,
    &'static str,
    fn(usize) -> String,
    &'static [usize],
);

const SHAPES: &[Shape] = &[
    (
        "chain of masses",
        "mass",
        shapes::chain,
        &[1000, 4000, 16000],
    ),
    ("one connection", "port", shapes::star, &[1000, 4000, 16000]),
    (
        "parallel springs",
        "spring",
        shapes::parallel,
        &[500, 2000, 8000],
    ),
    (
        "massless series",
        "spring",
        shapes::series,
        &[256, 512, 1024],
    ),
    ("modal line", "mode", shapes::modal, &[2000, 8000, 30000]),
];

/// Median of `runs` load + flatten times (fewer when one run exceeds 20 s).
fn time(json: &str, runs: usize) -> (Duration, usize) {
    let mut times = Vec::new();
    let mut states = 0;
    for _ in 0..runs {
        let t0 = Instant::now();
        let m = load_str(json, Path::new("generated.json")).expect("loads");
        let dae = flatten(&m).expect("flattens");
        times.push(t0.elapsed());
        states = dae.states.len();
        if t0.elapsed() > Duration::from_secs(20) {
            break;
        }
    }
    times.sort();
    (times[times.len() / 2], states)
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let runs = if quick { 1 } else { 3 };
    println!("| shape | n | states | load + flatten s | µs per element | exponent |");
    println!("|---|---|---|---|---|---|");
    for &(name, per, make, sizes) in SHAPES {
        let sizes: Vec<usize> = if quick {
            sizes.iter().map(|n| (n / 4).max(8)).collect()
        } else {
            sizes.to_vec()
        };
        let mut last: Option<(usize, f64)> = None;
        for n in sizes {
            let (t, states) = time(&make(n), runs);
            let s = t.as_secs_f64();
            let exponent = last.map_or("".to_string(), |(n0, s0)| {
                format!("{:.2}", (s / s0).ln() / (n as f64 / n0 as f64).ln())
            });
            println!(
                "| {name} | {n} | {states} | {s:.3} | {:.1} per {per} | {exponent} |",
                1e6 * s / n as f64
            );
            last = Some((n, s));
        }
    }
}
