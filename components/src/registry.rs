//! Every component type of the library, by netlist type name. Adding a
//! component is its type in a domain module plus one line here.

use std::sync::OnceLock;

use crate::{brake, hydraulic, rotational, signal, translational, Component, Library};

static REGISTRY: &[&dyn Component] = &[
    &translational::Fixed,
    &translational::Mass,
    &translational::Rod,
    &translational::Spring,
    &translational::Damper,
    &translational::SpringDamper,
    &translational::ElastoGap,
    &translational::PolynomialContact,
    &translational::Force,
    &translational::Position,
    &translational::Velocity,
    &translational::PositionSensor,
    &translational::VelocitySensor,
    &translational::ForceSensor,
    &translational::Brake,
    &translational::MassWithStopAndFriction,
    &translational::SupportFriction,
    &translational::Friction,
    &translational::StiffnessMatrix,
    &translational::ModalDamping,
    &rotational::Fixed,
    &rotational::Inertia,
    &rotational::Spring,
    &rotational::Damper,
    &rotational::SpringDamper,
    &rotational::Torque,
    &rotational::Speed,
    &rotational::IdealGear,
    &rotational::RackPinion,
    &rotational::Brake,
    &rotational::Clutch,
    // hydraulic elements
    &hydraulic::Tank,
    &hydraulic::PressureSource,
    &hydraulic::FlowSource,
    &hydraulic::Volume,
    &hydraulic::LaminarResistance,
    &hydraulic::Orifice,
    &hydraulic::Inertance,
    &hydraulic::Piston,
    &hydraulic::PistonChamber,
    &hydraulic::DiaphragmSeal,
    &hydraulic::GasAccumulator,
    &hydraulic::PressureSensor,
    &hydraulic::FlowSensor,
    // hydraulic lines
    &hydraulic::Pipe,
    // brake parts
    &brake::PadDiscContact,
    &brake::DiscRunout,
    &brake::AnnularContact,
    &brake::BrakeRod,
    &signal::Constant,
    &signal::Step,
    &signal::Ramp,
    &signal::Sine,
    &signal::Expression,
    &signal::Table,
    &signal::Gain,
    &signal::Add,
    &signal::Product,
    &signal::Saturation,
];

/// The components written in Rust, in reference order.
pub fn rust_registry() -> &'static [&'static dyn Component] {
    REGISTRY
}

/// The Rust component of a netlist `type` name.
pub fn rust_lookup(type_name: &str) -> Option<&'static dyn Component> {
    REGISTRY
        .iter()
        .copied()
        .find(|c| c.spec().type_name == type_name)
}

/// All built-in component types, in reference order: the Rust components,
/// then the definition files built into the library.
pub fn registry() -> &'static [&'static dyn Component] {
    static ALL: OnceLock<Vec<&'static dyn Component>> = OnceLock::new();
    ALL.get_or_init(|| Library::builtin().components())
}

/// The built-in component of a netlist `type` name.
pub fn lookup(type_name: &str) -> Option<&'static dyn Component> {
    Library::builtin().lookup(type_name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn type_names_are_unique_and_domain_qualified() {
        let mut names: Vec<_> = registry().iter().map(|c| c.spec().type_name).collect();
        assert!(names.iter().all(|n| n
            .split_once('.')
            .is_some_and(|(d, t)| !d.is_empty() && !t.is_empty())));
        names.sort();
        let n = names.len();
        names.dedup();
        assert_eq!(names.len(), n, "no two components share a type name");
    }
}
