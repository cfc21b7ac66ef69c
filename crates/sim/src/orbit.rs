//! Periodic orbits of a model: where the search starts (a settled transient through the
//! hybrid runtime, or the cycle the first Lyapunov coefficient predicts beyond a Hopf
//! point), the shooting itself (kirchhoff_analysis::orbit), and one period of the requested
//! variables with their statistics.

use kirchhoff_analysis::orbit::{
    estimate_period, lyapunov_coefficient, period_stats, periodic_orbit, HopfNormalForm, Orbit,
    OrbitOptions, VariableStats,
};
use kirchhoff_analysis::{equilibrium, AnalysisError, EquilibriumOptions};
use kirchhoff_flatten::Dae;
use kirchhoff_netlist::Model;

use crate::error::{Origin, Setting};
use crate::options::check_names;
use crate::run::units_of;
use crate::{state_at, SimError, SimRequest};

/// Where the orbit search starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OrbitStart {
    /// From the state the transient reaches at this time (sources are held at their values
    /// there); `None`: at the end of the model's experiment.
    FromTime(Option<f64>),
    /// From the small cycle the first Lyapunov coefficient predicts at the current
    /// parameters, just beyond a Hopf point of the equilibrium.
    FromHopf,
}

/// What `kirchhoff orbit` asks for.
#[derive(Clone, Debug)]
pub struct OrbitRequest {
    pub start: OrbitStart,
    /// A first guess of the period; by default the first return of the flow.
    pub period: Option<f64>,
    /// Variables to report; by default the model's outputs, else its states.
    pub vars: Option<Vec<String>>,
    /// With `FromHopf`: the parameter whose Hopf point this is near; the report then gives
    /// the rate σ' = dRe λ/dα, the Hopf point α_H ≈ α − Re λ/σ' and the amplitude law
    /// `A_j ≈ slope_j·√|α − α_H|` ([`AmplitudeLaw`]).
    pub hopf_param: Option<String>,
    pub options: OrbitOptions,
}

/// Why an orbit request failed.
#[derive(Debug, thiserror::Error)]
pub enum OrbitError {
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error("{stage}: {source}")]
    Analysis {
        stage: &'static str,
        source: AnalysisError,
    },
    #[error("the model's experiment has no t_end: give the start time of the search (from_time)")]
    NoStartTime,
    #[error("from_hopf: no small cycle is predicted at these parameters: the critical pair has Re λ = {re:.4e} 1/s and l1 = {l1:.4e} (a cycle exists where Re λ·l1 < 0: beyond a supercritical Hopf point, or before a subcritical one); set the parameter past the Hopf point")]
    NoPredictedCycle { re: f64, l1: f64 },
    #[error("period: must be a positive time, got {0}")]
    BadPeriod(f64),
}

impl OrbitError {
    /// 1 bad input, 3 numerical failure.
    pub fn exit_code(&self) -> u8 {
        match self {
            OrbitError::Sim(e) => e.exit_code(),
            OrbitError::Analysis { .. } => 3,
            _ => 1,
        }
    }
}

/// The Hopf analysis behind a `FromHopf` start.
#[derive(Clone, Debug)]
pub struct HopfStart {
    pub normal_form: HopfNormalForm,
    /// The radius |z| of the predicted cycle (x − x* ≈ 2 Re(z q)).
    pub radius: f64,
    /// Its predicted half peak-to-peak amplitude on each state (names as the normal form's).
    pub amplitudes: Vec<f64>,
    /// With a Hopf parameter: its name, σ' = dRe λ/dα, the Hopf point α_H and per state the
    /// slope of the amplitude law `A_j ≈ slope_j·√|α − α_H|`.
    pub law: Option<AmplitudeLaw>,
}

/// The square-root amplitude law of the cycles born at a Hopf point.
#[derive(Clone, Debug)]
pub struct AmplitudeLaw {
    pub param: String,
    pub dre_dparam: f64,
    pub hopf_value: f64,
    pub slopes: Vec<f64>,
}

