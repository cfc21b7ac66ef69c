//! `kirchhoff simulate`: integrate a model in time and write CSV, JSON and plots.

use std::path::{Path, PathBuf};

use kirchhoff_flatten::Dae;
use kirchhoff_netlist::Model;
use kirchhoff_sim::{
    resolve_overrides, InitialMode, ParamValue, SimError, SimOptions, SimRequest, SimResult, Solver,
};

use crate::CliError;

#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    pub model: PathBuf,
    /// End time (seconds, or a quantity such as "200 ms"); default: the model's experiment.t_end.
    #[arg(long, allow_hyphen_values = true)]
    pub t_end: Option<String>,
    /// Interval between output rows; default: the model's experiment, else t_end/500.
    #[arg(long, allow_hyphen_values = true)]
    pub output_interval: Option<String>,
    /// Output file, .csv or .json; default: CSV on standard output.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Variables to write (comma separated); default: the model's outputs, else every state and named variable.
    #[arg(long, value_delimiter = ',')]
    pub vars: Option<Vec<String>>,
    /// Override a parameter: NAME=VALUE (VALUE with units, e.g. spring.k="2 kN/m").
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    #[arg(long, allow_hyphen_values = true, value_parser = crate::flags::finite)]
    pub rtol: Option<f64>,
    #[arg(long, allow_hyphen_values = true, value_parser = crate::flags::finite)]
    pub atol: Option<f64>,
    /// given | equilibrium
    #[arg(long)]
    pub initial: Option<String>,
    /// esdirk34 (default) | trbdf2 | bdf | tsit45 (explicit, ODEs only)
    #[arg(long)]
    pub solver: Option<String>,
    /// Print solver statistics to standard error.
    #[arg(long)]
    pub stats: bool,
    /// Plot the written variables to a .png or .svg file (8 panels a page; more pages as FILE-2.png, …).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Display units of the plot: UNIT for every variable of its dimension, VAR=UNIT for one
    /// (comma separated: `bar,mm,kN` or `chamber.p=bar`).
    #[arg(long, value_delimiter = ',')]
    pub units: Vec<String>,
    /// Variables to overlay in one panel of the plot (comma separated; repeatable).
    #[arg(long = "plot-group", value_name = "A,B")]
    pub plot_group: Vec<String>,
}

impl SimulateArgs {
    /// The command line `kirchhoff simulate MODEL` with no flags: everything from the model.
    pub fn for_model(model: impl Into<PathBuf>) -> Self {
        Self {
            model: model.into(),
            t_end: None,
            output_interval: None,
            out: None,
            vars: None,
            set: Vec::new(),
            rtol: None,
            atol: None,
            initial: None,
            solver: None,
            stats: false,
            plot: None,
            units: Vec::new(),
            plot_group: Vec::new(),
        }
    }
}

/// The CSV of `kirchhoff simulate`: a `time` column, then one per variable, full precision.
pub fn to_csv(r: &SimResult) -> String {
    csv_text(&r.time, &r.names, &r.columns)
}

/// A result as CSV: header `time,<name>,…`, one row per time, `{:e}` full precision.
pub fn csv_text(time: &[f64], names: &[String], columns: &[Vec<f64>]) -> String {
    let mut s = String::from("time");
    for n in names {
        s.push(',');
        s.push_str(n);
    }
    s.push('\n');
    for (k, t) in time.iter().enumerate() {
        s.push_str(&format!("{t:e}"));
        for c in columns {
            s.push_str(&format!(",{:e}", c[k]));
        }
        s.push('\n');
    }
    s
}

fn parse_flag_value(flag: &str, s: &str) -> Result<f64, CliError> {
    if let Ok(v) = s.trim().parse::<f64>() {
        return Ok(v);
    }
    kirchhoff_netlist::parse_quantity(s)
        .map(|(v, _)| v)
        .map_err(|e| CliError::Flag {
            flag: flag.into(),
            message: format!("`{s}` is not a number or a quantity: {e}"),
        })
}

/// A time given on the command line: seconds, or a quantity of time.
pub fn parse_time_flag(flag: &str, s: &str) -> Result<f64, CliError> {
    if let Ok(v) = s.trim().parse::<f64>() {
        return Ok(v);
    }
    let (v, dim) = kirchhoff_netlist::parse_quantity(s).map_err(|e| CliError::Flag {
        flag: flag.into(),
        message: format!("`{s}` is not a time: {e}"),
    })?;
    if dim != kirchhoff_netlist::Dimension::TIME {
        return Err(CliError::Flag {
            flag: flag.into(),
            message: format!("`{s}` has dimension {dim}, expected a time (s, ms)"),
        });
    }
    Ok(v)
}

/// Refuse to write a result over the model (by any name: relative, absolute, linked).
pub fn refuse_overwrite(flag: &str, out: &Path, model: &Path) -> Result<(), CliError> {
    if same_file(out, model) {
        return Err(CliError::Flag {
            flag: flag.into(),
            message: "refusing to overwrite the model file".into(),
        });
    }
    Ok(())
}

