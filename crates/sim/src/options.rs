//! Typed simulation settings: what a shell asks for ([`SimRequest`], every field optional,
//! falling back to the model's `experiment`), and what a run uses ([`SimOptions`]).

use kirchhoff_flatten::{Dae, FlattenError};
use kirchhoff_netlist::{eval_scalar, Initial, Located, Model, Value};

use crate::error::{Origin, Setting, SimError};

/// Integration method (ESDIRK34 by default; `tsit45` is explicit and for ODEs only).
pub use kirchhoff_solve::Method as Solver;

/// Where a transient starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum InitialMode {
    /// From the model's start values (the algebraic part made consistent).
    #[default]
    Given,
    /// From the static equilibrium at t = 0, the start values serving as Newton's start.
    Equilibrium,
}

impl From<Initial> for InitialMode {
    fn from(i: Initial) -> Self {
        match i {
            Initial::Given => InitialMode::Given,
            Initial::Equilibrium => InitialMode::Equilibrium,
        }
    }
}

/// The value of a parameter override.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    /// A number in SI units.
    Number(f64),
    /// Text: a number, a quantity with units (`"2 kN/m"`, checked against the parameter's
    /// dimension) or an expression of numbers, `pi` and the model's parameters (`"2*k_nom"`,
    /// `"=pi/2"`).
    Text(String),
}

/// What a shell asks for. Every `None` falls back to the model's `experiment` (or `outputs`,
/// or `initial`), then to the documented default.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SimRequest {
    pub t_end: Option<f64>,
    pub output_interval: Option<f64>,
    pub rtol: Option<f64>,
    pub atol: Option<f64>,
    pub solver: Option<Solver>,
    /// Variables to record; `None`: the model's outputs, else every variable that is not a
    /// port's across or through variable.
    pub outputs: Option<Vec<String>>,
    pub initial: Option<InitialMode>,
}

/// The most values a simulation result may hold (2 GB of f64).
const MAX_RESULT_VALUES: f64 = 2.5e8;

/// The settings of one run, every default applied and checked against the model.
#[derive(Clone, Debug, PartialEq)]
pub struct SimOptions {
    /// End time, s (the run starts at 0).
    pub t_end: f64,
    /// Interval between output rows, s.
    pub output_interval: f64,
    pub rtol: f64,
    /// Absolute tolerance in units of each state's nominal magnitude.
    pub atol: f64,
    pub solver: Solver,
    /// Recorded variables, in column order.
    pub outputs: Vec<String>,
    pub initial: InitialMode,
}

impl SimOptions {
    /// A run to `t_end` with the defaults: 500 output intervals, rtol = atol = 1e-6,
    /// ESDIRK34, from the given start values, recording nothing.
    pub fn new(t_end: f64) -> Self {
        Self {
            t_end,
            output_interval: t_end / 500.0,
            rtol: 1e-6,
            atol: 1e-6,
            solver: Solver::Esdirk34,
            outputs: Vec::new(),
            initial: InitialMode::Given,
        }
    }
}

fn value_si(v: &Located<Value>, dae: &Dae) -> Result<f64, SimError> {
    let p = &dae.p;
    let table = &dae.params;
    Ok(eval_scalar(v, &mut |n: &str| {
        table.by_name.get(n).map(|&i| p[i as usize])
    })?)
}

fn setting(origin: Origin, message: String) -> SimError {
    SimError::Setting { origin, message }
}

