//! `kirchhoff._native.Model`: a loaded and flattened model, and the calls on it.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use kirchhoff_analysis::{equilibrium, linearize, modes, EquilibriumOptions};
use kirchhoff_flatten::Dae;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

use kirchhoff_sim::{InitialMode, ParamValue, SimRequest, Solver};

use crate::convert::{array, matrix, mode_dict, result_dict};
use crate::errors::{analysis, Kind, PyKhError};

/// A netlist loaded and flattened: the source text is kept, so that the model can be sent
/// to another process (pickled) as text and flattened there again.
#[pyclass(module = "kirchhoff._native", frozen)]
pub struct Model {
    model: kirchhoff_netlist::Model,
    dae: Dae,
    text: String,
    path: PathBuf,
}

type KhResult<T> = Result<T, PyKhError>;

/// The flattened model a call uses: the model's own, or one made with the call's `set`.
enum Flat<'a> {
    Shared(&'a Dae),
    Own(Box<Dae>),
}

impl std::ops::Deref for Flat<'_> {
    type Target = Dae;
    fn deref(&self) -> &Dae {
        match self {
            Flat::Shared(d) => d,
            Flat::Own(d) => d,
        }
    }
}

/// Where a linearisation is taken: time, state, parameters, and `"equilibrium"` or `"time"`.
type OperatingPoint = (f64, Vec<f64>, Vec<f64>, &'static str);

/// Run `work` with the GIL released on a worker thread; the calling thread checks Python's
/// signals every 100 ms and sets the interrupt flag `work` receives when Ctrl-C arrives.
/// Returns the work's value and the signal's exception, if one came.
fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool) -> T + Send,
) -> PyResult<(T, Option<PyErr>)> {
    let stop = AtomicBool::new(false);
    py.detach(|| {
        std::thread::scope(|s| {
            let (tx, rx) = std::sync::mpsc::channel();
            let stop = &stop;
            let handle = s.spawn(move || {
                let _ = tx.send(work(stop));
            });
            let mut signal = None;
            loop {
                match rx.recv_timeout(Duration::from_millis(100)) {
                    Ok(v) => return Ok((v, signal)),
                    Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                        if signal.is_none() {
                            if let Err(e) = Python::attach(|py| py.check_signals()) {
                                signal = Some(e);
                                stop.store(true, Ordering::Relaxed);
                            }
                        }
                    }
                    Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                        let cause = match handle.join() {
                            Err(p) => p
                                .downcast_ref::<String>()
                                .cloned()
                                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                                .unwrap_or_default(),
                            Ok(()) => String::new(),
                        };
                        return Err(crate::errors::KirchhoffError::new_err(format!(
                            "internal error (a bug; please report it): {cause}"
                        )));
                    }
                }
            }
        })
    })
}

fn setting(path: &str, message: impl Into<String>) -> PyKhError {
    PyKhError::new(Kind::Setting, message).at(path)
}

/// Overrides from a Python dict: numbers (SI) or text with units / expressions.
fn overrides(set: Option<&Bound<'_, PyDict>>) -> KhResult<Vec<(String, ParamValue)>> {
    let Some(set) = set else {
        return Ok(Vec::new());
    };
    let mut out = Vec::with_capacity(set.len());
    for (k, v) in set.iter() {
        let name: String = k
            .extract()
            .map_err(|_| setting("set", "parameter names must be strings"))?;
        let value = if let Ok(s) = v.cast::<PyString>() {
            ParamValue::Text(s.to_string())
        } else if let Ok(x) = v.extract::<f64>() {
            ParamValue::Number(x)
        } else {
            return Err(setting(
                &format!("set[{name:?}]"),
                format!("set {name}: expected a number (SI) or a string such as \"2 kN/m\""),
            ));
        };
        out.push((name, value));
    }
    Ok(out)
}

fn solver(s: Option<&str>) -> KhResult<Option<Solver>> {
    s.map(|s| {
        s.parse::<Solver>()
            .map_err(|e| setting("solver", format!("solver: {e}")))
    })
    .transpose()
}