/// Refuse to write over any file the model reads: its own file, its `extends` bases, its
/// super-component and definition files (by any name: relative, absolute, linked).
pub fn refuse_overwrite_inputs(flag: &str, out: &Path, model: &Model) -> Result<(), CliError> {
    for (k, input) in model.sources.iter().enumerate() {
        if same_file(out, input) {
            return Err(CliError::Flag {
                flag: flag.into(),
                message: if k == 0 {
                    "refusing to overwrite the model file".into()
                } else {
                    format!(
                        "refusing to overwrite `{}`, a file the model reads",
                        input.display()
                    )
                },
            });
        }
    }
    Ok(())
}

/// Parse `--set NAME=VALUE` flags (units checked against the parameter's declared dimension).
pub fn parse_overrides_for(dae: &Dae, set: &[String]) -> Result<Vec<(String, f64)>, CliError> {
    let mut out = Vec::with_capacity(set.len());
    for s in set {
        let (n, v) = s.split_once('=').ok_or_else(|| CliError::Flag {
            flag: format!("--set {s}"),
            message: "expected NAME=VALUE".into(),
        })?;
        let (n, v) = (n.trim(), v.trim().trim_matches('"'));
        let given = (n.to_string(), ParamValue::Text(v.to_string()));
        out.extend(resolve_overrides(dae, std::slice::from_ref(&given))?);
    }
    Ok(out)
}

/// Parse `--set NAME=VALUE` flags without a model to check them against.
pub fn parse_overrides(set: &[String]) -> Result<Vec<(String, f64)>, CliError> {
    set.iter()
        .map(|s| {
            let (n, v) = s.split_once('=').ok_or_else(|| CliError::Flag {
                flag: format!("--set {s}"),
                message: "expected NAME=VALUE".into(),
            })?;
            Ok((
                n.trim().to_string(),
                parse_flag_value(&format!("--set {}", n.trim()), v.trim().trim_matches('"'))?,
            ))
        })
        .collect()
}

/// Resolve the run's options from flags and the model's experiment.
pub fn setup(model: &Model, dae: &Dae, args: &SimulateArgs) -> Result<SimOptions, CliError> {
    let time =
        |flag: &str, s: &Option<String>| s.as_deref().map(|s| parse_time_flag(flag, s)).transpose();
    let t_end = time("--t-end", &args.t_end)?;
    let output_interval = time("--output-interval", &args.output_interval)?;
    let solver = args
        .solver
        .as_deref()
        .map(|m| {
            m.parse::<Solver>().map_err(|e| CliError::Flag {
                flag: "--solver".into(),
                message: e.to_string(),
            })
        })
        .transpose()?;
    let initial = match args.initial.as_deref() {
        None => None,
        Some("given") => Some(InitialMode::Given),
        Some("equilibrium") => Some(InitialMode::Equilibrium),
        Some(init) => {
            return Err(CliError::Flag {
                flag: "--initial".into(),
                message: format!("`{init}`: expected given or equilibrium"),
            })
        }
    };
    let request = SimRequest {
        t_end,
        output_interval,
        rtol: args.rtol,
        atol: args.atol,
        solver,
        outputs: args.vars.clone(),
        initial,
    };
    Ok(request.resolve(model, dae)?)
}

pub fn command(args: SimulateArgs) -> Result<(), CliError> {
    let (model, mut dae) = crate::load(&args.model)?;
    let overrides = parse_overrides_for(&dae, &args.set)?;
    dae.set_params(&overrides)?;
    let setup = setup(&model, &dae, &args)?;
    if let Some(out) = &args.out {
        refuse_overwrite_inputs("--out", out, &model)?;
        if !matches!(
            out.extension().and_then(|e| e.to_str()),
            Some("csv" | "json")
        ) {
            return Err(CliError::Flag {
                flag: "--out".into(),
                message: format!("`{}` must end in .csv or .json", out.display()),
            });
        }
    }
    if let Some(plot) = &args.plot {
        refuse_overwrite_inputs("--plot", plot, &model)?;
        if !matches!(
            plot.extension().and_then(|e| e.to_str()),
            Some("png" | "svg")
        ) {
            return Err(CliError::Flag {
                flag: "--plot".into(),
                message: format!("`{}` must end in .png or .svg", plot.display()),
            });
        }
    }
    let units = crate::display::UnitChoice::parse(&args.units)?;
    let dim_of = |n: &str| {
        dae.units
            .get(n)
            .copied()
            .unwrap_or(kirchhoff_netlist::Dimension::NONE)
    };
    match &args.plot {
        // the display units and groups are checked before the run, on the variables' names
        Some(_) => {
            let empty = vec![Vec::new(); setup.outputs.len()];
            crate::plot::result_panels(&setup.outputs, &empty, &dim_of, &units, &args.plot_group)?;
        }
        None if !args.units.is_empty() || !args.plot_group.is_empty() => {
            return Err(CliError::Flag {
                flag: if args.units.is_empty() {
                    "--plot-group"
                } else {
                    "--units"
                }
                .into(),
                message: "shapes the plot: add --plot FILE.png or FILE.svg".into(),
            });
        }
        None => {}
    }
    let result = match kirchhoff_sim::simulate(&dae, &setup) {
        Ok(result) => result,
        Err(e) => {
            let Some(partial) = e.partial().filter(|p| !p.time.is_empty()) else {
                return Err(e.into());
            };
            let note = write_partial(args.out.as_deref(), partial, &e)?;
            return Err(CliError::Partial {
                source: Box::new(e.into()),
                note,
            });
        }
    };
    if args.stats {
        eprintln!("{}", result.stats);
    }
    // the result file is staged first and replaces the old one only after the plot is drawn:
    // a failing plot leaves the previous result in place
    let staged = match &args.out {
        None => {
            crate::output::out!("{}", to_csv(&result))?;
            None
        }
        Some(path) => Some(crate::output::Staged::write(
            path,
            result_text(path, &result, None).as_bytes(),
        )?),
    };
    if let Some(plot) = &args.plot {
        crate::plot::register_font()?;
        let panels = crate::plot::result_panels(
            &result.names,
            &result.columns,
            &dim_of,
            &units,
            &args.plot_group,
        )?;
        crate::plot::time_plot(plot, &model.name, &result.time, &panels)?;
    }
    crate::output::commit_all(staged)?;
    if let Some(path) = &args.out {
        // a complete result replaces a partial one: its note goes too
        let _ = std::fs::remove_file(partial_note_path(path));
    }
    Ok(())
}

