//! Translational mechanics (1D): ports carry position `x` [m] and force `f` [N].
//!
//! Conventions (Modelica): a flange's `f` is the force acting on the
//! component at that flange, positive in +x. For two-flange parts
//! `s_rel = b.x − a.x`, `v_rel = der(s_rel)`, and the part's force `f` acts as
//! `b.f = f`, `a.f = −f` (f > 0 is tension).

use crate::*;

/// A flange held at `x0`.
pub struct Fixed;
static FIXED: ComponentSpec = ComponentSpec {
    type_name: "translational.Fixed",
    summary: "A flange fixed at position x0 (ground).",
    doc: "`flange.x = x0`. The reaction force `flange.f` is whatever the rest of the system needs.",
    ports: &[port("flange", TRANS, "the fixed flange")],
    params: &[real(
        "x0",
        Dimension::LENGTH,
        Default(0.0),
        "position of the flange",
    )],
    vars: &[],
};
impl Component for Fixed {
    fn spec(&self) -> &'static ComponentSpec {
        &FIXED
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        s.eq(s.across("flange"), s.p("x0"));
        Ok(())
    }
}

/// A sliding mass with two flanges, optionally of length L.
pub struct Mass;
static MASS: ComponentSpec = ComponentSpec {
    type_name: "translational.Mass",
    summary: "Sliding mass with inertia, of length L between its flanges.",
    doc: "`a.x = x − L/2`, `b.x = x + L/2`, `v = der(x)`, `m·der(v) = a.f + b.f` (Modelica.Mechanics.Translational.Components.Mass).",
    ports: &[port("a", TRANS, "left flange (x − L/2)"), port("b", TRANS, "right flange (x + L/2)")],
    params: &[
        real("m", Dimension::MASS, Required, "mass").positive(),
        real("L", Dimension::LENGTH, Default(0.0), "length between the flanges"),
    ],
    vars: &[
        state("x", Dimension::LENGTH, "position of the centre"),
        state("v", Dimension::VELOCITY, "velocity"),
    ],
};
impl Component for Mass {
    fn spec(&self) -> &'static ComponentSpec {
        &MASS
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (x, v, m, l) = (s.v("x"), s.v("v"), s.p("m"), s.p("L"));
        s.eq(s.across("a"), x - l / 2.0);
        s.eq(s.across("b"), x + l / 2.0);
        s.eq(v, s.der(x));
        s.eq(m * s.der(v), s.through("a") + s.through("b"));
        Ok(())
    }
}

/// A massless rigid rod.
pub struct Rod;
static ROD: ComponentSpec = ComponentSpec {
    type_name: "translational.Rod",
    summary: "Massless rigid rod of length L.",
    doc: "`b.x = a.x + L`, `a.f + b.f = 0`.",
    ports: &[
        port("a", TRANS, "left flange"),
        port("b", TRANS, "right flange"),
    ],
    params: &[real("L", Dimension::LENGTH, Required, "length").non_negative()],
    vars: &[],
};
impl Component for Rod {
    fn spec(&self) -> &'static ComponentSpec {
        &ROD
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        s.eq(s.across("b"), s.across("a") + s.p("L"));
        s.eq(s.through("a") + s.through("b"), 0.0);
        Ok(())
    }
}

/// The relative position and the force sign convention shared by every
/// compliant two-flange element: `s_rel = b.x − a.x`, `b.f = f`, `a.f = −f`.
fn compliant<'a>(s: &mut Scope<'a>) -> (Ex<'a>, Ex<'a>) {
    let (s_rel, f) = (s.v("s_rel"), s.v("f"));
    s.eq(s_rel, s.across("b") - s.across("a"));
    s.eq(s.through("b"), f);
    s.eq(s.through("a"), -f);
    (s_rel, f)
}

/// `v_rel = der(b.x) − der(a.x)`, written on the flange positions (not on
/// s_rel) so that s_rel never becomes a state of its own.
fn relative_velocity<'a>(s: &mut Scope<'a>) -> Ex<'a> {
    let v_rel = s.v("v_rel");
    let d = s.der(s.across("b") - s.across("a"));
    s.eq(v_rel, d);
    v_rel
}

const S_REL: VarSpec = var("s_rel", Dimension::LENGTH, "relative position b.x − a.x");
const V_REL: VarSpec = var("v_rel", Dimension::VELOCITY, "relative velocity der(s_rel)");
const F: VarSpec = var(
    "f",
    Dimension::FORCE,
    "force in the element (tension positive), b.f = f",
);

/// A linear spring.
pub struct Spring;
static SPRING: ComponentSpec = ComponentSpec {
    type_name: "translational.Spring",
    summary: "Linear spring.",
    doc: "`f = k·(s_rel − s_rel0)`.",
    ports: &[
        port("a", TRANS, "left flange"),
        port("b", TRANS, "right flange"),
    ],
    params: &[
        real("k", Dimension::STIFFNESS, Required, "spring constant"),
        real(
            "s_rel0",
            Dimension::LENGTH,
            Default(0.0),
            "unstretched length",
        ),
    ],
    vars: &[S_REL, F],
};
impl Component for Spring {
    fn spec(&self) -> &'static ComponentSpec {
        &SPRING
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (s_rel, f) = compliant(s);
        s.eq(f, s.p("k") * (s_rel - s.p("s_rel0")));
        Ok(())
    }
}

/// A linear damper.
pub struct Damper;
static DAMPER: ComponentSpec = ComponentSpec {
    type_name: "translational.Damper",
    summary: "Linear viscous damper.",
    doc: "`f = d·v_rel`.",
    ports: &[
        port("a", TRANS, "left flange"),
        port("b", TRANS, "right flange"),
    ],
    params: &[real("d", Dimension::DAMPING, Required, "damping constant")],
    vars: &[S_REL, V_REL, F],
};
impl Component for Damper {
    fn spec(&self) -> &'static ComponentSpec {
        &DAMPER
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (_, f) = compliant(s);
        let v_rel = relative_velocity(s);
        s.eq(f, s.p("d") * v_rel);
        Ok(())
    }
}

/// Spring and damper in parallel.
pub struct SpringDamper;
static SPRING_DAMPER: ComponentSpec = ComponentSpec {
    type_name: "translational.SpringDamper",
    summary: "Linear spring and damper in parallel.",
    doc: "`f = k·(s_rel − s_rel0) + d·v_rel`.",
    ports: &[
        port("a", TRANS, "left flange"),
        port("b", TRANS, "right flange"),
    ],
    params: &[
        real("k", Dimension::STIFFNESS, Required, "spring constant"),
        real("d", Dimension::DAMPING, Required, "damping constant"),
        real(
            "s_rel0",
            Dimension::LENGTH,
            Default(0.0),
            "unstretched length",
        ),
    ],
    vars: &[S_REL, V_REL, F],
};
impl Component for SpringDamper {
    fn spec(&self) -> &'static ComponentSpec {
        &SPRING_DAMPER
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (s_rel, f) = compliant(s);
        let v_rel = relative_velocity(s);
        s.eq(f, s.p("k") * (s_rel - s.p("s_rel0")) + s.p("d") * v_rel);
        Ok(())
    }
}

