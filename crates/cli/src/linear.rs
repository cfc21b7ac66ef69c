//! `kirchhoff equilibrium` and `kirchhoff modes`.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use kirchhoff_analysis::{equilibrium, linearize, modes, EquilibriumOptions};

use crate::CliError;
use kirchhoff_flatten::Dae;

fn flag_time(flag: &str, s: &Option<String>) -> Result<f64, CliError> {
    match s {
        None => Ok(0.0),
        Some(v) => crate::flags::quantity(
            flag,
            v,
            kirchhoff_netlist::Dimension::TIME,
            "a time (s, ms)",
        ),
    }
}

pub fn equilibrium_command(
    model: &Path,
    t: Option<String>,
    from_time: Option<String>,
    set: &[String],
    json: bool,
) -> Result<(), CliError> {
    let (m, mut dae) = crate::load(model)?;
    dae.set_params(&crate::simulate::parse_overrides_for(&dae, set)?)?;
    // Newton from the start values, or from where the transient has got to (a model whose
    // contacts and seals must first close, as an Amesim user runs to steady state first)
    let (t, y_start, p) = match &from_time {
        Some(_) => {
            let t_from = flag_time("--from-time", &from_time)?;
            let (y, p) = kirchhoff_sim::state_at(&m, &dae, t_from)?;
            let t = if t.is_some() {
                flag_time("--t", &t)?
            } else {
                t_from
            };
            (t, y, p)
        }
        None => (flag_time("--t", &t)?, dae.y0(), dae.p.clone()),
    };
    let opts = EquilibriumOptions {
        t,
        ..Default::default()
    };
    let eq = match equilibrium(&dae, &p, &y_start, &opts) {
        Ok(eq) => eq,
        Err(e) => {
            if json {
                let worst = match &e {
                    kirchhoff_analysis::AnalysisError::NoEquilibrium {
                        worst,
                        iterations,
                        residual,
                    } => serde_json::json!({
                        "iterations": iterations, "residual_norm": residual,
                        "worst": worst.iter().map(|(n, r)| serde_json::json!({"equation": n, "residual": r})).collect::<Vec<_>>()
                    }),
                    _ => serde_json::json!({}),
                };
                crate::output::outln!(
                    "{}",
                    serde_json::json!({"converged": false, "message": e.to_string(), "detail": worst})
                )?;
            }
            return Err(CliError::Analysis {
                flag: "equilibrium".into(),
                source: e,
            });
        }
    };
    let values = kirchhoff_sim::variable_values(&dae, t, &eq.y, &p);
    if json {
        let mut map = serde_json::Map::new();
        for (n, v) in &values {
            map.insert(n.clone(), serde_json::json!(v));
        }
        let report = serde_json::json!({
            "converged": true, "iterations": eq.iterations, "residual_norm": eq.residual_norm,
            "continuation_steps": eq.continuation_steps, "values": map,
        });
        crate::output::outln!("{report}")?;
    } else {
        crate::output::outln!(
            "equilibrium at t = {t}: converged in {} Newton iterations ({} continuation steps), scaled residual {:.3e}",
            eq.iterations, eq.continuation_steps, eq.residual_norm
        )?;
        for (i, s) in dae.states.iter().enumerate() {
            crate::output::outln!("  {:40} {:e}", s.name, eq.y[i])?;
        }
    }
    Ok(())
}

/// The modes of the linearisation at state `y` (time `t`, parameters `p`), with the
/// relations (contacts, friction modes) as they stand there.
pub fn modes_at(
    dae: &Dae,
    t: f64,
    y: &[f64],
    p: &[f64],
) -> Result<Vec<kirchhoff_analysis::Mode>, CliError> {
    let mut regs = vec![0.0; dae.scratch_len().max(1)];
    let live = dae.relations_now(t, y, p, &mut regs);
    let lin = linearize(dae, t, y, p, Some(&live)).map_err(|e| CliError::Analysis {
        flag: "modes".into(),
        source: e,
    })?;
    modes(&lin).map_err(|e| CliError::Analysis {
        flag: "modes".into(),
        source: e,
    })
}