/// The note beside a CSV result that holds only part of a run (`result.csv.partial`): the
/// CSV itself stays plain, so that every reader takes it; `metrics` and `spectrum` warn.
pub fn partial_note_path(csv: &Path) -> std::path::PathBuf {
    let mut name = csv.as_os_str().to_owned();
    name.push(".partial");
    std::path::PathBuf::from(name)
}

/// A run that failed (exit 3) or was interrupted keeps what it computed: the rows up to the
/// failure go where a complete result would, marked partial (in the JSON's `partial`
/// object, or by the note [`partial_note_path`] beside a CSV); returns what standard error
/// says of it after the failure.
fn write_partial(
    out: Option<&Path>,
    partial: &SimResult,
    e: &SimError,
) -> Result<String, CliError> {
    let t_last = partial.time.last().copied().unwrap_or(0.0);
    // where the run stopped; the last output row lies at or before it
    let t_stop = e.time().unwrap_or(t_last);
    let why = e.to_string();
    match out {
        None => crate::output::out!("{}", to_csv(partial))?,
        Some(path) => {
            let text = result_text(path, partial, Some((t_stop, &why)));
            let mut files = vec![crate::output::Staged::write(path, text.as_bytes())?];
            if path.extension().and_then(|e| e.to_str()) == Some("csv") {
                let note = format!(
                    "partial result: the run stopped at t = {t_stop:e} s ({why}); rows up to t = {t_last:e} s\n"
                );
                files.push(crate::output::Staged::write(
                    &partial_note_path(path),
                    note.as_bytes(),
                )?);
            }
            crate::output::commit_all(files)?;
        }
    }
    Ok(format!(
        "the {} rows up to t = {t_last:e} s were written{} (a partial result)",
        partial.time.len(),
        out.map(|p| format!(" to {}", p.display()))
            .unwrap_or_else(|| " to standard output".into())
    ))
}

/// The text of a result file by its extension (checked before the run: .csv or .json).
fn result_text(path: &Path, r: &SimResult, partial: Option<(f64, &str)>) -> String {
    match path.extension().and_then(|e| e.to_str()) {
        Some("csv") => to_csv(r),
        _ => to_json(r, partial),
    }
}

fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        // hard links share an inode
        if let (Ok(x), Ok(y)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            if x.dev() == y.dev() && x.ino() == y.ino() {
                return true;
            }
        }
    }
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

fn to_json(r: &SimResult, partial: Option<(f64, &str)>) -> String {
    let mut vars = serde_json::Map::new();
    let mut units = serde_json::Map::new();
    for ((n, c), u) in r.names.iter().zip(&r.columns).zip(&r.units) {
        vars.insert(n.clone(), serde_json::json!(c));
        units.insert(n.clone(), serde_json::json!(u));
    }
    let s = &r.stats;
    let mut doc = serde_json::json!({
        "time": r.time, "vars": vars, "units": units,
        "stats": {"steps": s.steps, "rejected_steps": s.rejected_steps,
                  "error_test_failures": s.error_test_failures,
                  "nonlinear_failures": s.nonlinear_failures,
                  "newton_iterations": s.newton_iterations, "rhs_evals": s.rhs_evals,
                  "jacobian_evals": s.jacobian_evals, "lu_factorisations": s.lu_factorisations,
                  "events": s.events, "restarts": s.restarts,
                  "output_rows_solved": s.output_rows_solved,
                  "output_rows_interpolated": s.output_rows_interpolated,
                  "wall_time_s": s.wall_time.as_secs_f64()},
    });
    if let Some((t, message)) = partial {
        doc["partial"] = serde_json::json!({"t_reached": t, "message": message});
    }
    doc.to_string()
}