/// Spring–damper acting only in contact, that never pulls (Modelica ElastoGap).
pub struct ElastoGap;
static ELASTO_GAP: ComponentSpec = ComponentSpec {
    type_name: "translational.ElastoGap",
    summary: "One-sided contact: spring and damper that act only when s_rel < s_rel0 and never pull.",
    doc: "Modelica.Mechanics.Translational.Components.ElastoGap: `contact = s_rel < s_rel0`; \
          in contact `f_c = −k·|s_rel − s_rel0|^n`, `f_d2 = d·v_rel`, the damping force is bounded to \
          `f_d = min(max(f_d2, f_c), −f_c)` so that `f = f_c + f_d ≤ 0` (the contact never pulls); \
          out of contact `f = 0`. The contact switch is a state event.",
    ports: &[port("a", TRANS, "left flange"), port("b", TRANS, "right flange")],
    params: &[
        real("k", Dimension::STIFFNESS, Required, "contact stiffness (for n ≠ 1 its unit is N/m^n, give it in SI)"),
        real("d", Dimension::DAMPING, Required, "contact damping"),
        real("s_rel0", Dimension::LENGTH, Default(0.0), "relative position at which contact begins"),
        real("n", Dimension::NONE, Default(1.0), "exponent of the contact force law"),
    ],
    vars: &[S_REL, V_REL, F, var("contact", Dimension::NONE, "1 in contact, 0 apart")],
};
impl Component for ElastoGap {
    fn spec(&self) -> &'static ComponentSpec {
        &ELASTO_GAP
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (s_rel, f) = compliant(s);
        let v_rel = relative_velocity(s);
        let (k, d, s0, n) = (s.p("k"), s.p("d"), s.p("s_rel0"), s.p("n"));
        let contact = s_rel.lt(s0);
        s.eq(s.v("contact"), contact);
        let f_c = -k * (s_rel - s0).abs().powf(n);
        let f_d2 = d * v_rel;
        let f_d = f_d2.max(f_c).min(-f_c);
        s.eq(f, contact.select(f_c + f_d, 0.0));
        Ok(())
    }
}

/// Polynomial (up to cubic) contact stiffness with a gap.
pub struct PolynomialContact;
static POLY_CONTACT: ComponentSpec = ComponentSpec {
    type_name: "translational.PolynomialContact",
    summary: "Contact with a cubic force–compression law and an initial gap.",
    doc: "Compression `δ = gap − s_rel`; `f = −(K0 + K1·δ + K2·δ² + K3·δ³)` when δ > 0, else 0 \
          (a compressed contact pushes the flanges apart). The coefficients are in SI \
          (N, N/m, N/m², N/m³), checked like any unit.",
    ports: &[
        port("a", TRANS, "left flange"),
        port("b", TRANS, "right flange"),
    ],
    params: &[
        real("K0", Dimension::FORCE, Default(0.0), "constant term"),
        real("K1", Dimension::STIFFNESS, Default(0.0), "linear stiffness"),
        real(
            "K2",
            Dimension([-1, 1, -2, 0]),
            Default(0.0),
            "quadratic coefficient [N/m²] (SI number)",
        ),
        real(
            "K3",
            Dimension([-2, 1, -2, 0]),
            Default(0.0),
            "cubic coefficient [N/m³] (SI number)",
        ),
        real(
            "gap",
            Dimension::LENGTH,
            Default(0.0),
            "s_rel at which contact begins",
        ),
    ],
    vars: &[
        S_REL,
        F,
        var("delta", Dimension::LENGTH, "compression gap − s_rel"),
    ],
};
impl Component for PolynomialContact {
    fn spec(&self) -> &'static ComponentSpec {
        &POLY_CONTACT
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (s_rel, f) = compliant(s);
        let delta = s.v("delta");
        s.eq(delta, s.p("gap") - s_rel);
        let law = s.p("K0") + delta * (s.p("K1") + delta * (s.p("K2") + delta * s.p("K3")));
        s.eq(f, delta.gt(0.0).select(-law, 0.0));
        Ok(())
    }
}

/// Force source driven by a signal.
pub struct Force;
static FORCE: ComponentSpec = ComponentSpec {
    type_name: "translational.Force",
    summary: "Force source: a positive input pushes the flange in +x.",
    doc: "`flange.f = −f` (the force acting on the component is the reaction of the force it applies).",
    ports: &[port("flange", TRANS, "driven flange"), port("f", SIG_IN, "force [N]")],
    params: &[],
    vars: &[],
};
impl Component for Force {
    fn spec(&self) -> &'static ComponentSpec {
        &FORCE
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        s.eq(s.through("flange"), -s.signal("f"));
        Ok(())
    }
}

/// Prescribed position.
pub struct Position;
static POSITION: ComponentSpec = ComponentSpec {
    type_name: "translational.Position",
    summary: "Prescribed position of a flange (its velocity and acceleration follow from the signal's derivatives).",
    doc: "`flange.x = x(t)`. The signal must be a function of time (a source block chain); its \
          derivatives are formed symbolically when the driven flange carries inertia.",
    ports: &[port("flange", TRANS, "driven flange"), port("x", SIG_IN, "position [m]")],
    params: &[],
    vars: &[],
};
impl Component for Position {
    fn spec(&self) -> &'static ComponentSpec {
        &POSITION
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        s.eq(s.across("flange"), s.signal("x"));
        Ok(())
    }
}

/// Prescribed velocity.
pub struct Velocity;
static VELOCITY: ComponentSpec = ComponentSpec {
    type_name: "translational.Velocity",
    summary: "Prescribed velocity of a flange.",
    doc: "`der(flange.x) = v(t)`.",
    ports: &[
        port("flange", TRANS, "driven flange"),
        port("v", SIG_IN, "velocity [m/s]"),
    ],
    params: &[],
    vars: &[],
};
impl Component for Velocity {
    fn spec(&self) -> &'static ComponentSpec {
        &VELOCITY
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let d = s.der(s.across("flange"));
        s.eq(d, s.signal("v"));
        Ok(())
    }
}

/// Ideal position sensor.
pub struct PositionSensor;
static POSITION_SENSOR: ComponentSpec = ComponentSpec {
    type_name: "translational.PositionSensor",
    summary: "Measures the absolute position of a flange.",
    doc: "`y = flange.x`, `flange.f = 0`.",
    ports: &[
        port("flange", TRANS, "measured flange"),
        port("y", SIG_OUT, "position [m]"),
    ],
    params: &[],
    vars: &[],
};
impl Component for PositionSensor {
    fn spec(&self) -> &'static ComponentSpec {
        &POSITION_SENSOR
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        s.eq(s.signal("y"), s.across("flange"));
        s.eq(s.through("flange"), 0.0);
        Ok(())
    }
}

/// Ideal velocity sensor.
pub struct VelocitySensor;
static VELOCITY_SENSOR: ComponentSpec = ComponentSpec {
    type_name: "translational.VelocitySensor",
    summary: "Measures the absolute velocity of a flange.",
    doc: "`y = der(flange.x)`, `flange.f = 0`.",
    ports: &[
        port("flange", TRANS, "measured flange"),
        port("y", SIG_OUT, "velocity [m/s]"),
    ],
    params: &[],
    vars: &[],
};
impl Component for VelocitySensor {
    fn spec(&self) -> &'static ComponentSpec {
        &VELOCITY_SENSOR
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let d = s.der(s.across("flange"));
        s.eq(s.signal("y"), d);
        s.eq(s.through("flange"), 0.0);
        Ok(())
    }
}

/// Ideal force sensor between two flanges.
pub struct ForceSensor;
static FORCE_SENSOR: ComponentSpec = ComponentSpec {
    type_name: "translational.ForceSensor",
    summary: "Measures the force transmitted from flange a to flange b.",
    doc: "`a.x = b.x`, `a.f + b.f = 0`, `y = a.f`.",
    ports: &[
        port("a", TRANS, "flange a"),
        port("b", TRANS, "flange b"),
        port("y", SIG_OUT, "force [N]"),
    ],
    params: &[],
    vars: &[],
};
impl Component for ForceSensor {
    fn spec(&self) -> &'static ComponentSpec {
        &FORCE_SENSOR
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        s.eq(s.across("a"), s.across("b"));
        s.eq(s.through("a") + s.through("b"), 0.0);
        s.eq(s.signal("y"), s.through("a"));
        Ok(())
    }
}

