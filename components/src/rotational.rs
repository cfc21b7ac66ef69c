//! Rotational mechanics (1D): ports carry angle `phi` [rad] and torque `tau` [N·m].
//!
//! Conventions as in translational: `phi_rel = b.phi − a.phi`, `w_rel =
//! der(phi_rel)`, the element's torque acts as `b.tau = tau`, `a.tau = −tau`.

use crate::*;

pub struct Fixed;
static FIXED: ComponentSpec = ComponentSpec {
    type_name: "rotational.Fixed",
    summary: "A flange fixed at angle phi0 (ground).",
    doc: "`flange.phi = phi0`.",
    ports: &[port("flange", ROT, "the fixed flange")],
    params: &[real(
        "phi0",
        Dimension::NONE,
        Default(0.0),
        "angle of the flange [rad]",
    )],
    vars: &[],
};
impl Component for Fixed {
    fn spec(&self) -> &'static ComponentSpec {
        &FIXED
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        s.eq(s.across("flange"), s.p("phi0"));
        Ok(())
    }
}

pub struct Inertia;
static INERTIA: ComponentSpec = ComponentSpec {
    type_name: "rotational.Inertia",
    summary: "Rotating body with moment of inertia J.",
    doc: "`a.phi = phi`, `b.phi = phi`, `w = der(phi)`, `J·der(w) = a.tau + b.tau`.",
    ports: &[port("a", ROT, "flange a"), port("b", ROT, "flange b")],
    params: &[real("J", Dimension::INERTIA, Required, "moment of inertia").positive()],
    vars: &[
        state("phi", Dimension::NONE, "angle [rad]"),
        state("w", Dimension::FREQUENCY, "angular velocity [rad/s]"),
    ],
};
impl Component for Inertia {
    fn spec(&self) -> &'static ComponentSpec {
        &INERTIA
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (phi, w) = (s.v("phi"), s.v("w"));
        s.eq(s.across("a"), phi);
        s.eq(s.across("b"), phi);
        s.eq(w, s.der(phi));
        s.eq(s.p("J") * s.der(w), s.through("a") + s.through("b"));
        Ok(())
    }
}

fn compliant<'a>(s: &mut Scope<'a>) -> (Ex<'a>, Ex<'a>) {
    let (phi_rel, tau) = (s.v("phi_rel"), s.v("tau"));
    s.eq(phi_rel, s.across("b") - s.across("a"));
    s.eq(s.through("b"), tau);
    s.eq(s.through("a"), -tau);
    (phi_rel, tau)
}
fn relative_speed<'a>(s: &mut Scope<'a>) -> Ex<'a> {
    let w_rel = s.v("w_rel");
    let d = s.der(s.across("b") - s.across("a"));
    s.eq(w_rel, d);
    w_rel
}
const PHI_REL: VarSpec = var(
    "phi_rel",
    Dimension::NONE,
    "relative angle b.phi − a.phi [rad]",
);
const W_REL: VarSpec = var(
    "w_rel",
    Dimension::FREQUENCY,
    "relative angular velocity [rad/s]",
);
const TAU: VarSpec = var(
    "tau",
    Dimension::TORQUE,
    "torque in the element, b.tau = tau",
);

pub struct Spring;
static SPRING: ComponentSpec = ComponentSpec {
    type_name: "rotational.Spring",
    summary: "Linear torsion spring.",
    doc: "`tau = k·(phi_rel − phi_rel0)`.",
    ports: &[port("a", ROT, "flange a"), port("b", ROT, "flange b")],
    params: &[
        real(
            "k",
            Dimension::TORQUE,
            Required,
            "torsional stiffness [N·m/rad]",
        ),
        real(
            "phi_rel0",
            Dimension::NONE,
            Default(0.0),
            "unstretched relative angle [rad]",
        ),
    ],
    vars: &[PHI_REL, TAU],
};
impl Component for Spring {
    fn spec(&self) -> &'static ComponentSpec {
        &SPRING
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (phi_rel, tau) = compliant(s);
        s.eq(tau, s.p("k") * (phi_rel - s.p("phi_rel0")));
        Ok(())
    }
}

