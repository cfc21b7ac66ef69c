//! `kirchhoff spectrum` and `kirchhoff metrics`: post-processing of the
//! results `kirchhoff simulate` writes (CSV `time,<var>,…` or its JSON form).
//!
//! Simulation outputs need not be uniform in time (event instants are added
//! to the output grid, and an event may give two rows at one time, its left
//! and right limits). Both commands treat a column as the piecewise-linear
//! function through its samples (at a repeated time, the later row wins):
//!
//! - `metrics` integrates that function with the trapezoid rule on the
//!   samples as they are (time-weighted averages, not sample averages);
//! - `spectrum` resamples it on a uniform grid by linear interpolation
//!   (default step: the median sample spacing in the window) before any
//!   Fourier or wavelet transform.
//!
//! Normalisations (derivations in docs/cli.md):
//!
//! - FFT: one-sided amplitude spectrum corrected for the taper's coherent
//!   gain `G = Σw_k/N`: `A_m = 2|X_m|/(N G)` (`|X_0|/(N G)` at 0 Hz and at
//!   Nyquist), so `A cos(2π f t + φ)` with `f` on a bin shows `A` and `φ`
//!   (phase of the cosine at the first sample of the window).
//! - STFT: the same normalisation per segment.
//! - CWT: the analytic Morlet wavelet of wavenumber ω0 with the
//!   admissibility correction, `ψ̂(ω) = e^{-(ω-ω0)²/2} - e^{-(ω²+ω0²)/2}` for
//!   ω > 0 (0 otherwise), applied in the Fourier domain at each scale `s`, with
//!   amplitude (1/s) normalisation: `W(s,t) = 2/(1-e^{-ω0²}) · IFFT[X̂(ω) ψ̂(sω)]`.
//!   A sine `A cos(ω_x t)` gives `|W| = A ψ̂(s ω_x)/(1-e^{-ω0²})`, whose
//!   maximum over `s` is `A` at `s = ω0/ω_x`; hence the scale of frequency `f`
//!   is `s = ω0/(2π f)` (see docs/cli.md for why Torrence & Compo's
//!   corrected Fourier period belongs to the √s-normalised power instead).

use std::path::{Path, PathBuf};

use plotters::prelude::*;
use rustfft::num_complex::Complex64;
use rustfft::FftPlanner;

use crate::plot::render;
use crate::simulate::{parse_time_flag, refuse_overwrite};
use crate::CliError;

/// Largest uniform grid `spectrum` builds (2^25 samples, 256 MiB per column).
const MAX_SAMPLES: usize = 1 << 25;
/// Largest time-frequency map (stft, cwt) held in memory: 2·10^7 values, 160 MB.
const MAX_MAP_VALUES: usize = 20_000_000;

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpectralMethod {
    /// One amplitude and phase spectrum of the whole window.
    Fft,
    /// Short-time Fourier transform: spectra of overlapping segments.
    Stft,
    /// Continuous wavelet transform with the Morlet wavelet.
    Cwt,
}

impl SpectralMethod {
    fn name(self) -> &'static str {
        match self {
            SpectralMethod::Fft => "fft",
            SpectralMethod::Stft => "stft",
            SpectralMethod::Cwt => "cwt",
        }
    }
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Taper {
    /// Periodic Hann window, w_k = (1 - cos(2πk/N))/2 (coherent gain 1/2).
    Hann,
    /// Rectangular window (no taper).
    None,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    Log,
    Linear,
}

#[derive(clap::Args, Debug)]
pub struct SpectrumArgs {
    /// A result of `kirchhoff simulate`, .csv or .json.
    pub result: PathBuf,
    /// Column to analyse; repeat (or separate with commas) for several (fft only).
    #[arg(
        long = "var",
        value_name = "NAME",
        required = true,
        value_delimiter = ','
    )]
    pub vars: Vec<String>,
    /// Time window START:END (seconds or quantities such as "20 ms"; an empty side is the data's end).
    #[arg(long, value_name = "S:E", allow_hyphen_values = true)]
    pub window: Option<String>,
    /// fft (default) | stft | cwt
    #[arg(long, value_enum, default_value_t = SpectralMethod::Fft)]
    pub method: SpectralMethod,
    /// Step of the uniform grid the data are interpolated on; default: the median sample spacing.
    #[arg(long, value_name = "DT", allow_hyphen_values = true)]
    pub resample: Option<String>,
    /// Taper of the fft and of each stft segment: hann (default) | none.
    #[arg(long, value_enum)]
    pub taper: Option<Taper>,
    /// stft: segment length (time); default: an eighth of the window.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub segment: Option<String>,
    /// stft: overlap of consecutive segments as a fraction in [0, 1); default 0.5.
    #[arg(long, value_name = "F", allow_hyphen_values = true, value_parser = crate::flags::finite)]
    pub overlap: Option<f64>,
    /// cwt: Morlet wavenumber ω0 (trade-off of frequency against time resolution); default 6.
    #[arg(long, value_name = "W", allow_hyphen_values = true, value_parser = crate::flags::finite)]
    pub wavenumber: Option<f64>,
    /// cwt: analysed frequencies START:STOP:COUNT in Hz; default: from the cone of influence to fs/4, 100 values.
    #[arg(long, value_name = "START:STOP:COUNT", allow_hyphen_values = true)]
    pub freq: Option<String>,
    /// cwt: spacing of the frequencies and the plot's frequency axis: log (default) | linear.
    #[arg(long, value_enum)]
    pub freq_scale: Option<Scale>,
    /// stft, cwt: colour scale of the plot: log (default, 60 dB below the maximum) | linear.
    #[arg(long, value_enum)]
    pub colour_scale: Option<Scale>,
    /// cwt: write every K-th time sample to the CSV (the plot uses them all); default 1.
    #[arg(long, value_name = "K")]
    pub stride: Option<usize>,
    /// fft, stft: only bins up to this frequency (Hz) in the CSV and the plot.
    #[arg(long, value_name = "HZ", allow_hyphen_values = true, value_parser = crate::flags::finite)]
    pub max_freq: Option<f64>,
    /// Output file (.csv); default: standard output.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Plot to a .png or .svg file: spectra (fft), spectrogram (stft), scalogram (cwt).
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
pub struct MetricsArgs {
    /// A result of `kirchhoff simulate`, .csv or .json.
    pub result: PathBuf,
    /// Column to evaluate; repeat (or separate with commas) for several.
    #[arg(
        long = "var",
        value_name = "NAME",
        required = true,
        value_delimiter = ','
    )]
    pub vars: Vec<String>,
    /// Time window START:END (seconds or quantities; an empty side is the data's end).
    #[arg(long, value_name = "S:E", allow_hyphen_values = true)]
    pub window: Option<String>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Statistics per whole revolution of this angle column (rad), against the mean
    /// rotation frequency of each revolution (an order-tracking view of a stop).
    #[arg(long, value_name = "ANGLE")]
    pub per_revolution: Option<String>,
    /// With --per-revolution: plot each variable's peak-to-peak against the rotation
    /// frequency to this .png or .svg file.
    #[arg(long, value_name = "FILE", requires = "per_revolution")]
    pub plot: Option<PathBuf>,
}

