//! Which quantities of a flattened model an FMU exposes, and their value references.
//!
//! The exporter (writing `modelDescription.xml`) and the instance (answering `fmi2GetReal`)
//! both call [`Exposed::of`] on the same model text with the same overrides, so the value
//! references they use agree by construction.
//!
//! Value references, in this order:
//! * `0 .. n_params`: the model's parameters (every entry of the parameter table that is not a
//!   discrete variable or `initial()`), causality `parameter`, variability `fixed`;
//! * then the variables: every variable `kirchhoff simulate` records by default (those that are
//!   not a port's across or through variable), the model's declared outputs and the
//!   differential states;
//! * then one derivative `der(x)` per differential state, in state order.

use kirchhoff_flatten::Dae;
use kirchhoff_netlist::{Dimension, Model};

/// A parameter as the FMU shows it.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamVar {
    pub name: String,
    /// Index into the parameter vector `Dae::p`.
    pub index: usize,
    pub dim: Option<Dimension>,
    pub start: f64,
    /// Fixed when the model was flattened (an override is refused, as `--set` refuses it).
    pub structural: bool,
}

/// A variable (output or local) as the FMU shows it.
#[derive(Clone, Debug, PartialEq)]
pub struct Var {
    pub name: String,
    pub dim: Option<Dimension>,
    /// The model declares it in `outputs` (or declares no outputs at all).
    pub output: bool,
    /// Its index among the differential states, when it is one.
    pub state: Option<usize>,
}

/// Everything the FMU exposes.
#[derive(Clone, Debug, PartialEq)]
pub struct Exposed {
    pub params: Vec<ParamVar>,
    pub vars: Vec<Var>,
    /// Value reference of each differential state's variable, in state order.
    pub state_vr: Vec<u32>,
}

impl Exposed {
    pub fn of(model: &Model, dae: &Dae) -> Self {
        let t = &dae.params;
        let params = (0..t.names.len())
            .filter(|&i| !t.discrete[i] && i != dae.initial_param as usize)
            .map(|i| ParamVar {
                name: t.names[i].clone(),
                index: i,
                dim: t.dims[i],
                start: dae.p[i],
                structural: t.structural[i],
            })
            .collect();
        let declared: Option<Vec<&str>> = model
            .outputs
            .as_ref()
            .map(|o| o.iter().map(|n| n.value.as_str()).collect());
        let state_names: Vec<&str> = dae.states[..dae.n_diff]
            .iter()
            .map(|s| s.name.as_str())
            .collect();
        let mut names: Vec<String> = dae
            .variables
            .keys()
            .zip(&dae.port_variable)
            .filter(|(n, port)| {
                !**port
                    || state_names.contains(&n.as_str())
                    || declared.as_ref().is_some_and(|d| d.contains(&n.as_str()))
            })
            .map(|(n, _)| n.clone())
            .collect();
        for s in &state_names {
            if !names.iter().any(|n| n == s) {
                names.push(s.to_string());
            }
        }
        // a variable the output tape cannot compute (none is known today) is left out
        // rather than failing the whole export
        while let Err(bad) = dae.output_tape(&names) {
            names.retain(|n| *n != bad);
        }
        let n_params = (0..t.names.len())
            .filter(|&i| !t.discrete[i] && i != dae.initial_param as usize)
            .count();
        let vars: Vec<Var> = names
            .iter()
            .map(|n| Var {
                name: n.clone(),
                dim: dae.units.get(n).copied(),
                output: declared.as_ref().is_none_or(|d| d.contains(&n.as_str())),
                state: state_names.iter().position(|s| s == n),
            })
            .collect();
        let state_vr = state_names
            .iter()
            .map(|s| {
                let k = vars
                    .iter()
                    .position(|v| v.name == *s)
                    .expect("every differential state is a variable");
                (n_params + k) as u32
            })
            .collect();
        Self {
            params,
            vars,
            state_vr,
        }
    }

    pub fn n_params(&self) -> usize {
        self.params.len()
    }

    /// The value reference of the first derivative `der(x_0)`.
    pub fn first_derivative_vr(&self) -> u32 {
        (self.params.len() + self.vars.len()) as u32
    }

    /// One past the last value reference.
    pub fn end_vr(&self) -> u32 {
        self.first_derivative_vr() + self.state_vr.len() as u32
    }

    pub fn var_names(&self) -> Vec<String> {
        self.vars.iter().map(|v| v.name.clone()).collect()
    }

    /// What a value reference names.
    pub fn lookup(&self, vr: u32) -> Option<Ref> {
        let vr = vr as usize;
        let np = self.params.len();
        let nv = self.vars.len();
        if vr < np {
            Some(Ref::Param(vr))
        } else if vr < np + nv {
            Some(Ref::Var(vr - np))
        } else if vr < np + nv + self.state_vr.len() {
            Some(Ref::Derivative(vr - np - nv))
        } else {
            None
        }
    }
}

/// What a value reference names: an index into [`Exposed::params`], [`Exposed::vars`], or
/// the differential states (for a derivative).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ref {
    Param(usize),
    Var(usize),
    Derivative(usize),
}
