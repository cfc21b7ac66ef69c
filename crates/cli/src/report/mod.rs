//! `kirchhoff report`: one self-contained HTML file about a model — its
//! diagram, parameters, check summary and, when asked, interactive time
//! plots of a transient, the modes at the equilibrium and a parameter sweep.
//!
//! The numbers come from the commands' own code paths, called from
//! [`gather`] alone (simulate's setup and run, modes' linearisation, the
//! analysis crate's sweep), so the report shows what `simulate`, `modes` and
//! `sweep` print. [`page`] turns them into HTML; the plots are drawn in the
//! browser by uPlot (MIT licence, vendored in crates/cli/assets/), embedded
//! in the file so that it opens without a network.

mod page;

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use kirchhoff_flatten::Dae;
use kirchhoff_netlist::{Dimension, Model};

use crate::simulate::SimulateArgs;
use crate::CliError;
use kirchhoff_sim::SimResult as SimulationResult;

#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    pub model: PathBuf,
    /// The HTML file to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Run the transient (the model's experiment, or --t-end) and plot its outputs.
    #[arg(long)]
    pub simulate: bool,
    /// List the modes at the static equilibrium (or at --at-time).
    #[arg(long)]
    pub modes: bool,
    /// With --modes: take them at the transient's state at this time (as `modes --at-time`),
    /// for a model without a static equilibrium (a spinning disc).
    #[arg(long, allow_hyphen_values = true)]
    pub at_time: Option<String>,
    /// Sweep one parameter, NAME=START:STOP:COUNT: modes at each point's equilibrium.
    #[arg(long, allow_hyphen_values = true, value_name = "NAME=START:STOP:COUNT")]
    pub sweep: Option<String>,
    /// Logarithmic spacing of the sweep.
    #[arg(long)]
    pub log: bool,
    /// Override a parameter: NAME=VALUE.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// End time of the transient (overrides the model's experiment).
    #[arg(long, allow_hyphen_values = true)]
    pub t_end: Option<String>,
    /// Variables to plot (comma separated); default: the model's outputs.
    #[arg(long, value_delimiter = ',')]
    pub vars: Option<Vec<String>>,
    /// Initial display units (UNIT or VAR=UNIT, comma separated); the page can change them.
    #[arg(long, value_delimiter = ',')]
    pub units: Vec<String>,
    /// Variables overlaid in one plot (comma separated; repeatable); default: one plot per unit.
    #[arg(long = "plot-group", value_name = "A,B")]
    pub plot_group: Vec<String>,
    /// Only modes up to this frequency [Hz] (table and sweep).
    #[arg(long)]
    pub max_freq: Option<f64>,
    /// Draw super-components' inner components in the diagram.
    #[arg(long)]
    pub expand: bool,
}

/// One mode at one sweep point: (mode index, frequency [Hz], damping ratio, stable).
pub type ModeAt = (usize, f64, f64, bool);

/// A parameter sweep's modes.
pub struct SweepData {
    pub label: String,
    pub values: Vec<f64>,
    /// Per point: its modes.
    pub modes: Vec<Vec<ModeAt>>,
    pub failures: usize,
}

/// Everything the page shows.
pub struct ReportData<'a> {
    pub model: &'a Model,
    pub dae: &'a Dae,
    pub transient: Option<SimulationResult>,
    pub panels: Vec<Vec<usize>>,
    pub units: crate::display::UnitChoice,
    pub modes: Option<Vec<kirchhoff_analysis::Mode>>,
    /// The time of the transient the modes were taken at; `None`: the static equilibrium.
    pub modes_at: Option<f64>,
    pub sweep: Option<SweepData>,
}

/// The default plots: the `--plot-group`s, then one plot per display unit.
fn default_panels(
    names: &[String],
    dims: &[Dimension],
    groups: &[String],
) -> Result<Vec<Vec<usize>>, CliError> {
    let mut panels = crate::plot::parse_groups(groups, names)?;
    let mut by_dim: Vec<(Dimension, Vec<usize>)> = Vec::new();
    for (i, d) in dims.iter().enumerate() {
        if panels.iter().flatten().any(|&j| j == i) {
            continue;
        }
        match by_dim.iter_mut().find(|(e, _)| e == d) {
            Some((_, v)) => v.push(i),
            None => by_dim.push((*d, vec![i])),
        }
    }
    panels.extend(by_dim.into_iter().map(|(_, v)| v));
    Ok(panels)
}

fn sweep(dae: &Dae, spec: &str, log: bool, max_freq: Option<f64>) -> Result<SweepData, CliError> {
    let (name, values) = crate::linear::parse_range(spec, log)?;
    if !dae.params.by_name.contains_key(&name) {
        return Err(CliError::Flag {
            flag: format!("--sweep {spec}"),
            message: format!(
                "no parameter `{name}`; model parameters are `name`, component parameters `component.param`"
            ),
        });
    }
    dae.params
        .check_overridable(&format!("--sweep {spec}"), &name)?;
    let y0 = dae.y0();
    let stop = AtomicBool::new(false);
    let points = kirchhoff_analysis::sweep_line_with(
        dae,
        std::slice::from_ref(&name),
        &[],
        &values,
        kirchhoff_analysis::SweepStart::Continue(&y0),
        &stop,
    );
    let mut out = SweepData {
        label: crate::linear::param_label(dae, &name),
        values: Vec::new(),
        modes: Vec::new(),
        failures: 0,
    };
    for p in points {
        match p {
            Ok(pt) => {
                out.values.push(pt.values[0]);
                out.modes.push(
                    pt.modes
                        .iter()
                        .filter(|m| max_freq.is_none_or(|f| m.freq_hz <= f))
                        .map(|m| (m.index, m.freq_hz, m.damping_ratio, m.stable))
                        .collect(),
                );
            }
            Err(_) => out.failures += 1,
        }
    }
    Ok(out)
}