static TRANS_FRICTION_PARAMS: [ParamSpec; 6] = crate::friction_params!(
    1e-3,
    "v_small",
    Dimension::VELOCITY,
    Dimension::NONE,
    "geometry factor (force = cgeo·mu·fn)"
);

/// A brake: friction between a body (flanges a and b, rigidly joined) and the housing.
pub struct Brake;
static BRAKE: ComponentSpec = ComponentSpec {
    type_name: "translational.Brake",
    summary: "Brake: Coulomb friction between a sliding body and its housing, with exact sticking.",
    doc: "Coulomb friction with exact sticking (Otter, Elmqvist & Mattsson, CACSD'99; Modelica PartialFriction \
          semantics): sliding force `cgeo·mu(|v|)·fn` against the motion; while stuck the force is the constraint \
          force `sa` that keeps the acceleration 0, until it exceeds `peak·cgeo·mu(0)·fn`; `fn = fn_max·f_normalized`, \
          free (mode 2) when fn ≤ 0. Flanges a and b share one position; the support is the housing (grounded when unconnected).",
    ports: &[
        port("a", TRANS, "flange a of the braked body"),
        port("b", TRANS, "flange b (same position as a)"),
        port("f_normalized", SIG_IN, "normal force / fn_max (0…1)"),
        optional_port("support", TRANS, "housing (else grounded)"),
    ],
    params: &TRANS_FRICTION_PARAMS,
    vars: &[
        var("s", Dimension::LENGTH, "position relative to the housing"),
        var("v", Dimension::VELOCITY, "velocity relative to the housing"),
        var("acc", Dimension::ACCELERATION, "acceleration relative to the housing"),
        F,
        var("fn", Dimension::FORCE, "normal force"),
        var("sa", Dimension::NONE, "path variable of the friction characteristic"),
        var("mode", Dimension::NONE, "−1 backward, 0 stuck, 1 forward, 2 free"),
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
        let (pos, v, acc, f) = (s.v("s"), s.v("v"), s.v("acc"), s.v("f"));
        s.eq(pos, s.across("a") - support);
        s.eq(s.across("b"), s.across("a"));
        s.eq(v, s.der(pos));
        s.eq(acc, s.der(v));
        s.eq(s.through("a") + s.through("b") - f, 0.0);
        if s.connected("support") {
            s.eq(s.through("support"), -f);
        }
        let (law, mode) = crate::friction::normally_loaded(s, v, acc, "v_small")?;
        s.eq(f, law);
        s.eq(s.v("mode"), mode);
        Ok(())
    }
}

/// Sliding mass with hard stops and Stribeck friction (Modelica MassWithStopAndFriction).
pub struct MassWithStopAndFriction;
static MASS_STOP_FRICTION: ComponentSpec = ComponentSpec {
    type_name: "translational.MassWithStopAndFriction",
    summary: "Sliding mass with Stribeck friction against ground, exact sticking, and inelastic hard stops.",
    doc: "Modelica.Mechanics.Translational.Components.MassWithStopAndFriction: `m·der(v) = a.f + b.f − f`; \
          sliding friction `f = F_prop·v ± (F_Coulomb + F_Stribeck·exp(−fexp·|v|))`, stuck until the force \
          exceeds `f0_max = 1.001·(F_Coulomb + F_Stribeck)` (Otter–Elmqvist–Mattsson state machine, see \
          rotational.Brake). Hard stops: when `x − L/2` reaches `smin` (or `x + L/2` reaches `smax`) the mass is \
          re-initialised at the stop with v = 0, and cannot slide further into it.",
    ports: &[port("a", TRANS, "left flange (x − L/2)"), port("b", TRANS, "right flange (x + L/2)")],
    params: &[
        real("m", Dimension::MASS, Required, "mass").positive(),
        real("L", Dimension::LENGTH, Default(0.0), "length"),
        real("smax", Dimension::LENGTH, Required, "right stop for the right end"),
        real("smin", Dimension::LENGTH, Required, "left stop for the left end"),
        real("F_prop", Dimension::DAMPING, Required, "velocity-proportional friction"),
        real("F_Coulomb", Dimension::FORCE, Required, "Coulomb friction force"),
        real("F_Stribeck", Dimension::FORCE, Required, "Stribeck peak above Coulomb"),
        real("fexp", Dimension([-1, 0, 1, 0]), Required, "exponential decay of the Stribeck term [s/m]"),
        real("v_small", Dimension::VELOCITY, Default(1e-3), "speed above which a reversal restarts sliding at once"),
    ],
    vars: &[
        state("x", Dimension::LENGTH, "position of the centre"),
        state("v", Dimension::VELOCITY, "velocity"),
        var("acc", Dimension::ACCELERATION, "acceleration"),
        F,
        var("sa", Dimension::NONE, "path variable of the friction characteristic"),
        var("mode", Dimension::NONE, "−1 backward, 0 stuck, 1 forward"),
    ],
};
impl Component for MassWithStopAndFriction {
    fn spec(&self) -> &'static ComponentSpec {
        &MASS_STOP_FRICTION
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (x, v, acc, f, sa) = (s.v("x"), s.v("v"), s.v("acc"), s.v("f"), s.v("sa"));
        let (m, l) = (s.p("m"), s.p("L"));
        let (lo, hi) = (s.p("smin") + l / 2.0, s.p("smax") - l / 2.0);
        let (fp, fc, fs, fexp) = (
            s.p("F_prop"),
            s.p("F_Coulomb"),
            s.p("F_Stribeck"),
            s.p("fexp"),
        );
        s.eq(s.across("a"), x - l / 2.0);
        s.eq(s.across("b"), x + l / 2.0);
        s.eq(v, s.der(x));
        s.eq(acc, s.der(v));
        s.eq(m * acc, s.through("a") + s.through("b") - f);
        let f0 = fc + fs;
        let f0_max = 1.001 * f0;
        let free = f0.le(0.0).and(fp.le(0.0)).and(x.gt(lo)).and(x.lt(hi));
        let fr = crate::friction::state_machine_limited(
            s,
            v,
            acc,
            sa,
            f0,
            f0_max,
            free,
            s.p("v_small"),
            x.lt(hi),
            x.gt(lo),
        );
        let stribeck = fs * (-fexp * v.abs()).exp();
        let sliding = fr.start_forward.select(
            fp * v + fc + fs,
            fr.start_backward.select(
                fp * v - fc - fs,
                fr.mode
                    .eq_to(crate::friction::FORWARD)
                    .select(fp * v + fc + stribeck, fp * v - fc - stribeck),
            ),
        );
        s.eq(f, fr.locked.select(sa, free.select(0.0, sliding)));
        s.eq(s.v("mode"), fr.mode);
        // inelastic hard stops
        let at_lo = x.le(lo);
        let at_hi = x.ge(hi);
        let stopped = at_lo.or(at_hi);
        s.when_reinit(stopped, x, at_lo.select(lo, hi));
        s.when_reinit(stopped, v, s.num(0.0));
        Ok(())
    }
}

/// Linear interpolation in rows [x, y], extrapolated from the end segments.
fn table<'a>(rows: &[Vec<Ex<'a>>], x: Ex<'a>) -> Ex<'a> {
    let n = rows.len();
    let seg = |i: usize| {
        rows[i][1]
            + (rows[i + 1][1] - rows[i][1]) * (x - rows[i][0]) / (rows[i + 1][0] - rows[i][0])
    };
    let mut y = seg(n - 2);
    for i in (0..n - 2).rev() {
        y = x.lt(rows[i + 1][0]).select(seg(i), y);
    }
    y
}

