//! The parameter table: every model and component parameter by name, its
//! value source, and its numeric value. Parameters stay symbolic in the
//! equations (leaves `Param(i)`), so a sweep or `--set` changes numbers
//! without flattening again.

use std::collections::HashMap;

use kirchhoff_netlist::expr::Expr;

use crate::FlattenError;

#[derive(Clone, Debug)]
pub enum ParamSource {
    Value(f64),
    Expr(Expr),
    /// Text-valued model parameters cannot be used in arithmetic.
    Text(String),
}

#[derive(Clone, Debug, Default)]
pub struct ParamTable {
    pub names: Vec<String>,
    pub sources: Vec<ParamSource>,
    pub by_name: HashMap<String, u32>,
    /// JSON location of each parameter's value, for messages.
    pub paths: Vec<String>,
    /// Discrete variables (and `initial()`) live in the parameter vector:
    /// constant between events, changed by event handling. They are never
    /// treated as constants by the simplification.
    pub discrete: Vec<bool>,
    /// The dimension each parameter is declared with, where known (for `--set` checks).
    pub dims: Vec<Option<kirchhoff_components::Dimension>>,
    /// Whether a component built its equations from the parameter's number
    /// (`Scope::value`: brake.AnnularContact's `n_theta`, the M and K that
    /// translational.ModalDamping eigen-decomposes), directly or through a
    /// parameter expression: its value is fixed when the model is flattened,
    /// and an override of it is refused ([`FlattenError::StructuralOverride`]).
    pub structural: Vec<bool>,
    /// The physical domain of each parameter (a mass > 0), from its
    /// component's declaration; checked by [`ParamTable::evaluate`], so at
    /// load, on every `--set` and at every sweep point.
    pub bounds: Vec<kirchhoff_netlist::Bounds>,
}

impl ParamTable {
    pub fn add(&mut self, name: String, source: ParamSource, path: String) -> u32 {
        let id = self.names.len() as u32;
        self.by_name.insert(name.clone(), id);
        self.names.push(name);
        self.sources.push(source);
        self.paths.push(path);
        self.discrete.push(false);
        self.dims.push(None);
        self.structural.push(false);
        self.bounds.push(kirchhoff_netlist::Bounds::ANY);
        id
    }

    /// Mark parameter `i` as fixed at flattening, and with it every parameter
    /// its value is computed from (the names of its expression, recursively:
    /// a component parameter `=N` makes the model parameter `N` structural).
    pub fn mark_structural(&mut self, i: u32) {
        let mut todo = vec![i];
        while let Some(i) = todo.pop() {
            let i = i as usize;
            if i >= self.len() || self.structural[i] {
                continue;
            }
            self.structural[i] = true;
            if let ParamSource::Expr(e) = &self.sources[i] {
                todo.extend(e.idents().iter().filter_map(|n| self.by_name.get(n)));
            }
        }
    }

    /// Refuse an override of a structural parameter: `flag` is where the user
    /// asked for it (`--set m1`, `--param K.n_theta`).
    pub fn check_overridable(&self, flag: &str, name: &str) -> Result<(), FlattenError> {
        match self.by_name.get(name) {
            Some(&i) if self.structural[i as usize] => Err(FlattenError::StructuralOverride {
                flag: flag.to_string(),
                name: name.to_string(),
            }),
            _ => Ok(()),
        }
    }

    pub fn add_discrete(&mut self, name: String, start: f64, path: String) -> u32 {
        let id = self.add(name, ParamSource::Value(start), path);
        self.discrete[id as usize] = true;
        id
    }

