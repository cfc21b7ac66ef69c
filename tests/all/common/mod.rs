//! Shared helpers of the validation tests.
//!
//! - [`tube`]: the csv-compare tube of the Modelica reference-results
//!   convention (tests/reference/msl/CONVENTIONS.md §6);
//! - [`Csv`]: a reader for reference and result CSVs;
//! - [`msl_reference_dir`]: the MSL reference results in tests/reference/msl;
//! - [`simulate_file`] / [`simulate_on_reference_grid`]: run a model file
//!   through the library API, the way `kirchhoff simulate` does;
//! - [`brake`]: modes at a transient's state and brake-torque statistics;
//! - [`binary`]: the real `kirchhoff` binary, run with a panic always a failure.

// Each test binary uses a different part of this module.
#![allow(dead_code)]

pub mod binary;
pub mod brake;

use std::path::{Path, PathBuf};

use kirchhoff::flatten::Dae;
use kirchhoff::netlist::Model;
use kirchhoff::sim::{load, SimRequest, SimResult};

/// Relative size of the tube (csv-compare's default and the MSL convention).
pub const TOL: f64 = 2e-3;
/// Floor of the tube's value base (csv-compare >= 2.1 "default nominal value").
pub const FLOOR: f64 = 1e-3;

/// The outcome of comparing one signal with its reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tube {
    /// Compared points (every point of the tested curve).
    pub points: usize,
    /// Points outside the tube (NaN counts as outside).
    pub outside: usize,
    /// Largest distance outside the tube, in units of `y_half` (0 when none is outside,
    /// infinite for NaN).
    pub worst: f64,
    /// Time of the worst point (NaN when none is outside).
    pub worst_time: f64,
    /// Largest `|y − y_ref(t)|` over the checked points in units of `y_half`, the
    /// reference interpolated at the tested time (its left limit at an event).
    /// Informational only (how close to the reference, not to the tube's edge); it is
    /// large next to jumps.
    pub max_dev: f64,
    /// Half-width of the tube in time.
    pub x_half: f64,
    /// Half-height of the tube in value.
    pub y_half: f64,
}

impl Tube {
    pub fn passed(&self) -> bool {
        self.outside == 0
    }
}

impl std::fmt::Display for Tube {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} of {} points outside, worst {:.3} Y (max |y - y_ref| = {:.3} Y; Y = {:.3e}, X = {:.3e} s",
            self.outside, self.points, self.worst, self.max_dev, self.y_half, self.x_half
        )?;
        if self.outside > 0 {
            write!(f, ", worst at t = {:.6} s", self.worst_time)?;
        }
        write!(f, ")")
    }
}

/// First index `i` with `a[i] >= x` (Python's `bisect_left`).
fn bisect_left(a: &[f64], x: f64) -> usize {
    a.partition_point(|&v| v < x)
}

/// First index `i` with `a[i] > x` (Python's `bisect_right`).
fn bisect_right(a: &[f64], x: f64) -> usize {
    a.partition_point(|&v| v <= x)
}

/// The csv-compare tube of `tube_compare.py`.
///
/// Half-width in time `X = tol·max(t_end − t_0, |t_0|)`, half-height
/// `Y = tol·max(range(y_ref), |min(y_ref)|, floor)`. A tested point passes when it
/// lies in `[min − Y, max + Y]` of the reference over `[t − X, t + X]`, the window's
/// ends interpolated linearly. Duplicated reference rows (events) are kept, so a
/// jump is a vertical segment of the tube. Points later than the reference's last
/// time (or earlier than its first) by more than X are not checked. NaN never passes.
pub fn tube(
    t_ref: &[f64],
    y_ref: &[f64],
    t_cmp: &[f64],
    y_cmp: &[f64],
    tol: f64,
    floor: f64,
) -> Tube {
    assert!(!t_ref.is_empty(), "empty reference");
    assert_eq!(
        t_ref.len(),
        y_ref.len(),
        "reference time and values differ in length"
    );
    assert_eq!(
        t_cmp.len(),
        y_cmp.len(),
        "tested time and values differ in length"
    );
    let (t_first, t_last) = (t_ref[0], t_ref[t_ref.len() - 1]);
    let span = (t_last - t_first).max(t_first.abs()).max(1e-12);
    let x_half = tol * span;
    let y_min = y_ref.iter().copied().fold(f64::INFINITY, f64::min);
    let y_max = y_ref.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let y_half = tol * (y_max - y_min).max(y_min.abs()).max(floor).max(1e-12);

    let interp = |t: f64| -> f64 {
        let i = bisect_left(t_ref, t);
        if i == 0 {
            return y_ref[0];
        }
        if i >= t_ref.len() {
            return y_ref[y_ref.len() - 1];
        }
        let (t0, t1) = (t_ref[i - 1], t_ref[i]);
        if t1 == t0 {
            return y_ref[i];
        }
        y_ref[i - 1] + (y_ref[i] - y_ref[i - 1]) * (t - t0) / (t1 - t0)
    };

    let mut result = Tube {
        points: y_cmp.len(),
        outside: 0,
        worst: 0.0,
        worst_time: f64::NAN,
        max_dev: 0.0,
        x_half,
        y_half,
    };
    for (&t, &y) in t_cmp.iter().zip(y_cmp) {
        if t < t_first - x_half || t > t_last + x_half {
            continue;
        }
        let dev = (y - interp(t)).abs() / y_half;
        if !dev.is_nan() {
            result.max_dev = result.max_dev.max(dev);
        }
        let (lo_t, hi_t) = (t - x_half, t + x_half);
        let (i0, i1) = (bisect_left(t_ref, lo_t), bisect_right(t_ref, hi_t));
        let ends = [interp(lo_t.max(t_first)), interp(hi_t.min(t_last))];
        let window = y_ref[i0..i1.max(i0)].iter().chain(&ends);
        let lo = window.clone().copied().fold(f64::INFINITY, f64::min) - y_half;
        let hi = window.copied().fold(f64::NEG_INFINITY, f64::max) + y_half;
        if y.is_nan() || y < lo || y > hi {
            result.outside += 1;
            let excess = if y.is_nan() {
                f64::INFINITY
            } else if y < lo {
                (lo - y) / y_half
            } else {
                (y - hi) / y_half
            };
            if excess > result.worst || result.worst_time.is_nan() {
                result.worst = result.worst.max(excess);
                result.worst_time = t;
            }
        }
    }
    result
}

