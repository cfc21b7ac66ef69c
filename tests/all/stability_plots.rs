//! The root loci and stability maps on the brake model pages (docs/models/liette_caliper.md,
//! sinou_whirl.md, chevillot_70dof.md), each made again through the real binary on a smaller
//! grid than the page's. Every test checks that the plot file is written (a non-empty PNG)
//! and that the sweep's CSV bears out one physical statement the page makes about the figure.
//!
//! Frequencies are |λ|/2π, the convention of `modes` and of the pages; a real eigenvalue −σ
//! counts as σ/2π (liette's 1st mode, the caliper creeping on its pin drag).

use crate::common;

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use common::binary::kirchhoff;

/// liette's caliper on a standing disc: the rolling model has no static equilibrium.
const LIETTE: &str = "models/brakes/liette_caliper_static.json";
const SINOU: &str = "models/brakes/sinou_whirl.json";
const CHEVILLOT: &str = "models/brakes/chevillot_70dof.json";

/// One row of a sweep CSV: the swept values, then one mode.
#[derive(Debug)]
struct Row {
    values: Vec<f64>,
    re: f64,
    im: f64,
    stable: bool,
}

impl Row {
    fn hz(&self) -> f64 {
        self.re.hypot(self.im) / (2.0 * PI)
    }
    fn real(&self) -> bool {
        self.im == 0.0
    }
}

/// The rows of a sweep CSV (`<param>,[<param2>,]mode,freq_hz,damping_ratio,re,im,stable`).
fn read_sweep(path: &Path) -> Vec<Row> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let n = header.len() - 6;
    assert_eq!(
        header[n..],
        ["mode", "freq_hz", "damping_ratio", "re", "im", "stable"]
    );
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let num = |i: usize| f[i].parse::<f64>().unwrap_or_else(|e| panic!("`{l}`: {e}"));
            Row {
                values: (0..n).map(num).collect(),
                re: num(n + 3),
                im: num(n + 4),
                stable: f[n + 5] == "true",
            }
        })
        .collect()
}

/// The modes of the grid point with these parameter values.
fn at<'a>(rows: &'a [Row], values: &[f64]) -> Vec<&'a Row> {
    let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs());
    let modes: Vec<&Row> = rows
        .iter()
        .filter(|r| r.values.iter().zip(values).all(|(&a, &b)| same(a, b)))
        .collect();
    assert!(
        !modes.is_empty(),
        "no modes at {values:?}: the point failed"
    );
    modes
}

fn unstable<'a>(modes: &[&'a Row]) -> Vec<&'a Row> {
    modes.iter().copied().filter(|m| !m.stable).collect()
}

/// The least stable mode of a point.
fn worst<'a>(modes: &[&'a Row]) -> &'a Row {
    modes
        .iter()
        .copied()
        .max_by(|a, b| a.re.total_cmp(&b.re))
        .expect("a mode")
}