fn initial(s: Option<&str>) -> KhResult<Option<InitialMode>> {
    match s {
        None => Ok(None),
        Some("given") => Ok(Some(InitialMode::Given)),
        Some("equilibrium") => Ok(Some(InitialMode::Equilibrium)),
        Some(other) => Err(setting(
            "initial",
            format!("initial: `{other}`: expected \"given\" or \"equilibrium\""),
        )),
    }
}

fn time_arg(name: &str, t: f64) -> KhResult<f64> {
    if t.is_finite() && t >= 0.0 {
        Ok(t)
    } else {
        Err(setting(
            name,
            format!("{name}: expected a time ≥ 0 s, got {t}"),
        ))
    }
}

impl Model {
    fn build(text: String, path: PathBuf) -> KhResult<Self> {
        let model = kirchhoff_netlist::load_str(&text, &path)?;
        let dae = kirchhoff_flatten::flatten(&model)?;
        Ok(Self {
            model,
            dae,
            text,
            path,
        })
    }

    /// The flattened model with `set` applied (flattened anew; this model is left as it is).
    fn with_overrides(&self, set: Option<&Bound<'_, PyDict>>) -> KhResult<Flat<'_>> {
        let given = overrides(set)?;
        if given.is_empty() {
            return Ok(Flat::Shared(&self.dae));
        }
        let values = kirchhoff_sim::resolve_overrides(&self.dae, &given)?;
        // a flattened model is not copied but made again (tens of ms for the largest
        // shipped models), so that the model itself never changes
        let mut dae = kirchhoff_flatten::flatten(&self.model)?;
        dae.set_params(&values)?;
        Ok(Flat::Own(Box::new(dae)))
    }

    /// The equilibrium (Newton from the start values, or from the transient's state at
    /// `from_time`), sources at `t` (default: 0, or `from_time`). Returns (t, p, solve).
    fn equilibrium_point(
        &self,
        dae: &Dae,
        from_time: Option<f64>,
        t: Option<f64>,
    ) -> KhResult<(f64, Vec<f64>, kirchhoff_analysis::Equilibrium)> {
        let (t0, y_start, p) = match from_time {
            Some(tf) => {
                let tf = time_arg("from_time", tf)?;
                let (y, p) = kirchhoff_sim::state_at(&self.model, dae, tf)?;
                (tf, y, p)
            }
            None => (0.0, dae.y0(), dae.p.clone()),
        };
        let t = match t {
            Some(t) => time_arg("t", t)?,
            None => t0,
        };
        let opts = EquilibriumOptions {
            t,
            ..Default::default()
        };
        let eq = equilibrium(dae, &p, &y_start, &opts).map_err(|e| analysis("equilibrium", e))?;
        Ok((t, p, eq))
    }

    /// The operating point of the modes: the equilibrium (see [`Self::equilibrium_point`]),
    /// or the transient's state at `at_time`.
    fn operating_point(
        &self,
        dae: &Dae,
        at_time: Option<f64>,
        from_time: Option<f64>,
    ) -> KhResult<OperatingPoint> {
        match at_time {
            Some(_) if from_time.is_some() => Err(setting(
                "from_time",
                "from_time: starts the equilibrium search; with at_time the modes are taken \
                 at the transient's state itself, so give one of the two",
            )),
            Some(ta) => {
                let ta = time_arg("at_time", ta)?;
                let (y, p) = kirchhoff_sim::state_at(&self.model, dae, ta)?;
                Ok((ta, y, p, "time"))
            }
            None => {
                let (t, p, eq) = self.equilibrium_point(dae, from_time, None)?;
                Ok((t, eq.y, p, "equilibrium"))
            }
        }
    }

    fn param_index(dae: &Dae, what: &str, name: &str) -> KhResult<u32> {
        let i = *dae.params.by_name.get(name).ok_or_else(|| {
            PyKhError::new(
                Kind::Model,
                format!("{what} {name}: no such parameter; parameters are model `name`s or `component.param`"),
            )
            .at(what)
            .in_component(name)
        })?;
        dae.params
            .check_overridable(&format!("{what} {name}"), name)?;
        Ok(i)
    }

    fn check_variable(dae: &Dae, what: &str, name: &str) -> KhResult<()> {
        if dae.variables.contains_key(name) {
            Ok(())
        } else {
            Err(
                PyKhError::new(Kind::Model, format!("{what} {name}: no such variable"))
                    .at(what)
                    .in_component(name),
            )
        }
    }
}

#[pymethods]
impl Model {
    /// Load and flatten a netlist file.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let text = std::fs::read_to_string(&path).map_err(|source| {
            PyKhError::from(kirchhoff_netlist::NetlistError::Io {
                file: path.clone(),
                source,
            })
            .into_pyerr(py)
        })?;
        Self::build(text, path).map_err(|e| e.into_pyerr(py))
    }

    /// Load and flatten a netlist from JSON text; `path` names it in messages and is where
    /// relative `extends` and super-component files are looked up.
    #[staticmethod]
    #[pyo3(signature = (text, path=None))]
    fn from_json(py: Python<'_>, text: String, path: Option<PathBuf>) -> PyResult<Self> {
        let path = path.unwrap_or_else(|| PathBuf::from("<string>.json"));
        Self::build(text, path).map_err(|e| e.into_pyerr(py))
    }

    /// The model's name.
    #[getter]
    fn name(&self) -> String {
        self.model.name.clone()
    }

    /// The netlist text the model was loaded from.
    #[getter]
    fn source(&self) -> String {
        self.text.clone()
    }

    /// The file the model was loaded from (or the name given to `from_json`).
    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }

    /// The counts `kirchhoff check --json` reports.
    fn check(&self, py: Python<'_>) -> PyResult<String> {
        let r = kirchhoff_sim::check(&self.model, &self.dae)
            .map_err(|e| PyKhError::from(e).into_pyerr(py))?;
        Ok(r.to_json().to_string())
    }

    /// The text of `kirchhoff equations` (`raw`: only the flattened system).
    #[pyo3(signature = (raw=false))]
    fn equations(&self, raw: bool) -> String {
        kirchhoff_sim::equations_text(&self.dae, raw)
    }

    /// Every parameter that may be set: name → value (SI).
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let t = &self.dae.params;
        for (i, n) in t.names.iter().enumerate() {
            if n.contains('(') || t.discrete[i] || t.structural[i] {
                continue;
            }
            d.set_item(n, self.dae.p[i])?;
        }
        Ok(d)
    }

    /// Every variable: name → SI unit.
    fn variables<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for n in self.dae.variables.keys() {
            let unit = self.dae.units.get(n).map(|u| u.to_string());
            d.set_item(n, unit.unwrap_or_default())?;
        }
        Ok(d)
    }

    /// The relations (zero-crossing conditions) as text, by event root index.
    fn relations(&self) -> Vec<String> {
        (0..self.dae.relations.len())
            .map(|k| self.dae.relation_text(k))
            .collect()
    }

    /// A transient; see `kirchhoff.Model.simulate`.
    #[pyo3(signature = (t_end=None, set=None, solver=None, outputs=None, output_interval=None, rtol=None, atol=None, initial=None))]
    #[allow(clippy::too_many_arguments)]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        t_end: Option<f64>,
        set: Option<&Bound<'py, PyDict>>,
        solver: Option<&str>,
        outputs: Option<Vec<String>>,
        output_interval: Option<f64>,
        rtol: Option<f64>,
        atol: Option<f64>,
        initial: Option<&str>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let prepare = || -> KhResult<_> {
            let dae = self.with_overrides(set)?;
            let request = SimRequest {
                t_end,
                output_interval,
                rtol,
                atol,
                solver: self::solver(solver)?,
                outputs,
                initial: self::initial(initial)?,
            };
            let opts = request.resolve(&self.model, &dae)?;
            Ok((dae, opts))
        };
        let (dae, opts) = prepare().map_err(|e| e.into_pyerr(py))?;
        let (r, signal) = interruptible(py, |stop| -> Result<_, kirchhoff_sim::SimError> {
            let start = kirchhoff_sim::start_state(&dae, opts.initial)?;
            kirchhoff_sim::simulate_from(&dae, &opts, start, Some(stop))
        })?;
        match (r, signal) {
            (Ok(r), _) => result_dict(py, r),
            (Err(_), Some(sig)) => Err(sig),
            (Err(e), None) => Err(PyKhError::from(e).into_pyerr(py)),
        }
    }

    /// The static equilibrium; see `kirchhoff.Model.equilibrium`.
    #[pyo3(signature = (t=None, from_time=None, set=None))]
    fn equilibrium<'py>(
        &self,
        py: Python<'py>,
        t: Option<f64>,
        from_time: Option<f64>,
        set: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let dae = self.with_overrides(set).map_err(|e| e.into_pyerr(py))?;
        let run = || -> KhResult<_> {
            let (t, p, eq) = self.equilibrium_point(&dae, from_time, t)?;
            let values = kirchhoff_sim::variable_values(&dae, t, &eq.y, &p);
            let states: Vec<(String, f64)> = dae
                .states
                .iter()
                .zip(&eq.y)
                .map(|(s, &v)| (s.name.clone(), v))
                .collect();
            Ok((t, eq, values, states))
        };
        let (t, eq, values, states) = py.detach(run).map_err(|e| e.into_pyerr(py))?;
        let d = PyDict::new(py);
        d.set_item("converged", true)?;
        d.set_item("t", t)?;
        d.set_item("iterations", eq.iterations)?;
        d.set_item("residual_norm", eq.residual_norm)?;
        d.set_item("continuation_steps", eq.continuation_steps)?;
        let v = PyDict::new(py);
        for (n, x) in values {
            v.set_item(n, x)?;
        }
        d.set_item("values", v)?;
        let s = PyDict::new(py);
        for (n, x) in states {
            s.set_item(n, x)?;
        }
        d.set_item("states", s)?;
        Ok(d)
    }

    /// The modes at an operating point; see `kirchhoff.Model.modes`.
    #[pyo3(signature = (at_time=None, from_time=None, set=None, max_freq=None))]
    fn modes<'py>(
        &self,
        py: Python<'py>,
        at_time: Option<f64>,
        from_time: Option<f64>,
        set: Option<&Bound<'py, PyDict>>,
        max_freq: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let dae = self.with_overrides(set).map_err(|e| e.into_pyerr(py))?;
        let run = || -> KhResult<_> {
            let (t, y, p, kind) = self.operating_point(&dae, at_time, from_time)?;
            let mut regs = vec![0.0; dae.scratch_len().max(1)];
            let live = dae.relations_now(t, &y, &p, &mut regs);
            let lin = linearize(&dae, t, &y, &p, Some(&live)).map_err(|e| analysis("modes", e))?;
            let mut ms = modes(&lin).map_err(|e| analysis("modes", e))?;
            if let Some(f) = max_freq {
                ms.retain(|m| m.freq_hz <= f);
            }
            Ok((t, kind, ms))
        };
        let (t, kind, ms) = py.detach(run).map_err(|e| e.into_pyerr(py))?;
        let d = PyDict::new(py);
        let op = PyDict::new(py);
        op.set_item("time", t)?;
        op.set_item("kind", kind)?;
        d.set_item("operating_point", op)?;
        let list = PyList::empty(py);
        for m in &ms {
            list.append(mode_dict(py, m)?)?;
        }
        d.set_item("modes", list)?;
        Ok(d)
    }

    /// The descriptor form and the reduced state space at the equilibrium.
    #[pyo3(signature = (inputs=Vec::new(), outputs=Vec::new(), set=None))]
    fn linearize<'py>(
        &self,
        py: Python<'py>,
        inputs: Vec<String>,
        outputs: Vec<String>,
        set: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let dae = self.with_overrides(set).map_err(|e| e.into_pyerr(py))?;
        let run = || -> KhResult<_> {
            let mut idx = Vec::with_capacity(inputs.len());
            for i in &inputs {
                idx.push(Self::param_index(&dae, "input", i)?);
            }
            for o in &outputs {
                Self::check_variable(&dae, "output", o)?;
            }
            let eq = equilibrium(&dae, &dae.p, &dae.y0(), &EquilibriumOptions::default())
                .map_err(|e| analysis("equilibrium", e))?;
            let d = kirchhoff_analysis::descriptor(&dae, 0.0, &eq.y, &dae.p, &idx, &outputs)
                .map_err(|e| analysis("linearize", e))?;
            Ok((eq.y, d))
        };
        let (y, d) = py.detach(run).map_err(|e| e.into_pyerr(py))?;
        let out = PyDict::new(py);
        let op = PyDict::new(py);
        for (s, v) in d.states.iter().zip(&y) {
            op.set_item(s, v)?;
        }
        out.set_item("operating_point", op)?;
        out.set_item("states", d.states.clone())?;
        out.set_item("differential", d.differential)?;
        out.set_item("inputs", d.inputs.clone())?;
        out.set_item("outputs", d.outputs.clone())?;
        for (k, m) in [
            ("E", &d.e),
            ("A", &d.a),
            ("B", &d.b),
            ("C", &d.c),
            ("D", &d.d),
            ("Ar", &d.ar),
            ("Br", &d.br),
            ("Cr", &d.cr),
            ("Dr", &d.dr),
        ] {
            out.set_item(k, matrix(py, m)?)?;
        }
        Ok(out)
    }

    /// The frequency response from a parameter to a variable at the equilibrium.
    #[pyo3(signature = (input, output, freqs, set=None))]
    fn freqresp<'py>(
        &self,
        py: Python<'py>,
        input: String,
        output: String,
        freqs: Vec<f64>,
        set: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let dae = self.with_overrides(set).map_err(|e| e.into_pyerr(py))?;
        let run = || -> KhResult<_> {
            let i = Self::param_index(&dae, "input", &input)?;
            Self::check_variable(&dae, "output", &output)?;
            if freqs.iter().any(|f| !f.is_finite() || *f < 0.0) {
                return Err(setting(
                    "freqs",
                    "freqs: expected finite frequencies ≥ 0 Hz",
                ));
            }
            let eq = equilibrium(&dae, &dae.p, &dae.y0(), &EquilibriumOptions::default())
                .map_err(|e| analysis("equilibrium", e))?;
            kirchhoff_analysis::frequency_response(&dae, 0.0, &eq.y, &dae.p, i, &output, &freqs)
                .map_err(|e| analysis("freqresp", e))
        };
        let resp = py.detach(run).map_err(|e| e.into_pyerr(py))?;
        let d = PyDict::new(py);
        d.set_item(
            "freq_hz",
            array(py, resp.iter().map(|r| r.freq_hz).collect()),
        )?;
        d.set_item("mag", array(py, resp.iter().map(|r| r.mag()).collect()))?;
        d.set_item(
            "phase_deg",
            array(py, resp.iter().map(|r| r.phase_deg()).collect()),
        )?;
        d.set_item("re", array(py, resp.iter().map(|r| r.re).collect()))?;
        d.set_item("im", array(py, resp.iter().map(|r| r.im).collect()))?;
        Ok(d)
    }

    /// Modes over one or two swept parameters, rows as `kirchhoff sweep` writes them:
    /// a dict of columns (the parameters, `mode`, `freq_hz`, `damping_ratio`, `re`, `im`,
    /// `stable`) and `failures` (messages of the points that failed). With `second`, one line
    /// over `first` per value of `second`; a subset of `second` gives the same lines.
    #[pyo3(signature = (names, first, second=None, set=None, from_time=None, max_freq=None))]
    #[allow(clippy::too_many_arguments)]
    fn sweep<'py>(
        &self,
        py: Python<'py>,
        names: Vec<String>,
        first: Vec<f64>,
        second: Option<Vec<f64>>,
        set: Option<&Bound<'py, PyDict>>,
        from_time: Option<f64>,
        max_freq: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let prepare = || -> KhResult<_> {
            let dae = self.with_overrides(set)?;
            let expected = if second.is_some() { 2 } else { 1 };
            if names.len() != expected {
                return Err(setting(
                    "params",
                    format!(
                        "params: {expected} parameter name(s) expected, got {}",
                        names.len()
                    ),
                ));
            }
            for n in &names {
                Self::param_index(&dae, "param", n)?;
            }
            let from_time = from_time.map(|t| time_arg("from_time", t)).transpose()?;
            Ok((dae, from_time))
        };
        let (dae, from_time) = prepare().map_err(|e| e.into_pyerr(py))?;
        let (lines, signal) = interruptible(py, |stop| {
            let starts = kirchhoff_sim::SweepStarts::new(&self.model, &dae, from_time);
            kirchhoff_sim::sweep(&starts, &names, &first, second.as_deref(), &|| {}, stop)
        })?;
        if let Some(sig) = signal {
            return Err(sig);
        }
        let mut values: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
        let (mut index, mut freq, mut zeta, mut re, mut im, mut stable) = (
            Vec::new(),
            Vec::new(),
            Vec::new(),
            Vec::new(),
            Vec::new(),
            Vec::new(),
        );
        let mut failures = Vec::new();
        for point in lines.iter().flatten() {
            match point {
                Ok(pt) => {
                    for m in &pt.modes {
                        if max_freq.is_some_and(|f| m.freq_hz > f) {
                            continue;
                        }
                        for (col, v) in values.iter_mut().zip(&pt.values) {
                            col.push(*v);
                        }
                        index.push(m.index);
                        freq.push(m.freq_hz);
                        zeta.push(m.damping_ratio);
                        re.push(m.re);
                        im.push(m.im);
                        stable.push(m.stable);
                    }
                }
                Err(e) => failures.push(e.clone()),
            }
        }
        let d = PyDict::new(py);
        for (n, col) in names.iter().zip(values) {
            d.set_item(n, array(py, col))?;
        }
        d.set_item("mode", index)?;
        d.set_item("freq_hz", array(py, freq))?;
        d.set_item("damping_ratio", array(py, zeta))?;
        d.set_item("re", array(py, re))?;
        d.set_item("im", array(py, im))?;
        d.set_item("stable", stable)?;
        d.set_item("failures", failures)?;
        Ok(d)
    }

    /// Modes at each row of a design of experiments, each point on its own: a dict of
    /// columns (`point`: the row index, `mode`, `freq_hz`, `damping_ratio`, `re`, `im`,
    /// `stable`), `failures` ((row, message) pairs) and `count` (rows).
    #[pyo3(signature = (names, rows, set=None, from_time=None, max_freq=None))]
    fn points<'py>(
        &self,
        py: Python<'py>,
        names: Vec<String>,
        rows: Vec<Vec<f64>>,
        set: Option<&Bound<'py, PyDict>>,
        from_time: Option<f64>,
        max_freq: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let prepare = || -> KhResult<_> {
            let dae = self.with_overrides(set)?;
            for n in &names {
                Self::param_index(&dae, "param", n)?;
            }
            if let Some(k) = rows.iter().position(|r| r.len() != names.len()) {
                return Err(setting(
                    "design",
                    format!(
                        "design row {k}: {} values for {} parameters",
                        rows[k].len(),
                        names.len()
                    ),
                ));
            }
            let from_time = from_time.map(|t| time_arg("from_time", t)).transpose()?;
            Ok((dae, from_time))
        };
        let (dae, from_time) = prepare().map_err(|e| e.into_pyerr(py))?;
        let (solved, signal) = interruptible(py, |stop| {
            let starts = kirchhoff_sim::SweepStarts::new(&self.model, &dae, from_time);
            kirchhoff_sim::design_points(&starts, &names, &rows, stop)
        })?;
        if let Some(sig) = signal {
            return Err(sig);
        }
        let (mut point, mut index, mut freq, mut zeta, mut re, mut im, mut stable) = (
            Vec::new(),
            Vec::new(),
            Vec::new(),
            Vec::new(),
            Vec::new(),
            Vec::new(),
            Vec::new(),
        );
        let mut failures = Vec::new();
        for (k, r) in solved.into_iter().enumerate() {
            match r {
                Some(Ok(modes)) => {
                    for m in modes
                        .iter()
                        .filter(|m| max_freq.is_none_or(|f| m.freq_hz <= f))
                    {
                        point.push(k);
                        index.push(m.index);
                        freq.push(m.freq_hz);
                        zeta.push(m.damping_ratio);
                        re.push(m.re);
                        im.push(m.im);
                        stable.push(m.stable);
                    }
                }
                Some(Err(e)) => failures.push((k, e)),
                None => failures.push((k, "not computed (interrupted)".to_string())),
            }
        }
        let d = PyDict::new(py);
        d.set_item("point", point)?;
        d.set_item("mode", index)?;
        d.set_item("freq_hz", array(py, freq))?;
        d.set_item("damping_ratio", array(py, zeta))?;
        d.set_item("re", array(py, re))?;
        d.set_item("im", array(py, im))?;
        d.set_item("stable", stable)?;
        d.set_item("failures", failures)?;
        d.set_item("count", rows.len())?;
        Ok(d)
    }
}