/// Friction between a body (flanges a and b rigidly joined) and ground, with a tabulated force law.
pub struct SupportFriction;
static SUPPORT_FRICTION: ComponentSpec = ComponentSpec {
    type_name: "translational.SupportFriction",
    summary: "Coulomb/Stribeck friction of a body against its support, force given as a table of speed.",
    doc: "Modelica.Mechanics.Translational.Components.SupportFriction: the friction force for forward sliding \
          is `f_table(v)` (rows [v, f], linear, extrapolated from the last two rows), backward `−f_table(−v)`; \
          stuck until the force exceeds `peak·f_table(0)` (Otter–Elmqvist–Mattsson state machine). Never free.",
    ports: &[
        port("a", TRANS, "flange a of the body"),
        port("b", TRANS, "flange b (same position as a)"),
        optional_port("support", TRANS, "housing (else grounded)"),
    ],
    params: &[
        ParamSpec { name: "f_table", kind: ParamKind::Matrix, dim: Dimension::NONE, default: Required, doc: "rows [v (m/s), f (N)], v ≥ 0 increasing", bounds: Bounds::ANY },
        real("peak", Dimension::NONE, Default(1.0), "break-away factor"),
        real("v_small", Dimension::VELOCITY, Default(1e-3), "speed above which a reversal restarts sliding at once"),
    ],
    vars: &[
        var("s", Dimension::LENGTH, "position relative to the support"),
        var("v", Dimension::VELOCITY, "velocity relative to the support"),
        var("acc", Dimension::ACCELERATION, "acceleration relative to the support"),
        F,
        var("sa", Dimension::NONE, "path variable of the friction characteristic"),
        var("mode", Dimension::NONE, "−1 backward, 0 stuck, 1 forward"),
    ],
};
impl Component for SupportFriction {
    fn spec(&self) -> &'static ComponentSpec {
        &SUPPORT_FRICTION
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let rows = s.matrix("f_table");
        if rows.len() < 2 || rows.iter().any(|r| r.len() != 2) {
            return Err(s.bad_param("f_table", "at least two rows [v, f]"));
        }
        let support = if s.connected("support") {
            s.across("support")
        } else {
            s.num(0.0)
        };
        let (pos, v, acc, f, sa) = (s.v("s"), s.v("v"), s.v("acc"), s.v("f"), s.v("sa"));
        s.eq(pos, s.across("a") - support);
        s.eq(s.across("b"), s.across("a"));
        s.eq(v, s.der(pos));
        s.eq(acc, s.der(v));
        s.eq(s.through("a") + s.through("b") - f, 0.0);
        if s.connected("support") {
            s.eq(s.through("support"), -f);
        }
        let f0 = table(&rows, s.num(0.0));
        let f0_max = s.p("peak") * f0;
        let free = s.num(0.0);
        let fr = crate::friction::state_machine(s, v, acc, sa, f0, f0_max, free, s.p("v_small"));
        let law = crate::friction::friction_force(
            &fr,
            free,
            s.num(1.0),
            table(&rows, v),
            table(&rows, -v),
        );
        s.eq(f, law);
        s.eq(s.v("mode"), fr.mode);
        Ok(())
    }
}

/// Regularised (smooth) friction between two flanges, with a choice of laws.
pub struct Friction;
static FRICTION: ComponentSpec = ComponentSpec {
    type_name: "translational.Friction",
    summary: "Smooth velocity-dependent friction between two flanges (Coulomb, Stribeck or cubic polynomial law).",
    doc: "`f = mu_eff(v_rel)·fn`, acting like a damper (b.f = f opposes the relative motion), with the sign of \
          the sliding speed regularised as `tanh(v_rel/v_reg)` so the law is smooth and event-free (for exact \
          sticking use `translational.Brake`). Laws: `coulomb` `mu_eff = mu·tanh(v/v_reg)`; `stribeck` \
          `mu_eff = [mu_k + (mu_s − mu_k)·exp(−(v/v_s)²)]·tanh(v/v_reg)`; `polynomial` \
          `mu_eff = a0·tanh(v/v_reg) + a1·v + a3·v³` (the cubic law of Emira 2007, eq. 4, with v = V − w the \
          sliding speed; coefficients in SI: a1 [s/m], a3 [s³/m³]). The normal force is the signal `fn` when \
          connected, else the parameter `f_normal`.",
    ports: &[
        port("a", TRANS, "flange a"),
        port("b", TRANS, "flange b"),
        optional_port("fn", SIG_IN, "normal force [N] (else the parameter f_normal)"),
    ],
    params: &[
        ParamSpec { name: "law", kind: ParamKind::Choice(&["coulomb", "stribeck", "polynomial"]), dim: Dimension::NONE, default: DefaultValue::Text("coulomb"), doc: "friction law", bounds: Bounds::ANY },
        real("mu", Dimension::NONE, Default(0.5), "Coulomb coefficient (law coulomb)"),
        real("mu_s", Dimension::NONE, Default(0.6), "static coefficient (law stribeck)"),
        real("mu_k", Dimension::NONE, Default(0.4), "kinetic coefficient (law stribeck)"),
        real("v_s", Dimension::VELOCITY, Default(0.1), "Stribeck speed (law stribeck)"),
        real("a0", Dimension::NONE, Default(0.0), "constant term (law polynomial)"),
        real("a1", Dimension([-1, 0, 1, 0]), Default(0.0), "linear term [s/m] (law polynomial)"),
        real("a3", Dimension([-3, 0, 3, 0]), Default(0.0), "cubic term [s³/m³] (law polynomial)"),
        real("v_reg", Dimension::VELOCITY, Default(1e-3), "regularisation speed of the sign"),
        real("f_normal", Dimension::FORCE, Optional, "normal force when no `fn` signal is connected"),
    ],
    vars: &[S_REL, V_REL, F, var("mu_eff", Dimension::NONE, "effective friction coefficient (signed)")],
};
impl Component for Friction {
    fn spec(&self) -> &'static ComponentSpec {
        &FRICTION
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (_, f) = compliant(s);
        let v = relative_velocity(s);
        let mu_eff = s.v("mu_eff");
        let sgn = (v / s.p("v_reg")).tanh();
        let law = match s.text("law") {
            "coulomb" => s.p("mu") * sgn,
            "stribeck" => {
                let r = v / s.p("v_s");
                (s.p("mu_k") + (s.p("mu_s") - s.p("mu_k")) * (-(r * r)).exp()) * sgn
            }
            _ => s.p("a0") * sgn + s.p("a1") * v + s.p("a3") * v * v * v,
        };
        s.eq(mu_eff, law);
        let normal = if s.connected("fn") {
            s.signal("fn")
        } else {
            s.p_opt("f_normal").ok_or_else(|| {
                s.bad_param("f_normal", "a normal force [N], or connect the `fn` input")
            })?
        };
        s.eq(f, mu_eff * normal);
        Ok(())
    }
}

const MECH: Domain = Domain::Mechanical;
macro_rules! gen_ports {
    ($($n:literal),*) => { [$(optional_port($n, MECH, "generalized coordinate (translational or rotational)")),*] };
}
static STIFFNESS_PORTS: [PortSpec; 24] = gen_ports!(
    "p1", "p2", "p3", "p4", "p5", "p6", "p7", "p8", "p9", "p10", "p11", "p12", "p13", "p14", "p15",
    "p16", "p17", "p18", "p19", "p20", "p21", "p22", "p23", "p24"
);