pub struct Damper;
static DAMPER: ComponentSpec = ComponentSpec {
    type_name: "rotational.Damper",
    summary: "Linear torsional damper.",
    doc: "`tau = d·w_rel`.",
    ports: &[port("a", ROT, "flange a"), port("b", ROT, "flange b")],
    params: &[real(
        "d",
        Dimension::ROT_DAMPING,
        Required,
        "damping [N·m·s/rad]",
    )],
    vars: &[PHI_REL, W_REL, TAU],
};
impl Component for Damper {
    fn spec(&self) -> &'static ComponentSpec {
        &DAMPER
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (_, tau) = compliant(s);
        let w_rel = relative_speed(s);
        s.eq(tau, s.p("d") * w_rel);
        Ok(())
    }
}

pub struct SpringDamper;
static SPRING_DAMPER: ComponentSpec = ComponentSpec {
    type_name: "rotational.SpringDamper",
    summary: "Torsion spring and damper in parallel.",
    doc: "`tau = k·(phi_rel − phi_rel0) + d·w_rel`.",
    ports: &[port("a", ROT, "flange a"), port("b", ROT, "flange b")],
    params: &[
        real(
            "k",
            Dimension::TORQUE,
            Required,
            "torsional stiffness [N·m/rad]",
        ),
        real("d", Dimension::ROT_DAMPING, Required, "damping [N·m·s/rad]"),
        real(
            "phi_rel0",
            Dimension::NONE,
            Default(0.0),
            "unstretched relative angle [rad]",
        ),
    ],
    vars: &[PHI_REL, W_REL, TAU],
};
impl Component for SpringDamper {
    fn spec(&self) -> &'static ComponentSpec {
        &SPRING_DAMPER
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (phi_rel, tau) = compliant(s);
        let w_rel = relative_speed(s);
        s.eq(
            tau,
            s.p("k") * (phi_rel - s.p("phi_rel0")) + s.p("d") * w_rel,
        );
        Ok(())
    }
}

pub struct Torque;
static TORQUE: ComponentSpec = ComponentSpec {
    type_name: "rotational.Torque",
    summary: "Torque source: a positive input accelerates the flange in +phi.",
    doc:
        "`flange.tau = −tau`; with `support` connected the reaction `support.tau = tau` goes there.",
    ports: &[
        port("flange", ROT, "driven flange"),
        port("tau", SIG_IN, "torque [N·m]"),
        optional_port(
            "support",
            ROT,
            "housing that takes the reaction (else grounded)",
        ),
    ],
    params: &[],
    vars: &[],
};
impl Component for Torque {
    fn spec(&self) -> &'static ComponentSpec {
        &TORQUE
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        s.eq(s.through("flange"), -s.signal("tau"));
        if s.connected("support") {
            s.eq(s.through("support"), s.signal("tau"));
        }
        Ok(())
    }
}

pub struct Speed;
static SPEED: ComponentSpec = ComponentSpec {
    type_name: "rotational.Speed",
    summary: "Prescribed angular velocity of a flange.",
    doc: "`der(flange.phi) = w(t)`.",
    ports: &[
        port("flange", ROT, "driven flange"),
        port("w", SIG_IN, "angular velocity [rad/s]"),
    ],
    params: &[],
    vars: &[],
};
impl Component for Speed {
    fn spec(&self) -> &'static ComponentSpec {
        &SPEED
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let d = s.der(s.across("flange"));
        s.eq(d, s.signal("w"));
        Ok(())
    }
}

pub struct IdealGear;
static IDEAL_GEAR: ComponentSpec = ComponentSpec {
    type_name: "rotational.IdealGear",
    summary: "Ideal gear without inertia or losses.",
    doc: "`a.phi − support.phi = ratio·(b.phi − support.phi)`, `0 = ratio·a.tau + b.tau`, and \
          `support.tau = −(a.tau + b.tau)` when the support is connected (else it is grounded at 0).",
    ports: &[
        port("a", ROT, "input flange"),
        port("b", ROT, "output flange"),
        optional_port("support", ROT, "gear housing"),
    ],
    params: &[real("ratio", Dimension::NONE, Required, "transmission ratio a.phi/b.phi")],
    vars: &[],
};
impl Component for IdealGear {
    fn spec(&self) -> &'static ComponentSpec {
        &IDEAL_GEAR
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let ratio = s.p("ratio");
        let support = if s.connected("support") {
            s.across("support")
        } else {
            s.num(0.0)
        };
        s.eq(s.across("a") - support, ratio * (s.across("b") - support));
        s.eq(ratio * s.through("a") + s.through("b"), 0.0);
        if s.connected("support") {
            s.eq(s.through("support"), -(s.through("a") + s.through("b")));
        }
        Ok(())
    }
}

