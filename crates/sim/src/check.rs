//! `check`: everything `simulate` would refuse, found without running, and the size of the
//! flattened system.

use kirchhoff_flatten::Dae;
use kirchhoff_netlist::Model;
use serde::Serialize;

use crate::{check_output_names, SimError, SimRequest};

/// What `kirchhoff check` reports of a model that passed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CheckReport {
    pub states: usize,
    pub algebraics: usize,
    pub equations: usize,
    /// The differential index after index reduction (always 1: higher-index models are
    /// reduced or refused while flattening).
    pub index: usize,
    pub components: usize,
    /// Relations that become event conditions.
    pub events: usize,
    pub aliases_eliminated: usize,
    /// Equations as the components and connections emit them, before simplification.
    pub raw_equations: usize,
    pub jacobian_nonzeros: usize,
    /// Instances of the model's own component definitions.
    pub user_components: Vec<UserComponent>,
}

impl CheckReport {
    /// The report as `kirchhoff check --json` prints it (and Python's `Model.check()`
    /// returns it): `"ok": true` first, then the fields.
    pub fn to_json(&self) -> serde_json::Value {
        let mut doc = serde_json::Map::new();
        doc.insert("ok".into(), true.into());
        if let Ok(serde_json::Value::Object(fields)) = serde_json::to_value(self) {
            doc.extend(fields);
        }
        serde_json::Value::Object(doc)
    }
}

/// An instance of a component type the model defines itself (a definition file or an
/// inline `definitions` entry).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct UserComponent {
    pub name: String,
    #[serde(rename = "type")]
    pub type_name: String,
    /// Where the definition was written (`parts/pad.json: component`).
    pub definition: String,
    pub equations: usize,
}

/// Check the whole model as `simulate` would see it: declared outputs name variables, and an
/// experiment with a `t_end` is complete and consistent (a model without one is complete too:
/// `simulate` then asks for the end time).
pub fn check(model: &Model, dae: &Dae) -> Result<CheckReport, SimError> {
    if let Some(outs) = &model.outputs {
        check_output_names(dae, outs)?;
    }
    if model.experiment.t_end.is_some() {
        SimRequest::default().resolve(model, dae)?;
    }
    let i = &dae.info;
    Ok(CheckReport {
        states: i.states,
        algebraics: i.algebraics,
        equations: i.equations,
        index: 1,
        components: i.components,
        events: i.events,
        aliases_eliminated: i.aliases_eliminated,
        raw_equations: i.raw_equations,
        jacobian_nonzeros: i.jacobian_nonzeros,
        user_components: user_components(model),
    })
}

fn user_components(m: &Model) -> Vec<UserComponent> {
    m.components
        .values()
        .filter_map(|c| {
            let d = m.definitions.get(&c.type_name.value)?;
            Some(UserComponent {
                name: c.name.clone(),
                type_name: d.type_name.clone(),
                definition: d.path.clone(),
                equations: d.equations.len(),
            })
        })
        .collect()
}
