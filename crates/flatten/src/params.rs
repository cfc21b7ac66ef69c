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
        id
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

    /// Replace the value of a parameter by name (`--set`).
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), FlattenError> {
        match self.by_name.get(name) {
            Some(&i) => {
                self.sources[i as usize] = ParamSource::Value(value);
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
        Ok(values)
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