pub struct RackPinion;
static RACK_PINION: ComponentSpec = ComponentSpec {
    type_name: "rotational.RackPinion",
    summary: "Ideal rotational–translational converter (pinion of a given radius on a rack).",
    doc: "`trans.x = radius·rot.phi`, `rot.tau + radius·trans.f = 0` (lossless: power in = power out).",
    ports: &[port("rot", ROT, "pinion flange"), port("trans", TRANS, "rack flange")],
    params: &[real("radius", Dimension::LENGTH, Required, "pinion radius").positive()],
    vars: &[],
};
impl Component for RackPinion {
    fn spec(&self) -> &'static ComponentSpec {
        &RACK_PINION
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let r = s.p("radius");
        s.eq(s.across("trans"), r * s.across("rot"));
        s.eq(s.through("rot") + r * s.through("trans"), 0.0);
        Ok(())
    }
}

static ROT_FRICTION_PARAMS: [ParamSpec; 6] = crate::friction_params!(1e10, "w_small", Dimension::FREQUENCY, Dimension::LENGTH, "geometry factor: the effective friction radius (torque = cgeo·mu·fn), e.g. N·(r_o + r_i)/2 for N faces");
const FRICTION_DOC: &str = "Coulomb friction with exact sticking (Otter, Elmqvist & Mattsson, CACSD'99; Modelica \
    PartialFriction semantics): sliding torque `cgeo·mu(|w|)·fn` against the motion; while stuck the torque is \
    the constraint torque `sa` that keeps the relative acceleration 0, until it exceeds `peak·cgeo·mu(0)·fn`; \
    `fn = fn_max·f_normalized`, free (no torque, mode 2) when fn ≤ 0. Mode switches are state events.";

/// A brake: friction between a shaft (flanges a and b, rigidly joined) and the housing.
pub struct Brake;
static BRAKE: ComponentSpec = ComponentSpec {
    type_name: "rotational.Brake",
    summary: "Brake: Coulomb friction between a shaft and its housing, with exact sticking.",
    doc: FRICTION_DOC,
    ports: &[
        port("a", ROT, "shaft flange a"),
        port("b", ROT, "shaft flange b (same angle as a)"),
        port("f_normalized", SIG_IN, "normal force / fn_max (0…1)"),
        optional_port("support", ROT, "housing (else grounded)"),
    ],
    params: &ROT_FRICTION_PARAMS,
    vars: &[
        var(
            "phi",
            Dimension::NONE,
            "angle of the shaft relative to the housing [rad]",
        ),
        var(
            "w",
            Dimension::FREQUENCY,
            "angular velocity relative to the housing [rad/s]",
        ),
        var(
            "acc",
            Dimension::ANGULAR_ACCELERATION,
            "angular acceleration relative to the housing [rad/s²]",
        ),
        TAU,
        var("fn", Dimension::FORCE, "normal force"),
        var(
            "sa",
            Dimension::NONE,
            "path variable of the friction characteristic",
        ),
        var(
            "mode",
            Dimension::NONE,
            "−1 backward, 0 stuck, 1 forward, 2 free",
        ),
    ],
};
impl Component for Brake {
    fn spec(&self) -> &'static ComponentSpec {
        &BRAKE
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let support = if s.connected("support") {
            s.across("support")
        } else {
            s.num(0.0)
        };
        let (phi, w, acc, tau) = (s.v("phi"), s.v("w"), s.v("acc"), s.v("tau"));
        s.eq(phi, s.across("a") - support);
        s.eq(s.across("b"), s.across("a"));
        s.eq(w, s.der(phi));
        s.eq(acc, s.der(w));
        s.eq(s.through("a") + s.through("b") - tau, 0.0);
        if s.connected("support") {
            s.eq(s.through("support"), -tau);
        }
        let (law, mode) = crate::friction::normally_loaded(s, w, acc, "w_small")?;
        s.eq(tau, law);
        s.eq(s.v("mode"), mode);
        Ok(())
    }
}