/// Linear stiffness and damping coupling n scalar mechanical ports.
pub struct StiffnessMatrix;
static STIFFNESS_MATRIX: ComponentSpec = ComponentSpec {
    type_name: "translational.StiffnessMatrix",
    summary: "Linear coupling of n mechanical coordinates by a stiffness matrix K and a damping matrix C.",
    doc: "Generalized forces on the connected bodies `F = −K·(q − x0) − C·q̇`, q = (p1.q … pn.q) the port \
          coordinates (positions or angles: each port joins translational or rotational ports). K may be \
          non-symmetric (friction coupling, follower forces). The through variable is the reaction on the \
          matrix, `pi.Q = −F_i`. Ports p(n+1)… must stay unconnected; p1…pn must be connected.",
    ports: &STIFFNESS_PORTS,
    params: &[
        ParamSpec { name: "n", kind: ParamKind::Integer, dim: Dimension::NONE, default: Required, doc: "number of coordinates (≤ 24)", bounds: Bounds::ANY },
        ParamSpec { name: "K", kind: ParamKind::Matrix, dim: Dimension::NONE, default: Required, doc: "n×n stiffness matrix (SI)", bounds: Bounds::ANY },
        ParamSpec { name: "C", kind: ParamKind::Matrix, dim: Dimension::NONE, default: Optional, doc: "n×n damping matrix (SI), default 0", bounds: Bounds::ANY },
        ParamSpec { name: "x0", kind: ParamKind::Vector, dim: Dimension::NONE, default: Optional, doc: "unloaded coordinates, default 0", bounds: Bounds::ANY },
    ],
    vars: &[],
};
impl Component for StiffnessMatrix {
    fn spec(&self) -> &'static ComponentSpec {
        &STIFFNESS_MATRIX
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let n = s.int("n");
        if !(1..=24).contains(&n) {
            return Err(s.bad_param("n", format!("between 1 and 24, got {n}")));
        }
        let n = n as usize;
        let square = |m: &Vec<Vec<Ex>>| m.len() == n && m.iter().all(|r| r.len() == n);
        let k = s.matrix("K");
        if !square(&k) {
            return Err(s.bad_param("K", format!("an {n}×{n} matrix")));
        }
        let c = if s.given("C") {
            Some(s.matrix("C"))
        } else {
            None
        };
        if c.as_ref().is_some_and(|c| !square(c)) {
            return Err(s.bad_param("C", format!("an {n}×{n} matrix")));
        }
        let x0 = if s.given("x0") {
            s.vector("x0")
        } else {
            vec![s.num(0.0); n]
        };
        if x0.len() != n {
            return Err(s.bad_param("x0", format!("{n} values")));
        }
        let names: Vec<String> = (1..=24).map(|i| format!("p{i}")).collect();
        for (i, name) in names.iter().enumerate() {
            if i >= n && s.connected(name) {
                return Err(s.bad_param(
                    "n",
                    format!("at least {} (port {name} is connected)", i + 1),
                ));
            }
            if i < n && !s.connected(name) {
                return Err(s.bad_param("n", format!("port {name} must be connected (n = {n})")));
            }
        }
        let q: Vec<Ex> = names[..n].iter().map(|p| s.across(p)).collect();
        let dq: Vec<Ex> = q.iter().map(|&x| s.der(x)).collect();
        for i in 0..n {
            let mut force = s.num(0.0);
            for j in 0..n {
                force = force + k[i][j] * (q[j] - x0[j]);
                if let Some(c) = &c {
                    force = force + c[i][j] * dq[j];
                }
            }
            // reaction on the matrix: pi.Q = K(q − x0) + C q̇ = −F_i
            s.eq(s.through(&names[i]), force);
        }
        Ok(())
    }
}

static MODAL_PORTS: [PortSpec; 96] = gen_ports!(
    "p1", "p2", "p3", "p4", "p5", "p6", "p7", "p8", "p9", "p10", "p11", "p12", "p13", "p14", "p15",
    "p16", "p17", "p18", "p19", "p20", "p21", "p22", "p23", "p24", "p25", "p26", "p27", "p28",
    "p29", "p30", "p31", "p32", "p33", "p34", "p35", "p36", "p37", "p38", "p39", "p40", "p41",
    "p42", "p43", "p44", "p45", "p46", "p47", "p48", "p49", "p50", "p51", "p52", "p53", "p54",
    "p55", "p56", "p57", "p58", "p59", "p60", "p61", "p62", "p63", "p64", "p65", "p66", "p67",
    "p68", "p69", "p70", "p71", "p72", "p73", "p74", "p75", "p76", "p77", "p78", "p79", "p80",
    "p81", "p82", "p83", "p84", "p85", "p86", "p87", "p88", "p89", "p90", "p91", "p92", "p93",
    "p94", "p95", "p96"
);

/// Largest number of coordinates of a translational.ModalDamping.
pub const MODAL_DAMPING_MAX: usize = 96;

/// Why a modal damping matrix cannot be built from the given M and K.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum ModalDampingError {
    #[error(
        "{name} is not symmetric: {name}[{row},{col}] = {a:e} but {name}[{col},{row}] = {b:e}"
    )]
    NotSymmetric {
        name: &'static str,
        row: usize,
        col: usize,
        a: f64,
        b: f64,
    },
    #[error("M is not positive definite (Cholesky factorisation failed)")]
    MassNotPositiveDefinite,
    #[error("K has the negative eigenvalue {lambda:e} (ω² of mode {mode}): the undamped structure is unstable")]
    NegativeStiffness { mode: usize, lambda: f64 },
}

/// The undamped modes of `M ẍ + K x = 0`, mass-normalised: angular
/// frequencies ω_i (ascending) and the columns u_i = M·φ_i (φ_iᵀ·M·φ_j = δ_ij),
/// so that the modal damping matrix is `C = Σ_i 2·ζ_i·ω_i·u_i·u_iᵀ`.
///
/// Method: Cholesky M = L·Lᵀ, symmetric eigen-decomposition of
/// L⁻¹·K·L⁻ᵀ = V·Λ·Vᵀ; then φ = L⁻ᵀ·V and u = M·φ = L·V. Eigenvalues within
/// 1e-12·max|λ| of zero are rigid-body modes (ω = 0, they get no damping);
/// clearly negative ones are an error.
pub fn undamped_modes(
    m: &nalgebra::DMatrix<f64>,
    k: &nalgebra::DMatrix<f64>,
) -> Result<(Vec<f64>, nalgebra::DMatrix<f64>), ModalDampingError> {
    for (name, a) in [("M", m), ("K", k)] {
        let scale = a.amax().max(f64::MIN_POSITIVE);
        for r in 0..a.nrows() {
            for c in r + 1..a.ncols() {
                if (a[(r, c)] - a[(c, r)]).abs() > 1e-9 * scale {
                    return Err(ModalDampingError::NotSymmetric {
                        name,
                        row: r + 1,
                        col: c + 1,
                        a: a[(r, c)],
                        b: a[(c, r)],
                    });
                }
            }
        }
    }
    let m = (m + m.transpose()) * 0.5;
    let k = (k + k.transpose()) * 0.5;
    let l = m
        .clone()
        .cholesky()
        .ok_or(ModalDampingError::MassNotPositiveDefinite)?
        .l();
    // A = L⁻¹ K L⁻ᵀ by two triangular solves
    let li_k = l
        .solve_lower_triangular(&k)
        .ok_or(ModalDampingError::MassNotPositiveDefinite)?;
    let a = l
        .solve_lower_triangular(&li_k.transpose())
        .ok_or(ModalDampingError::MassNotPositiveDefinite)?;
    let a = (&a + a.transpose()) * 0.5;
    let eig = a.symmetric_eigen();
    let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let lmax = eig.eigenvalues.amax();
    let mut omega = Vec::with_capacity(order.len());
    let mut u = nalgebra::DMatrix::zeros(m.nrows(), order.len());
    for (col, &i) in order.iter().enumerate() {
        let lambda = eig.eigenvalues[i];
        if lambda < -1e-12 * lmax {
            return Err(ModalDampingError::NegativeStiffness {
                mode: col + 1,
                lambda,
            });
        }
        omega.push(lambda.max(0.0).sqrt());
        u.set_column(col, &(&l * eig.eigenvectors.column(i)));
    }
    Ok((omega, u))
}