/// `kirchhoff sweep MODEL ARGS… --out NAME.csv --plot NAME.png` in a fresh directory:
/// exit 0, a PNG written, and the CSV's rows.
fn sweep(name: &str, model: &str, args: &[&str]) -> Vec<Row> {
    let dir: PathBuf = std::env::temp_dir().join(format!(
        "kirchhoff-stability-plots-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (csv, png) = (
        dir.join(format!("{name}.csv")),
        dir.join(format!("{name}.png")),
    );
    let model = common::workspace_path(model);
    let mut all = vec!["sweep", model.to_str().unwrap()];
    all.extend_from_slice(args);
    all.extend_from_slice(&[
        "--out",
        csv.to_str().unwrap(),
        "--plot",
        png.to_str().unwrap(),
    ]);
    let run = kirchhoff(&all);
    assert_eq!(run.code, 0, "kirchhoff {all:?} failed:\n{}", run.stderr);
    assert!(
        !run.stderr.contains("failed"),
        "every point must converge: {}",
        run.stderr
    );
    let bytes = std::fs::read(&png).unwrap_or_else(|e| panic!("{}: {e}", png.display()));
    assert!(
        bytes.len() > 1000 && bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
        "{} is not a PNG image ({} bytes)",
        png.display(),
        bytes.len()
    );
    let rows = read_sweep(&csv);
    let _ = std::fs::remove_dir_all(&dir);
    rows
}

/// liette's two modes below 30 Hz: (1st, the real caliper-creep eigenvalue; 2nd, the
/// oscillatory fluid-column mode), as |λ|/2π.
fn liette_modes(modes: &[&Row]) -> (f64, f64) {
    let one: Vec<f64> = modes
        .iter()
        .filter(|m| m.real() && m.hz() > 1.0)
        .map(|m| m.hz())
        .collect();
    let two: Vec<f64> = modes
        .iter()
        .filter(|m| !m.real() && m.hz() > 10.0)
        .map(|m| m.hz())
        .collect();
    assert!(
        one.len() == 1 && two.len() == 1,
        "expected one real and one oscillatory mode: {modes:?}"
    );
    (one[0], two[0])
}

const LIETTE_FLAGS: [&str; 5] = ["--from-time", "0.26", "--natural-freq", "--max-freq", "30"];

#[test]
fn liette_root_locus_in_caliper_stiffness_moves_the_first_mode_only() {
    let mut args = LIETTE_FLAGS.to_vec();
    args.extend(["--param", "k_calp=75e6:300e6:3"]);
    let rows = sweep("liette_k_calp", LIETTE, &args);
    let (soft, stiff) = (
        liette_modes(&at(&rows, &[75e6])),
        liette_modes(&at(&rows, &[300e6])),
    );
    // the caliper creeps on its pin drag against the outer pad and the caliper spring in series,
    // λ₁ ≈ −k_out/c_pin: a stiffer caliper shortens that time constant (page: 2.81 → 4.99 Hz)
    assert!(stiff.0 > 1.5 * soft.0, "mode 1: {soft:?} → {stiff:?}");
    // the fluid column barely involves the caliper, which the pin drag holds at 20 Hz
    assert!(
        (stiff.1 / soft.1 - 1.0).abs() < 0.01,
        "mode 2: {soft:?} → {stiff:?}"
    );
}

#[test]
fn liette_root_locus_in_hose_length_moves_the_second_mode_only() {
    let mut args = LIETTE_FLAGS.to_vec();
    args.extend(["--param", "L_hose=0.25:0.9:3"]);
    let rows = sweep("liette_L_hose", LIETTE, &args);
    let (short, long) = (
        liette_modes(&at(&rows, &[0.25])),
        liette_modes(&at(&rows, &[0.9])),
    );
    // mode 2 falls as the hose lengthens: more line compliance and more fluid mass (25 → 18.5 Hz)
    assert!(long.1 < 0.8 * short.1, "mode 2: {short:?} → {long:?}");
    // mode 1 is mechanical: the master cylinder holds the pressure, the hose is not in its path
    assert!(
        (long.0 / short.0 - 1.0).abs() < 0.01,
        "mode 1: {short:?} → {long:?}"
    );
}

#[test]
fn liette_stability_map_is_stable_everywhere() {
    let mut args = LIETTE_FLAGS.to_vec();
    args.extend([
        "--param",
        "k_calp=75e6:300e6:2",
        "--param",
        "L_hose=0.25:0.9:2",
    ]);
    let rows = sweep("liette_map", LIETTE, &args);
    // on a standing disc the brake is masses, springs, dampers and fluid resistance, compliance
    // and inertia held at a constant pressure: nothing feeds energy in, so no mode can go unstable
    for k in [75e6, 300e6] {
        for l in [0.25, 0.9] {
            let modes = at(&rows, &[k, l]);
            assert!(
                unstable(&modes).is_empty(),
                "k_calp {k}, L_hose {l}: {modes:?}"
            );
        }
    }
}

#[test]
fn sinou_root_locus_in_mu_couples_the_two_wobble_modes() {
    let rows = sweep(
        "sinou_mu",
        SINOU,
        &["--param", "mu=0:1:3", "--max-freq", "40"],
    );
    let band = |modes: Vec<&Row>| -> Vec<f64> {
        modes
            .iter()
            .filter(|m| (20.0..30.0).contains(&m.hz()))
            .map(|m| m.hz())
            .collect()
    };
    let free = at(&rows, &[0.0]);
    assert!(
        unstable(&free).is_empty(),
        "stable without friction: {free:?}"
    );
    let split = band(free);
    assert!(
        split.len() == 2 && (split[1] - split[0]).abs() > 3.0,
        "22.8 and 26.4 Hz apart at μ = 0: {split:?}"
    );
    // friction couples the θ- and ψ-plane wobbles: they draw together and one of them grows
    let full = at(&rows, &[1.0]);
    let growing = unstable(&full);
    assert!(
        growing.len() == 1 && (23.0..25.0).contains(&growing[0].hz()),
        "one whirl near 24 Hz at μ = 1: {growing:?}"
    );
    let near = band(full);
    assert!(
        near.len() == 2 && (near[1] - near[0]).abs() < 0.5,
        "the pair has closed up at μ = 1: {near:?}"
    );
}

#[test]
fn chevillot_root_locus_in_mu_is_stable_at_zero_and_has_five_instabilities_at_nominal() {
    let rows = sweep(
        "chevillot_mu",
        CHEVILLOT,
        &["--param", "mu=0:0.35:2", "--max-freq", "1000"],
    );
    let free = at(&rows, &[0.0]);
    assert!(
        unstable(&free).is_empty(),
        "modal damping alone: stable at μ = 0"
    );
    // at μ = 0.35 friction has coalesced five pairs of disc tilt/lateral modes (mode coupling)
    let mut f: Vec<f64> = unstable(&at(&rows, &[0.35]))
        .iter()
        .map(|m| m.hz())
        .collect();
    f.sort_by(f64::total_cmp);
    let page = [269.5, 391.1, 581.3, 666.6, 977.7];
    assert!(
        f.len() == 5 && f.iter().zip(page).all(|(a, b)| (a - b).abs() < 1.0),
        "unstable at μ = 0.35: {f:?}, page {page:?}"
    );
}

#[test]
fn chevillot_mu_zeta_map_more_modal_damping_delays_the_onset() {
    let rows = sweep(
        "chevillot_mu_zeta",
        CHEVILLOT,
        &[
            "--param",
            "mu=0:0.4:3",
            "--param",
            "zeta=0.01:0.1:2",
            "--max-freq",
            "1000",
        ],
    );
    for z in [0.01, 0.1] {
        assert!(
            unstable(&at(&rows, &[0.0, z])).is_empty(),
            "ζ = {z}: stable at μ = 0"
        );
    }
    // the coupling must outgrow the damping of both partners: onset 0.037 at ζ = 0.01, 0.453 at 0.1
    assert!(
        !unstable(&at(&rows, &[0.2, 0.01])).is_empty(),
        "ζ = 0.01 whirls at μ = 0.2"
    );
    for mu in [0.2, 0.4] {
        let modes = at(&rows, &[mu, 0.1]);
        assert!(
            unstable(&modes).is_empty(),
            "ζ = 0.1 is stable at μ = {mu}: {:?}",
            worst(&modes)
        );
    }
}

#[test]
fn chevillot_mu_pressure_map_the_whirl_stiffens_with_pressure() {
    let rows = sweep(
        "chevillot_mu_P",
        CHEVILLOT,
        &[
            "--param",
            "mu=0:0.35:2",
            "--param",
            "P=1e6:2e7:2",
            "--max-freq",
            "1000",
        ],
    );
    for p in [1e6, 2e7] {
        assert!(
            unstable(&at(&rows, &[0.0, p])).is_empty(),
            "P = {p}: stable at μ = 0"
        );
    }
    let (low, high) = (
        worst(&at(&rows, &[0.35, 1e6])),
        worst(&at(&rows, &[0.35, 2e7])),
    );
    assert!(
        !low.stable && !high.stable,
        "unstable at μ = 0.35: {low:?}, {high:?}"
    );
    // the cubic contact law's tangent stiffness grows with the compression: the leading whirl
    // is at 335 Hz at 1 MPa and 418 Hz at 20 MPa
    assert!(
        high.hz() > 1.15 * low.hz(),
        "whirl {} Hz at 1 MPa, {} Hz at 20 MPa",
        low.hz(),
        high.hz()
    );
}