// ---------------------------------------------------------------- reading

/// The columns of a simulation result.
#[derive(Clone, Debug)]
pub struct Series {
    /// The file, as given (for messages).
    pub path: String,
    pub time: Vec<f64>,
    pub names: Vec<String>,
    /// One column per name, aligned with `time`.
    pub columns: Vec<Vec<f64>>,
    /// The SI unit of each column where the file says (a JSON result's `units`; CSV has none).
    pub units: Vec<Option<String>>,
}

impl Series {
    /// ` [unit]` of the column `name` when the file gave it, for plot labels.
    pub fn unit_bracket(&self, name: &str) -> String {
        self.names
            .iter()
            .position(|n| n == name)
            .and_then(|i| self.units[i].clone())
            .filter(|u| !u.is_empty() && u != "1")
            .map(|u| format!(" [{u}]"))
            .unwrap_or_default()
    }

    /// The column `name`, or an error that lists the available ones.
    pub fn column(&self, name: &str) -> Result<&[f64], CliError> {
        match self.names.iter().position(|n| n == name) {
            Some(i) => Ok(&self.columns[i]),
            None => Err(CliError::UnknownColumn {
                path: self.path.clone(),
                name: name.to_string(),
                available: self.names.join(", "),
            }),
        }
    }
}

/// Read a `simulate` result: CSV with a `time` first column, or the JSON form
/// `{"time": [...], "vars": {"<var>": [...]}}`. Every value must be a finite
/// number and time must not decrease.
pub fn read_result(path: &Path) -> Result<Series, CliError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| CliError::Io {
        path: shown.clone(),
        message: e.to_string(),
    })?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    // a result that holds only part of a run (issue 18.14) is read with a warning: a CSV
    // by its `.partial` note, JSON by its `partial` object
    let (series, partial) = match ext.as_str() {
        "csv" => {
            let note = std::fs::read_to_string(crate::simulate::partial_note_path(path));
            (
                parse_csv(&shown, &text)?,
                note.ok().map(|n| n.trim().to_string()),
            )
        }
        "json" => {
            let (series, message) = parse_json(&shown, &text)?;
            (series, message.map(|m| format!("partial result: {m}")))
        }
        _ => {
            return Err(CliError::Flag {
                flag: "RESULT".into(),
                message: format!("`{shown}` must end in .csv or .json"),
            })
        }
    };
    check_series(&series)?;
    if let Some(why) = partial {
        eprintln!("warning: {shown}: {why}");
    }
    Ok(series)
}

fn format_error(path: &str, location: String, message: String) -> CliError {
    CliError::ResultFormat {
        path: path.to_string(),
        location,
        message,
    }
}

fn parse_csv(path: &str, text: &str) -> Result<Series, CliError> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        return Err(format_error(
            path,
            "line 1".into(),
            "empty file; expected a header `time,<var>,...`".into(),
        ));
    };
    let head: Vec<String> = header
        .split(',')
        .map(|h| h.trim().trim_matches('"').to_string())
        .collect();
    if head[0] != "time" {
        return Err(format_error(
            path,
            "line 1, column 1".into(),
            format!("the first column is `{}`, expected `time`", head[0]),
        ));
    }
    // two columns of one name: which one a `--var` means is not decidable
    for (k, h) in head.iter().enumerate() {
        if let Some(first) = head[..k].iter().position(|e| e == h) {
            return Err(format_error(
                path,
                format!("line 1, column {}", k + 1),
                format!(
                    "column `{h}` appears twice (columns {} and {})",
                    first + 1,
                    k + 1
                ),
            ));
        }
    }
    let mut time = Vec::new();
    let mut columns = vec![Vec::new(); head.len() - 1];
    for (i, line) in lines {
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != head.len() {
            return Err(format_error(
                path,
                format!("line {}", i + 1),
                format!("{} cells, the header has {}", cells.len(), head.len()),
            ));
        }
        for (j, c) in cells.iter().enumerate() {
            let v: f64 = c.trim().parse().map_err(|_| {
                format_error(
                    path,
                    format!("line {}, column {} (`{}`)", i + 1, j + 1, head[j]),
                    format!("`{}` is not a number", c.trim()),
                )
            })?;
            if !v.is_finite() {
                return Err(format_error(
                    path,
                    format!("line {}, column {} (`{}`)", i + 1, j + 1, head[j]),
                    format!("`{}` is not a finite number", c.trim()),
                ));
            }
            if j == 0 {
                time.push(v);
            } else {
                columns[j - 1].push(v);
            }
        }
    }
    Ok(Series {
        path: path.to_string(),
        time,
        names: head[1..].to_vec(),
        units: vec![None; columns.len()],
        columns,
    })
}

fn json_numbers(path: &str, location: &str, v: &serde_json::Value) -> Result<Vec<f64>, CliError> {
    let arr = v.as_array().ok_or_else(|| {
        format_error(
            path,
            location.to_string(),
            "expected an array of numbers".into(),
        )
    })?;
    arr.iter()
        .enumerate()
        .map(|(k, x)| {
            x.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
                format_error(
                    path,
                    format!("{location}[{k}]"),
                    format!("`{x}` is not a finite number"),
                )
            })
        })
        .collect()
}

/// The series, and the message of the `partial` object of a run that stopped early.
fn parse_json(path: &str, text: &str) -> Result<(Series, Option<String>), CliError> {
    let root: serde_json::Value = serde_json::from_str(text).map_err(|e| {
        format_error(
            path,
            format!("line {}, column {}", e.line(), e.column()),
            e.to_string(),
        )
    })?;
    let time = match root.get("time") {
        Some(t) => json_numbers(path, "time", t)?,
        None => {
            return Err(format_error(
                path,
                "/".into(),
                "no `time` array (expected {\"time\": [...], \"vars\": {...}})".into(),
            ))
        }
    };
    let vars = root
        .get("vars")
        .and_then(|v| v.as_object())
        .ok_or_else(|| {
            format_error(
                path,
                "/".into(),
                "no `vars` object (expected {\"time\": [...], \"vars\": {...}})".into(),
            )
        })?;
    let mut names = Vec::new();
    let mut columns = Vec::new();
    for (n, v) in vars {
        let loc = format!("vars.{n}");
        let c = json_numbers(path, &loc, v)?;
        if c.len() != time.len() {
            return Err(format_error(
                path,
                loc,
                format!("{} values, `time` has {}", c.len(), time.len()),
            ));
        }
        names.push(n.clone());
        columns.push(c);
    }
    let units = names
        .iter()
        .map(|n| {
            root.get("units")
                .and_then(|u| u.get(n))
                .and_then(|u| u.as_str())
                .map(str::to_string)
        })
        .collect();
    let partial = root
        .get("partial")
        .and_then(|p| p["message"].as_str().map(str::to_string));
    let series = Series {
        path: path.to_string(),
        time,
        names,
        columns,
        units,
    };
    Ok((series, partial))
}