/// The operating-point flags of `linearize` and `freqresp` (those of `modes`).
#[derive(clap::Args, Debug)]
pub struct PointArgs {
    /// The operating point: `equilibrium` (default).
    #[arg(long)]
    pub at: Option<String>,
    /// Linearise at the transient's state at this time instead (as `modes --at-time`).
    #[arg(long, allow_hyphen_values = true)]
    pub at_time: Option<String>,
    /// Start the equilibrium's Newton from the transient's state at this time (as
    /// `modes --from-time`).
    #[arg(long, allow_hyphen_values = true)]
    pub from_time: Option<String>,
}

/// (t, y, p with the discrete state at t, kind: "equilibrium" or "time").
pub type OperatingPoint = (f64, Vec<f64>, Vec<f64>, &'static str);

/// The operating point of `modes`, `linearize` and `freqresp`: the static
/// equilibrium (`--at equilibrium`, the default), its Newton started from the
/// transient's state at `--from-time S`, or the transient's state itself at
/// `--at-time S` (contacts closed, friction and seal modes as they stand
/// there).
pub fn operating_point(
    m: &kirchhoff_netlist::Model,
    dae: &Dae,
    point: &PointArgs,
) -> Result<OperatingPoint, CliError> {
    let PointArgs {
        at,
        at_time,
        from_time,
    } = point;
    if let Some(a) = &at {
        if a != "equilibrium" {
            return Err(CliError::Flag {
                flag: "--at".into(),
                message: format!("`{a}`: expected `equilibrium` (or use --at-time S)"),
            });
        }
    }
    if at_time.is_some() && from_time.is_some() {
        return Err(CliError::Flag {
            flag: "--from-time".into(),
            message: "starts the equilibrium search of `--at equilibrium`; with --at-time the modes are taken at the transient's state itself, so give one of the two".into(),
        });
    }
    if at_time.is_some() {
        let t = flag_time("--at-time", at_time)?;
        let (y, p) = kirchhoff_sim::state_at(m, dae, t)?;
        return Ok((t, y, p, "time"));
    }
    let (t, y_start, p) = match &from_time {
        Some(_) => {
            let t = flag_time("--from-time", from_time)?;
            let (y, p) = kirchhoff_sim::state_at(m, dae, t)?;
            (t, y, p)
        }
        None => (0.0, dae.y0(), dae.p.clone()),
    };
    let opts = EquilibriumOptions {
        t,
        ..Default::default()
    };
    let eq = equilibrium(dae, &p, &y_start, &opts).map_err(|e| CliError::Analysis {
        flag: "--at equilibrium".into(),
        source: e,
    })?;
    Ok((t, eq.y, p, "equilibrium"))
}

/// Which modes `modes` lists.
pub struct ModeFilter {
    /// Only up to this frequency (Hz).
    pub max_freq: Option<f64>,
    /// Only complex pairs larger than the spectrum's round-off
    /// ([`kirchhoff_analysis::round_off`]): no real eigenvalues, no rigid-body
    /// or free coordinates at ±10⁻¹¹.
    pub oscillatory: bool,
}

pub fn modes_command(
    model: &Path,
    at: Option<String>,
    at_time: Option<String>,
    from_time: Option<String>,
    set: &[String],
    shown: ModeFilter,
    json: bool,
) -> Result<(), CliError> {
    let (m, mut dae) = crate::load(model)?;
    dae.set_params(&crate::simulate::parse_overrides_for(&dae, set)?)?;
    let point = PointArgs {
        at,
        at_time,
        from_time,
    };
    let (t, y, p, kind) = operating_point(&m, &dae, &point)?;
    let mut ms = modes_at(&dae, t, &y, &p)?;
    if shown.oscillatory {
        let tol = kirchhoff_analysis::round_off(&ms);
        ms.retain(|m| m.im != 0.0 && m.re.hypot(m.im) > tol);
    }
    if let Some(f) = shown.max_freq {
        ms.retain(|m| m.freq_hz <= f);
    }
    if json {
        let list: Vec<serde_json::Value> = ms
            .iter()
            .map(|m| {
                let mut shape = serde_json::Map::new();
                for e in &m.shape {
                    shape.insert(e.name.clone(), serde_json::json!({"mag": e.mag, "phase_deg": e.phase_deg}));
                }
                let mut part = serde_json::Map::new();
                for (c, v) in &m.participation {
                    part.insert(c.clone(), serde_json::json!(v));
                }
                serde_json::json!({"index": m.index, "freq_hz": m.freq_hz, "damping_ratio": m.damping_ratio,
                    "re": m.re, "im": m.im, "stable": m.stable, "shape": shape, "participation": part})
            })
            .collect();
        crate::output::outln!(
            "{}",
            serde_json::json!({"operating_point": {"time": t, "kind": kind}, "modes": list})
        )?;
    } else {
        crate::output::outln!(
            "{} mode{} at the {kind} (t = {t}):",
            ms.len(),
            if ms.len() == 1 { "" } else { "s" }
        )?;
        crate::output::outln!(
            "{:>4} {:>14} {:>12} {:>14} {:>14}  stable  where it lives (participation)",
            "#",
            "freq [Hz]",
            "zeta",
            "Re",
            "Im"
        )?;
        for m in &ms {
            let mut top: Vec<_> = m
                .participation
                .iter()
                .filter(|(_, v)| *v > 0.05)
                .map(|(c, v)| format!("{c} {:.0}%", 100.0 * v))
                .collect();
            top.truncate(3);
            crate::output::outln!(
                "{:>4} {:>14.6} {:>12.3e} {:>14.6e} {:>14.6e}  {:6}  {}",
                m.index,
                m.freq_hz,
                m.damping_ratio + 0.0,
                m.re,
                m.im,
                if m.stable { "yes" } else { "NO" },
                top.join(", ")
            )?;
        }
    }
    Ok(())
}

/// One `--param NAME=START:STOP:COUNT`.
pub fn parse_range(s: &str, log: bool) -> Result<(String, Vec<f64>), CliError> {
    let flag = format!("--param {s}");
    let bad = |m: &str| CliError::Flag {
        flag: flag.clone(),
        message: m.into(),
    };
    let (name, range) = s
        .split_once('=')
        .filter(|(_, r)| r.split(':').count() == 3)
        .ok_or_else(|| bad("expected NAME=START:STOP:COUNT"))?;
    let values = crate::flags::grid(&flag, range, crate::flags::Spacing::Linear)?;
    if log && !(values[0] > 0.0 && values[values.len() - 1] > 0.0) {
        return Err(bad("--log needs positive START and STOP"));
    }
    let spacing = if log {
        crate::flags::Spacing::Log
    } else {
        crate::flags::Spacing::Linear
    };
    let values = crate::flags::grid(&flag, range, spacing)?;
    Ok((name.trim().to_string(), values))
}

#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    pub model: std::path::PathBuf,
    /// NAME=START:STOP:COUNT (once or twice).
    #[arg(long = "param", required = true, allow_hyphen_values = true)]
    pub params: Vec<String>,
    /// Logarithmic spacing.
    #[arg(long)]
    pub log: bool,
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    #[arg(long, value_parser = crate::flags::finite)]
    pub max_freq: Option<f64>,
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// Locate each crossing of the imaginary axis by bisection (one swept parameter).
    #[arg(long)]
    pub refine_hopf: bool,
    /// Root locus (one parameter) or stability map (two), .png or .svg.
    #[arg(long)]
    pub plot: Option<std::path::PathBuf>,
    /// Start each point's equilibrium search from the state its transient reaches at this time
    /// (as `modes --from-time`); sources are evaluated there.
    #[arg(long, allow_hyphen_values = true)]
    pub from_time: Option<String>,
    /// Count a real eigenvalue −σ at σ/2π (the |λ|/2π of the oscillatory modes; AMESim's and
    /// MATLAB's `damp` convention) for --max-freq and the plots, not at 0 Hz; the CSV is unchanged.
    #[arg(long)]
    pub natural_freq: bool,
}

