//! `kirchhoff orbit`: a periodic orbit, its multipliers and one period of chosen variables.

use std::path::PathBuf;

use kirchhoff_netlist::Dimension;
use kirchhoff_sim::orbit::{orbit, OrbitError, OrbitReport, OrbitRequest, OrbitStart};

use crate::CliError;

#[derive(clap::Args, Debug)]
pub struct OrbitArgs {
    pub model: PathBuf,
    /// Start from the state the transient reaches at this time (default: the end of the
    /// model's experiment); sources are held at their values there.
    #[arg(long, allow_hyphen_values = true, conflicts_with = "from_hopf")]
    pub from_time: Option<String>,
    /// Start from the small cycle predicted by the first Lyapunov coefficient of the
    /// equilibrium at the current parameters (just past a Hopf point of `sweep --refine-hopf`).
    #[arg(long)]
    pub from_hopf: bool,
    /// With --from-hopf: the bifurcation parameter, for dRe λ/dNAME, the Hopf point and the
    /// amplitude law A ≈ slope·√|NAME − NAME_H|.
    #[arg(long, value_name = "NAME", requires = "from_hopf")]
    pub param: Option<String>,
    /// A first guess of the period (default: the flow's first return, or 2π/ω at a Hopf point).
    #[arg(long, allow_hyphen_values = true)]
    pub period: Option<String>,
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Variables to report (comma-separated; default: the model's outputs, else its states).
    #[arg(long, value_delimiter = ',')]
    pub vars: Option<Vec<String>>,
    /// Write one period of the variables as CSV.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    /// Plot one period of the variables (SVG or PNG by extension).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Relative tolerance of the orbit integrator.
    #[arg(long, value_parser = crate::flags::finite)]
    pub rtol: Option<f64>,
    /// Points of the written period (uniform in time, both ends).
    #[arg(long, default_value_t = 1001)]
    pub samples: usize,
}

impl From<OrbitError> for CliError {
    fn from(e: OrbitError) -> Self {
        match e {
            OrbitError::Sim(e) => e.into(),
            OrbitError::Analysis { stage, source } => CliError::Analysis {
                flag: format!("orbit ({stage})"),
                source,
            },
            OrbitError::NoStartTime => CliError::Flag {
                flag: "--from-time".into(),
                message: "the model's experiment has no t_end: give the start time".into(),
            },
            e @ OrbitError::NoPredictedCycle { .. } => CliError::Flag {
                flag: "--from-hopf".into(),
                message: e.to_string().trim_start_matches("from_hopf: ").to_string(),
            },
            OrbitError::BadPeriod(t) => CliError::Flag {
                flag: "--period".into(),
                message: format!("must be a positive time, got {t}"),
            },
        }
    }
}

fn time_flag(flag: &str, text: &Option<String>) -> Result<Option<f64>, CliError> {
    text.as_ref()
        .map(|t| crate::flags::quantity(flag, t, Dimension::TIME, "a time (s, ms)"))
        .transpose()
}

pub fn command(args: OrbitArgs) -> Result<(), CliError> {
    let (model, mut dae) = crate::load(&args.model)?;
    dae.set_params(&crate::simulate::parse_overrides_for(&dae, &args.set)?)?;
    if args.samples < 3 {
        return Err(CliError::Flag {
            flag: "--samples".into(),
            message: format!("at least 3 points of the period, got {}", args.samples),
        });
    }
    let mut options = kirchhoff_analysis::orbit::OrbitOptions {
        samples: args.samples,
        ..Default::default()
    };
    if let Some(r) = args.rtol {
        if !(r > 0.0 && r < 1.0) {
            return Err(CliError::Flag {
                flag: "--rtol".into(),
                message: format!("must lie in (0, 1), got {r}"),
            });
        }
        options.rtol = r;
    }
    let start = if args.from_hopf {
        OrbitStart::FromHopf
    } else {
        OrbitStart::FromTime(time_flag("--from-time", &args.from_time)?)
    };
    let req = OrbitRequest {
        start,
        period: time_flag("--period", &args.period)?,
        vars: args.vars.clone(),
        hopf_param: args.param.clone(),
        options,
    };
    for (flag, out) in [("--out", &args.out), ("--plot", &args.plot)] {
        if let Some(out) = out {
            crate::simulate::refuse_overwrite_inputs(flag, out, &model)?;
        }
    }
    let report = orbit(&model, &dae, &req)?;
    if let Some(path) = &args.out {
        write_csv(path, &report)?;
    }
    if let Some(path) = &args.plot {
        crate::plot::register_font()?;
        let columns: Vec<(String, Vec<f64>)> = report
            .names
            .iter()
            .zip(&report.units)
            .zip(&report.columns)
            .map(|((n, u), c)| {
                let label = if u.is_empty() {
                    n.clone()
                } else {
                    format!("{n} [{u}]")
                };
                (label, c.clone())
            })
            .collect();
        let title = format!(
            "{}: periodic orbit, T = {:.6e} s ({})",
            model.name,
            report.orbit.period,
            if report.orbit.stable {
                "stable"
            } else {
                "unstable"
            }
        );
        crate::plot::xy_plot(
            path,
            &title,
            "time in the period [s]",
            &report.orbit.time,
            &columns,
        )?;
    }
    if !report.switching.is_empty() {
        eprintln!(
            "warning: relations switch along the orbit ({}): the flow is integrated through them as smooth, the monodromy has no saltation terms (multipliers approximate)",
            report.switching.join("; ")
        );
    }
    let text = if args.json {
        format!("{}\n", to_json(&report))
    } else {
        text_report(&report)
    };
    crate::output::print(&text)
}

fn write_csv(path: &std::path::Path, r: &OrbitReport) -> Result<(), CliError> {
    let text = crate::simulate::csv_text(&r.orbit.time, &r.names, &r.columns);
    crate::output::write_file(path, text)
}

fn to_json(r: &OrbitReport) -> serde_json::Value {
    let o = &r.orbit;
    let multipliers: Vec<_> = o
        .multipliers
        .iter()
        .map(|m| serde_json::json!({"re": m.re, "im": m.im, "modulus": m.modulus(), "trivial": m.trivial}))
        .collect();
    let vars: Vec<_> = r
        .stats
        .iter()
        .zip(&r.units)
        .map(|(s, u)| {
            serde_json::json!({"name": s.name, "unit": u, "min": s.min, "max": s.max,
                "mean": s.mean, "rms": s.rms, "amplitude": s.amplitude})
        })
        .collect();
    let hopf = r.hopf.as_ref().map(|h| {
        let nf = &h.normal_form;
        serde_json::json!({
            "omega": nf.omega, "freq_hz": nf.omega / (2.0 * std::f64::consts::PI),
            "re": nf.re, "l1": nf.l1,
            "kind": if nf.supercritical() { "supercritical" } else { "subcritical" },
            "radius": h.radius,
            "predicted_amplitudes": nf.states.iter().zip(&h.amplitudes)
                .map(|(n, a)| serde_json::json!({"state": n, "amplitude": a})).collect::<Vec<_>>(),
            "amplitude_law": h.law.as_ref().map(|l| serde_json::json!({
                "param": l.param, "dre_dparam": l.dre_dparam, "hopf_value": l.hopf_value,
                "slopes": nf.states.iter().zip(&l.slopes)
                    .map(|(n, s)| serde_json::json!({"state": n, "slope": s})).collect::<Vec<_>>(),
            })),
        })
    });
    serde_json::json!({
        "period": o.period, "freq_hz": 1.0 / o.period, "stable": o.stable,
        "iterations": o.iterations, "residual": o.residual, "steps": o.steps,
        "multipliers": multipliers, "variables": vars, "hopf": hopf,
        "switching_relations": r.switching,
        "monodromy_exact": r.switching.is_empty(),
    })
}

fn text_report(r: &OrbitReport) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let o = &r.orbit;
    if let Some(h) = &r.hopf {
        let nf = &h.normal_form;
        let _ = writeln!(
            out,
            "Hopf analysis: ω = {:.6e} rad/s ({:.6e} Hz), Re λ = {:.3e} 1/s, l1 = {:.6e} ({}), predicted radius {:.3e}",
            nf.omega,
            nf.omega / (2.0 * std::f64::consts::PI),
            nf.re,
            nf.l1,
            if nf.supercritical() { "supercritical" } else { "subcritical" },
            h.radius
        );
        if let Some(l) = &h.law {
            let (k, slope) = l
                .slopes
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                .map(|(k, s)| (k, *s))
                .unwrap_or((0, f64::NAN));
            let _ = writeln!(
                out,
                "  dRe λ/d{} = {:.6e}, Hopf point {} = {:.9e}; amplitude law (largest) {} ≈ {:.4e}·√|{} − {:.6e}|",
                l.param,
                l.dre_dparam,
                l.param,
                l.hopf_value,
                nf.states.get(k).map(String::as_str).unwrap_or(""),
                slope,
                l.param,
                l.hopf_value
            );
        }
    }
    let _ = writeln!(
            out,
        "periodic orbit: T = {:.9e} s ({:.6e} Hz), {}; {} Newton iterations, mismatch {:.2e}, {} steps per period",
        o.period,
        1.0 / o.period,
        if o.stable { "stable" } else { "unstable" },
        o.iterations,
        o.residual,
        o.steps
    );
    let _ = writeln!(
        out,
        "Floquet multipliers (|μ| < 1 for every non-trivial one: stable):"
    );
    for m in &o.multipliers {
        let _ = writeln!(
            out,
            "  {:>14.6e} {:+.6e}i   |μ| = {:.6e}{}",
            m.re,
            m.im,
            m.modulus(),
            if m.trivial {
                "   (trivial: the flow direction)"
            } else {
                ""
            }
        );
    }
    let _ = writeln!(
        out,
        "  {:40} {:>13} {:>13} {:>13} {:>13} {:>13}",
        "variable", "min", "max", "mean", "rms", "amplitude"
    );
    for (s, u) in r.stats.iter().zip(&r.units) {
        let name = if u.is_empty() {
            s.name.clone()
        } else {
            format!("{} [{u}]", s.name)
        };
        let _ = writeln!(
            out,
            "  {:40} {:>13.5e} {:>13.5e} {:>13.5e} {:>13.5e} {:>13.5e}",
            name, s.min, s.max, s.mean, s.rms, s.amplitude
        );
    }
    out
}