/// A CSV of named columns: a header line (names may be quoted), then numbers.
#[derive(Clone, Debug)]
pub struct Csv {
    pub names: Vec<String>,
    pub columns: Vec<Vec<f64>>,
}

impl Csv {
    pub fn read(path: &Path) -> Result<Csv, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        Csv::parse(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    pub fn parse(text: &str) -> Result<Csv, String> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let (_, header) = lines.next().ok_or("empty file")?;
        let names: Vec<String> = header
            .split(',')
            .map(|h| h.trim().trim_matches('"').to_string())
            .collect();
        let mut columns = vec![Vec::new(); names.len()];
        for (n, line) in lines {
            let fields: Vec<&str> = line.split(',').collect();
            if fields.len() != names.len() {
                return Err(format!(
                    "line {}: {} fields, the header has {}",
                    n + 1,
                    fields.len(),
                    names.len()
                ));
            }
            for (c, f) in columns.iter_mut().zip(fields) {
                let v = f
                    .trim()
                    .parse::<f64>()
                    .map_err(|e| format!("line {}: `{f}`: {e}", n + 1))?;
                c.push(v);
            }
        }
        Ok(Csv { names, columns })
    }

    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }

    /// The `time` column.
    pub fn time(&self) -> &[f64] {
        self.column("time").expect("the CSV has no `time` column")
    }
}

/// The MSL reference results shipped with the repository (tests/reference/msl, BSD-3,
/// Modelica Association; see its README and LICENSE).
pub fn msl_reference_dir() -> PathBuf {
    let d = workspace_path("tests/reference/msl");
    assert!(
        d.is_dir(),
        "{} is missing: the MSL reference results are part of the repository",
        d.display()
    );
    d
}

/// A path relative to the workspace root.
pub fn workspace_path(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

/// Every file below `dir` (recursively) whose name ends in `extension`
/// (any file when `None`), sorted so that runs are reproducible.
pub fn files_below(dir: &Path, extension: Option<&str>) -> Vec<PathBuf> {
    fn walk(dir: &Path, extension: Option<&str>, out: &mut Vec<PathBuf>) {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, extension, out);
            } else if extension.is_none_or(|x| p.extension().is_some_and(|e| e == x)) {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, extension, &mut out);
    out
}

/// Whether a netlist file is a part (a super-component: it declares `ports`;
/// or a component definition: it has a `component`) rather than a model of its own.
pub fn is_part(path: &Path) -> bool {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    matches!(
        serde_json::from_str::<serde_json::Value>(&text),
        Ok(serde_json::Value::Object(o)) if o.contains_key("ports") || o.contains_key("component")
    )
}

/// The shipped models: every netlist under models/ that is not a part.
pub fn shipped_models() -> Vec<PathBuf> {
    files_below(&workspace_path("models"), Some("json"))
        .into_iter()
        .filter(|p| !is_part(p))
        .collect()
}