pub fn sweep_command(args: SweepArgs) -> Result<(), CliError> {
    use std::fmt::Write as _;
    let (m, mut dae) = crate::load(&args.model)?;
    dae.set_params(&crate::simulate::parse_overrides_for(&dae, &args.set)?)?;
    if args.params.len() > 2 {
        return Err(CliError::Flag {
            flag: "--param".into(),
            message: "at most two swept parameters".into(),
        });
    }
    let ranges: Vec<(String, Vec<f64>)> = args
        .params
        .iter()
        .map(|s| parse_range(s, args.log))
        .collect::<Result<_, _>>()?;
    for (n, _) in &ranges {
        if !dae.params.by_name.contains_key(n) {
            return Err(CliError::Flag {
                flag: format!("--param {n}"),
                message: "no such parameter; model parameters are `name`, component parameters `component.param`".into(),
            });
        }
        dae.params.check_overridable(&format!("--param {n}"), n)?;
    }
    let names: Vec<String> = ranges.iter().map(|r| r.0.clone()).collect();
    // a range reaching outside a parameter's physical domain (a mass ≤ 0) is refused
    // before the sweep: the domains are intervals, so the ends of the ranges tell
    for v in &ranges {
        for x in [v.1.first(), v.1.last()].into_iter().flatten() {
            let fixed: Vec<f64> = ranges.iter().map(|r| r.1[0]).collect();
            let mut at = fixed;
            let k = names.iter().position(|n| *n == v.0).unwrap_or(0);
            at[k] = *x;
            kirchhoff_analysis::params_with(&dae, &names, &at)?;
        }
    }
    // check the destination before the (long) computation, so that an
    // interrupted sweep can always write what it finished
    if let Some(o) = &args.out {
        crate::simulate::refuse_overwrite_inputs("--out", o, &m)?;
        if o.extension().and_then(|e| e.to_str()) != Some("csv") {
            return Err(CliError::Flag {
                flag: "--out".into(),
                message: format!(
                    "`{}`: the sweep table is CSV; name the file .csv",
                    o.display()
                ),
            });
        }
    }
    let t_from = match &args.from_time {
        Some(_) => Some(flag_time("--from-time", &args.from_time)?),
        None => None,
    };
    // with --from-time every point runs its own transient (its parameters change where the
    // contacts close and the seals slip) and starts Newton from where that transient got to
    let starts = kirchhoff_sim::SweepStarts::new(&m, &dae, t_from);
    let stop = interrupt_flag();
    let lines = match ranges.get(1) {
        None => kirchhoff_sim::sweep(&starts, &names, &ranges[0].1, None, &|| {}, stop),
        Some((_, second)) => {
            let bar = indicatif::ProgressBar::new(second.len() as u64);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} lines ({elapsed} elapsed, {eta} left)",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            let tick = || bar.inc(1);
            let grid =
                kirchhoff_sim::sweep(&starts, &names, &ranges[0].1, Some(second), &tick, stop);
            bar.finish_and_clear();
            grid
        }
    };
    let interrupted = stop.load(Ordering::Relaxed);
    // the frequency --max-freq and the plots go by (freq_hz is |λ|/2π, 0 for a real λ)
    let freq_of = |m: &kirchhoff_analysis::Mode| {
        if args.natural_freq {
            m.re.hypot(m.im) / (2.0 * std::f64::consts::PI)
        } else {
            m.freq_hz
        }
    };
    let mut csv = String::new();
    let _ = writeln!(
        csv,
        "{},mode,freq_hz,damping_ratio,re,im,stable",
        names.join(",")
    );
    let mut failures = Vec::new();
    for line in &lines {
        for point in line {
            match point {
                Ok(pt) => {
                    let vals: Vec<String> = pt.values.iter().map(|v| format!("{v:e}")).collect();
                    for m in &pt.modes {
                        if args.max_freq.is_some_and(|f| freq_of(m) > f) {
                            continue;
                        }
                        let _ = writeln!(
                            csv,
                            "{},{},{:e},{:e},{:e},{:e},{}",
                            vals.join(","),
                            m.index,
                            m.freq_hz,
                            m.damping_ratio,
                            m.re,
                            m.im,
                            m.stable
                        );
                    }
                }
                Err(e) => failures.push(e.clone()),
            }
        }
    }
    if !failures.is_empty() {
        eprintln!(
            "warning: {} sweep points failed; first: {}",
            failures.len(),
            failures[0]
        );
    }
    // a sweep none of whose points could be computed has no result to give (issue 18.15)
    let computed = lines.iter().flatten().filter(|p| p.is_ok()).count();
    if !interrupted && computed == 0 && !failures.is_empty() {
        return Err(CliError::SweepFailed {
            points: failures.len(),
            first: failures[0].to_string(),
        });
    }
    if interrupted {
        let done = lines.iter().map(Vec::len).sum();
        let total = ranges.iter().map(|r| r.1.len()).product();
        let written = match &args.out {
            Some(path) => {
                write_file(path, &csv)?;
                Some(path.display().to_string())
            }
            None => {
                crate::output::out!("{csv}")?;
                None
            }
        };
        return Err(CliError::Interrupted {
            done,
            total,
            written,
        });
    }
    if let Some(plot) = &args.plot {
        crate::simulate::refuse_overwrite_inputs("--plot", plot, &m)?;
        crate::plot::register_font()?;
        let title = args
            .model
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        if ranges.len() == 1 {
            let pts: Vec<(f64, f64, f64, f64, bool)> = lines[0]
                .iter()
                .filter_map(|p| p.as_ref().ok())
                .flat_map(|p| {
                    p.modes
                        .iter()
                        .map(move |m| (p.values[0], m.re, m.im, freq_of(m), m.stable))
                })
                .filter(|x| args.max_freq.is_none_or(|f| x.3 <= f))
                .collect();
            let freq_label = if args.natural_freq {
                "|λ|/2π [Hz] (real λ included)"
            } else {
                "frequency [Hz]"
            };
            crate::plot::root_locus(
                plot,
                &title,
                &param_label(&dae, &names[0]),
                freq_label,
                &pts,
            )?;
        } else {
            let cells: Vec<(f64, f64, Option<f64>)> = lines
                .iter()
                .flatten()
                .filter_map(|p| p.as_ref().ok())
                .map(|p| {
                    let worst = p
                        .modes
                        .iter()
                        .filter(|m| !m.stable)
                        .max_by(|a, b| a.re.total_cmp(&b.re))
                        .map(freq_of);
                    (p.values[0], p.values[1], worst)
                })
                .collect();
            crate::plot::stability_map(
                plot,
                &title,
                (&param_label(&dae, &names[0]), &param_label(&dae, &names[1])),
                &cells,
            )?;
        }
    }
    match &args.out {
        Some(path) => write_file(path, &csv)?,
        // with --refine-hopf standard output carries the JSON report alone
        None if !args.refine_hopf => crate::output::out!("{csv}")?,
        None => {}
    }
    if args.refine_hopf {
        if ranges.len() != 1 {
            return Err(CliError::Flag {
                flag: "--refine-hopf".into(),
                message: "needs exactly one swept parameter".into(),
            });
        }
        let hopf = starts.with(|start| {
            kirchhoff_analysis::refine_hopf_with(&dae, &names[0], &lines[0], start, 1e-6)
        });
        let list: Vec<serde_json::Value> = hopf
            .iter()
            .map(|h| {
                serde_json::json!({"param": names[0], "value": h.value, "freq_hz": h.freq_hz,
                    "to": if h.to_unstable { "unstable" } else { "stable" }})
            })
            .collect();
        crate::output::outln!("{}", serde_json::json!({ "hopf": list }))?;
    }
    Ok(())
}

