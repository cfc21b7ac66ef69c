//! Operating points taken from a transient, and every variable's value at a point.

use kirchhoff_flatten::Dae;
use kirchhoff_netlist::Model;

use crate::{simulate, SimError, SimRequest};

/// The state and parameter vector (with its discrete part) the transient from the model's
/// start reaches at `t`, as `kirchhoff simulate --t-end t` computes it: the model's tolerances,
/// solver and `initial`, one output row at `t`.
pub fn state_at(model: &Model, dae: &Dae, t: f64) -> Result<(Vec<f64>, Vec<f64>), SimError> {
    let request = SimRequest {
        t_end: Some(t),
        output_interval: Some(t),
        outputs: Some(Vec::new()),
        ..SimRequest::default()
    };
    let opts = request.resolve(model, dae)?;
    let r = simulate(dae, &opts)?;
    Ok((r.final_state, r.final_p))
}

/// Every variable of the model at a point, relations taken as they stand there.
pub fn variable_values(dae: &Dae, t: f64, y: &[f64], p: &[f64]) -> Vec<(String, f64)> {
    let names: Vec<String> = dae.variables.keys().cloned().collect();
    let Ok(tape) = dae.output_tape(&names) else {
        return Vec::new();
    };
    let mut regs = vec![0.0; tape.n_registers().max(dae.scratch_len()).max(1)];
    let modes = dae.relations_now(t, y, p, &mut regs);
    let mut out = vec![0.0; names.len()];
    tape.eval(t, y, p, Some(&modes), &mut regs, &mut out);
    names.into_iter().zip(out).collect()
}
