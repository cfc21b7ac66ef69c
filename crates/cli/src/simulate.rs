//! `kirchhoff simulate`: integrate a model in time and write CSV, JSON and plots.

use std::path::{Path, PathBuf};

use kirchhoff_flatten::Dae;
use kirchhoff_netlist::{eval_scalar, Located, Model, Value};
use kirchhoff_solve::{simulate, Method, SolverOptions, SolverStats};

use crate::system::ModelSystem;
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

/// Options of one simulation, after defaults from the model are applied.
#[derive(Clone, Debug)]
pub struct SimulationSetup {
    pub t_end: f64,
    pub output_interval: f64,
    pub rtol: f64,
    pub atol: f64,
    pub method: Method,
    pub vars: Vec<String>,
}

/// Time histories of the requested variables.
#[derive(Clone, Debug)]
pub struct SimulationResult {
    pub time: Vec<f64>,
    pub names: Vec<String>,
    /// One column per name, aligned with `time`.
    pub columns: Vec<Vec<f64>>,
    pub stats: SolverStats,
    /// The solver vector and the parameter vector (with discrete values) at the last row.
    pub final_state: Vec<f64>,
    pub final_p: Vec<f64>,
}

impl SimulationResult {
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }

    pub fn to_csv(&self) -> String {
        let mut s = String::from("time");
        for n in &self.names {
            s.push(',');
            s.push_str(n);
        }
        s.push('\n');
        for (k, t) in self.time.iter().enumerate() {
            s.push_str(&format!("{t:e}"));
            for c in &self.columns {
                s.push_str(&format!(",{:e}", c[k]));
            }
            s.push('\n');
        }
        s
    }
}