/// A found orbit with one period of the requested variables.
#[derive(Clone, Debug)]
pub struct OrbitReport {
    pub orbit: Orbit,
    pub hopf: Option<HopfStart>,
    pub names: Vec<String>,
    pub units: Vec<String>,
    /// One column per name over `orbit.time`.
    pub columns: Vec<Vec<f64>>,
    pub stats: Vec<VariableStats>,
    /// Relations (contacts, friction modes) that switch along the orbit: the flow is
    /// non-smooth there and the monodromy lacks the saltation terms (approximate).
    pub switching: Vec<String>,
}

fn analysis(stage: &'static str) -> impl Fn(AnalysisError) -> OrbitError {
    move |source| OrbitError::Analysis { stage, source }
}

/// Find a periodic orbit of `dae` (its current parameters) as `req` says.
pub fn orbit(model: &Model, dae: &Dae, req: &OrbitRequest) -> Result<OrbitReport, OrbitError> {
    if let Some(t) = req.period {
        if !(t > 0.0 && t.is_finite()) {
            return Err(OrbitError::BadPeriod(t));
        }
    }
    let names = match &req.vars {
        Some(v) => check_names(
            dae,
            v.iter()
                .map(|n| (n.clone(), Origin::Given(Setting::Outputs))),
        )?,
        None => default_vars(model, dae),
    };
    let mut opts = req.options.clone();
    let (y, p, guess, hopf) = match req.start {
        OrbitStart::FromTime(t) => {
            let t = match t {
                Some(t) => t,
                None => {
                    SimRequest::default()
                        .resolve(model, dae)
                        .map_err(|_| OrbitError::NoStartTime)?
                        .t_end
                }
            };
            let (y, p) = state_at(model, dae, t)?;
            opts.t0 = t;
            let guess = match req.period {
                Some(g) => g,
                None => {
                    estimate_period(dae, &p, &y, t, &opts).map_err(analysis("period estimate"))?
                }
            };
            (y, p, guess, None)
        }
        OrbitStart::FromHopf => {
            let (y, h) = hopf_start(dae, &opts, req.hopf_param.as_deref())?;
            let guess = req
                .period
                .unwrap_or(2.0 * std::f64::consts::PI / h.normal_form.omega);
            (y, dae.p.clone(), guess, Some(h))
        }
    };
    let orbit = periodic_orbit(dae, &p, &y, guess, &opts).map_err(analysis("shooting"))?;
    let columns = sample_columns(dae, &orbit, &p, &names, opts.t0);
    let stats = names
        .iter()
        .zip(&columns)
        .map(|(n, c)| period_stats(n, &orbit.time, c))
        .collect();
    let switching = switching_relations(dae, &orbit, &p, opts.t0);
    Ok(OrbitReport {
        units: units_of(dae, &names),
        orbit,
        hopf,
        names,
        columns,
        stats,
        switching,
    })
}

fn default_vars(model: &Model, dae: &Dae) -> Vec<String> {
    match &model.outputs {
        Some(o) if !o.is_empty() => o.iter().map(|l| l.value.clone()).collect(),
        _ => dae.states[..dae.n_diff]
            .iter()
            .map(|s| s.name.clone())
            .collect(),
    }
}

/// The equilibrium at the current parameters and the start on the predicted cycle.
fn hopf_start(
    dae: &Dae,
    opts: &OrbitOptions,
    param: Option<&str>,
) -> Result<(Vec<f64>, HopfStart), OrbitError> {
    let eq_opts = EquilibriumOptions {
        t: opts.t0,
        ..Default::default()
    };
    let eq = equilibrium(dae, &dae.p, &dae.y0(), &eq_opts).map_err(analysis("equilibrium"))?;
    let nf =
        lyapunov_coefficient(dae, &dae.p, &eq.y, opts.t0).map_err(analysis("Hopf analysis"))?;
    let radius = nf.radius(nf.re).ok_or(OrbitError::NoPredictedCycle {
        re: nf.re,
        l1: nf.l1,
    })?;
    let mut y = eq.y.clone();
    for (name, q) in nf.states.iter().zip(&nf.q) {
        if let Some(i) = dae.states.iter().position(|s| &s.name == name) {
            y[i] += 2.0 * radius * q.re;
        }
    }
    let amplitudes = nf.q.iter().map(|q| 2.0 * radius * q.norm()).collect();
    let law = match param {
        Some(name) => Some(amplitude_law(dae, opts, name, &eq.y, &nf)?),
        None => None,
    };
    Ok((
        y,
        HopfStart {
            normal_form: nf,
            radius,
            amplitudes,
            law,
        },
    ))
}