impl SimRequest {
    /// Resolve the request against the model's experiment and check every setting.
    pub fn resolve(&self, model: &Model, dae: &Dae) -> Result<SimOptions, SimError> {
        let ex = &model.experiment;
        let given = |s: Setting| Origin::Given(s);
        let t_end = match (self.t_end, &ex.t_end) {
            (Some(t), _) => t,
            (None, Some(v)) => {
                let t = value_si(v, dae)?;
                if !(t > 0.0 && t.is_finite()) {
                    return Err(setting(
                        Origin::Model(v.path.clone()),
                        format!("must be a positive time, got {t}"),
                    ));
                }
                t
            }
            (None, None) => return Err(SimError::NoEndTime),
        };
        if !(t_end > 0.0 && t_end.is_finite()) {
            return Err(setting(
                given(Setting::TEnd),
                format!("must be a positive time, got {t_end}"),
            ));
        }
        let output_interval = match (self.output_interval, &ex.output_interval) {
            (Some(dt), _) => dt,
            (None, Some(v)) => value_si(v, dae)?,
            (None, None) => t_end / 500.0,
        };
        if output_interval.is_nan() || output_interval <= 0.0 {
            return Err(setting(
                given(Setting::OutputInterval),
                format!("must be positive, got {output_interval}"),
            ));
        }
        let rtol = self
            .rtol
            .or(ex.rtol.as_ref().map(|v| v.value))
            .unwrap_or(1e-6);
        let atol = self
            .atol
            .or(ex.atol.as_ref().map(|v| v.value))
            .unwrap_or(1e-6);
        // where a setting came from: the request, or the model's experiment
        let source = |given: bool, s: Setting| {
            if given {
                Origin::Given(s)
            } else {
                Origin::Model(format!("experiment.{}", s.name()))
            }
        };
        if !(rtol > 0.0 && rtol < 1.0) {
            return Err(setting(
                source(self.rtol.is_some(), Setting::Rtol),
                format!("expected 0 < rtol < 1, got {rtol}"),
            ));
        }
        if !(atol > 0.0 && atol.is_finite()) {
            return Err(setting(
                source(self.atol.is_some(), Setting::Atol),
                format!("expected a positive atol, got {atol}"),
            ));
        }
        let solver = match (self.solver, &ex.solver) {
            (Some(s), _) => s,
            // (reported as the solver setting, as the command line always has)
            (None, Some(text)) => text
                .value
                .parse::<Solver>()
                .map_err(|e| setting(given(Setting::Solver), e.to_string()))?,
            (None, None) => Solver::Esdirk34,
        };
        if solver == Solver::Tsit45 && dae.n_diff < dae.states.len() {
            return Err(setting(
                source(self.solver.is_some(), Setting::Solver),
                format!(
                    "tsit45 is explicit and integrates ODEs only; this model has {} algebraic \
                     unknowns: expected esdirk34, trbdf2 or bdf",
                    dae.states.len() - dae.n_diff
                ),
            ));
        }
        let outputs = match (&self.outputs, &model.outputs) {
            (Some(v), _) => {
                check_names(dae, v.iter().map(|n| (n.clone(), given(Setting::Outputs))))?
            }
            (None, Some(outs)) => check_names(
                dae,
                outs.iter()
                    .map(|o| (o.value.clone(), Origin::Model(o.path.clone()))),
            )?,
            (None, None) => dae
                .variables
                .keys()
                .zip(&dae.port_variable)
                .filter(|(_, port)| !**port)
                .map(|(n, _)| n.clone())
                .collect(),
        };
        // the grid's rows hold every state (the solver's record) and every output column;
        // a result that would not fit in memory is refused before the run (issue 18.12)
        let rows = t_end / output_interval + 1.0;
        let per_row = (outputs.len().max(dae.size()) + 1) as f64;
        if rows * per_row > MAX_RESULT_VALUES {
            return Err(setting(
                given(Setting::OutputInterval),
                format!(
                    "{output_interval:e} s over {t_end:e} s makes {rows:.3e} output rows of {per_row} \
                     values, {:.1} GB of memory; at most {MAX_RESULT_VALUES:e} values: choose a longer interval",
                    rows * per_row * 8.0 / 1e9
                ),
            ));
        }
        let initial = self.initial.unwrap_or_else(|| model.initial.value.into());
        Ok(SimOptions {
            t_end,
            output_interval,
            rtol,
            atol,
            solver,
            outputs,
            initial,
        })
    }
}

/// The model's `outputs` must name variables.
pub fn check_output_names(dae: &Dae, outs: &[Located<String>]) -> Result<(), SimError> {
    check_names(
        dae,
        outs.iter()
            .map(|o| (o.value.clone(), Origin::Model(o.path.clone()))),
    )
    .map(|_| ())
}

pub(crate) fn check_names(
    dae: &Dae,
    names: impl Iterator<Item = (String, Origin)>,
) -> Result<Vec<String>, SimError> {
    let mut out = Vec::new();
    for (n, origin) in names {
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
            return Err(SimError::UnknownOutput {
                origin,
                name: n,
                suggestion,
            });
        }
        if out.contains(&n) {
            // a result with two columns of one name reads back as the first of them only
            return Err(SimError::Setting {
                origin,
                message: format!("`{n}` is listed twice; each variable is one column"),
            });
        }
        out.push(n);
    }
    Ok(out)
}

/// The SI values of parameter overrides, each checked: the parameter exists, it may change
/// after flattening, and a quantity has the parameter's declared dimension. Apply them with
/// [`Dae::set_params`].
pub fn resolve_overrides(
    dae: &Dae,
    overrides: &[(String, ParamValue)],
) -> Result<Vec<(String, f64)>, SimError> {
    overrides
        .iter()
        .map(|(n, v)| Ok((n.clone(), override_value(dae, n, v)?)))
        .collect()
}

fn override_value(dae: &Dae, n: &str, v: &ParamValue) -> Result<f64, SimError> {
    let Some(&i) = dae.params.by_name.get(n) else {
        return Err(SimError::UnknownParameter {
            name: n.to_string(),
            known: dae
                .params
                .names
                .iter()
                .filter(|x| !x.contains('.') && !x.contains('('))
                .cloned()
                .collect::<Vec<_>>()
                .join(", "),
        });
    };
    // a number a component built its equations from cannot change any more
    if let Err(FlattenError::StructuralOverride { .. }) = dae.params.check_overridable("", n) {
        return Err(SimError::StructuralParameter {
            name: n.to_string(),
        });
    }
    let v = match v {
        ParamValue::Number(x) => return Ok(*x),
        ParamValue::Text(t) => t.trim().trim_matches('"'),
    };
    if let Ok(x) = v.parse::<f64>() {
        return Ok(x);
    }
    // an expression of numbers, `pi` and model parameters (`pi/2`, `=2*k_nom`)
    if let Ok(e) = kirchhoff_netlist::parse_expr(v.trim_start_matches('=')) {
        let (p, table) = (&dae.p, &dae.params);
        if let Ok(x) = e.eval(&mut |name: &str| table.by_name.get(name).map(|&i| p[i as usize])) {
            return Ok(x);
        }
    }
    let bad = |message: String| SimError::OverrideValue {
        name: n.to_string(),
        message,
    };
    let (x, dim) = kirchhoff_netlist::parse_quantity(v)
        .map_err(|e| bad(format!("`{v}` is not a number or a quantity: {e}")))?;
    if let Some(expected) = dae.params.dims[i as usize] {
        if expected != dim {
            return Err(bad(format!(
                "`{v}` has dimension {dim}, expected {expected}"
            )));
        }
    }
    Ok(x)
}