fn value_si(v: &Located<Value>, dae: &Dae) -> Result<f64, CliError> {
    let p = &dae.p;
    let table = &dae.params;
    Ok(eval_scalar(v, &mut |n: &str| {
        table.by_name.get(n).map(|&i| p[i as usize])
    })?)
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

/// The most values a simulation result may hold (2 GB of f64): more is refused before the
/// run, with the estimate, instead of aborting on the allocation.
const MAX_RESULT_VALUES: f64 = 2.5e8;

/// Parse `--set NAME=VALUE` flags (units checked against the parameter's declared dimension).
pub fn parse_overrides_for(dae: &Dae, set: &[String]) -> Result<Vec<(String, f64)>, CliError> {
    set.iter()
        .map(|s| {
            let (n, v) = s.split_once('=').ok_or_else(|| CliError::Flag {
                flag: format!("--set {s}"),
                message: "expected NAME=VALUE".into(),
            })?;
            let (n, v) = (n.trim(), v.trim().trim_matches('"'));
            let flag = format!("--set {n}");
            let Some(&i) = dae.params.by_name.get(n) else {
                return Err(CliError::Flatten(
                    kirchhoff_flatten::FlattenError::UnknownOverride {
                        path: flag,
                        name: n.to_string(),
                        known: dae
                            .params
                            .names
                            .iter()
                            .filter(|x| !x.contains('.') && !x.contains('('))
                            .cloned()
                            .collect::<Vec<_>>()
                            .join(", "),
                    },
                ));
            };
            // a number a component built its equations from cannot change any more
            dae.params.check_overridable(&flag, n)?;
            if let Ok(x) = v.parse::<f64>() {
                return Ok((n.to_string(), x));
            }
            // an expression of numbers, `pi` and model parameters (`pi/2`, `=2*k_nom`)
            if let Ok(e) = kirchhoff_netlist::parse_expr(v.trim_start_matches('=')) {
                let (p, table) = (&dae.p, &dae.params);
                if let Ok(x) =
                    e.eval(&mut |name: &str| table.by_name.get(name).map(|&i| p[i as usize]))
                {
                    return Ok((n.to_string(), x));
                }
            }
            let (x, dim) = kirchhoff_netlist::parse_quantity(v).map_err(|e| CliError::Flag {
                flag: flag.clone(),
                message: format!("`{v}` is not a number or a quantity: {e}"),
            })?;
            if let Some(expected) = dae.params.dims[i as usize] {
                if expected != dim {
                    return Err(CliError::Flag {
                        flag,
                        message: format!("`{v}` has dimension {dim}, expected {expected}"),
                    });
                }
            }
            Ok((n.to_string(), x))
        })
        .collect()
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
pub fn setup(model: &Model, dae: &Dae, args: &SimulateArgs) -> Result<SimulationSetup, CliError> {
    let ex = &model.experiment;
    let t_end = match (&args.t_end, &ex.t_end) {
        (Some(s), _) => parse_time_flag("--t-end", s)?,
        (None, Some(v)) => {
            let t = value_si(v, dae)?;
            if !(t > 0.0 && t.is_finite()) {
                return Err(CliError::Flag {
                    flag: v.path.clone(),
                    message: format!("must be a positive time, got {t}"),
                });
            }
            t
        }
        (None, None) => {
            return Err(CliError::Flag {
                flag: "--t-end".into(),
                message: "the model has no experiment.t_end; give --t-end".into(),
            })
        }
    };
    if !(t_end > 0.0 && t_end.is_finite()) {
        return Err(CliError::Flag {
            flag: "--t-end".into(),
            message: format!("must be a positive time, got {t_end}"),
        });
    }
    let output_interval = match (&args.output_interval, &ex.output_interval) {
        (Some(s), _) => parse_time_flag("--output-interval", s)?,
        (None, Some(v)) => value_si(v, dae)?,
        (None, None) => t_end / 500.0,
    };
    if output_interval.is_nan() || output_interval <= 0.0 {
        return Err(CliError::Flag {
            flag: "--output-interval".into(),
            message: format!("must be positive, got {output_interval}"),
        });
    }
    let rtol = args
        .rtol
        .or(ex.rtol.as_ref().map(|v| v.value))
        .unwrap_or(1e-6);
    let atol = args
        .atol
        .or(ex.atol.as_ref().map(|v| v.value))
        .unwrap_or(1e-6);
    // where a setting came from: the flag, or the model's experiment
    let source = |given: bool, name: &str| {
        if given {
            format!("--{name}")
        } else {
            format!("experiment.{name}")
        }
    };
    if !(rtol > 0.0 && rtol < 1.0) {
        return Err(CliError::Flag {
            flag: source(args.rtol.is_some(), "rtol"),
            message: format!("expected 0 < rtol < 1, got {rtol}"),
        });
    }
    if !(atol > 0.0 && atol.is_finite()) {
        return Err(CliError::Flag {
            flag: source(args.atol.is_some(), "atol"),
            message: format!("expected a positive atol, got {atol}"),
        });
    }
    let method_text = args
        .solver
        .clone()
        .or(ex.solver.as_ref().map(|v| v.value.clone()));
    let method = match method_text {
        Some(m) => m.parse::<Method>().map_err(|e| CliError::Flag {
            flag: "--solver".into(),
            message: e.to_string(),
        })?,
        None => Method::Esdirk34,
    };
    if method == Method::Tsit45 && dae.n_diff < dae.states.len() {
        return Err(CliError::Flag {
            flag: source(args.solver.is_some(), "solver"),
            message: format!(
                "tsit45 is explicit and integrates ODEs only; this model has {} algebraic \
                 unknowns: expected esdirk34, trbdf2 or bdf",
                dae.states.len() - dae.n_diff
            ),
        });
    }
    if let Some(init) = &args.initial {
        if !matches!(init.as_str(), "given" | "equilibrium") {
            return Err(CliError::Flag {
                flag: "--initial".into(),
                message: format!("`{init}`: expected given or equilibrium"),
            });
        }
    }
    let vars = match (&args.vars, &model.outputs) {
        (Some(v), _) => check_names(dae, v.iter().map(|n| (n.clone(), "--vars".to_string())))?,
        (None, Some(outs)) => {
            check_names(dae, outs.iter().map(|o| (o.value.clone(), o.path.clone())))?
        }
        (None, None) => dae
            .variables
            .keys()
            .zip(&dae.port_variable)
            .filter(|(_, port)| !**port)
            .map(|(n, _)| n.clone())
            .collect(),
    };
    // the grid's rows hold every state (the solver's record) and every output column
    let rows = t_end / output_interval + 1.0;
    let per_row = (vars.len().max(dae.size()) + 1) as f64;
    if rows * per_row > MAX_RESULT_VALUES {
        return Err(CliError::Flag {
            flag: if args.output_interval.is_some() {
                "--output-interval".into()
            } else {
                "experiment.output_interval".into()
            },
            message: format!(
                "{output_interval:e} s over {t_end:e} s makes {rows:.3e} output rows of {per_row} \
                 values, {} of memory; at most {MAX_RESULT_VALUES:e} values: choose a longer interval",
                crate::flags::bytes(rows * per_row * 8.0)
            ),
        });
    }
    Ok(SimulationSetup {
        t_end,
        output_interval,
        rtol,
        atol,
        method,
        vars,
    })
}

/// The model's `outputs` must name variables.
pub fn check_output_names(
    dae: &Dae,
    outs: &[kirchhoff_netlist::Located<String>],
) -> Result<(), CliError> {
    check_names(dae, outs.iter().map(|o| (o.value.clone(), o.path.clone()))).map(|_| ())
}

fn check_names(
    dae: &Dae,
    names: impl Iterator<Item = (String, String)>,
) -> Result<Vec<String>, CliError> {
    let mut out = Vec::new();
    for (n, path) in names {
        if !dae.variables.contains_key(&n) {
            let close: Vec<&String> = dae
                .variables
                .keys()
                .filter(|k| k.ends_with(&n) || n.ends_with(k.as_str()))
                .take(3)
                .collect();
            let suggestion = if close.is_empty() {
                String::new()
            } else {
                format!(" (did you mean {close:?}?)")
            };
            return Err(kirchhoff_flatten::FlattenError::UnknownOutput {
                path,
                name: n,
                suggestion,
            }
            .into());
        }
        out.push(n);
    }
    Ok(out)
}

/// Run a transient of a flattened model from its given start values.
pub fn run_simulation(dae: &Dae, setup: &SimulationSetup) -> Result<SimulationResult, CliError> {
    run_simulation_from(dae, setup, None)
}

/// Where a transient starts: the static equilibrium when `--initial equilibrium` is given, or
/// the model says `"initial": "equilibrium"` and no flag overrides it; otherwise `None`, the
/// model's start values.
pub fn initial_state(
    model: &Model,
    dae: &Dae,
    initial_flag: Option<&str>,
) -> Result<Option<Vec<f64>>, CliError> {
    let from_equilibrium = match initial_flag {
        Some(i) => i == "equilibrium",
        None => model.initial.value == kirchhoff_netlist::Initial::Equilibrium,
    };
    if !from_equilibrium {
        return Ok(None);
    }
    static_equilibrium(dae, "--initial equilibrium").map(Some)
}

/// The static equilibrium from the start values, sources at t = 0; a failure names `flag`.
pub fn static_equilibrium(dae: &Dae, flag: &str) -> Result<Vec<f64>, CliError> {
    let eq = kirchhoff_analysis::equilibrium(
        dae,
        &dae.p,
        &dae.y0(),
        &kirchhoff_analysis::EquilibriumOptions::default(),
    )
    .map_err(|e| CliError::Analysis {
        flag: flag.into(),
        source: e,
    })?;
    Ok(eq.y)
}

/// Run a transient from a given solver vector (e.g. a static equilibrium), or from the model's start values.
pub fn run_simulation_from(
    dae: &Dae,
    setup: &SimulationSetup,
    start: Option<Vec<f64>>,
) -> Result<SimulationResult, CliError> {
    let tape = dae.output_tape(&setup.vars).map_err(|n| CliError::Flag {
        flag: "--vars".into(),
        message: format!("`{n}` cannot be computed"),
    })?;
    let mut regs = vec![0.0; tape.n_registers().max(dae.scratch_len()).max(1)];
    let mut y0 = start.unwrap_or_else(|| dae.y0());
    let opts = SolverOptions {
        method: setup.method,
        rtol: setup.rtol,
        atol: setup.atol,
        t_start: 0.0,
        t_end: setup.t_end,
        output_interval: setup.output_interval,
        record_events: true,
        ..SolverOptions::default()
    };
    let sys = ModelSystem::new(dae, setup.rtol);
    let (time, states, stats) = if dae.size() == 0 {
        // nothing to integrate: every variable is a function of time
        sys.initialize(0.0, &mut y0)?;
        let n = (setup.t_end / setup.output_interval).round() as usize;
        let time: Vec<f64> = (0..=n)
            .map(|k| (k as f64 * setup.output_interval).min(setup.t_end))
            .collect();
        let states = vec![Vec::new(); time.len()];
        (time, states, SolverStats::default())
    } else {
        sys.initialize(0.0, &mut y0)?;
        let sol = simulate(&sys, y0, &opts)?;
        (sol.time, sol.states, sol.stats)
    };
    let history = sys.history.borrow().clone();

    // outputs, each row with the hybrid state in force at its time
    let mut columns = vec![Vec::with_capacity(time.len()); setup.vars.len()];
    let mut out = vec![0.0; setup.vars.len()];
    let mut current = sys
        .initial_snapshot
        .borrow()
        .clone()
        .unwrap_or_else(|| sys.snapshot(0.0));
    let mut next = 0;
    for (k, (&t, y)) in time.iter().zip(&states).enumerate() {
        let same = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + a.abs());
        while next < history.len()
            // an event row comes twice (left limit, then right limit) with the same time exactly
            && (history[next].t < t && !same(history[next].t, t) || (same(history[next].t, t) && k > 0 && time[k - 1] == t))
        {
            current = history[next].clone();
            next += 1;
        }
        if dae.size() == 0 {
            // nothing integrates, so no event fires: relations of time are taken as they stand
            current.modes = dae.relations_now(t, y, &current.p, &mut regs);
        }
        tape.eval(t, y, &current.p, Some(&current.modes), &mut regs, &mut out);
        for (c, &v) in columns.iter_mut().zip(&out) {
            c.push(v);
        }
        if let Some(i) = out.iter().position(|v| !v.is_finite()) {
            return Err(CliError::NonFinite {
                t,
                message: format!("`{}` became {}", setup.vars[i], out[i]),
            });
        }
    }
    let final_state = states.last().cloned().unwrap_or_default();
    Ok(SimulationResult {
        time,
        names: setup.vars.clone(),
        columns,
        stats,
        final_state,
        final_p: current.p,
    })
}

pub fn command(args: SimulateArgs) -> Result<(), CliError> {
    let (model, mut dae) = crate::load(&args.model)?;
    let overrides = parse_overrides_for(&dae, &args.set)?;
    dae.set_params(&overrides)?;
    let setup = setup(&model, &dae, &args)?;
    if let Some(out) = &args.out {
        refuse_overwrite("--out", out, &args.model)?;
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
        refuse_overwrite("--plot", plot, &args.model)?;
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
            let empty = vec![Vec::new(); setup.vars.len()];
            crate::plot::result_panels(&setup.vars, &empty, &dim_of, &units, &args.plot_group)?;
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
    let start = initial_state(&model, &dae, args.initial.as_deref())?;
    let result = run_simulation_from(&dae, &setup, start)?;
    if args.stats {
        eprintln!("{}", result.stats);
    }
    match &args.out {
        None => print!("{}", result.to_csv()),
        Some(path) => {
            let text = match path.extension().and_then(|e| e.to_str()) {
                Some("csv") => result.to_csv(),
                Some("json") => to_json(&dae, &result),
                _ => {
                    return Err(CliError::Flag {
                        flag: "--out".into(),
                        message: format!("`{}` must end in .csv or .json", path.display()),
                    })
                }
            };
            std::fs::write(path, text).map_err(|e| CliError::Io {
                path: path.display().to_string(),
                message: e.to_string(),
            })?;
        }
    }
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
    Ok(())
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

fn to_json(dae: &Dae, r: &SimulationResult) -> String {
    let mut vars = serde_json::Map::new();
    let mut units = serde_json::Map::new();
    for (n, c) in r.names.iter().zip(&r.columns) {
        vars.insert(n.clone(), serde_json::json!(c));
        units.insert(
            n.clone(),
            serde_json::json!(dae.units.get(n).map(|d| d.to_string()).unwrap_or_default()),
        );
    }
    let s = &r.stats;
    serde_json::json!({
        "time": r.time, "vars": vars, "units": units,
        "stats": {"steps": s.steps, "rejected_steps": s.rejected_steps,
                  "error_test_failures": s.error_test_failures,
                  "nonlinear_failures": s.nonlinear_failures,
                  "newton_iterations": s.newton_iterations, "rhs_evals": s.rhs_evals,
                  "jacobian_evals": s.jacobian_evals, "lu_factorisations": s.lu_factorisations,
                  "events": s.events, "restarts": s.restarts,
                  "output_rows_solved": s.output_rows_solved,
                  "output_rows_interpolated": s.output_rows_interpolated,
                  "wall_time_s": s.wall_time.as_secs_f64()}
    })
    .to_string()
}