fn check_series(s: &Series) -> Result<(), CliError> {
    if s.time.len() < 2 {
        return Err(CliError::TooFewSamples {
            what: format!("{}: rows", s.path),
            got: s.time.len(),
            need: 2,
        });
    }
    if let Some(k) = (1..s.time.len()).find(|&k| s.time[k] < s.time[k - 1]) {
        return Err(format_error(
            &s.path,
            format!("row {} of `time`", k + 1),
            format!("time decreases from {:e} to {:e}", s.time[k - 1], s.time[k]),
        ));
    }
    let span = s.time[s.time.len() - 1] - s.time[0];
    if span <= 0.0 {
        return Err(format_error(
            &s.path,
            "time".into(),
            format!("all rows are at t = {:e}; no time span", s.time[0]),
        ));
    }
    Ok(())
}

// ------------------------------------------------------- window, sampling

/// Parse `--window S:E` (either side may be empty) against the data's span.
pub fn parse_window(spec: Option<&str>, time: &[f64]) -> Result<(f64, f64), CliError> {
    let (t_first, t_last) = (time[0], time[time.len() - 1]);
    let Some(spec) = spec else {
        return Ok((t_first, t_last));
    };
    let (a, b) = spec.split_once(':').ok_or_else(|| CliError::Flag {
        flag: "--window".into(),
        message: format!("`{spec}`: expected START:END (seconds)"),
    })?;
    let start = if a.trim().is_empty() {
        t_first
    } else {
        parse_time_flag("--window", a)?
    };
    let end = if b.trim().is_empty() {
        t_last
    } else {
        parse_time_flag("--window", b)?
    };
    if !(start.is_finite() && end.is_finite() && end > start) {
        return Err(CliError::Flag {
            flag: "--window".into(),
            message: format!("`{spec}`: expected START < END"),
        });
    }
    // the ends as printed in a CSV (`{:e}`, shortest round trip) may differ in the last bit
    let tol = 1e-9 * (t_last - t_first).abs().max(t_last.abs());
    if start < t_first - tol || end > t_last + tol {
        return Err(CliError::WindowOutsideData {
            start,
            end,
            t_first,
            t_last,
        });
    }
    Ok((start.max(t_first), end.min(t_last)))
}

/// The piecewise-linear function through the samples at `t` (the right
/// limit where a time repeats; the end values outside the data).
pub use kirchhoff_sim::stats::right_limit as interpolate;

/// Median of the positive sample spacings inside the window (the bracketing
/// interval when the window holds no sample).
pub fn median_spacing(time: &[f64], start: f64, end: f64) -> f64 {
    let i0 = time.partition_point(|&v| v < start).saturating_sub(1);
    let i1 = (time.partition_point(|&v| v <= end) + 1).min(time.len());
    let mut d: Vec<f64> = time[i0..i1]
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|&d| d > 0.0)
        .collect();
    if d.is_empty() {
        return end - start;
    }
    d.sort_by(f64::total_cmp);
    let n = d.len();
    if n % 2 == 1 {
        d[n / 2]
    } else {
        0.5 * (d[n / 2 - 1] + d[n / 2])
    }
}

/// Number of points of the uniform grid `start, start + dt, …` within `end`.
fn grid_len(start: f64, end: f64, dt: f64) -> usize {
    // a grid point within 1e-9 dt of the end counts (the end is often a multiple of dt)
    (((end - start) / dt) + 1e-9).floor() as usize + 1
}

/// Linear interpolation of a column on the uniform grid `start + k dt`.
pub fn resample(time: &[f64], x: &[f64], start: f64, dt: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| interpolate(time, x, start + k as f64 * dt))
        .collect()
}

// ----------------------------------------------------------------- metrics

// The time-weighted statistics `metrics` prints are the sim crate's, shared with the tests
// (trapezoid rule on the actual time stamps, event rows as left/right limits).
use kirchhoff_sim::stats::window_stats;

/// A window `parse_window` accepted is inside the data; the other refusals name the flag.
fn window_error(e: kirchhoff_sim::StatsError) -> CliError {
    match e {
        kirchhoff_sim::StatsError::OutsideData {
            start,
            end,
            t_first,
            t_last,
        } => CliError::WindowOutsideData {
            start,
            end,
            t_first,
            t_last,
        },
        other => CliError::Flag {
            flag: "--window".into(),
            message: other.to_string(),
        },
    }
}

pub fn metrics_command(args: MetricsArgs) -> Result<(), CliError> {
    let series = read_result(&args.result)?;
    let (start, end) = parse_window(args.window.as_deref(), &series.time)?;
    if let Some(angle) = &args.per_revolution {
        return per_revolution_command(&args, &series, angle, start, end);
    }
    let mut rows = Vec::new();
    for name in &args.vars {
        let x = series.column(name)?;
        let m = window_stats(&series.time, x, start, end).map_err(window_error)?;
        rows.push((name.clone(), m));
    }
    finite_or_bug(
        rows.iter()
            .flat_map(|(_, r)| [r.mean, r.min, r.max, r.p2p, r.rms, r.std]),
        "metrics",
    )?;
    if args.json {
        let mut m = serde_json::Map::new();
        for (n, r) in &rows {
            m.insert(
                n.clone(),
                serde_json::json!({"mean": r.mean, "p2p": r.p2p, "rms": r.rms, "std": r.std, "min": r.min, "max": r.max}),
            );
        }
        crate::output::outln!(
            "{}",
            serde_json::json!({"window": [start, end], "metrics": m})
        )?;
    } else {
        crate::output::outln!(
            "window {start:e} s to {end:e} s (time-weighted: trapezoid rule on the samples)"
        )?;
        let w = rows.iter().map(|r| r.0.len()).max().unwrap_or(0).max(8);
        crate::output::outln!(
            "{:w$}  {:>14} {:>14} {:>14} {:>14} {:>14} {:>14}",
            "variable",
            "mean",
            "min",
            "max",
            "p2p",
            "rms",
            "std"
        )?;
        for (n, r) in &rows {
            crate::output::outln!(
                "{n:w$}  {:>14.6e} {:>14.6e} {:>14.6e} {:>14.6e} {:>14.6e} {:>14.6e}",
                r.mean,
                r.min,
                r.max,
                r.p2p,
                r.rms,
                r.std
            )?;
        }
    }
    Ok(())
}