/// Modal (per-mode) damping over n generalized coordinates.
pub struct ModalDamping;
static MODAL_DAMPING: ComponentSpec = ComponentSpec {
    type_name: "translational.ModalDamping",
    summary: "Modal damping: a damping ratio per undamped mode of a structure (M, K), applied as the force C·q̇ over n mechanical coordinates.",
    doc: "Chevillot et al. (2010) §2.2.4: the damping matrix is built in the modal basis of the undamped, \
          frictionless linear structure, so that each mode (and each friction instability the modes form) is \
          damped separately. With the mass-normalised modes φ_i of `M·ẍ + K·x = 0` (φ_iᵀ·M·φ_j = δ_ij, \
          K·φ_i = ω_i²·M·φ_i) the modal damping matrix D = diag(2·ζ_i·ω_i) is projected back by \
          `C = Φ⁻ᵀ·D·Φ⁻¹ = M·Φ·D·Φᵀ·M` (chevillot eqs. 5–7, Φ⁻¹ = Φᵀ·M), i.e. `C = Σ_i 2·ζ_i·ω_i·u_i·u_iᵀ` \
          with u_i = M·φ_i; then M·ẍ + C·ẋ + K·x = 0 decouples into η̈_i + 2·ζ_i·ω_i·η̇_i + ω_i²·η_i = 0 and \
          mode i has exactly the damping ratio ζ_i. Generalized forces on the connected bodies `F = −C·q̇`, \
          q = (p1.q … pn.q) (positions or angles, the order of the rows of M and K); the through variable is \
          the reaction `pi.Q = (C·q̇)_i`. M and K must be symmetric, M positive definite, K positive \
          semi-definite (rigid-body modes, ω = 0, get no damping). They describe the structure the ports \
          belong to (the masses and inertias, and the stiffness of the linearised structure at the operating \
          point: springs, stiffness matrices and contact tangents, friction left out); the component adds \
          neither mass nor stiffness. The modes are computed numerically when the equations are generated \
          (Cholesky M = L·Lᵀ, symmetric eigen-decomposition of L⁻¹·K·L⁻ᵀ = V·Λ·Vᵀ, u = L·V; nalgebra): M and \
          K are read as numbers at flattening, and a `--set` or sweep of their entries, or of model \
          parameters they are written from, is refused (it could not recompute the modes; error \
          `structural_override`). ζ stays a live parameter (C is \
          linear in ζ_i), so sweeps and `--set` of `zeta` are exact. Modes are numbered by ascending ω_i; \
          `zeta` is the ratio of every mode, `modes`/`zeta_modes` give listed modes their own (chevillot's \
          damping configurations, Appendix B): C = Σ_g ζ_g·C_g over the distinct ratios, C_g numeric, so \
          the cost of the exact Jacobian grows with the number of listed modes. Ports p(n+1)… must stay unconnected; p1…pn must \
          be connected.",
    ports: &MODAL_PORTS,
    params: &[
        ParamSpec { name: "n", kind: ParamKind::Integer, dim: Dimension::NONE, default: Required, doc: "number of coordinates (≤ 96)", bounds: Bounds::ANY },
        ParamSpec { name: "M", kind: ParamKind::Matrix, dim: Dimension::NONE, default: Required, doc: "n×n mass matrix of the structure (SI: kg, kg·m²), numbers at flattening", bounds: Bounds::ANY },
        ParamSpec { name: "K", kind: ParamKind::Matrix, dim: Dimension::NONE, default: Required, doc: "n×n stiffness matrix of the linearised structure (SI), numbers at flattening", bounds: Bounds::ANY },
        real("zeta", Dimension::NONE, Required, "damping ratio of every mode not listed in `modes`"),
        ParamSpec { name: "modes", kind: ParamKind::Vector, dim: Dimension::NONE, default: Optional, doc: "mode numbers (1 = lowest ω) that take their own ratio from `zeta_modes` (numbers at flattening)", bounds: Bounds::ANY },
        ParamSpec { name: "zeta_modes", kind: ParamKind::Vector, dim: Dimension::NONE, default: Optional, doc: "damping ratios of the modes listed in `modes`, in the same order", bounds: Bounds::ANY },
    ],
    vars: &[],
};
impl Component for ModalDamping {
    fn spec(&self) -> &'static ComponentSpec {
        &MODAL_DAMPING
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let n = s.int("n");
        if !(1..=MODAL_DAMPING_MAX as i64).contains(&n) {
            return Err(s.bad_param("n", format!("between 1 and {MODAL_DAMPING_MAX}, got {n}")));
        }
        let n = n as usize;
        let numeric = |name: &str| -> Result<nalgebra::DMatrix<f64>, ComponentError> {
            let rows = s.matrix(name);
            if rows.len() != n || rows.iter().any(|r| r.len() != n) {
                return Err(s.bad_param(name, format!("an {n}×{n} matrix")));
            }
            let mut a = nalgebra::DMatrix::zeros(n, n);
            for (r, row) in rows.iter().enumerate() {
                for (c, &e) in row.iter().enumerate() {
                    a[(r, c)] = s.value(e).ok_or_else(|| {
                        s.bad_param(
                            name,
                            format!(
                                "numbers known when the equations are generated ({name}[{},{}] is not)",
                                r + 1,
                                c + 1
                            ),
                        )
                    })?;
                }
            }
            Ok(a)
        };
        let m = numeric("M")?;
        let k = numeric("K")?;
        let (omega, u) = undamped_modes(&m, &k).map_err(|e| {
            let param = if matches!(
                e,
                ModalDampingError::NotSymmetric { name: "M", .. }
                    | ModalDampingError::MassNotPositiveDefinite
            ) {
                "M"
            } else {
                "K"
            };
            s.bad_param(param, e.to_string())
        })?;
        // one group per distinct ratio parameter: the default `zeta`, then each listed mode
        let mut group_of = vec![0usize; n];
        let mut ratios = vec![s.p("zeta")];
        if s.given("modes") || s.given("zeta_modes") {
            if !(s.given("modes") && s.given("zeta_modes")) {
                return Err(s.bad_param("modes", "`modes` and `zeta_modes` given together"));
            }
            let (modes, zm) = (s.vector("modes"), s.vector("zeta_modes"));
            if modes.len() != zm.len() {
                return Err(s.bad_param(
                    "zeta_modes",
                    format!("{} ratios, one per listed mode", modes.len()),
                ));
            }
            for (&m, &z) in modes.iter().zip(&zm) {
                let i = match s.value(m) {
                    Some(v) if v.fract() == 0.0 && v >= 1.0 && v <= n as f64 => v as usize - 1,
                    _ => {
                        return Err(s.bad_param("modes", format!("mode numbers between 1 and {n}")))
                    }
                };
                if group_of[i] != 0 {
                    return Err(s.bad_param("modes", format!("mode {} listed once", i + 1)));
                }
                group_of[i] = ratios.len();
                ratios.push(z);
            }
        }
        let names: Vec<String> = (1..=MODAL_DAMPING_MAX).map(|i| format!("p{i}")).collect();
        for (i, name) in names.iter().enumerate() {
            if i >= n && s.connected(name) {
                return Err(s.bad_param(
                    "n",
                    format!("at least {} (port {name} is connected)", i + 1),
                ));
            }
            if i < n && !s.connected(name) {
                return Err(s.bad_param("n", format!("port {name} must be connected (n = {n})")));
            }
        }
        let dq: Vec<Ex> = names[..n].iter().map(|p| s.der(s.across(p))).collect();
        // C = Σ_g ζ_g·C_g with the numeric C_g = Σ_{i in group g} 2·ω_i·u_i·u_iᵀ: each row has
        // (groups × n) terms, so the exact Jacobian costs O(groups·n³) to build
        let mut cg = vec![nalgebra::DMatrix::<f64>::zeros(n, n); ratios.len()];
        for (i, &w) in omega.iter().enumerate() {
            if w > 0.0 {
                let ui = u.column(i);
                cg[group_of[i]] += (2.0 * w) * (ui * ui.transpose());
            }
        }
        for (j, name) in names[..n].iter().enumerate() {
            // balanced sums: a row of up to 128 terms evaluates with independent
            // additions and differentiates along a path of ⌈log₂ n⌉ sums
            let force_terms: Vec<Ex> = cg
                .iter()
                .zip(&ratios)
                .map(|(c, &ratio)| {
                    let row: Vec<Ex> = dq
                        .iter()
                        .enumerate()
                        .filter(|&(kk, _)| c[(j, kk)] != 0.0)
                        .map(|(kk, &v)| c[(j, kk)] * v)
                        .collect();
                    ratio * s.sum(&row)
                })
                .collect();
            let force = s.sum(&force_terms);
            // reaction on the component: pj.Q = (C·q̇)_j = −F_j
            s.eq(s.through(name), force);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{check_jacobian, Isolated};

    #[test]
    fn mass_accelerates_under_the_sum_of_its_flange_forces() {
        let c = Isolated::new(&Mass, &[("m", 2.0), ("L", 0.4)]).unwrap();
        // at x = 1, v = 3, der(v) = 0.5 the flange forces 0.4 + 0.6 balance m·a = 1
        let r = c.residuals(&[
            ("x", 1.0),
            ("v", 3.0),
            ("der(x)", 3.0),
            ("der(v)", 0.5),
            ("a.x", 0.8),
            ("b.x", 1.2),
            ("a.f", 0.4),
            ("b.f", 0.6),
        ]);
        assert!(
            r.iter().all(|v| v.abs() < 1e-15),
            "a consistent point satisfies every equation: {r:?}"
        );
        check_jacobian(&c);
    }

    #[test]
    fn spring_pulls_both_flanges_together_when_stretched() {
        let c = Isolated::new(&Spring, &[("k", 100.0), ("s_rel0", 0.1)]).unwrap();
        // stretched by 0.05: tension 5 N, a is pulled toward +x (a.f = −f is the force on the spring)
        let r = c.residuals(&[
            ("a.x", 0.0),
            ("b.x", 0.15),
            ("s_rel", 0.15),
            ("f", 5.0),
            ("b.f", 5.0),
            ("a.f", -5.0),
        ]);
        assert!(r.iter().all(|v| v.abs() < 1e-12), "{r:?}");
        check_jacobian(&c);
    }

    #[test]
    fn elasto_gap_never_pulls() {
        let c = Isolated::new(
            &ElastoGap,
            &[("k", 1e4), ("d", 1e3), ("s_rel0", 0.0), ("n", 1.0)],
        )
        .unwrap();
        // in contact (s_rel = −1 mm) but separating at 10 m/s: the damping force (1e4 N) would
        // pull, the bound limits it to −f_c = 10 N so that f = f_c + f_d = 0
        let r = c.residuals(&[
            ("a.x", 0.0),
            ("b.x", -1e-3),
            ("s_rel", -1e-3),
            ("der(b.x)", 10.0),
            ("v_rel", 10.0),
            ("contact", 1.0),
            ("f", 0.0),
        ]);
        assert!(
            r.iter().all(|v| v.abs() < 1e-12),
            "a separating contact exerts no pull: {r:?}"
        );
        check_jacobian(&c);
    }

    #[test]
    fn cubic_friction_law_matches_emira_eq_4() {
        // μ = a0·sgn(v) + a1·v + a3·v³ with the paper's fit a0 = 0.649, a1 = −0.623, a3 = 0.297
        let c = Isolated::with_text(
            &Friction,
            &[
                ("a0", 0.649),
                ("a1", -0.623),
                ("a3", 0.297),
                ("f_normal", 10.0),
                ("v_reg", 1e-6),
            ],
            &[("law", "polynomial")],
        )
        .unwrap();
        let v: f64 = 0.8;
        let mu = 0.649 + -0.623 * v + 0.297 * v.powi(3);
        // (the isolated component has its optional `fn` input connected: give the normal force there)
        let r = c.residuals(&[
            ("v_rel", v),
            ("mu_eff", mu),
            ("f", 10.0 * mu),
            ("b.f", 10.0 * mu),
            ("a.f", -10.0 * mu),
            ("der(b.x)", v),
            ("fn", 10.0),
        ]);
        assert!(r.iter().all(|x| x.abs() < 1e-9), "μ(0.8 m/s) = {mu}: {r:?}");
        check_jacobian(
            &Isolated::with_text(
                &Friction,
                &[("mu_s", 0.6), ("f_normal", 5.0)],
                &[("law", "stribeck")],
            )
            .unwrap(),
        );
    }

    /// Only p1…pn connected.
    fn first(n: usize) -> impl Fn(&str) -> bool {
        move |p: &str| p[1..].parse::<usize>().is_ok_and(|i| i <= n)
    }

    /// C of an isolated ModalDamping: r_j = pj.Q − (C·q̇)_j, so C_jk = −r_j at q̇ = e_k, Q = 0.
    fn damping_matrix(c: &Isolated, n: usize) -> nalgebra::DMatrix<f64> {
        let mut out = nalgebra::DMatrix::zeros(n, n);
        for k in 0..n {
            let name = format!("der(p{}.q)", k + 1);
            let r = c.residuals(&[(name.as_str(), 1.0)]);
            for j in 0..n {
                out[(j, k)] = -r[j];
            }
        }
        out
    }

    /// Damping ratios −Re λ/|λ| and |λ| of the oscillatory eigenvalues (Im λ > 0) of
    /// M ẍ + C ẋ + K x = 0 in first-order form, by nalgebra's general (Schur) eigensolver.
    fn damped_modes(
        m: &nalgebra::DMatrix<f64>,
        c: &nalgebra::DMatrix<f64>,
        k: &nalgebra::DMatrix<f64>,
    ) -> Vec<(f64, f64)> {
        let n = m.nrows();
        let mi = m.clone().try_inverse().unwrap();
        let mut a = nalgebra::DMatrix::zeros(2 * n, 2 * n);
        a.view_mut((0, n), (n, n))
            .copy_from(&nalgebra::DMatrix::identity(n, n));
        a.view_mut((n, 0), (n, n)).copy_from(&(-&mi * k));
        a.view_mut((n, n), (n, n)).copy_from(&(-&mi * c));
        let mut out: Vec<(f64, f64)> = a
            .complex_eigenvalues()
            .iter()
            .filter(|l| l.im > 0.0)
            .map(|l| (l.norm(), -l.re / l.norm()))
            .collect();
        out.sort_by(|x, y| x.0.total_cmp(&y.0));
        out
    }

    #[test]
    fn modal_damping_gives_each_mode_exactly_its_ratio() {
        // 3 DOF, coupled (non-diagonal) mass matrix and a chain stiffness
        let m = vec![
            vec![2.0, 0.3, 0.0],
            vec![0.3, 1.5, 0.2],
            vec![0.0, 0.2, 0.8],
        ];
        let k = vec![
            vec![3.0e4, -1.0e4, 0.0],
            vec![-1.0e4, 2.5e4, -1.5e4],
            vec![0.0, -1.5e4, 1.5e4],
        ];
        // modes 1 and 3 listed, mode 2 takes the default ratio
        let zeta = [[0.01, 0.05, 0.2]];
        let c = Isolated::with_lists(
            &ModalDamping,
            &[("n", 3.0), ("zeta", 0.05)],
            &[
                ("M", &m),
                ("K", &k),
                ("modes", &[vec![3.0, 1.0]]),
                ("zeta_modes", &[vec![0.2, 0.01]]),
            ],
            &first(3),
        )
        .unwrap();
        let to = |a: &Vec<Vec<f64>>| nalgebra::DMatrix::from_fn(3, 3, |r, c| a[r][c]);
        let (mm, kk) = (to(&m), to(&k));
        let cc = damping_matrix(&c, 3);
        assert!(
            (&cc - cc.transpose()).amax() < 1e-9 * cc.amax(),
            "C = M·Φ·D·Φᵀ·M is symmetric: {cc}"
        );
        let modes = damped_modes(&mm, &cc, &kk);
        assert_eq!(modes.len(), 3, "three underdamped modes: {modes:?}");
        // undamped ω_i independently: the state matrix with C = 0
        let undamped = damped_modes(&mm, &nalgebra::DMatrix::zeros(3, 3), &kk);
        for (i, ((w, z), (w0, _))) in modes.iter().zip(&undamped).enumerate() {
            assert!(
                (z - zeta[0][i]).abs() < 1e-10,
                "mode {}: ζ = {z} but {} was requested (modal damping decouples the modes)",
                i + 1,
                zeta[0][i]
            );
            assert!(
                (w - w0).abs() < 1e-9 * w0,
                "mode {}: |λ| = ω_i is unchanged by modal damping ({w} vs {w0})",
                i + 1
            );
        }
        check_jacobian(&c);
    }

    #[test]
    fn modal_damping_builds_from_the_numbers_of_m_k_and_modes_but_keeps_the_ratios_symbolic() {
        // M, K and the mode numbers are fixed at flattening (an override of them
        // must be refused); ζ and the listed modes' ratios stay parameters
        let m = vec![vec![2.0, 0.3], vec![0.3, 1.5]];
        let k = vec![vec![3.0e4, -1.0e4], vec![-1.0e4, 2.5e4]];
        let c = Isolated::with_lists(
            &ModalDamping,
            &[("n", 2.0), ("zeta", 0.05)],
            &[
                ("M", &m),
                ("K", &k),
                ("modes", &[vec![2.0]]),
                ("zeta_modes", &[vec![0.2]]),
            ],
            &first(2),
        )
        .unwrap();
        let mut expected: Vec<String> = ["M", "K"]
            .iter()
            .flat_map(|n| [(1, 1), (1, 2), (2, 1), (2, 2)].map(|(r, c)| format!("{n}[{r},{c}]")))
            .collect();
        expected.push("modes[1]".into());
        let mut read = c.params_read.clone();
        read.sort();
        expected.sort();
        assert_eq!(read, expected);
    }

    #[test]
    fn modal_damping_scalar_ratio_on_a_two_mass_chain_matches_the_closed_form() {
        // m1 = m2 = 1, k1 = k2 = 1 (ground–m1–m2): ω² = (3 ∓ √5)/2
        let m = vec![vec![1.0, 0.0], vec![0.0, 1.0]];
        let k = vec![vec![2.0, -1.0], vec![-1.0, 1.0]];
        let c = Isolated::with_lists(
            &ModalDamping,
            &[("n", 2.0), ("zeta", 0.03)],
            &[("M", &m), ("K", &k)],
            &first(2),
        )
        .unwrap();
        let to = |a: &Vec<Vec<f64>>| nalgebra::DMatrix::from_fn(2, 2, |r, c| a[r][c]);
        let modes = damped_modes(&to(&m), &damping_matrix(&c, 2), &to(&k));
        let exact = [
            ((3.0 - 5f64.sqrt()) / 2.0).sqrt(),
            ((3.0 + 5f64.sqrt()) / 2.0).sqrt(),
        ];
        for ((w, z), w0) in modes.iter().zip(exact) {
            assert!((z - 0.03).abs() < 1e-10, "one ratio for all modes: ζ = {z}");
            assert!((w - w0).abs() < 1e-12, "ω = {w} vs the closed form {w0}");
        }
        check_jacobian(&c);
    }

    #[test]
    fn modal_damping_refuses_what_has_no_modal_basis() {
        let spd = vec![vec![1.0, 0.0], vec![0.0, 1.0]];
        let build = |m: &[Vec<f64>], k: &[Vec<f64>], modes: &[Vec<f64>]| {
            Isolated::with_lists(
                &ModalDamping,
                &[("n", 2.0), ("zeta", 0.02)],
                &[
                    ("M", m),
                    ("K", k),
                    ("modes", modes),
                    ("zeta_modes", &[vec![0.1]]),
                ],
                &first(2),
            )
        };
        let one = [vec![1.0]];
        let nonsym = vec![vec![2.0, -1.0], vec![0.0, 1.0]];
        let e = build(&spd, &nonsym, &one)
            .err()
            .expect("a friction-like K has no modal basis");
        assert_eq!(e.param, "K", "{e}");
        let indefinite = vec![vec![1.0, 2.0], vec![2.0, 1.0]];
        let e = build(&indefinite, &spd, &one)
            .err()
            .expect("M must be positive definite");
        assert_eq!(e.param, "M", "{e}");
        let e = build(&spd, &indefinite, &one)
            .err()
            .expect("a negative ω² is an unstable structure");
        assert_eq!(e.param, "K", "{e}");
        let e = build(&spd, &spd, &[vec![3.0]])
            .err()
            .expect("there is no mode 3 of 2");
        assert_eq!(e.param, "modes", "{e}");
        let e = build(&spd, &spd, &[vec![1.0, 2.0]])
            .err()
            .expect("2 modes, 1 ratio");
        assert_eq!(e.param, "zeta_modes", "{e}");
    }

    #[test]
    fn every_translational_jacobian_matches_finite_differences() {
        for (comp, params) in [
            (&Fixed as &dyn Component, vec![("x0", 0.3)]),
            (&Rod, vec![("L", 0.5)]),
            (&Damper, vec![("d", 3.0)]),
            (&SpringDamper, vec![("k", 10.0), ("d", 2.0)]),
            (
                &PolynomialContact,
                vec![("K1", 1e3), ("K3", 1e9), ("gap", 1e-3)],
            ),
            (&Force, vec![]),
            (&Position, vec![]),
            (&Velocity, vec![]),
            (&PositionSensor, vec![]),
            (&VelocitySensor, vec![]),
            (&ForceSensor, vec![]),
            (&Brake, vec![("fn_max", 10.0)]),
            (
                &MassWithStopAndFriction,
                vec![
                    ("m", 1.0),
                    ("smax", 1.0),
                    ("smin", -1.0),
                    ("F_prop", 1.0),
                    ("F_Coulomb", 3.0),
                    ("F_Stribeck", 5.0),
                    ("fexp", 2.0),
                ],
            ),
        ] {
            let c = Isolated::new(comp, &params).unwrap();
            check_jacobian(&c);
        }
    }
}