/// σ' by a central difference of the critical pair's real part over the parameter (each
/// side's equilibrium continued from this one), and the amplitude law it gives:
/// |z|² = −σ'(α − α_H)/(ω l₁), A_j = 2|q_j||z|.
fn amplitude_law(
    dae: &Dae,
    opts: &OrbitOptions,
    name: &str,
    y_eq: &[f64],
    nf: &HopfNormalForm,
) -> Result<AmplitudeLaw, OrbitError> {
    let i = *dae
        .params
        .by_name
        .get(name)
        .ok_or_else(|| SimError::UnknownParameter {
            name: name.to_string(),
            known: dae
                .params
                .by_name
                .keys()
                .cloned()
                .collect::<Vec<_>>()
                .join(", "),
        })? as usize;
    let alpha = dae.p[i];
    let delta = 1e-4 * alpha.abs().max(1e-3);
    let mut re = [0.0; 2];
    for (k, sign) in [1.0, -1.0].into_iter().enumerate() {
        let p = kirchhoff_analysis::params_with(dae, &[name.to_string()], &[alpha + sign * delta])
            .map_err(SimError::from)?;
        let eq_opts = EquilibriumOptions {
            t: opts.t0,
            ..Default::default()
        };
        let eq = equilibrium(dae, &p, y_eq, &eq_opts).map_err(analysis("equilibrium"))?;
        re[k] = lyapunov_coefficient(dae, &p, &eq.y, opts.t0)
            .map_err(analysis("Hopf analysis"))?
            .re;
    }
    let dre = (re[0] - re[1]) / (2.0 * delta);
    let scale = (dre.abs() / (nf.omega * nf.l1.abs())).sqrt();
    Ok(AmplitudeLaw {
        param: name.to_string(),
        dre_dparam: dre,
        hopf_value: alpha - nf.re / dre,
        slopes: nf.q.iter().map(|q| 2.0 * q.norm() * scale).collect(),
    })
}

fn sample_columns(dae: &Dae, orbit: &Orbit, p: &[f64], names: &[String], t0: f64) -> Vec<Vec<f64>> {
    let Ok(tape) = dae.output_tape(names) else {
        return vec![Vec::new(); names.len()];
    };
    let mut regs = vec![0.0; tape.n_registers().max(dae.scratch_len()).max(1)];
    let mut out = vec![0.0; names.len()];
    let mut columns = vec![Vec::with_capacity(orbit.ys.len()); names.len()];
    for y in &orbit.ys {
        tape.eval(t0, y, p, None, &mut regs, &mut out);
        for (c, v) in columns.iter_mut().zip(&out) {
            c.push(*v);
        }
    }
    columns
}

fn switching_relations(dae: &Dae, orbit: &Orbit, p: &[f64], t0: f64) -> Vec<String> {
    if dae.relations.is_empty() {
        return Vec::new();
    }
    let mut regs = vec![0.0; dae.scratch_len().max(1)];
    let first = dae.relations_now(t0, &orbit.ys[0], p, &mut regs);
    let mut switched = vec![false; first.len()];
    for y in &orbit.ys[1..] {
        let now = dae.relations_now(t0, y, p, &mut regs);
        for ((s, a), b) in switched.iter_mut().zip(&first).zip(&now) {
            *s |= a != b;
        }
    }
    switched
        .iter()
        .enumerate()
        .filter(|(_, s)| **s)
        .map(|(k, _)| dae.relation_text(k))
        .collect()
}