/// `metrics --per-revolution ANGLE`: one row per whole revolution of `ANGLE` in the
/// window, with the time-weighted statistics of every variable over it.
fn per_revolution_command(
    args: &MetricsArgs,
    series: &Series,
    angle: &str,
    start: f64,
    end: f64,
) -> Result<(), CliError> {
    let phi = series.column(angle)?;
    let mut per_var = Vec::new();
    for name in &args.vars {
        let x = series.column(name)?;
        let revs = kirchhoff_sim::per_revolution(&series.time, phi, x, start, end)
            .map_err(window_error)?;
        finite_or_bug(
            revs.iter()
                .flat_map(|r| [r.freq_hz, r.stats.mean, r.stats.p2p, r.stats.rms]),
            "metrics",
        )?;
        per_var.push((name.clone(), revs));
    }
    let revs = &per_var[0].1;
    if revs.is_empty() {
        return Err(CliError::Flag {
            flag: "--per-revolution".into(),
            message: format!(
                "`{angle}` turns by less than one revolution (2π rad) from {start:e} s to {end:e} s"
            ),
        });
    }
    if args.json {
        let list: Vec<serde_json::Value> = (0..revs.len())
            .map(|k| {
                let mut m = serde_json::Map::new();
                for (n, rv) in &per_var {
                    let r = rv[k].stats;
                    m.insert(
                        n.clone(),
                        serde_json::json!({"mean": r.mean, "p2p": r.p2p, "rms": r.rms, "std": r.std, "min": r.min, "max": r.max}),
                    );
                }
                serde_json::json!({"t_start": revs[k].t_start, "t_end": revs[k].t_end, "freq": revs[k].freq_hz, "metrics": m})
            })
            .collect();
        crate::output::outln!(
            "{}",
            serde_json::json!({"window": [start, end], "angle": angle, "revolutions": list})
        )?;
    } else {
        crate::output::outln!("{} whole revolutions of {angle} from {start:e} s to {end:e} s (time-weighted per revolution)", revs.len())?;
        let mut head = format!(
            "{:>5} {:>12} {:>12} {:>10}",
            "rev", "t_start", "t_end", "f [Hz]"
        );
        for (n, _) in &per_var {
            head.push_str(&format!(
                " {:>14} {:>14}",
                format!("{n} mean"),
                format!("{n} p2p")
            ));
        }
        crate::output::outln!("{head}")?;
        for (k, r) in revs.iter().enumerate() {
            let mut line = format!(
                "{:>5} {:>12.6e} {:>12.6e} {:>10.4}",
                k, r.t_start, r.t_end, r.freq_hz
            );
            for (_, rv) in &per_var {
                line.push_str(&format!(
                    " {:>14.6e} {:>14.6e}",
                    rv[k].stats.mean, rv[k].stats.p2p
                ));
            }
            crate::output::outln!("{line}")?;
        }
    }
    if let Some(path) = &args.plot {
        // the plot's abscissa ascends: the revolutions sorted by frequency (a stop's descend)
        let mut order: Vec<usize> = (0..revs.len()).collect();
        order.sort_by(|&a, &b| revs[a].freq_hz.total_cmp(&revs[b].freq_hz));
        let freq: Vec<f64> = order.iter().map(|&k| revs[k].freq_hz).collect();
        let columns: Vec<(String, Vec<f64>)> = per_var
            .iter()
            .map(|(n, rv)| {
                (
                    format!("{n} p2p per revolution"),
                    order.iter().map(|&k| rv[k].stats.p2p).collect(),
                )
            })
            .collect();
        let title = format!("peak-to-peak per revolution of {angle}");
        crate::plot::register_font()?;
        crate::plot::xy_plot(path, &title, "rotation frequency [Hz]", &freq, &columns)?;
    }
    Ok(())
}

// ----------------------------------------------------------------- spectra

/// One-sided amplitude and phase spectrum.
#[derive(Clone, Debug)]
pub struct Spectrum {
    pub freq: Vec<f64>,
    pub amp: Vec<f64>,
    pub phase_deg: Vec<f64>,
}

fn taper_weights(n: usize, taper: Taper) -> Vec<f64> {
    match taper {
        Taper::None => vec![1.0; n],
        Taper::Hann => (0..n)
            .map(|k| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / n as f64).cos())
            .collect(),
    }
}

/// One-sided spectrum of uniform samples `x` (step `dt`): bins `m/(N dt)`,
/// `m = 0..=N/2`, amplitude `2|X_m|/(N G)` (no factor 2 at 0 Hz and at
/// Nyquist) with `G = Σw/N` the taper's coherent gain, phase `arg X_m`.
pub fn fft_spectrum(x: &[f64], dt: f64, taper: Taper, planner: &mut FftPlanner<f64>) -> Spectrum {
    let n = x.len();
    let w = taper_weights(n, taper);
    let gain = w.iter().sum::<f64>() / n as f64;
    let mut buf: Vec<Complex64> = x
        .iter()
        .zip(&w)
        .map(|(v, w)| Complex64::new(v * w, 0.0))
        .collect();
    planner.plan_fft_forward(n).process(&mut buf);
    let half = n / 2;
    let mut s = Spectrum {
        freq: Vec::with_capacity(half + 1),
        amp: Vec::with_capacity(half + 1),
        phase_deg: Vec::with_capacity(half + 1),
    };
    for (m, z) in buf.iter().enumerate().take(half + 1) {
        let one_sided = if m == 0 || (n & 1 == 0 && m == half) {
            1.0
        } else {
            2.0
        };
        s.freq.push(m as f64 / (n as f64 * dt));
        s.amp.push(one_sided * z.norm() / (n as f64 * gain));
        s.phase_deg.push(z.im.atan2(z.re).to_degrees());
    }
    s
}

/// Amplitudes over time and frequency (`amp[time][freq]`).
#[derive(Clone, Debug)]
pub struct TimeFrequency {
    pub time: Vec<f64>,
    pub freq: Vec<f64>,
    pub amp: Vec<Vec<f64>>,
}

/// Short-time Fourier transform: segments of `len` samples every `hop`
/// samples, each tapered and normalised as [`fft_spectrum`]; the time of a
/// segment is its centre.
pub fn stft(
    x: &[f64],
    t0: f64,
    dt: f64,
    len: usize,
    hop: usize,
    taper: Taper,
    planner: &mut FftPlanner<f64>,
) -> TimeFrequency {
    let count = 1 + (x.len() - len) / hop;
    let mut out = TimeFrequency {
        time: Vec::with_capacity(count),
        freq: Vec::new(),
        amp: Vec::with_capacity(count),
    };
    for j in 0..count {
        let a = j * hop;
        let s = fft_spectrum(&x[a..a + len], dt, taper, planner);
        out.time
            .push(t0 + (a as f64 + 0.5 * (len as f64 - 1.0)) * dt);
        if j == 0 {
            out.freq = s.freq;
        }
        out.amp.push(s.amp);
    }
    out
}