/// Simulate a model file as `kirchhoff simulate` does: the model's experiment,
/// with `t_end` / `output_interval` / `vars` overriding it when given. Errors come
/// back as the library's message (settings named as `SimRequest` fields).
pub fn simulate_file(
    model: &Path,
    t_end: Option<f64>,
    output_interval: Option<f64>,
    vars: Option<&[&str]>,
) -> Result<SimResult, String> {
    let (m, dae) = load(model).map_err(|e| e.to_string())?;
    simulate_loaded(&m, &dae, t_end, output_interval, vars)
}

/// [`simulate_file`] for a model already loaded and flattened.
pub fn simulate_loaded(
    model: &Model,
    dae: &Dae,
    t_end: Option<f64>,
    output_interval: Option<f64>,
    vars: Option<&[&str]>,
) -> Result<SimResult, String> {
    let request = SimRequest {
        t_end,
        output_interval,
        outputs: vars.map(|v| v.iter().map(|s| s.to_string()).collect()),
        ..SimRequest::default()
    };
    let opts = request.resolve(model, dae).map_err(|e| e.to_string())?;
    // from the static equilibrium when the model asks for it, as `kirchhoff simulate` does
    kirchhoff::sim::simulate(dae, &opts).map_err(|e| e.to_string())
}

/// The reference's stop time and its equidistant output interval (the grid
/// without the event instants added to it).
pub fn reference_grid(reference: &Csv) -> (f64, f64) {
    let t = reference.time();
    assert!(t.len() >= 2, "the reference has fewer than 2 rows");
    assert_eq!(t[0], 0.0, "the reference does not start at t = 0");
    let t_end = t[t.len() - 1];
    let mut steps: Vec<f64> = t
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|&d| d > 0.0)
        .collect();
    steps.sort_by(f64::total_cmp);
    let median = steps[steps.len() / 2];
    let n = (t_end / median).round().max(1.0);
    (t_end, t_end / n)
}