    pub fn len(&self) -> usize {
        self.names.len()
    }

    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Replace the value of a parameter by name (`--set`); a structural
    /// parameter is refused, its new value would reach only the equations
    /// that keep it symbolic.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), FlattenError> {
        self.set_from(name, value, &format!("--set {name}"))
    }

    /// [`ParamTable::set`], with `flag` naming where the value was given
    /// (`--set m`, `--param m`): messages about the value then name it.
    pub fn set_from(&mut self, name: &str, value: f64, flag: &str) -> Result<(), FlattenError> {
        match self.by_name.get(name) {
            Some(&i) => {
                self.check_overridable(flag, name)?;
                self.sources[i as usize] = ParamSource::Value(value);
                self.paths[i as usize] = flag.to_string();
                Ok(())
            }
            None => Err(FlattenError::UnknownOverride {
                path: format!("--set {name}"),
                name: name.to_string(),
                known: self
                    .names
                    .iter()
                    .filter(|n| !n.contains('.') && !n.contains('('))
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", "),
            }),
        }
    }

    /// Numeric values of all parameters, expressions evaluated in dependency order.
    pub fn evaluate(&self) -> Result<Vec<f64>, FlattenError> {
        let mut values: Vec<Option<f64>> = vec![None; self.len()];
        let mut visiting = vec![false; self.len()];
        for i in 0..self.len() {
            self.eval_one(i, &mut values, &mut visiting)?;
        }
        let values: Vec<f64> = values.into_iter().map(|v| v.unwrap_or(f64::NAN)).collect();
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(FlattenError::ParamEval {
                name: self.names[i].clone(),
                message: format!(
                    "its value is {} ({}); parameters must be finite numbers",
                    values[i], self.paths[i]
                ),
            });
        }
        for (i, b) in self.bounds.iter().enumerate() {
            if !b.contains(values[i]) {
                return Err(self.out_of_domain(i, values[i]));
            }
        }
        Ok(values)
    }

    /// A parameter's value outside its domain: where it was written and,
    /// for an expression, what it was computed from.
    fn out_of_domain(&self, i: usize, value: f64) -> FlattenError {
        let from = match &self.sources[i] {
            ParamSource::Expr(e) => {
                let given: Vec<String> = e
                    .idents()
                    .iter()
                    .filter_map(|n| self.by_name.get(n).map(|&j| (n, j as usize)))
                    .map(|(n, j)| format!("{n} from {}", self.paths[j]))
                    .collect();
                if given.is_empty() {
                    format!(" (`={e}`)")
                } else {
                    format!(" (`={e}`; {})", given.join(", "))
                }
            }
            _ => String::new(),
        };
        FlattenError::OutOfDomain {
            path: format!("{}{from}", self.paths[i]),
            name: self.names[i].clone(),
            value,
            bounds: self.bounds[i].to_string(),
        }
    }

    /// The value of parameter `i` if it evaluates to a finite number, `memo`
    /// caching values between calls (for components that need numbers while
    /// their equations are generated, `Scope::value`).
    pub(crate) fn value_cached(&self, i: usize, memo: &mut Vec<Option<f64>>) -> Option<f64> {
        if memo.len() < self.len() {
            memo.resize(self.len(), None);
        }
        if let Some(v) = memo.get(i).copied().flatten() {
            return Some(v);
        }
        let v = match self.sources.get(i)? {
            ParamSource::Value(v) => *v,
            ParamSource::Text(_) => return None,
            ParamSource::Expr(_) => {
                let mut visiting = vec![false; self.len()];
                self.eval_one(i, memo, &mut visiting).ok()?
            }
        };
        memo[i] = Some(v);
        v.is_finite().then_some(v)
    }

    fn eval_one(
        &self,
        i: usize,
        values: &mut Vec<Option<f64>>,
        visiting: &mut Vec<bool>,
    ) -> Result<f64, FlattenError> {
        if let Some(v) = values[i] {
            return Ok(v);
        }
        if visiting[i] {
            return Err(FlattenError::ParamEval {
                name: self.names[i].clone(),
                message: "its value depends on itself".into(),
            });
        }
        visiting[i] = true;
        let v = match &self.sources[i] {
            ParamSource::Value(v) => *v,
            ParamSource::Text(t) => {
                return Err(FlattenError::ParamEval {
                    name: self.names[i].clone(),
                    message: format!("`{t}` is text, not a number ({})", self.paths[i]),
                })
            }
            ParamSource::Expr(e) => {
                let mut err = None;
                let r = e.eval(&mut |name: &str| match self.by_name.get(name) {
                    Some(&j) => match self.eval_one(j as usize, values, visiting) {
                        Ok(v) => Some(v),
                        Err(e) => {
                            err = Some(e);
                            Some(f64::NAN)
                        }
                    },
                    None => None,
                });
                if let Some(e) = err {
                    return Err(e);
                }
                r.map_err(|e| FlattenError::ParamEval {
                    name: self.names[i].clone(),
                    message: format!("{e} ({})", self.paths[i]),
                })?
            }
        };
        visiting[i] = false;
        values[i] = Some(v);
        Ok(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flatten(json: &str) -> crate::Dae {
        let m = kirchhoff_netlist::load_str(json, std::path::Path::new("test.json")).unwrap();
        crate::flatten(&m).unwrap()
    }

    fn structural(dae: &crate::Dae) -> Vec<&str> {
        let t = &dae.params;
        let mut s: Vec<&str> = (0..t.len())
            .filter(|&i| t.structural[i])
            .map(|i| t.names[i].as_str())
            .collect();
        s.sort();
        s
    }

    const MODAL: &str = r#"{
      "format": "kirchhoff/1", "name": "modal",
      "parameters": { "m": "2 kg", "k": "1 kN/m", "k2": "=2*k", "z": 0.05 },
      "components": {
        "wall": { "type": "translational.Fixed" },
        "spring": { "type": "translational.Spring", "params": { "k": "=k2/2" } },
        "mass": { "type": "translational.Mass", "params": { "m": "=m" } },
        "modal": { "type": "translational.ModalDamping",
                   "params": { "n": 1, "M": [["=m"]], "K": [["=k2/2"]], "zeta": "=z" } }
      },
      "connections": [["wall.flange", "spring.a"], ["spring.b", "mass.a", "modal.p1"]]
    }"#;

    #[test]
    fn flattening_records_what_modal_damping_read_and_the_parameters_behind_it() {
        let dae = flatten(MODAL);
        // M and K entries, and the model parameters their expressions name (k through k2);
        // the ratio stays symbolic, and so do the mass and the spring themselves
        assert_eq!(
            structural(&dae),
            ["k", "k2", "m", "modal.K[1,1]", "modal.M[1,1]"]
        );
    }

    #[test]
    fn a_structural_parameter_cannot_be_set_and_the_others_still_can() {
        let mut dae = flatten(MODAL);
        for name in ["m", "k", "modal.M[1,1]"] {
            let e = dae.set_params(&[(name.into(), 3.0)]).unwrap_err();
            match &e {
                FlattenError::StructuralOverride { flag, name: n } => {
                    assert_eq!(
                        (flag.as_str(), n.as_str()),
                        (format!("--set {name}").as_str(), name)
                    );
                }
                other => panic!("{name}: {other}"),
            }
            assert!(
                e.to_string().contains("fixed when the model is flattened"),
                "{e}"
            );
        }
        dae.set_params(&[("z".into(), 0.1), ("mass.m".into(), 3.0)])
            .unwrap();
        assert_eq!(dae.p[dae.params.by_name["z"] as usize], 0.1);
    }

    #[test]
    fn marking_follows_expressions_to_every_parameter_they_name() {
        let mut t = ParamTable::default();
        let e = |s: &str| ParamSource::Expr(kirchhoff_netlist::parse_expr(s).unwrap());
        t.add("a".into(), ParamSource::Value(1.0), "a".into());
        t.add("b".into(), e("if(a > 0, 2*a, c)"), "b".into());
        t.add("c".into(), ParamSource::Value(3.0), "c".into());
        t.add("d".into(), e("b + 1"), "d".into());
        t.add("x.n".into(), e("d"), "x.n".into());
        t.add("free".into(), e("a + 1"), "free".into());
        t.mark_structural(4);
        assert_eq!(t.structural, [true, true, true, true, true, false]);
        // marking again (a shared parameter read twice) is harmless
        t.mark_structural(0);
        assert_eq!(t.structural, [true, true, true, true, true, false]);
        assert!(t.check_overridable("--param free", "free").is_ok());
        assert!(t.set("free", 2.0).is_ok());
        let e = t.check_overridable("--param c", "c").unwrap_err();
        assert_eq!(e.path().as_deref(), Some("--param c"));
        assert!(matches!(
            t.set("a", 2.0),
            Err(FlattenError::StructuralOverride { .. })
        ));
    }

    /// Issue 18 item 3: a value outside a parameter's physical domain is refused
    /// at load, on `--set` and at a sweep point, naming where it came from.
    #[test]
    fn issue18_out_of_domain_values_are_refused_with_their_source() {
        let json = r#"{"format": "kirchhoff/1", "parameters": {"m_nom": "2 kg"},
          "components": {
            "wall": {"type": "translational.Fixed"},
            "spring": {"type": "translational.Spring", "params": {"k": "1 kN/m"}},
            "mass": {"type": "translational.Mass", "params": {"m": "=m_nom"}}},
          "connections": [["wall.flange", "spring.a"], ["spring.b", "mass.a"]]}"#;
        let mut dae = flatten(json);
        // through the expression that reads it
        let e = dae.set_params(&[("m_nom".into(), -1.0)]).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.starts_with("components.mass.params.m (`=m_nom`; m_nom from --set m_nom):"),
            "{msg}"
        );
        assert!(
            msg.contains("mass.m = -1 is outside its physical domain: it must be > 0"),
            "{msg}"
        );
        // zero is outside an exclusive bound too; a positive value is fine
        let mut t = dae.params.clone();
        t.set_from("mass.m", 0.0, "--param mass.m = 0").unwrap();
        let e = t.evaluate().unwrap_err();
        assert_eq!(e.path().as_deref(), Some("--param mass.m = 0"));
        dae.set_params(&[("m_nom".into(), 3.0)]).unwrap();
        // at load: the same check
        let bad = json.replace("\"m_nom\": \"2 kg\"", "\"m_nom\": \"-2 kg\"");
        let m = kirchhoff_netlist::load_str(&bad, std::path::Path::new("test.json")).unwrap();
        assert!(matches!(
            crate::flatten(&m),
            Err(FlattenError::OutOfDomain { .. })
        ));
    }
}