/// The Fourier transform of the admissible (corrected) Morlet wavelet at
/// `u = s ω`, analytic (zero for `u ≤ 0`) and scaled to 1 at `u = ω0`.
fn morlet_hat(u: f64, w0: f64) -> f64 {
    if u <= 0.0 {
        return 0.0;
    }
    let c = -(w0 * w0);
    ((-0.5 * (u - w0) * (u - w0)).exp() - (-0.5 * (u * u + w0 * w0)).exp()) / (1.0 - c.exp())
}

/// Continuous wavelet transform with the Morlet wavelet of wavenumber `w0`,
/// by FFT: `W(s, t_k) = 2 · IFFT[X̂(ω_j) ψ̂(s ω_j)]_k` with `s = ω0/(2π f)`
/// and ψ̂ from [`morlet_hat`]; the mean is removed and the record padded
/// with zeros (at least 5 s of the largest scale, at most three lengths)
/// so the circular convolution does not wrap. Returns `|W|` as `[freq][time]`:
/// `A` for a sine `A cos(2π f t)` at its frequency, away from the edges.
pub fn cwt(
    x: &[f64],
    dt: f64,
    freqs: &[f64],
    w0: f64,
    planner: &mut FftPlanner<f64>,
) -> Vec<Vec<f64>> {
    use std::f64::consts::PI;
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let f_min = freqs.iter().copied().fold(f64::INFINITY, f64::min);
    let s_max = w0 / (2.0 * PI * f_min);
    let extra = ((5.0 * s_max / dt).ceil() as usize).min(3 * n);
    let m = (n + extra).next_power_of_two();
    let mut spec: Vec<Complex64> = (0..m)
        .map(|k| Complex64::new(if k < n { x[k] - mean } else { 0.0 }, 0.0))
        .collect();
    planner.plan_fft_forward(m).process(&mut spec);
    let inverse = planner.plan_fft_inverse(m);
    let dw = 2.0 * PI / (m as f64 * dt);
    let mut buf = vec![Complex64::new(0.0, 0.0); m];
    freqs
        .iter()
        .map(|&f| {
            let s = w0 / (2.0 * PI * f);
            for (j, b) in buf.iter_mut().enumerate() {
                // positive frequencies only (j < m/2); the analytic wavelet is 0 elsewhere
                *b = if j > 0 && j < m / 2 {
                    spec[j] * (2.0 * morlet_hat(s * j as f64 * dw, w0) / m as f64)
                } else {
                    Complex64::new(0.0, 0.0)
                };
            }
            inverse.process(&mut buf);
            buf[..n].iter().map(|z| z.norm()).collect()
        })
        .collect()
}

fn not_for(flag: &str, method: SpectralMethod) -> CliError {
    CliError::FlagNotApplicable {
        flag: flag.into(),
        method: method.name().into(),
    }
}

/// `--freq START:STOP:COUNT` (Hz), spaced linearly or logarithmically.
fn parse_freqs(spec: &str, scale: Scale) -> Result<Vec<f64>, CliError> {
    let spacing = match scale {
        Scale::Linear => crate::flags::Spacing::Linear,
        Scale::Log => crate::flags::Spacing::Log,
    };
    let freqs = crate::flags::grid("--freq", spec, spacing)?;
    let (a, b) = (freqs[0], freqs[freqs.len() - 1]);
    if !(a > 0.0 && b > a) {
        return Err(CliError::Flag {
            flag: "--freq".into(),
            message: format!("`{spec}`: expected 0 < START < STOP and COUNT >= 2"),
        });
    }
    Ok(freqs)
}

fn spaced(a: f64, b: f64, count: usize, scale: Scale) -> Vec<f64> {
    (0..count)
        .map(|i| {
            let u = i as f64 / (count - 1) as f64;
            match scale {
                Scale::Linear => a + u * (b - a),
                Scale::Log => a * (b / a).powf(u),
            }
        })
        .collect()
}

fn write_text(out: Option<&Path>, text: &str) -> Result<(), CliError> {
    match out {
        None => crate::output::print(text),
        Some(p) => crate::output::write_file(p, text),
    }
}

/// Every number written must be finite: the inputs are checked, so only an
/// overflow (values near 1e154 squared) can make one infinite.
fn finite_or_bug(values: impl Iterator<Item = f64>, what: &str) -> Result<(), CliError> {
    for v in values {
        if !v.is_finite() {
            return Err(CliError::NonFiniteOutput { what: what.into() });
        }
    }
    Ok(())
}

