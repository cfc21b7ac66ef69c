//! Benchmark (not a test): CPU cost of each hydraulic line model on the
//! brake-line circuit of models/hydraulic/brake_line_*.json (a 100 bar ramp
//! through a 3 m line into a caliper volume) — the thesis chose its line
//! model by CPU time. `cargo bench --bench lines`.

use std::time::Instant;

use kirchhoff::sim::{load, SimRequest};

fn main() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/hydraulic");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("models/hydraulic")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("brake_line_"))
        })
        .collect();
    files.sort();
    println!("| model | states | steps | rhs evals | wall ms (median of 5) |");
    println!("|---|---:|---:|---:|---:|");
    for f in files {
        let (model, dae) = load(&f).expect("model loads");
        let request = SimRequest {
            outputs: Some(Vec::new()),
            ..SimRequest::default()
        };
        let s = request.resolve(&model, &dae).expect("setup");
        let mut times = Vec::new();
        let mut last = None;
        for _ in 0..5 {
            let t0 = Instant::now();
            let r = kirchhoff::sim::simulate_from(&dae, &s, None, None).expect("runs");
            times.push(t0.elapsed().as_secs_f64() * 1e3);
            last = Some(r);
        }
        times.sort_by(|a, b| a.total_cmp(b));
        let r = last.expect("ran");
        println!(
            "| {} | {} | {} | {} | {:.2} |",
            f.file_stem().unwrap().to_string_lossy(),
            dae.size(),
            r.stats.steps,
            r.stats.rhs_evals,
            times[2]
        );
    }
}