/// A clutch: friction between two flanges.
pub struct Clutch;
static CLUTCH: ComponentSpec = ComponentSpec {
    type_name: "rotational.Clutch",
    summary: "Clutch: Coulomb friction between two flanges, with exact sticking.",
    doc: FRICTION_DOC,
    ports: &[
        port("a", ROT, "flange a"),
        port("b", ROT, "flange b"),
        port("f_normalized", SIG_IN, "normal force / fn_max (0…1)"),
    ],
    params: &ROT_FRICTION_PARAMS,
    vars: &[
        PHI_REL,
        W_REL,
        var(
            "a_rel",
            Dimension::ANGULAR_ACCELERATION,
            "relative angular acceleration [rad/s²]",
        ),
        TAU,
        var("fn", Dimension::FORCE, "normal force"),
        var(
            "sa",
            Dimension::NONE,
            "path variable of the friction characteristic",
        ),
        var(
            "mode",
            Dimension::NONE,
            "−1 backward, 0 stuck, 1 forward, 2 free",
        ),
    ],
};
impl Component for Clutch {
    fn spec(&self) -> &'static ComponentSpec {
        &CLUTCH
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (_, tau) = compliant(s);
        let w_rel = relative_speed(s);
        let a_rel = s.v("a_rel");
        s.eq(a_rel, s.der(w_rel));
        let (law, mode) = crate::friction::normally_loaded(s, w_rel, a_rel, "w_small")?;
        s.eq(tau, law);
        s.eq(s.v("mode"), mode);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{check_jacobian, Isolated};

    #[test]
    fn ideal_gear_conserves_power() {
        let c = Isolated::new(&IdealGear, &[("ratio", 10.0)]).unwrap();
        // a turns 10× faster than b; the torque on b is 10× the torque on a, opposite
        let r = c.residuals(&[
            ("a.phi", 1.0),
            ("b.phi", 0.1),
            ("a.tau", 2.0),
            ("b.tau", -20.0),
            ("support.phi", 0.0),
        ]);
        assert!(r[..2].iter().all(|v| v.abs() < 1e-12), "{r:?}");
        check_jacobian(&c);
    }

    #[test]
    fn a_sliding_clutch_transmits_its_coulomb_torque_against_the_slip() {
        let c = Isolated::new(&Clutch, &[("fn_max", 20.0), ("mu", 0.5)]).unwrap();
        // forward sliding (mode 1): tau = cgeo·mu·fn = 10 N·m at f_normalized = 1; the last
        // equations are tau = law and mode = pre(mode); check the law's residual is zero
        let law = c.equations.len() - 2;
        let mut vals = vec![
            ("f_normalized", 1.0),
            ("fn", 20.0),
            ("tau", 10.0),
            ("w_rel", 3.0),
            ("mode", 1.0),
        ];
        let r = c.residuals_with_discrete(&vals, &[("mode", 1.0)]);
        assert!(
            r[law].abs() < 1e-12,
            "forward sliding torque is +10 N·m: residual {}",
            r[law]
        );
        vals[2] = ("tau", -10.0);
        let r = c.residuals_with_discrete(&vals, &[("mode", -1.0)]);
        assert!(
            r[law].abs() < 1e-12,
            "backward sliding torque is −10 N·m: residual {}",
            r[law]
        );
    }

    #[test]
    fn every_rotational_jacobian_matches_finite_differences() {
        for (comp, params) in [
            (&Fixed as &dyn Component, vec![]),
            (&Inertia, vec![("J", 2.0)]),
            (&Spring, vec![("k", 1e4)]),
            (&Damper, vec![("d", 10.0)]),
            (&SpringDamper, vec![("k", 160.0), ("d", 1.0)]),
            (&Torque, vec![]),
            (&Speed, vec![]),
            (&RackPinion, vec![("radius", 0.05)]),
            (&Brake, vec![("fn_max", 100.0)]),
            (&Clutch, vec![("fn_max", 100.0), ("peak", 1.1)]),
        ] {
            check_jacobian(&Isolated::new(comp, &params).unwrap());
        }
    }
}