pub fn spectrum_command(args: SpectrumArgs) -> Result<(), CliError> {
    use std::f64::consts::PI;
    let method = args.method;
    // flags of another method are a usage error, not silently ignored
    if method != SpectralMethod::Stft {
        if args.segment.is_some() {
            return Err(not_for("--segment", method));
        }
        if args.overlap.is_some() {
            return Err(not_for("--overlap", method));
        }
    }
    if method != SpectralMethod::Cwt {
        for (given, flag) in [
            (args.wavenumber.is_some(), "--wavenumber"),
            (args.freq.is_some(), "--freq"),
            (args.freq_scale.is_some(), "--freq-scale"),
            (args.stride.is_some(), "--stride"),
        ] {
            if given {
                return Err(not_for(flag, method));
            }
        }
    }
    if method == SpectralMethod::Cwt && args.taper.is_some() {
        return Err(not_for("--taper", method));
    }
    if method == SpectralMethod::Fft && args.colour_scale.is_some() {
        return Err(not_for("--colour-scale", method));
    }
    if method != SpectralMethod::Fft && args.vars.len() > 1 {
        return Err(CliError::Flag {
            flag: "--var".into(),
            message: format!(
                "--method {} takes one variable, got {}; run once per variable",
                method.name(),
                args.vars.len()
            ),
        });
    }
    if let Some(out) = &args.out {
        refuse_overwrite("--out", out, &args.result)?;
        if out.extension().and_then(|e| e.to_str()) != Some("csv") {
            return Err(CliError::Flag {
                flag: "--out".into(),
                message: format!("`{}` must end in .csv", out.display()),
            });
        }
    }
    if let Some(plot) = &args.plot {
        refuse_overwrite("--plot", plot, &args.result)?;
        crate::plot::register_font()?;
    }

    let series = read_result(&args.result)?;
    let (start, end) = parse_window(args.window.as_deref(), &series.time)?;
    let columns: Vec<&[f64]> = args
        .vars
        .iter()
        .map(|n| series.column(n))
        .collect::<Result<_, _>>()?;
    let dt = match &args.resample {
        Some(s) => {
            let dt = parse_time_flag("--resample", s)?;
            if !(dt > 0.0 && dt.is_finite()) {
                return Err(CliError::Flag {
                    flag: "--resample".into(),
                    message: format!("`{s}`: expected a positive time step"),
                });
            }
            dt
        }
        // differences of printed times carry rounding noise (9.999999999998899e-5 for
        // 1e-4); ten significant digits keep the grid on the intended step
        None => format!("{:.9e}", median_spacing(&series.time, start, end))
            .parse::<f64>()
            .unwrap_or(end - start),
    };
    if (end - start) / dt > MAX_SAMPLES as f64 {
        return Err(CliError::Flag {
            flag: if args.resample.is_some() {
                "--resample".into()
            } else {
                "--window".into()
            },
            message: format!(
                "{:.3e} s at dt = {dt:e} s would be more than {MAX_SAMPLES} samples",
                end - start
            ),
        });
    }
    let n = grid_len(start, end, dt);
    eprintln!(
        "spectrum: {} linearly interpolated on a uniform grid: {n} samples from {start:e} s, dt = {dt:e} s ({}), fs = {:.6e} Hz",
        series.path,
        if args.resample.is_some() { "--resample" } else { "the median sample spacing; --resample to change" },
        1.0 / dt
    );
    let need = 8;
    if n < need {
        return Err(CliError::TooFewSamples {
            what: format!("the window {start:e} s to {end:e} s at dt = {dt:e} s"),
            got: n,
            need,
        });
    }
    let data: Vec<Vec<f64>> = columns
        .iter()
        .map(|x| resample(&series.time, x, start, dt, n))
        .collect();
    if method == SpectralMethod::Cwt && args.max_freq.is_some() {
        return Err(not_for("--max-freq", method));
    }
    let max_freq = match args.max_freq {
        Some(f) if !(f > 0.0 && f.is_finite()) => {
            return Err(CliError::Flag {
                flag: "--max-freq".into(),
                message: format!("{f}: expected a positive frequency in Hz"),
            })
        }
        Some(f) => f,
        None => f64::INFINITY,
    };
    let mut planner = FftPlanner::new();
    let colour = args.colour_scale.unwrap_or(Scale::Log);

    match method {
        SpectralMethod::Fft => {
            let taper = args.taper.unwrap_or(Taper::Hann);
            let mut spectra: Vec<Spectrum> = data
                .iter()
                .map(|x| fft_spectrum(x, dt, taper, &mut planner))
                .collect();
            for s in &mut spectra {
                let keep = bins_below(&s.freq, max_freq);
                s.freq.truncate(keep);
                s.amp.truncate(keep);
                s.phase_deg.truncate(keep);
            }
            let df = 1.0 / (n as f64 * dt);
            for (name, s) in args.vars.iter().zip(&spectra) {
                if let Some((m, a)) = s
                    .amp
                    .iter()
                    .enumerate()
                    .skip(1)
                    .max_by(|a, b| a.1.total_cmp(b.1))
                {
                    eprintln!(
                        "spectrum: {name}: largest peak at {:.6e} Hz, amplitude {a:.6e} (resolution {df:.3e} Hz)",
                        s.freq[m]
                    );
                }
            }
            let mut text = String::from("freq_hz");
            for name in &args.vars {
                text.push_str(&format!(",{name}_amp,{name}_phase_deg"));
            }
            text.push('\n');
            for (m, f) in spectra[0].freq.iter().enumerate() {
                text.push_str(&format!("{f:e}"));
                for s in &spectra {
                    text.push_str(&format!(",{:e},{:e}", s.amp[m], s.phase_deg[m]));
                }
                text.push('\n');
            }
            finite_or_bug(
                spectra
                    .iter()
                    .flat_map(|s| s.amp.iter().chain(&s.phase_deg).copied()),
                "the FFT",
            )?;
            write_text(args.out.as_deref(), &text)?;
            if let Some(plot) = &args.plot {
                let cols: Vec<(String, Vec<f64>)> = args
                    .vars
                    .iter()
                    .zip(&spectra)
                    .map(|(n, s)| {
                        (
                            format!("{n} amplitude{}", series.unit_bracket(n)),
                            s.amp.clone(),
                        )
                    })
                    .collect();
                crate::plot::xy_plot(
                    plot,
                    &format!("FFT of {} ({})", series.path, taper_name(taper)),
                    "frequency [Hz]",
                    &spectra[0].freq,
                    &cols,
                )?;
            }
        }
        SpectralMethod::Stft => {
            let taper = args.taper.unwrap_or(Taper::Hann);
            let len = match &args.segment {
                Some(s) => {
                    let seg = parse_time_flag("--segment", s)?;
                    if !(seg > 0.0 && seg.is_finite()) {
                        return Err(CliError::Flag {
                            flag: "--segment".into(),
                            message: format!("`{s}`: expected a positive time"),
                        });
                    }
                    (seg / dt).round() as usize
                }
                None => (n / 8).max(16),
            };
            if len < 4 || len > n {
                return Err(CliError::TooFewSamples {
                    what: format!(
                        "--segment: a segment of {len} samples in a window of {n} (dt = {dt:e} s)"
                    ),
                    got: len.min(n),
                    need: 4,
                });
            }
            let overlap = args.overlap.unwrap_or(0.5);
            if !(0.0..1.0).contains(&overlap) {
                return Err(CliError::Flag {
                    flag: "--overlap".into(),
                    message: format!("{overlap}: expected a fraction in [0, 1)"),
                });
            }
            let hop = (((1.0 - overlap) * len as f64).round() as usize).max(1);
            let values = (1 + (n - len) / hop) * (len / 2 + 1);
            if values > MAX_MAP_VALUES {
                return Err(CliError::Flag {
                    flag: "--segment".into(),
                    message: format!(
                        "{values} time-frequency values (more than {MAX_MAP_VALUES}); use a smaller --overlap, a coarser --resample or a shorter --window"
                    ),
                });
            }
            let mut tf = stft(&data[0], start, dt, len, hop, taper, &mut planner);
            let keep = bins_below(&tf.freq, max_freq);
            tf.freq.truncate(keep);
            for a in &mut tf.amp {
                a.truncate(keep);
            }
            eprintln!(
                "spectrum: stft: {} segments of {len} samples ({:e} s), hop {hop}, resolution {:.3e} Hz",
                tf.time.len(),
                len as f64 * dt,
                1.0 / (len as f64 * dt)
            );
            finite_or_bug(tf.amp.iter().flatten().copied(), "the STFT")?;
            write_long_csv(args.out.as_deref(), &tf, 1)?;
            if let Some(plot) = &args.plot {
                heat_map(
                    plot,
                    &format!(
                        "STFT of {} ({}, {} s segments)",
                        args.vars[0],
                        taper_name(taper),
                        fmt_g(len as f64 * dt)
                    ),
                    &tf,
                    Scale::Linear,
                    colour,
                    "amplitude",
                    None,
                )?;
            }
        }
        SpectralMethod::Cwt => {
            let w0 = args.wavenumber.unwrap_or(6.0);
            if !(w0.is_finite() && w0 >= 3.0) {
                // below 3 the wavelet is no longer a band-pass (ψ̂(0) correction dominates)
                return Err(CliError::Flag {
                    flag: "--wavenumber".into(),
                    message: format!("{w0}: expected a Morlet wavenumber >= 3"),
                });
            }
            let scale = args.freq_scale.unwrap_or(Scale::Log);
            let nyquist = 0.5 / dt;
            let span = (n - 1) as f64 * dt;
            let freqs = match &args.freq {
                Some(spec) => parse_freqs(spec, scale)?,
                None => {
                    // cone of influence (e-folding time √2 s, Torrence & Compo 1998) at
                    // mid-record, up to fs/4 where the wavelet's band is well below Nyquist
                    let lo = 2f64.sqrt() * w0 / (PI * span);
                    let hi = 0.5 * nyquist;
                    if lo >= hi {
                        return Err(CliError::TooFewSamples {
                            what: format!("--method cwt: the window {span:e} s at dt = {dt:e} s"),
                            got: n,
                            need: (2.0 * lo / hi * n as f64).ceil() as usize,
                        });
                    }
                    spaced(lo, hi, 100, scale)
                }
            };
            if let Some(&f) = freqs.iter().find(|&&f| f >= nyquist) {
                return Err(CliError::Flag {
                    flag: "--freq".into(),
                    message: format!(
                        "{f} Hz is at or above the Nyquist frequency {nyquist:.6e} Hz of dt = {dt:e} s (use --resample)"
                    ),
                });
            }
            let stride = args.stride.unwrap_or(1);
            if stride == 0 {
                return Err(CliError::Flag {
                    flag: "--stride".into(),
                    message: "expected a positive integer".into(),
                });
            }
            if n * freqs.len() > MAX_MAP_VALUES {
                return Err(CliError::Flag {
                    flag: "--freq".into(),
                    message: format!(
                        "{n} samples × {} frequencies is more than {MAX_MAP_VALUES} values; use fewer frequencies, a coarser --resample or a shorter --window",
                        freqs.len()
                    ),
                });
            }
            let modulus = cwt(&data[0], dt, &freqs, w0, &mut planner);
            let tf = TimeFrequency {
                time: (0..n).map(|k| start + k as f64 * dt).collect(),
                amp: (0..n)
                    .map(|k| modulus.iter().map(|row| row[k]).collect())
                    .collect(),
                freq: freqs,
            };
            eprintln!(
                "spectrum: cwt: Morlet ω0 = {w0}, {} frequencies {:.4e}–{:.4e} Hz ({}), edge effects within √2·ω0/(2π f) of the window's ends",
                tf.freq.len(),
                tf.freq[0],
                tf.freq[tf.freq.len() - 1],
                if scale == Scale::Log { "log" } else { "linear" }
            );
            finite_or_bug(tf.amp.iter().flatten().copied(), "the CWT")?;
            write_long_csv(args.out.as_deref(), &tf, stride)?;
            if let Some(plot) = &args.plot {
                heat_map(
                    plot,
                    &format!(
                        "Morlet CWT of {} (ω0 = {}; shaded: cone of influence)",
                        args.vars[0],
                        fmt_g(w0)
                    ),
                    &tf,
                    scale,
                    colour,
                    "|W| (amplitude)",
                    Some(w0),
                )?;
            }
        }
    }
    Ok(())
}