/// Simulate `model` to the reference's stop time on its output grid, writing `vars`.
pub fn simulate_on_reference_grid(
    model: &Path,
    reference: &Csv,
    vars: &[&str],
) -> Result<SimResult, String> {
    let (t_end, interval) = reference_grid(reference);
    simulate_file(model, Some(t_end), Some(interval), Some(vars))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(t_end: f64, n: usize) -> Vec<f64> {
        (0..=n).map(|k| t_end * k as f64 / n as f64).collect()
    }

    fn sine(t: &[f64]) -> Vec<f64> {
        t.iter()
            .map(|t| (2.0 * std::f64::consts::PI * 3.0 * t).sin())
            .collect()
    }

    #[test]
    fn tube_sizes_follow_the_convention() {
        let t = grid(5.0, 100);
        let y: Vec<f64> = t.iter().map(|t| 2.0 + t).collect();
        let r = tube(&t, &y, &t, &y, TOL, FLOOR);
        assert!((r.x_half - 0.01).abs() < 1e-15);
        // max(range 5, |min| 2, floor) = 5
        assert!((r.y_half - 0.01).abs() < 1e-15);
        let zeros = vec![0.0; t.len()];
        assert!((tube(&t, &zeros, &t, &zeros, TOL, FLOOR).y_half - 2e-6).abs() < 1e-18);
    }

    #[test]
    fn a_signal_inside_passes() {
        let t_ref = grid(1.0, 2000);
        let y_ref = sine(&t_ref);
        // another grid, a small time shift (X/2) and a small offset (Y/2), away from
        // the ends (where the window is cut and a shifted curve has no reference)
        let t: Vec<f64> = grid(1.0, 777)
            .into_iter()
            .filter(|&t| (0.01..0.99).contains(&t))
            .collect();
        let shifted: Vec<f64> = t.iter().map(|t| t - 1e-3).collect();
        let y: Vec<f64> = sine(&shifted).iter().map(|v| v + 0.5 * TOL * 2.0).collect();
        let r = tube(&t_ref, &y_ref, &t, &y, TOL, FLOOR);
        assert!(r.passed(), "{r}");
        assert_eq!(r.worst, 0.0);
        assert_eq!(r.points, t.len());
    }

    #[test]
    fn an_offset_signal_fails_by_its_excess() {
        let t = grid(1.0, 100);
        let y_ref = vec![1.0; t.len()];
        // Y = 2e-3 * |min| = 2e-3; an offset of 3Y is 2Y outside
        let y: Vec<f64> = y_ref.iter().map(|v| v + 3.0 * 2e-3).collect();
        let r = tube(&t, &y_ref, &t, &y, TOL, FLOOR);
        assert_eq!(r.outside, t.len());
        assert!((r.worst - 2.0).abs() < 1e-9, "{r}");
        let below: Vec<f64> = y_ref.iter().map(|v| v - 1.5 * 2e-3).collect();
        let r = tube(&t, &y_ref, &t, &below, TOL, FLOOR);
        assert_eq!(r.outside, t.len());
        assert!((r.worst - 0.5).abs() < 1e-9, "{r}");
    }

    #[test]
    fn a_time_shifted_signal_fails() {
        let t_ref = grid(1.0, 2000);
        let y_ref = sine(&t_ref);
        // shifted by 3X = 6 ms: the steep parts leave the tube
        let shifted: Vec<f64> = t_ref.iter().map(|t| t - 6e-3).collect();
        let r = tube(&t_ref, &y_ref, &t_ref, &sine(&shifted), TOL, FLOOR);
        assert!(r.outside > 100, "{r}");
        assert!(r.worst > 1.0, "{r}");
    }

    /// A step at t = 0.5 written like Dymola: the event time twice, first the row before.
    fn step_reference() -> (Vec<f64>, Vec<f64>) {
        let mut t = grid(1.0, 100);
        let k = t.iter().position(|&t| t >= 0.5).unwrap();
        t.insert(k, 0.5);
        let y = t
            .iter()
            .enumerate()
            .map(|(i, &t)| if t < 0.5 || i == k { 0.0 } else { 1.0 })
            .collect();
        (t, y)
    }

    #[test]
    fn a_step_with_a_duplicated_event_row_is_a_vertical_segment() {
        let (t_ref, y_ref) = step_reference();
        assert_eq!(t_ref.iter().filter(|&&t| t == 0.5).count(), 2);
        // the same step, also with a duplicated row: both values at 0.5 are inside
        let r = tube(&t_ref, &y_ref, &t_ref, &y_ref, TOL, FLOOR);
        assert!(r.passed(), "{r}");
        // a tested point exactly at the event may take any value between the two sides
        let r = tube(
            &t_ref,
            &y_ref,
            &[0.5, 0.5, 0.5],
            &[0.0, 0.37, 1.0],
            TOL,
            FLOOR,
        );
        assert!(r.passed(), "{r}");
        // but not beyond them
        let r = tube(&t_ref, &y_ref, &[0.5], &[1.01], TOL, FLOOR);
        assert_eq!(r.outside, 1);
        // a step late by X/2 passes, late by 3X fails on the points in between
        let t: Vec<f64> = grid(1.0, 1000);
        let late = |d: f64| -> Vec<f64> {
            t.iter()
                .map(|&t| if t < 0.5 + d { 0.0 } else { 1.0 })
                .collect()
        };
        let r = tube(&t_ref, &y_ref, &t, &late(1e-3), TOL, FLOOR);
        assert!(r.passed(), "{r}");
        let r = tube(&t_ref, &y_ref, &t, &late(6e-3), TOL, FLOOR);
        assert!(r.outside >= 3, "{r}");
        assert!((r.worst - (1.0 - 2e-3) / 2e-3).abs() < 1e-6, "{r}");
    }

    #[test]
    fn the_window_ends_are_interpolated() {
        // two reference points only: the window around t = 0.5 holds no reference point
        let (t_ref, y_ref) = (vec![0.0, 1.0], vec![0.0, 1.0]);
        let (x, y) = (2e-3, 2e-3);
        let r = tube(&t_ref, &y_ref, &[0.5], &[0.5 + x + 0.9 * y], TOL, FLOOR);
        assert!(r.passed(), "{r}");
        let r = tube(&t_ref, &y_ref, &[0.5], &[0.5 - x - 1.1 * y], TOL, FLOOR);
        assert_eq!(r.outside, 1, "{r}");
        assert!((r.worst - 0.1).abs() < 1e-6, "{r}");
    }

    #[test]
    fn nan_never_passes_and_late_points_are_not_checked() {
        let t = grid(1.0, 10);
        let y = vec![0.0; t.len()];
        let r = tube(&t, &y, &[0.5, 0.6], &[f64::NAN, 0.0], TOL, FLOOR);
        assert_eq!(r.outside, 1);
        assert!(r.worst.is_infinite());
        assert_eq!(r.worst_time, 0.5);
        let r = tube(&t, &y, &[1.0 + 1e-3, 1.5], &[0.0, 1e9], TOL, FLOOR);
        assert!(r.passed(), "{r}");
    }

    #[test]
    fn csv_reader_keeps_duplicated_rows() {
        let csv = Csv::parse("\"time\",\"a.x\"\n0,1\n0.5,2\n0.5,3\n1,4e0\n\n").unwrap();
        assert_eq!(csv.names, ["time", "a.x"]);
        assert_eq!(csv.time(), [0.0, 0.5, 0.5, 1.0]);
        assert_eq!(csv.column("a.x").unwrap(), [1.0, 2.0, 3.0, 4.0]);
        assert!(Csv::parse("time,a\n0,1,2\n").is_err());
        assert!(Csv::parse("time,a\n0,x\n").is_err());
        let (t_end, dt) = reference_grid(&csv);
        assert_eq!((t_end, dt), (1.0, 0.5));
    }
}
