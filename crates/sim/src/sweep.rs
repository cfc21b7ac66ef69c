//! Parameter sweeps: modes at each point's equilibrium, the search started by continuation
//! from the previous point or, with a start time, from the state each point's own transient
//! reaches there.

use std::sync::atomic::AtomicBool;
use std::sync::Mutex;

use kirchhoff_analysis::{SweepPoint, SweepStart};
use kirchhoff_flatten::Dae;
use kirchhoff_netlist::Model;

use crate::state_at;

/// One sweep's lines: each a `Vec` over the first parameter's values, in order; a point
/// that failed holds its message.
pub type SweepLines = Vec<Vec<Result<SweepPoint, String>>>;

/// Where each point's equilibrium search starts, with what that needs (flattened models for
/// the transients, one per worker thread, reused).
pub struct SweepStarts<'a> {
    model: &'a Model,
    dae: &'a Dae,
    from_time: Option<f64>,
    y0: Vec<f64>,
    spare: Mutex<Vec<Dae>>,
}

impl<'a> SweepStarts<'a> {
    /// Continuation from the start values (`from_time` is `None`), or each point from the
    /// state its transient reaches at `from_time`, sources evaluated there.
    pub fn new(model: &'a Model, dae: &'a Dae, from_time: Option<f64>) -> Self {
        Self {
            model,
            dae,
            from_time,
            y0: dae.y0(),
            spare: Mutex::new(Vec::new()),
        }
    }

    /// The transient to `from_time` with the point's parameters `p`. It reads the
    /// parameters from its flattened model, so each worker takes one from the pool
    /// (flattened again only when the pool is empty: once per thread).
    fn transient(&self, t: f64, p: &[f64]) -> Result<(Vec<f64>, Vec<f64>), String> {
        let taken = self.spare.lock().ok().and_then(|mut v| v.pop());
        let mut at_point = match taken {
            Some(d) => d,
            None => kirchhoff_flatten::flatten(self.model).map_err(|e| e.to_string())?,
        };
        at_point.p = p.to_vec();
        let r = state_at(self.model, &at_point, t)
            .map_err(|e| format!("the transient to t = {t}: {e}"));
        if let Ok(mut v) = self.spare.lock() {
            v.push(at_point);
        }
        r
    }

    /// Call `f` with the analysis crate's [`SweepStart`] for these starts.
    pub fn with<R>(&self, f: impl FnOnce(SweepStart<'_>) -> R) -> R {
        match self.from_time {
            Some(t) => {
                let state = |p: &[f64]| self.transient(t, p);
                f(SweepStart::State { t, state: &state })
            }
            None => f(SweepStart::Continue(&self.y0)),
        }
    }
}

/// Sweep `names[0]` over `first` (a line, the equilibrium continued from point to point);
/// with a second parameter `names[1]`, one such line for each value of `second`, the lines
/// computed in parallel. `progress` is called after each line, `stop` (Ctrl-C) ends the
/// sweep early with the lines and points finished so far. A line depends only on its own
/// value of the second parameter, so any subset of `second` gives the same lines as the
/// whole (what a sweep split into batches across processes relies on).
pub fn sweep(
    starts: &SweepStarts<'_>,
    names: &[String],
    first: &[f64],
    second: Option<&[f64]>,
    progress: &(dyn Fn() + Sync),
    stop: &AtomicBool,
) -> SweepLines {
    let dae = starts.dae;
    starts.with(|start| match second {
        None => vec![kirchhoff_analysis::sweep_line_with(
            dae,
            names,
            &[],
            first,
            start,
            stop,
        )],
        Some(second) => {
            kirchhoff_analysis::sweep_grid_with(dae, names, first, second, start, progress, stop)
        }
    })
}

/// Modes at each point of a design of experiments (`rows` of values of `names`), each
/// point's equilibrium searched on its own — from the start values, or from the state its
/// own transient reaches at the start time — with no continuation between points, so any
/// subset of rows gives the same points. Rows not reached before `stop` is set are `None`.
pub fn design_points(
    starts: &SweepStarts<'_>,
    names: &[String],
    rows: &[Vec<f64>],
    stop: &AtomicBool,
) -> Vec<Option<Result<Vec<kirchhoff_analysis::Mode>, String>>> {
    use rayon::prelude::*;
    let dae = starts.dae;
    rows.par_iter()
        .map(|row| {
            if stop.load(std::sync::atomic::Ordering::Relaxed) {
                return None;
            }
            let p = match kirchhoff_analysis::params_with(dae, names, row) {
                Ok(p) => p,
                Err(e) => return Some(Err(e.to_string())),
            };
            let solved = match starts.from_time {
                None => kirchhoff_analysis::point(dae, &p, &starts.y0).map_err(|e| e.to_string()),
                Some(t) => starts.transient(t, &p).and_then(|(y, p_start)| {
                    kirchhoff_analysis::point_at(dae, t, &p_start, &y).map_err(|e| e.to_string())
                }),
            };
            Some(solved.map(|(_, modes)| modes))
        })
        .collect()
}