/// A swept parameter with its SI unit, for plot axes: `k_pad [N/m]`.
pub fn param_label(dae: &Dae, name: &str) -> String {
    let dim = dae
        .params
        .by_name
        .get(name)
        .and_then(|&i| dae.params.dims.get(i as usize).copied().flatten());
    match dim {
        Some(d) if !d.is_none() => format!("{name} [{}]", d.si_name()),
        _ => name.to_string(),
    }
}

fn write_file(path: &std::path::Path, text: &str) -> Result<(), CliError> {
    crate::output::write_file(path, text)
}

/// Set by the first Ctrl-C (SIGINT): the sweep stops dispatching points and
/// writes what it finished. A second Ctrl-C ends the process at once.
fn interrupt_flag() -> &'static AtomicBool {
    static FLAG: AtomicBool = AtomicBool::new(false);
    static INSTALL: std::sync::Once = std::sync::Once::new();
    INSTALL.call_once(|| {
        // without a handler (another one is installed) Ctrl-C keeps its
        // default effect, ending the process: nothing is silently lost
        let _ = ctrlc::set_handler(|| {
            if FLAG.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
        });
    });
    &FLAG
}

#[derive(clap::Args, Debug)]
pub struct FreqrespArgs {
    pub model: std::path::PathBuf,
    /// The input: a parameter (model `name` or `component.param`, e.g. a source's amplitude).
    #[arg(long)]
    pub input: String,
    /// The output: a variable such as `mass.x`.
    #[arg(long)]
    pub output: String,
    /// START:STOP:COUNT in Hz (logarithmic spacing when START > 0, else linear).
    #[arg(long)]
    pub freq: String,
    #[command(flatten)]
    pub point: PointArgs,
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// Bode plot (.png or .svg).
    #[arg(long)]
    pub plot: Option<std::path::PathBuf>,
}