/// Run what the flags ask for, through the commands' own functions.
fn gather<'a>(
    args: &ReportArgs,
    model: &'a Model,
    dae: &'a Dae,
) -> Result<ReportData<'a>, CliError> {
    let units = crate::display::UnitChoice::parse(&args.units)?;
    let mut data = ReportData {
        model,
        dae,
        transient: None,
        panels: Vec::new(),
        units,
        modes: None,
        modes_at: None,
        sweep: None,
    };
    if args.at_time.is_some() && !args.modes {
        return Err(CliError::Flag {
            flag: "--at-time".into(),
            message: "chooses where --modes are taken; add --modes".into(),
        });
    }
    if args.simulate {
        let sim_args = SimulateArgs {
            t_end: args.t_end.clone(),
            vars: args.vars.clone(),
            ..SimulateArgs::for_model(&args.model)
        };
        let setup = crate::simulate::setup(model, dae, &sim_args)?;
        let r = kirchhoff_sim::simulate(dae, &setup)?;
        let dims: Vec<Dimension> = r.names.iter().map(|n| dim_of(dae, n)).collect();
        data.units
            .check_vars(|v| r.names.iter().any(|n| n.as_str() == v))?;
        for (n, d) in r.names.iter().zip(&dims) {
            data.units.for_var(n, *d)?;
        }
        data.panels = default_panels(&r.names, &dims, &args.plot_group)?;
        data.transient = Some(r);
    } else if !args.plot_group.is_empty() || args.vars.is_some() || args.t_end.is_some() {
        return Err(CliError::Flag {
            flag: "--simulate".into(),
            message:
                "--vars, --t-end and --plot-group choose the transient's plots; add --simulate"
                    .into(),
        });
    }
    if args.modes {
        let (t, y, p) = match &args.at_time {
            Some(s) => {
                let t = crate::simulate::parse_time_flag("--at-time", s)?;
                let (y, p) = kirchhoff_sim::state_at(model, dae, t)?;
                (t, y, p)
            }
            None => (
                0.0,
                kirchhoff_analysis::equilibrium(dae, &dae.p, &dae.y0(), &Default::default())
                    .map_err(|e| CliError::Analysis {
                        flag: "--modes".into(),
                        source: e,
                    })?
                    .y,
                dae.p.clone(),
            ),
        };
        let mut ms = crate::linear::modes_at(dae, t, &y, &p)?;
        data.modes_at = args.at_time.as_ref().map(|_| t);
        if let Some(f) = args.max_freq {
            ms.retain(|m| m.freq_hz <= f);
        }
        data.modes = Some(ms);
    }
    if let Some(spec) = &args.sweep {
        data.sweep = Some(sweep(dae, spec, args.log, args.max_freq)?);
    }
    Ok(data)
}

pub fn dim_of(dae: &Dae, name: &str) -> Dimension {
    dae.units.get(name).copied().unwrap_or(Dimension::NONE)
}

pub fn command(args: ReportArgs) -> Result<(), CliError> {
    if args.out.extension().and_then(|e| e.to_str()) != Some("html") {
        return Err(CliError::Flag {
            flag: "--out".into(),
            message: format!(
                "`{}`: the report is HTML; name the file .html",
                args.out.display()
            ),
        });
    }
    let (model, mut dae) = crate::load(&args.model)?;
    crate::simulate::refuse_overwrite_inputs("--out", &args.out, &model)?;
    dae.set_params(&crate::simulate::parse_overrides_for(&dae, &args.set)?)?;
    if let Some(outs) = &model.outputs {
        kirchhoff_sim::check_output_names(&dae, outs)?;
    }
    let data = gather(&args, &model, &dae)?;
    let html = page::html(&data, args.expand);
    crate::output::write_file(&args.out, html)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_plots_overlay_variables_of_one_unit() {
        let names: Vec<String> = ["a.N", "b.N", "c.p", "d.x", "e.N"]
            .map(String::from)
            .to_vec();
        let dims = [
            Dimension::FORCE,
            Dimension::FORCE,
            Dimension::PRESSURE,
            Dimension::LENGTH,
            Dimension::FORCE,
        ];
        let p = default_panels(&names, &dims, &[]).unwrap();
        assert_eq!(p, vec![vec![0, 1, 4], vec![2], vec![3]]);
        // a group takes its members out of the unit plots
        let p = default_panels(&names, &dims, &["e.N,d.x".into()]).unwrap();
        assert_eq!(p, vec![vec![4, 3], vec![0, 1], vec![2]]);
    }
}