/// How many of the (ascending) bins lie at or below `max_freq`.
fn bins_below(freq: &[f64], max_freq: f64) -> usize {
    freq.partition_point(|&f| f <= max_freq).max(2)
}

fn taper_name(t: Taper) -> &'static str {
    match t {
        Taper::Hann => "Hann taper",
        Taper::None => "no taper",
    }
}

/// Three significant digits, no trailing zeros (axis labels, titles).
fn fmt_g(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// `time,freq_hz,amp`, one row per (time, frequency), every `stride`-th
/// time; streamed (a scalogram's CSV can reach hundreds of megabytes).
fn write_long_csv(out: Option<&Path>, tf: &TimeFrequency, stride: usize) -> Result<(), CliError> {
    use std::io::Write;
    let write = |w: &mut dyn Write| -> std::io::Result<()> {
        writeln!(w, "time,freq_hz,amp")?;
        for (k, t) in tf.time.iter().enumerate().step_by(stride) {
            for (f, a) in tf.freq.iter().zip(&tf.amp[k]) {
                writeln!(w, "{t:e},{f:e},{a:e}")?;
            }
        }
        Ok(())
    };
    match out {
        None => crate::output::print_with(write),
        Some(p) => crate::output::Staged::write_with(p, write)?.commit(),
    }
}

// -------------------------------------------------------------- heat maps

/// Viridis, sampled at five points and interpolated linearly.
fn viridis(u: f64) -> RGBColor {
    const C: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let u = u.clamp(0.0, 1.0) * 4.0;
    let i = (u.floor() as usize).min(3);
    let w = u - i as f64;
    let mix = |a: f64, b: f64| (a + w * (b - a)).round() as u8;
    RGBColor(
        mix(C[i].0, C[i + 1].0),
        mix(C[i].1, C[i + 1].1),
        mix(C[i].2, C[i + 1].2),
    )
}

/// Edges of cells centred on `c` (half-way between centres; the outer ones mirrored).
fn edges(c: &[f64]) -> Vec<f64> {
    let n = c.len();
    if n == 1 {
        return vec![c[0] - 0.5, c[0] + 0.5];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(c[0] - 0.5 * (c[1] - c[0]));
    for w in c.windows(2) {
        e.push(0.5 * (w[0] + w[1]));
    }
    e.push(c[n - 1] + 0.5 * (c[n - 1] - c[n - 2]));
    e
}

/// Time × frequency heat map with a colour bar; frequency axis linear or
/// logarithmic (drawn as log10 f with labels in Hz), colour linear or
/// logarithmic (60 dB below the maximum). With `coi = Some(ω0)` (a Morlet
/// CWT) the cone of influence is shaded: within the e-folding time
/// `√2·s = √2·ω0/(2π f)` of either end of the record the transform feels the
/// edge (Torrence & Compo 1998, §3g).
#[allow(clippy::too_many_arguments)]
fn heat_map(
    path: &Path,
    title: &str,
    tf: &TimeFrequency,
    freq_scale: Scale,
    colour: Scale,
    label: &str,
    coi: Option<f64>,
) -> Result<(), CliError> {
    let size = (1100, 650);
    render!(
        path,
        size,
        draw_heat(title, tf, freq_scale, colour, label, 300, coi)
    )
}

/// The cone of influence's half-width at frequency `f` for a Morlet wavelet of wavenumber `w0`.
pub fn coi_time(f: f64, w0: f64) -> f64 {
    std::f64::consts::SQRT_2 * w0 / (2.0 * std::f64::consts::PI * f)
}

#[allow(clippy::too_many_arguments)]
fn draw_heat<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    tf: &TimeFrequency,
    freq_scale: Scale,
    colour: Scale,
    label: &str,
    max_columns: usize,
    coi: Option<f64>,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, ("sans-serif", 20)).map_err(err)?;
    let (main, bar) = root.split_horizontally(960);
    let log_f = freq_scale == Scale::Log;
    // rows: drop 0 Hz on a log axis
    let rows: Vec<usize> = (0..tf.freq.len())
        .filter(|&i| !log_f || tf.freq[i] > 0.0)
        .collect();
    let fy = |f: f64| if log_f { f.log10() } else { f };
    let y_centres: Vec<f64> = rows.iter().map(|&i| fy(tf.freq[i])).collect();
    let y_edges = edges(&y_centres);
    // columns: groups of consecutive times, each shown by its largest value (keeps ridges)
    let group = tf.time.len().div_ceil(max_columns).max(1);
    let cols: Vec<(f64, Vec<f64>)> = tf
        .time
        .chunks(group)
        .zip(tf.amp.chunks(group))
        .map(|(ts, amps)| {
            let t = 0.5 * (ts[0] + ts[ts.len() - 1]);
            let v = rows
                .iter()
                .map(|&i| amps.iter().map(|a| a[i]).fold(0.0, f64::max))
                .collect();
            (t, v)
        })
        .collect();
    let t_centres: Vec<f64> = cols.iter().map(|c| c.0).collect();
    let t_edges = edges(&t_centres);
    let vmax = cols
        .iter()
        .flat_map(|c| c.1.iter().copied())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let (c_lo, c_hi) = match colour {
        Scale::Log => (vmax.log10() - 3.0, vmax.log10()),
        Scale::Linear => (0.0, vmax),
    };
    let cval = |v: f64| match colour {
        Scale::Log => v.max(f64::MIN_POSITIVE).log10(),
        Scale::Linear => v,
    };
    let norm = |v: f64| ((cval(v) - c_lo) / (c_hi - c_lo)).clamp(0.0, 1.0);
    let label_f = |v: &f64| {
        if log_f {
            fmt_g(10f64.powf(*v))
        } else {
            fmt_g(*v)
        }
    };
    let (y0, y1) = (y_edges[0], y_edges[y_edges.len() - 1]);
    let mut chart = ChartBuilder::on(&main)
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(t_edges[0]..t_edges[t_edges.len() - 1], y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("time [s]")
        .y_desc(if log_f {
            "frequency [Hz] (log)"
        } else {
            "frequency [Hz]"
        })
        .y_label_formatter(&label_f)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .draw()
        .map_err(err)?;
    chart
        .draw_series(cols.iter().enumerate().flat_map(|(c, (_, v))| {
            let (ta, tb) = (t_edges[c], t_edges[c + 1]);
            let ye = &y_edges;
            v.iter().enumerate().map(move |(r, &a)| {
                Rectangle::new([(ta, ye[r]), (tb, ye[r + 1])], viridis(norm(a)).filled())
            })
        }))
        .map_err(err)?;
    if let Some(w0) = coi {
        let (ta, tb) = (tf.time[0], tf.time[tf.time.len() - 1]);
        let shade = WHITE.mix(0.55).filled();
        let mut left = Vec::new();
        let mut right = Vec::new();
        for (r, &i) in rows.iter().enumerate() {
            let tau = coi_time(tf.freq[i], w0).min(tb - ta);
            let (y_lo, y_hi) = (y_edges[r], y_edges[r + 1]);
            chart
                .draw_series([
                    Rectangle::new([(t_edges[0], y_lo), (ta + tau, y_hi)], shade),
                    Rectangle::new(
                        [(tb - tau, y_lo), (t_edges[t_edges.len() - 1], y_hi)],
                        shade,
                    ),
                ])
                .map_err(err)?;
            left.push((ta + tau, y_centres[r]));
            right.push((tb - tau, y_centres[r]));
        }
        for line in [left, right] {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    line,
                    WHITE.stroke_width(2),
                )))
                .map_err(err)?;
        }
    }
    let label_c = |v: &f64| match colour {
        Scale::Log => format!("{:.1e}", 10f64.powf(*v)),
        Scale::Linear => format!("{v:.2e}"),
    };
    crate::plot::colour_bar(&bar, (c_lo, c_hi), label, &viridis, Some(&label_c))?;
    root.present().map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shaded cone of influence is where the record's edge matters: for a
    /// sine of amplitude 1 the zero padding halves |W| at the edge itself (half
    /// the wavelet's Gaussian envelope is outside the record), and at the
    /// cone's boundary, `√2 σ_t` in (σ_t = ω0/(2π f), the envelope's standard
    /// deviation), the lost part is the Gaussian tail beyond √2 σ: |W| ≈
    /// Φ(√2) ≈ 0.92 of the amplitude, 0.99 a further σ_t in.
    #[test]
    fn issue17_the_cone_of_influence_bounds_the_edge_effect() {
        let (f, dt, w0) = (10.0, 1e-3, 6.0);
        let x: Vec<f64> = (0..2000)
            .map(|k| (2.0 * std::f64::consts::PI * f * k as f64 * dt).cos())
            .collect();
        let w = cwt(&x, dt, &[f], w0, &mut FftPlanner::new());
        let at = |t: f64| w[0][(t / dt).round() as usize];
        let coi = coi_time(f, w0);
        let sigma = w0 / (2.0 * std::f64::consts::PI * f);
        assert!((coi - std::f64::consts::SQRT_2 * sigma).abs() < 1e-15);
        assert!((at(0.0) - 0.5).abs() < 0.1, "at the edge {}", at(0.0));
        assert!((at(coi) - 0.92).abs() < 0.05, "at the cone {}", at(coi));
        assert!(at(coi + sigma) > 0.97, "inside {}", at(coi + sigma));
        assert!((at(1.0) - 1.0).abs() < 0.01, "mid-record {}", at(1.0));
    }
}