pub fn freqresp_command(args: FreqrespArgs) -> Result<(), CliError> {
    use std::fmt::Write as _;
    let (m, mut dae) = crate::load(&args.model)?;
    dae.set_params(&crate::simulate::parse_overrides_for(&dae, &args.set)?)?;
    let input = *dae.params.by_name.get(&args.input).ok_or_else(|| CliError::Flag {
        flag: format!("--input {}", args.input),
        message: "no such parameter; the input is a parameter such as a source's amplitude (`load.k`)".into(),
    })?;
    dae.params
        .check_overridable(&format!("--input {}", args.input), &args.input)?;
    if !dae.variables.contains_key(&args.output) {
        return Err(CliError::Flag {
            flag: format!("--output {}", args.output),
            message: "no such variable".into(),
        });
    }
    // logarithmic spacing when START > 0, else linear
    let flag = format!("--freq {}", args.freq);
    let bad = |m: &str| CliError::Flag {
        flag: flag.clone(),
        message: m.into(),
    };
    let linear = crate::flags::grid(&flag, &args.freq, crate::flags::Spacing::Linear)?;
    let (a, b) = (linear[0], linear[linear.len() - 1]);
    if b <= a {
        return Err(bad("need STOP > START"));
    }
    let freqs: Vec<f64> = if a > 0.0 {
        crate::flags::grid(&flag, &args.freq, crate::flags::Spacing::Log)?
    } else {
        linear
    };
    let (t, y, p, _) = operating_point(&m, &dae, &args.point)?;
    let resp = kirchhoff_analysis::frequency_response(&dae, t, &y, &p, input, &args.output, &freqs)
        .map_err(|e| CliError::Analysis {
            flag: "freqresp".into(),
            source: e,
        })?;
    if let Some(o) = &args.out {
        crate::simulate::refuse_overwrite_inputs("--out", o, &m)?;
        if o.extension().and_then(|e| e.to_str()) != Some("csv") {
            return Err(CliError::Flag {
                flag: "--out".into(),
                message: format!("`{}`: the response is CSV; name the file .csv", o.display()),
            });
        }
    }
    let mut csv = String::from("freq_hz,mag,phase_deg,re,im\n");
    for r in &resp {
        let _ = writeln!(
            csv,
            "{:e},{:e},{:e},{:e},{:e}",
            r.freq_hz,
            r.mag(),
            r.phase_deg(),
            r.re,
            r.im
        );
    }
    match &args.out {
        Some(path) => crate::output::write_file(path, &csv)?,
        None => crate::output::out!("{csv}")?,
    }
    if let Some(plot) = &args.plot {
        crate::simulate::refuse_overwrite_inputs("--plot", plot, &m)?;
        crate::plot::register_font()?;
        let lf: Vec<f64> = resp.iter().map(|r| r.freq_hz.log10()).collect();
        let cols = vec![
            (
                format!("|{} / {}| [dB]", args.output, args.input),
                resp.iter().map(|r| 20.0 * r.mag().log10()).collect(),
            ),
            (
                "phase [deg]".to_string(),
                resp.iter().map(|r| r.phase_deg()).collect(),
            ),
        ];
        crate::plot::xy_plot(
            plot,
            "frequency response",
            "log10 frequency [Hz]",
            &lf,
            &cols,
        )?;
    }
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct LinearizeArgs {
    pub model: std::path::PathBuf,
    /// Input parameters (repeatable).
    #[arg(long = "input")]
    pub inputs: Vec<String>,
    /// Output variables (repeatable).
    #[arg(long = "output")]
    pub outputs: Vec<String>,
    #[command(flatten)]
    pub point: PointArgs,
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Write the JSON here instead of standard output.
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
}

fn matrix_json(m: &nalgebra::DMatrix<f64>) -> serde_json::Value {
    serde_json::json!((0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect::<Vec<_>>())
        .collect::<Vec<_>>())
}

/// `kirchhoff linearize`: the descriptor form (E, A, B, C, D) and the reduced state space at the equilibrium, as JSON.
pub fn linearize_command(args: LinearizeArgs) -> Result<(), CliError> {
    let (m, mut dae) = crate::load(&args.model)?;
    dae.set_params(&crate::simulate::parse_overrides_for(&dae, &args.set)?)?;
    let mut inputs = Vec::new();
    for i in &args.inputs {
        inputs.push(*dae.params.by_name.get(i).ok_or_else(|| CliError::Flag {
            flag: format!("--input {i}"),
            message: "no such parameter".into(),
        })?);
        dae.params.check_overridable(&format!("--input {i}"), i)?;
    }
    for o in &args.outputs {
        if !dae.variables.contains_key(o) {
            return Err(CliError::Flag {
                flag: format!("--output {o}"),
                message: "no such variable".into(),
            });
        }
    }
    let (t, y, p, kind) = operating_point(&m, &dae, &args.point)?;
    let d =
        kirchhoff_analysis::descriptor(&dae, t, &y, &p, &inputs, &args.outputs).map_err(|e| {
            CliError::Analysis {
                flag: "linearize".into(),
                source: e,
            }
        })?;
    let mut op = serde_json::Map::new();
    for (s, v) in d.states.iter().zip(&y) {
        op.insert(s.clone(), serde_json::json!(v));
    }
    let report = serde_json::json!({
        "operating_point": {"time": t, "kind": kind, "values": op},
        "descriptor": {"states": d.states, "differential": d.differential, "inputs": d.inputs, "outputs": d.outputs,
                       "E": matrix_json(&d.e), "A": matrix_json(&d.a), "B": matrix_json(&d.b), "C": matrix_json(&d.c), "D": matrix_json(&d.d)},
        "state_space": {"states": &d.states[..d.differential], "A": matrix_json(&d.ar), "B": matrix_json(&d.br), "C": matrix_json(&d.cr), "D": matrix_json(&d.dr)},
    });
    let text = serde_json::to_string_pretty(&report).unwrap_or_default();
    if let Some(o) = &args.out {
        crate::simulate::refuse_overwrite_inputs("--out", o, &m)?;
    }
    match &args.out {
        Some(path) => crate::output::write_file(path, text)?,
        None => crate::output::outln!("{text}")?,
    }
    Ok(())
}
