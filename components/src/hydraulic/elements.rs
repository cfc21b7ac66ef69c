//! Hydraulic elements: sources, the capacitive `Volume`, the laminar and
//! square-root resistances, the inertance, the piston as an area
//! transformer, the piston chamber, the caliper's diaphragm seal, the
//! gas-bag accumulator and the sensors. The physics, its sources and the
//! choices made are in docs/theory/hydraulic_elements.md.
//!
//! Conventions: pressures are gauge [Pa], flows volumetric [m³/s], every
//! port's `q` is positive into the component. Components that need
//! absolute pressures (gas laws, entrained air) add the model's `p_atm`.
//! A two-port element's flow `q` is positive from `a` to `b`
//! (`a.q = q`, `b.q = −q`). Mechanical parts follow the translational
//! convention: a flange's `f` is the force acting on the component there,
//! so the force the element exerts on the body at that flange is `−f`.

use crate::*;

// ---------------------------------------------------------------------------
// fluid compressibility

/// A further property of a fluid by name (`air_fraction`, ...).
fn fluid_extra<'a>(s: &Scope<'a>, fluid: &FluidParams, name: &str) -> Option<Ex<'a>> {
    fluid
        .extra
        .iter()
        .find(|(k, _)| k == name)
        .map(|(_, id)| s.leaf(*id))
}

/// The liquid's capacitance `V/K_eff(p)` [m³/Pa] of a volume `V` at gauge
/// pressure `p`, for the fluid's properties.
///
/// Pure liquid (no `air_fraction` among the fluid's properties): `V/K`, with
/// `K` the fluid's `bulk_modulus`.
///
/// With entrained (undissolved) air, fluid properties `air_fraction` = x₀
/// (volume fraction of free air at the absolute reference pressure
/// `air_p_ref`, default `p_atm`) and `air_n` = n (polytropic exponent of the
/// bubbles, default 1, isothermal): the mixture's specific volume, per unit
/// volume at the reference state, is
///
/// `v(p) = (1 − x₀)·exp(−(p_abs − p_ref)/K) + x₀·(p_ref/p_abs)^(1/n)`,
///
/// (liquid of constant bulk modulus K, air bubbles compressed polytropically,
/// `p_abs = p + p_atm`), and the effective bulk modulus is
/// `1/K_eff = −v′/v`:
///
/// `1/K_eff = [(1 − x₀)/K·e^(−(p_abs − p_ref)/K) + x₀/(n·p_abs)·(p_ref/p_abs)^(1/n)] / v(p)`.
///
/// This is the mixture-volume model surveyed by Gholizadeh, Burton &
/// Schoenau, "Fluid bulk modulus: a literature survey", Int. J. Fluid Power
/// 12(3), 2011 (their "Nykanen" and "Yu" forms; Merritt, Hydraulic Control
/// Systems, 1967, §2.4 for the series-compliance view), written with an
/// exponential liquid law so that x₀ = 0 gives `K_eff = K` exactly. With
/// `C = V·(−v′/v)` the balance `C·der(p) = q` is the exact mass balance of
/// the mixture in a rigid volume fed by local volumetric flows, and the
/// volume taken in between two pressures is `V·ln(v(p₁)/v(p₂))`. The
/// absolute pressure is floored at 1 % of
/// `p_ref` so that a cavitating circuit stays finite.
pub fn fluid_capacitance<'a>(
    s: &Scope<'a>,
    fluid: &FluidParams,
    volume: Ex<'a>,
    p: Ex<'a>,
) -> Ex<'a> {
    let k = s.leaf(fluid.bulk_modulus);
    match air_law(s, fluid, p) {
        None => volume / k,
        Some(a) => {
            let liquid = (1.0 - a.x0) * a.e_liq;
            let air = a.x0 * a.ratio;
            volume * (liquid / k + air / (a.n * a.p_abs)) / (liquid + air)
        }
    }
}

struct AirLaw<'a> {
    x0: Ex<'a>,
    n: Ex<'a>,
    p_abs: Ex<'a>,
    /// exp(−(p_abs − p_ref)/K)
    e_liq: Ex<'a>,
    /// (p_ref/p_abs)^(1/n)
    ratio: Ex<'a>,
}

fn air_law<'a>(s: &Scope<'a>, fluid: &FluidParams, p: Ex<'a>) -> Option<AirLaw<'a>> {
    let x0 = fluid_extra(s, fluid, "air_fraction")?;
    let p_atm = s.leaf(fluid.p_atm);
    let n = fluid_extra(s, fluid, "air_n").unwrap_or_else(|| s.num(1.0));
    let p_ref = fluid_extra(s, fluid, "air_p_ref").unwrap_or(p_atm);
    let k = s.leaf(fluid.bulk_modulus);
    let p_abs = (p + p_atm).max(0.01 * p_ref);
    let e_liq = (-(p_abs - p_ref) / k).exp();
    let ratio = (p_ref / p_abs).powf(1.0 / n);
    Some(AirLaw {
        x0,
        n,
        p_abs,
        e_liq,
        ratio,
    })
}

const FLUID: ParamSpec = ParamSpec {
    name: "fluid",
    kind: ParamKind::Fluid,
    dim: Dimension::NONE,
    default: Optional,
    doc: "name of one of the model's fluids (default: the only one)",
    bounds: Bounds::ANY,
};

/// The smooth square-root orifice law (see [`Orifice`]).
fn orifice_law<'a>(dp: Ex<'a>, area: Ex<'a>, cd: Ex<'a>, rho: Ex<'a>, dp_t: Ex<'a>) -> Ex<'a> {
    cd * area * (2.0 / rho).sqrt() * dp / (dp * dp + dp_t * dp_t).powf(0.25)
}

// ---------------------------------------------------------------------------
// sources and sinks

/// A reservoir at a fixed pressure.
pub struct Tank;
static TANK: ComponentSpec = ComponentSpec {
    type_name: "hydraulic.Tank",
    summary: "Reservoir at a constant gauge pressure p (default atmospheric, 0).",
    doc: "`port.p = p`; the tank delivers or absorbs whatever flow the circuit needs.",
    ports: &[port("port", HYD, "connection to the reservoir")],
    params: &[real(
        "p",
        Dimension::PRESSURE,
        Default(0.0),
        "gauge pressure of the reservoir",
    )],
    vars: &[],
};
impl Component for Tank {
    fn spec(&self) -> &'static ComponentSpec {
        &TANK
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        s.eq(s.across("port"), s.p("p"));
        Ok(())
    }
}

/// Prescribed pressure.
pub struct PressureSource;
static PRESSURE_SOURCE: ComponentSpec = ComponentSpec {
    type_name: "hydraulic.PressureSource",
    summary: "Prescribed gauge pressure: the signal p_set when connected, else the parameter p.",
    doc: "`port.p = p_set(t)` (or `= p`). An ideal source: it delivers any flow. Wired straight onto a \
          capacitance (a `Volume`, a `PistonChamber`), the capacitance's pressure becomes a function of time \
          and the flattening differentiates the constraint (the source then delivers `C·dp_set/dt`).",
    ports: &[port("port", HYD, "outlet"), optional_port("p_set", SIG_IN, "prescribed gauge pressure [Pa]")],
    params: &[real("p", Dimension::PRESSURE, Optional, "gauge pressure when no `p_set` signal is connected")],
    vars: &[],
};
impl Component for PressureSource {
    fn spec(&self) -> &'static ComponentSpec {
        &PRESSURE_SOURCE
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let p = if s.connected("p_set") {
            s.signal("p_set")
        } else {
            s.p_opt("p")
                .ok_or_else(|| s.bad_param("p", "a pressure, or connect the `p_set` input"))?
        };
        s.eq(s.across("port"), p);
        Ok(())
    }
}

/// Prescribed flow.
pub struct FlowSource;
static FLOW_SOURCE: ComponentSpec = ComponentSpec {
    type_name: "hydraulic.FlowSource",
    summary: "Prescribed volume flow delivered into the circuit: the signal q_set when connected, else the parameter q.",
    doc: "`port.q = −q_set` (a positive `q_set` leaves the source and enters the connected circuit; the \
          through-variable source convention of MSL and ModelingToolkitStandardLibrary). The pressure is \
          whatever the circuit sets.",
    ports: &[port("port", HYD, "outlet"), optional_port("q_set", SIG_IN, "delivered flow [m³/s]")],
    params: &[real("q", Dimension::FLOW, Optional, "delivered flow when no `q_set` signal is connected")],
    vars: &[],
};
impl Component for FlowSource {
    fn spec(&self) -> &'static ComponentSpec {
        &FLOW_SOURCE
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let q = if s.connected("q_set") {
            s.signal("q_set")
        } else {
            s.p_opt("q")
                .ok_or_else(|| s.bad_param("q", "a flow, or connect the `q_set` input"))?
        };
        s.eq(s.through("port"), -q);
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// capacitance, resistances, inertance

/// The physical limit of a liquid's pressure: the absolute pressure `p + p_atm` stays ≥ 0.
/// Below it a real liquid cavitates (its vapour pressure is a few kPa absolute); the lumped
/// compressibility law has no cavitation, and would go on to any negative pressure (a master
/// cylinder pulled back ran to −5.4e9 Pa), so a run that gets there stops (exit 3, the
/// component named) instead.
pub(crate) fn guard_absolute_pressure<'a>(
    s: &mut Scope<'a>,
    fluid: &crate::FluidParams,
    p: Ex<'a>,
) {
    let p_atm = s.leaf(fluid.p_atm);
    s.guard_nonnegative(
        p + p_atm,
        "absolute pressure p + p_atm (a liquid cannot take tension: it would cavitate)",
    );
}

/// A rigid (or wall-compliant) volume of fluid: the hydraulic node with capacitance.
pub struct Volume;
static VOLUME: ComponentSpec = ComponentSpec {
    type_name: "hydraulic.Volume",
    summary: "Fluid volume with compressibility and wall compliance: a node with capacitance (connect any number of ports to it).",
    doc: "`p = port.p`, `(V/K_eff(p) + wall_compliance)·der(p) = port.q` (the volume balance of a rigid \
          volume, Merritt 1967 §2.4; Amesim/Simscape `dp/dt = K/V·Σq`). `K_eff = K` (the fluid's \
          bulk_modulus) for a pure liquid; with the fluid property `air_fraction` (x₀ at `air_p_ref`, default \
          p_atm, polytropic `air_n`, default 1) the mixture law `1/K_eff = −v′/v`, \
          `v(p) = (1−x₀)·exp(−(p_abs−p_ref)/K) + x₀·(p_ref/p_abs)^(1/n)`, `p_abs = p + p_atm` (Gholizadeh, \
          Burton & Schoenau, Int. J. Fluid Power 12(3), 2011). Any number of ports join at `port`; two volumes \
          on one node share the pressure and form a small algebraic block. The fluid volume taken in between \
          two pressures is `∫C dp`: `(V/K + wall_compliance)·Δp` for a pure liquid, \
          `V·ln(v(p₁)/v(p₂)) + wall_compliance·Δp` with air.",
    ports: &[port("port", HYD, "the node (connect any number of ports)")],
    params: &[
        real("V", Dimension::VOLUME, Required, "volume").positive(),
        FLUID,
        real("wall_compliance", Dimension::HYD_COMPLIANCE, Default(0.0), "volume change of the walls per pressure [m³/Pa]").non_negative(),
    ],
    vars: &[state("p", Dimension::PRESSURE, "gauge pressure")],
};
impl Component for Volume {
    fn spec(&self) -> &'static ComponentSpec {
        &VOLUME
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let fluid = s.fluid("fluid");
        let (p, v, cw) = (s.v("p"), s.p("V"), s.p("wall_compliance"));
        s.eq(p, s.across("port"));
        let c = fluid_capacitance(s, &fluid, v, p) + cw;
        s.eq(c * s.der(p), s.through("port"));
        guard_absolute_pressure(s, &fluid, p);
        Ok(())
    }
}

// UNIT_COEFFICIENT: a linear law between a flow and a pressure is written with the unit
// coefficient on the variable that is not a state candidate (`q = dp/R`, not `dp = R·q`). The
// alias elimination removes two-unknown affine equations and prefers to eliminate the unknown
// whose coefficient is a plain number; with `dp = R·q` that can be a volume's pressure state,
// which then stops being a state (its `init` is refused as "a combination of several states").
fn two_port_flow<'a>(s: &mut Scope<'a>) -> (Ex<'a>, Ex<'a>) {
    let (q, dp) = (s.v("q"), s.v("dp"));
    s.eq(s.through("a"), q);
    s.eq(s.through("b"), -q);
    s.eq(dp, s.across("a") - s.across("b"));
    (q, dp)
}
const Q: VarSpec = var("q", Dimension::FLOW, "flow from a to b");
const DP: VarSpec = var("dp", Dimension::PRESSURE, "pressure drop a.p − b.p");
const AB: [PortSpec; 2] = [
    port("a", HYD, "port a (q > 0 flows from a to b)"),
    port("b", HYD, "port b"),
];

/// Linear (laminar) resistance.
pub struct LaminarResistance;
static LAMINAR: ComponentSpec = ComponentSpec {
    type_name: "hydraulic.LaminarResistance",
    summary: "Linear hydraulic resistance: a.p − b.p = R·q.",
    doc: "`dp = a.p − b.p = R·q`, `a.q = q`, `b.q = −q`. For a tube in laminar (Hagen–Poiseuille) flow \
          `R = 128·μ·L/(π·D⁴)`.",
    ports: &AB,
    params: &[real("R", Dimension::HYD_RESISTANCE, Required, "resistance [Pa·s/m³]").positive()],
    vars: &[Q, DP],
};
impl Component for LaminarResistance {
    fn spec(&self) -> &'static ComponentSpec {
        &LAMINAR
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (q, dp) = two_port_flow(s);
        // conductance form (q has the unit coefficient): see `UNIT_COEFFICIENT`
        s.eq(q, dp / s.p("R"));
        Ok(())
    }
}

/// Sharp-edged orifice with a regularised square-root law.
pub struct Orifice;
static ORIFICE: ComponentSpec = ComponentSpec {
    type_name: "hydraulic.Orifice",
    summary: "Turbulent orifice: q = cd·area·sqrt(2|dp|/ρ)·sign(dp), regularised to a finite slope at zero flow.",
    doc: "`q = cd·area·sqrt(2/ρ)·dp/(dp² + dp_transition²)^(1/4)`, `dp = a.p − b.p`. For |dp| ≫ dp_transition \
          this is the orifice equation `cd·area·sqrt(2|dp|/ρ)·sign(dp)` (relative error \
          `1 − (1 + (dp_t/dp)²)^(−1/4) ≈ (dp_t/dp)²/4`, 2.5e-5 at dp = 100·dp_t); at dp = 0 it is smooth (C∞) \
          with the finite slope `cd·area·sqrt(2/ρ)/sqrt(dp_t)`, a laminar conductance, instead of the infinite \
          slope of the bare square root (MSL #693, ibpsa #745). It is the regularisation given in the \
          reference notes (§8, row 3) and keeps the sign of the flow for either direction (AixLib #232).",
    ports: &AB,
    params: &[
        real("area", Dimension::AREA, Required, "flow area").positive(),
        real("cd", Dimension::NONE, Default(0.7), "discharge coefficient").positive(),
        real("dp_transition", Dimension::PRESSURE, Default(1000.0), "pressure drop below which the law turns laminar").positive(),
        FLUID,
    ],
    vars: &[Q, DP],
};
impl Component for Orifice {
    fn spec(&self) -> &'static ComponentSpec {
        &ORIFICE
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let rho = s.leaf(s.fluid("fluid").density);
        let (q, dp) = two_port_flow(s);
        s.eq(
            q,
            orifice_law(dp, s.p("area"), s.p("cd"), rho, s.p("dp_transition")),
        );
        Ok(())
    }
}

/// Fluid inertia of a column.
pub struct Inertance;
static INERTANCE: ComponentSpec = ComponentSpec {
    type_name: "hydraulic.Inertance",
    summary: "Inertia of a fluid column: a.p − b.p = I·der(q), I given or ρ·length/area.",
    doc: "`a.p − b.p = I·der(q)`, `a.q = q`, `b.q = −q`, q a state. `I` is the parameter when given, else \
          `ρ·length/area` (a column of the fluid of that length and cross-section). Two inertances in series \
          (no capacitance between them) share one flow; the flattening reduces the index.",
    ports: &AB,
    params: &[
        real("I", Dimension::HYD_INERTANCE, Optional, "inertance [Pa·s²/m³] (else ρ·length/area)").positive(),
        real("length", Dimension::LENGTH, Optional, "length of the fluid column (with `area`)").positive(),
        real("area", Dimension::AREA, Optional, "cross-section of the fluid column (with `length`)").positive(),
        FLUID,
    ],
    vars: &[state("q", Dimension::FLOW, "flow from a to b"), DP],
};
impl Component for Inertance {
    fn spec(&self) -> &'static ComponentSpec {
        &INERTANCE
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let inertance = match (s.p_opt("I"), s.p_opt("length"), s.p_opt("area")) {
            (Some(i), _, _) => i,
            (None, Some(l), Some(a)) => s.leaf(s.fluid("fluid").density) * l / a,
            _ => {
                return Err(s.bad_param(
                    "I",
                    "an inertance, or both `length` and `area` (I = ρ·length/area)",
                ))
            }
        };
        let (q, dp) = two_port_flow(s);
        s.eq(dp, inertance * s.der(q));
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// hydraulic–mechanical

/// `housing.x`, or 0 when the optional housing is not connected (fixed).
fn housing_x<'a>(s: &Scope<'a>) -> Option<Ex<'a>> {
    s.connected("housing").then(|| s.across("housing"))
}

/// `der(moving.x − housing.x)`, written on the flange positions.
fn relative_speed<'a>(s: &Scope<'a>, moving: &str) -> Ex<'a> {
    match housing_x(s) {
        Some(h) => s.der(s.across(moving) - h),
        None => s.der(s.across(moving)),
    }
}

/// The reaction `housing.f = force` when the housing is connected.
fn housing_reaction<'a>(s: &mut Scope<'a>, force: Ex<'a>) {
    if s.connected("housing") {
        s.eq(s.through("housing"), force);
    }
}

/// Ideal piston: area transformer between pressure/flow and force/velocity.
pub struct Piston;
static PISTON: ComponentSpec = ComponentSpec {
    type_name: "hydraulic.Piston",
    summary: "Ideal piston without volume: q = direction·A·v_rel into the port, force direction·A·p on the rod.",
    doc: "`s_rel = rod.x − housing.x` (housing fixed at 0 when unconnected), `v_rel = der(s_rel)`, \
          `port.q = direction·area·v_rel` (the chamber on the port side grows as the rod moves in \
          `direction`), `f = direction·area·port.p` is the force the fluid exerts on the rod in +x, \
          `rod.f = −f`, `housing.f = f`. Lossless: `port.p·port.q + rod.f·der(rod.x) + \
          housing.f·der(housing.x) = 0`. Amesim's displacement element; the chamber's compressibility is a \
          separate `Volume` (or use `PistonChamber`).",
    ports: &[
        port("port", HYD, "fluid side"),
        port("rod", TRANS, "piston rod"),
        optional_port("housing", TRANS, "cylinder housing (else fixed)"),
    ],
    params: &[
        real("area", Dimension::AREA, Required, "piston area").positive(),
        real("direction", Dimension::NONE, Default(1.0), "+1: pressure pushes the rod in +x; −1: in −x"),
    ],
    vars: &[
        var("s_rel", Dimension::LENGTH, "rod position relative to the housing"),
        var("v_rel", Dimension::VELOCITY, "rod velocity relative to the housing"),
        var("f", Dimension::FORCE, "force of the fluid on the rod, +x positive"),
    ],
};
impl Component for Piston {
    fn spec(&self) -> &'static ComponentSpec {
        &PISTON
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (s_rel, v_rel, f) = (s.v("s_rel"), s.v("v_rel"), s.v("f"));
        let da = s.p("direction") * s.p("area");
        let h = housing_x(s).unwrap_or_else(|| s.num(0.0));
        s.eq(s_rel, s.across("rod") - h);
        s.eq(v_rel, relative_speed(s, "rod"));
        s.eq(s.through("port"), da * v_rel);
        s.eq(f, da * s.across("port"));
        s.eq(s.through("rod"), -f);
        housing_reaction(s, f);
        Ok(())
    }
}

/// Piston chamber: variable volume V_dead + A·x with compressibility, force on the piston, leakage.
pub struct PistonChamber;
static PISTON_CHAMBER: ComponentSpec = ComponentSpec {
    type_name: "hydraulic.PistonChamber",
    summary: "Cylinder chamber of volume V_dead + direction·A·s_rel with fluid compressibility, the pressure force on the piston and optional leakage.",
    doc: "`s_rel = piston.x − housing.x` (housing fixed at 0 when unconnected), \
          `V = V_dead + direction·area·s_rel`, \
          `(V/K_eff(p) + wall_compliance)·der(p) = port.q − direction·area·der(s_rel) − q_leak` (the mass balance \
          `d(ρV)/dt = ρ·Σq` of a variable volume, Merritt 1967 §3.6; Amesim's chamber `dp/dt = K/(V₀ + A x)·(Σq − \
          A ẋ)`; K_eff as in `hydraulic.Volume`, entrained air included), `q_leak = p/leak_R` to atmosphere \
          (0 without `leak_R`), `f = direction·area·p` the force of the fluid on the piston in +x, \
          `piston.f = −f`, `housing.f = f`. `direction = +1`: the pressure pushes the piston in +x and the \
          chamber grows with s_rel. The chamber must keep V > 0: put an end stop (`translational.ElastoGap`) \
          where V_dead is reached if the stroke can get there.",
    ports: &[
        port("port", HYD, "fluid inlet"),
        port("piston", TRANS, "piston (moving wall)"),
        optional_port("housing", TRANS, "cylinder housing (else fixed)"),
    ],
    params: &[
        real("area", Dimension::AREA, Required, "piston area").positive(),
        real("V_dead", Dimension::VOLUME, Required, "chamber volume at s_rel = 0").positive(),
        FLUID,
        real("direction", Dimension::NONE, Default(1.0), "+1: pressure pushes the piston in +x; −1: in −x"),
        real("leak_R", Dimension::HYD_RESISTANCE, Optional, "laminar leakage resistance to atmosphere (none when absent)").positive(),
        real("wall_compliance", Dimension::HYD_COMPLIANCE, Default(0.0), "volume change of the walls per pressure [m³/Pa]").non_negative(),
    ],
    vars: &[
        state("p", Dimension::PRESSURE, "gauge pressure"),
        var("V", Dimension::VOLUME, "chamber volume"),
        var("s_rel", Dimension::LENGTH, "piston position relative to the housing"),
        var("f", Dimension::FORCE, "force of the fluid on the piston, +x positive"),
        var("q_leak", Dimension::FLOW, "leakage flow to atmosphere"),
    ],
};
impl Component for PistonChamber {
    fn spec(&self) -> &'static ComponentSpec {
        &PISTON_CHAMBER
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let fluid = s.fluid("fluid");
        let (p, vol, s_rel, f, q_leak) =
            (s.v("p"), s.v("V"), s.v("s_rel"), s.v("f"), s.v("q_leak"));
        let da = s.p("direction") * s.p("area");
        let h = housing_x(s).unwrap_or_else(|| s.num(0.0));
        s.eq(p, s.across("port"));
        s.eq(s_rel, s.across("piston") - h);
        s.eq(vol, s.p("V_dead") + da * s_rel);
        match s.p_opt("leak_R") {
            Some(r) => s.eq(q_leak, p / r),
            None => s.eq(q_leak, 0.0),
        }
        let c = fluid_capacitance(s, &fluid, vol, p) + s.p("wall_compliance");
        guard_absolute_pressure(s, &fluid, p);
        s.guard_nonnegative(vol, "chamber volume V = V_dead + direction·area·s_rel (the piston went through the end of the cylinder: add an end stop)");
        let swept = da * relative_speed(s, "piston");
        s.eq(c * s.der(p), s.through("port") - swept - q_leak);
        s.eq(f, da * p);
        s.eq(s.through("piston"), -f);
        housing_reaction(s, f);
        Ok(())
    }
}

/// The caliper's square-cut piston seal: elastic up to its slip force, then the piston slides through it.
pub struct DiaphragmSeal;
static DIAPHRAGM_SEAL: ComponentSpec = ComponentSpec {
    type_name: "hydraulic.DiaphragmSeal",
    summary: "Piston seal held in a housing groove: elastic (k, d) until the lip's grip reaches slip_force, then the piston slides through it (caliper seal rollback).",
    doc: "An elastic–plastic (Jenkins / play-operator) element: the seal, fixed in the housing groove, \
          deflects with the piston by `deflection` δ (a state) while its lip grips the piston, and the piston \
          slides through the lip once the grip force reaches the slip force (liette2009 §5.6: the diaphragm-type \
          seal; reference notes §1 and §8: a stiff spring in series with Coulomb slip). \
          `s_rel = piston.x − housing.x`, `v_rel = der(s_rel)`; grip force (what the lip transmits by friction) \
          `f_grip = preload + k·δ − area_eff·p`, with p = port.p when the optional port is connected (the fluid \
          pressing on the seal's face, area area_eff, in +x), else 0; `f = f_grip + d·v_rel` (d: viscous drag in \
          parallel), `piston.f = f`, `housing.f = −f` (f > 0 pulls the piston back toward −x). \
          Modes (discrete `mode`): stuck (0) `der(δ) = v_rel`, exactly elastic; sliding forward (+1) or backward \
          (−1) the grip is held at ±slip_force: δ relaxes to `δ_s = (±slip_force − preload + area_eff·p)/k` \
          within `t_relax`, `der(δ) = (δ_s − δ)/t_relax` (without the port δ_s is constant and this only removes \
          the root finder's overshoot at break-away; with it, a lag of t_relax instead of the exact \
          `k·der(δ) = area_eff·der(p)`, which would make the node's der(p) an algebraic unknown of the solver). \
          `v_slip = v_rel − der(δ)` is the piston's speed relative to the lip (0 while stuck). Stuck → sliding \
          forward when `f_grip` exceeds slip_force and the piston would slide forward, `v_rel − (δ_s − δ)/t_relax \
          > 0` (backward alike); sliding → stuck when that slip velocity changes sign. The transitions are state \
          events. With the port, `port.q = area_eff·der(δ)` (the seal face sweeps volume). Power balance: \
          `f·v_rel + p·port.q = d(k·δ²/2)/dt + d·v_rel² + slip_force·|v_slip|` while sliding. Rollback: the \
          piston slides at `δ = (slip_force − preload + area_eff·p)/k`; on release the seal sticks and, as the \
          pressure falls to 0, pulls the piston back by that deflection: `(slip_force − preload)/k`, plus \
          `area_eff·p/k` with the pressure face (rollback growing with the apply pressure, as measured on \
          caliper seals).",
    ports: &[
        port("piston", TRANS, "piston (gripped by the seal lip)"),
        optional_port("housing", TRANS, "housing holding the seal groove (else fixed)"),
        optional_port("port", HYD, "fluid on the seal's pressure face (else atmospheric)"),
    ],
    params: &[
        real("k", Dimension::STIFFNESS, Required, "seal shear stiffness"),
        real("d", Dimension::DAMPING, Required, "viscous damping between piston and housing"),
        real("area_eff", Dimension::AREA, Optional, "effective pressure area of the seal face (with the port)").positive(),
        real("preload", Dimension::FORCE, Default(0.0), "grip force at zero deflection"),
        real("slip_force", Dimension::FORCE, Required, "grip force at which the piston slides through the seal"),
        real("t_relax", Dimension::TIME, Default(1e-5), "time in which a sliding lip relaxes to its slip deflection (and follows the face pressure)").positive(),
    ],
    vars: &[
        var("f", Dimension::FORCE, "force of the element, piston.f = f (f > 0 pulls the piston toward −x)"),
        state("deflection", Dimension::LENGTH, "seal deflection δ (lip position relative to its rest in the groove)"),
        var("s_rel", Dimension::LENGTH, "piston position relative to the housing"),
        var("v_rel", Dimension::VELOCITY, "piston velocity relative to the housing"),
        var("f_grip", Dimension::FORCE, "force the lip transmits by friction, preload + k·δ − area_eff·p"),
        var("v_slip", Dimension::VELOCITY, "piston speed relative to the lip, v_rel − der(δ) (0 while stuck)"),
        var("mode", Dimension::NONE, "0 stuck, +1 sliding forward, −1 sliding backward"),
    ],
};
impl Component for DiaphragmSeal {
    fn spec(&self) -> &'static ComponentSpec {
        &DIAPHRAGM_SEAL
    }
    fn equations<'a>(&self, s: &mut Scope<'a>) -> Result<(), ComponentError> {
        let (f, delta, s_rel, v_rel) = (s.v("f"), s.v("deflection"), s.v("s_rel"), s.v("v_rel"));
        let (f_grip, v_slip) = (s.v("f_grip"), s.v("v_slip"));
        let (k, d, fs) = (s.p("k"), s.p("d"), s.p("slip_force"));
        let h = housing_x(s).unwrap_or_else(|| s.num(0.0));
        s.eq(s_rel, s.across("piston") - h);
        s.eq(v_rel, relative_speed(s, "piston"));
        // the pressure on the seal face
        let face = if s.connected("port") {
            let a = s.p_opt("area_eff").ok_or_else(|| {
                s.bad_param("area_eff", "the seal face's area (the `port` is connected)")
            })?;
            Some((a, a * s.across("port")))
        } else {
            None
        };
        let force_p = face.map_or_else(|| s.num(0.0), |(_, fp)| fp);
        s.eq(f_grip, s.p("preload") + k * delta - force_p);
        s.eq(f, f_grip + d * v_rel);
        s.eq(s.through("piston"), f);
        housing_reaction(s, -f);

        // while sliding in direction `dir` (±1) the grip is held at dir·slip_force: δ relaxes to
        // (dir·F_s − preload + A·p)/k within t_relax (no der(p) needed: see the doc)
        let (t_relax, preload) = (s.p("t_relax"), s.p("preload"));
        let slide_rate = |dir: f64| ((dir * fs - preload + force_p) / k - delta) / t_relax;
        // the slip velocity (piston relative to the lip) the seal has, or would have, sliding
        let (v_fwd, v_bwd) = (v_rel - slide_rate(1.0), v_rel - slide_rate(-1.0));

        // mode logic: every relation is guarded by the modes it serves, so that it never sits on
        // its threshold elsewhere; no relation is nested in another (the event iteration
        // evaluates nested relations afresh but the rule's own relations frozen)
        let mode = s.discrete("mode", 0.0);
        let stuck = mode.eq_to(0.0);
        let forward = mode.eq_to(1.0);
        let backward = mode.eq_to(-1.0);
        let break_forward = stuck.select(f_grip - fs, -1.0).gt(0.0);
        let break_backward = stuck.select(f_grip + fs, 1.0).lt(0.0);
        // a stuck seal breaks away only if the piston would slide that way (far from the slip
        // force v_fwd is strongly negative: no crossings while the seal merely vibrates)
        let moving_forward = forward.or(stuck).select(v_fwd, 1.0).gt(0.0);
        let moving_backward = backward.or(stuck).select(v_bwd, -1.0).lt(0.0);
        let from_stuck = break_forward
            .and(moving_forward)
            .select(1.0, break_backward.and(moving_backward).select(-1.0, 0.0));
        let rule = stuck.select(
            from_stuck,
            forward.select(
                moving_forward.select(1.0, 0.0),
                backward.select(moving_backward.select(-1.0, 0.0), 0.0),
            ),
        );
        s.update(mode, rule);
        s.eq(s.v("mode"), mode);

        let d_delta = stuck.select(v_rel, forward.select(slide_rate(1.0), slide_rate(-1.0)));
        s.eq(s.der(delta), d_delta);
        s.eq(v_slip, v_rel - d_delta);
        if let Some((a, _)) = face {
            s.eq(s.through("port"), a * d_delta);
        }
        Ok(())
    }
}

/// Gas-charged (bladder) accumulator.
pub struct GasAccumulator;
static GAS_ACCUMULATOR: ComponentSpec = ComponentSpec {
    type_name: "hydraulic.GasAccumulator",
    summary: "Gas-bag accumulator: polytropic gas with absolute pressures, precharge, bladder end stops, inlet orifice or resistance.",
    doc: "Liquid volume `V_liquid` (state), `der(V_liquid) = port.q`. The gas fills the rest of the shell, \
          `V_gas = V_total − clamp(V_liquid, 0, V_total − V_gas_min)`, and follows the polytropic law with \
          absolute pressures `(p_gas + p_atm)·V_gas^n = (p_precharge + p_atm)·V_total^n` (reference notes §1; \
          Simscape Gas-Charged Accumulator; liette2009 §6.7's gas-bag super-component). Bladder end stops as \
          stiff one-sided contacts on the liquid volume: below precharge the bladder seats on the inlet poppet \
          (V_liquid < 0 only by the stop's compliance), and full it can compress the gas no further \
          (V_gas ≥ V_gas_min): `p_liquid = p_gas + stop_stiffness·(V_liquid − clamp(V_liquid, …))`; \
          the stop contacts are state events. Inlet, from the port: the smooth orifice law of \
          `hydraulic.Orifice` (`orifice_area`, `cd`, `dp_transition`) down to `p_inlet`, then \
          `p_inlet − p_liquid = R_inlet·q`; an absent orifice or resistance is a direct connection (with \
          neither, `port.p = p_liquid`). Small-signal capacitance between the stops: \
          `dV_liquid/dp = V_gas/(n·(p_gas + p_atm))`. The liquid itself is taken as incompressible.",
    ports: &[port("port", HYD, "inlet")],
    params: &[
        real("V_total", Dimension::VOLUME, Required, "shell volume (gas volume at precharge)").positive(),
        real("p_precharge", Dimension::PRESSURE, Required, "gas precharge, gauge"),
        real("n", Dimension::NONE, Default(1.4), "polytropic exponent (1 isothermal, 1.4 adiabatic)").positive(),
        FLUID,
        real("orifice_area", Dimension::AREA, Optional, "inlet orifice area (square-root inlet law)").positive(),
        real("cd", Dimension::NONE, Default(0.7), "inlet orifice discharge coefficient").positive(),
        real("dp_transition", Dimension::PRESSURE, Default(1000.0), "inlet orifice laminar transition").positive(),
        real("R_inlet", Dimension::HYD_RESISTANCE, Optional, "linear inlet resistance (in series after the orifice, if any)").positive(),
        real("V_gas_min", Dimension::VOLUME, Optional, "gas volume when the bladder is full (end stop); default V_total/10").positive(),
        real(
            "stop_stiffness",
            Dimension([-4, 1, -2, 0]),
            Optional,
            "pressure per liquid volume beyond an end stop [Pa/m³]; default 1e6·n·(p_precharge + p_atm)/V_total",
        ),
    ],
    vars: &[
        state("V_liquid", Dimension::VOLUME, "liquid volume in the shell"),
        var("V_gas", Dimension::VOLUME, "gas volume"),
        var("p_gas", Dimension::PRESSURE, "gas pressure, gauge"),
        var("p_liquid", Dimension::PRESSURE, "liquid pressure in the shell, gauge"),
        var("q", Dimension::FLOW, "flow into the accumulator"),
        var("p_inlet", Dimension::PRESSURE, "pressure between the inlet orifice and the inlet resistance"),
    ],
};
impl Component for GasAccumulator {
    fn spec(&self) -> &'static ComponentSpec {
        &GAS_ACCUMULATOR
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let fluid = s.fluid("fluid");
        let p_atm = s.leaf(fluid.p_atm);
        let (v_l, v_g, p_gas, p_liq, q) = (
            s.v("V_liquid"),
            s.v("V_gas"),
            s.v("p_gas"),
            s.v("p_liquid"),
            s.v("q"),
        );
        let (v_tot, p_pre, n) = (s.p("V_total"), s.p("p_precharge"), s.p("n"));
        let v_gas_min = s.p_opt("V_gas_min").unwrap_or(v_tot / 10.0);
        let k_stop = s
            .p_opt("stop_stiffness")
            .unwrap_or(1e6 * n * (p_pre + p_atm) / v_tot);
        let v_cap = v_tot - v_gas_min;
        let clamped = v_l.lt(0.0).select(0.0, v_l.gt(v_cap).select(v_cap, v_l));
        s.eq(q, s.through("port"));
        s.eq(s.der(v_l), q);
        // the gas law and the stops as expressions of the state V_liquid alone, so that a direct
        // connection to another capacitance is seen as a constraint among states (see below)
        let gas = (p_pre + p_atm) * (v_tot / (v_tot - clamped)).powf(n) - p_atm;
        let liquid = gas + k_stop * (v_l - clamped);
        s.eq(v_g, v_tot - clamped);
        s.eq(p_gas, gas);
        s.eq(p_liq, liquid);
        guard_absolute_pressure(s, &fluid, p_liq);
        // inlet: orifice from the port to p_inlet, then the resistance to the liquid (either may be absent)
        let p_in = s.v("p_inlet");
        let (orifice, resistance) = (s.p_opt("orifice_area"), s.p_opt("R_inlet"));
        match orifice {
            Some(a) => {
                let rho = s.leaf(fluid.density);
                s.eq(
                    q,
                    orifice_law(
                        s.across("port") - p_in,
                        a,
                        s.p("cd"),
                        rho,
                        s.p("dp_transition"),
                    ),
                );
            }
            None => s.eq(p_in, s.across("port")),
        }
        match (resistance, orifice) {
            (Some(r), _) => s.eq(q, (p_in - p_liq) / r),
            (None, Some(_)) => s.eq(p_in, p_liq),
            // no inlet loss: the port pressure is written on V_liquid itself; wired to a volume
            // (whose pressure is a state too) the flattening then sees the constraint between the
            // two states and differentiates it (capacitance–capacitance adjacency)
            (None, None) => s.eq(s.across("port"), liquid),
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// sensors

/// Ideal pressure sensor.
pub struct PressureSensor;
static PRESSURE_SENSOR: ComponentSpec = ComponentSpec {
    type_name: "hydraulic.PressureSensor",
    summary: "Measures the gauge pressure at a node.",
    doc: "`y = port.p`, `port.q = 0`.",
    ports: &[
        port("port", HYD, "measured node"),
        port("y", SIG_OUT, "gauge pressure [Pa]"),
    ],
    params: &[],
    vars: &[],
};
impl Component for PressureSensor {
    fn spec(&self) -> &'static ComponentSpec {
        &PRESSURE_SENSOR
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        s.eq(s.signal("y"), s.across("port"));
        s.eq(s.through("port"), 0.0);
        Ok(())
    }
}

/// Ideal flow sensor.
pub struct FlowSensor;
static FLOW_SENSOR: ComponentSpec = ComponentSpec {
    type_name: "hydraulic.FlowSensor",
    summary: "Measures the volume flow from a to b (inserted in series, no pressure drop).",
    doc: "`a.p = b.p`, `a.q + b.q = 0`, `y = a.q`.",
    ports: &[
        port("a", HYD, "inlet (y > 0 flows from a to b)"),
        port("b", HYD, "outlet"),
        port("y", SIG_OUT, "flow [m³/s]"),
    ],
    params: &[],
    vars: &[],
};
impl Component for FlowSensor {
    fn spec(&self) -> &'static ComponentSpec {
        &FLOW_SENSOR
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        s.eq(s.across("a"), s.across("b"));
        s.eq(s.through("a") + s.through("b"), 0.0);
        s.eq(s.signal("y"), s.through("a"));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{check_jacobian, Isolated};

    // the test fluid of `Isolated`: ρ = 850 kg/m³, K = 1.5 GPa, p_atm = 101325 Pa
    const RHO: f64 = 850.0;
    const K: f64 = 1.5e9;
    const P_ATM: f64 = 101_325.0;

    fn assert_zero(r: &[f64], scale: f64, what: &str) {
        assert!(r.iter().all(|v| v.abs() <= 1e-12 * scale), "{what}: {r:?}");
    }

    #[test]
    fn sources_impose_their_variable() {
        let c = Isolated::new(&Tank, &[("p", 2e5)]).unwrap();
        assert_zero(
            &c.residuals(&[("port.p", 2e5), ("port.q", 3.0)]),
            1e5,
            "a tank holds its pressure whatever the flow",
        );
        let c = Isolated::new(&PressureSource, &[]).unwrap();
        assert_zero(
            &c.residuals(&[("port.p", 7e6), ("p_set", 7e6)]),
            1e6,
            "the source's port follows p_set",
        );
        let c = Isolated::new(&FlowSource, &[]).unwrap();
        // q_set > 0 leaves the source: the flow into the source at its port is −q_set
        assert_zero(
            &c.residuals(&[("port.q", -2e-5), ("q_set", 2e-5), ("port.p", 1e5)]),
            1e-5,
            "port.q = −q_set",
        );
        for comp in [
            &Tank as &dyn Component,
            &PressureSource,
            &FlowSource,
            &PressureSensor,
            &FlowSensor,
            &LaminarResistance,
        ] {
            check_jacobian(&Isolated::new(comp, &[("R", 1e9)]).unwrap());
        }
    }

    #[test]
    fn volume_balance_is_capacitance_times_pressure_rate() {
        let (v, cw, dp_dt) = (1e-4, 2e-15, 3e7);
        let c = Isolated::new(&Volume, &[("V", v), ("wall_compliance", cw)]).unwrap();
        let q = (v / K + cw) * dp_dt;
        let r = c.residuals(&[
            ("p", 5e6),
            ("port.p", 5e6),
            ("der(p)", dp_dt),
            ("port.q", q),
        ]);
        assert_zero(&r, 1e-5, "(V/K + C_wall)·dp/dt equals the net inflow");
        check_jacobian(&c);
    }

    #[test]
    fn laminar_resistance_drops_pressure_proportionally() {
        let c = Isolated::new(&LaminarResistance, &[("R", 4e10)]).unwrap();
        let q = 2.5e-6;
        let r = c.residuals(&[
            ("a.p", 3e5),
            ("b.p", 2e5),
            ("dp", 1e5),
            ("q", q),
            ("a.q", q),
            ("b.q", -q),
        ]);
        assert_zero(
            &r,
            1e5,
            "1 bar over 4e10 Pa·s/m³ drives 2.5 cm³/s from a to b",
        );
    }

    #[test]
    fn orifice_follows_the_square_root_law_and_is_laminar_at_zero() {
        let (area, cd, dp_t) = (1e-6, 0.65, 500.0);
        let c = Isolated::new(
            &Orifice,
            &[("area", area), ("cd", cd), ("dp_transition", dp_t)],
        )
        .unwrap();
        let at = |dp: f64, q: f64| {
            c.residuals(&[("a.p", dp), ("dp", dp), ("q", q), ("a.q", q), ("b.q", -q)])
        };
        for sign in [1.0, -1.0] {
            let dp = sign * 100.0 * dp_t;
            let q_turb = sign * cd * area * (2.0 * dp.abs() / RHO).sqrt();
            // residual of the flow equation is q − law(dp): relative deviation (dp_t/dp)²/4
            let dev = at(dp, q_turb).iter().map(|r| r.abs()).fold(0.0, f64::max) / q_turb.abs();
            assert!(
                dev < 2.6e-5 && dev > 2.4e-5,
                "100·dp_t above the transition the law is cd·A·sqrt(2Δp/ρ) to (dp_t/dp)²/4: {dev}"
            );
        }
        // slope at zero: q/dp → cd·A·sqrt(2/ρ)/sqrt(dp_t)
        let h = 1e-3;
        let q_small = -at(h, 0.0).iter().copied().find(|r| r.abs() > 0.0).unwrap();
        let g0 = cd * area * (2.0 / RHO).sqrt() / dp_t.sqrt();
        assert!(
            (q_small / h / g0 - 1.0).abs() < 1e-9,
            "finite conductance at zero flow: {} vs {g0}",
            q_small / h
        );
        check_jacobian(&c);
    }

    #[test]
    fn inertance_from_parameter_or_from_the_fluid_column() {
        let c = Isolated::new(&Inertance, &[("I", 2e9)]).unwrap();
        let r = c.residuals(&[
            ("a.p", 4e5),
            ("dp", 4e5),
            ("der(q)", 2e-4),
            ("q", 1e-5),
            ("a.q", 1e-5),
            ("b.q", -1e-5),
        ]);
        assert_zero(&r, 1e5, "Δp = I·dq/dt");
        check_jacobian(&c);
        let (l, a) = (2.0, 8e-6);
        let c = Isolated::new(&Inertance, &[("length", l), ("area", a)]).unwrap();
        let i = RHO * l / a;
        let r = c.residuals(&[("a.p", i * 3e-4), ("dp", i * 3e-4), ("der(q)", 3e-4)]);
        assert_zero(&r, 1e5, "I = ρ·length/area");
        check_jacobian(&c);
        assert!(
            Isolated::new(&Inertance, &[("length", l)]).is_err(),
            "length alone does not define an inertance"
        );
    }

    #[test]
    fn piston_transforms_power_without_loss() {
        let (area, dir) = (1.2e-3, -1.0);
        let c = Isolated::new(&Piston, &[("area", area), ("direction", dir)]).unwrap();
        let (p, v_rod, v_h) = (3e6, 0.02, -0.01);
        let (v_rel, f) = (v_rod - v_h, dir * area * p);
        let q = dir * area * v_rel;
        let vals = [
            ("port.p", p),
            ("port.q", q),
            ("rod.x", 0.1),
            ("housing.x", 0.04),
            ("s_rel", 0.06),
            ("der(rod.x)", v_rod),
            ("der(housing.x)", v_h),
            ("v_rel", v_rel),
            ("f", f),
            ("rod.f", -f),
            ("housing.f", f),
        ];
        assert_zero(&c.residuals(&vals), 1e6, "area transformer");
        let power = p * q + (-f) * v_rod + f * v_h;
        assert!(
            power.abs() < 1e-12,
            "hydraulic power in equals mechanical power out: {power}"
        );
        check_jacobian(&c);
    }

    #[test]
    fn piston_chamber_mass_balance_and_force() {
        let (area, v0, r_leak, cw) = (2e-3, 5e-6, 1e12, 1e-15);
        let c = Isolated::new(
            &PistonChamber,
            &[
                ("area", area),
                ("V_dead", v0),
                ("leak_R", r_leak),
                ("wall_compliance", cw),
            ],
        )
        .unwrap();
        let (p, x, v, dpdt) = (4e6, 1e-3, 0.01, -2e8);
        let vol = v0 + area * x;
        let q_leak = p / r_leak;
        // inflow = compression + swept volume + leakage
        let q_in = (vol / K + cw) * dpdt + area * v + q_leak;
        let vals = [
            ("p", p),
            ("port.p", p),
            ("port.q", q_in),
            ("piston.x", x),
            ("housing.x", 0.0),
            ("s_rel", x),
            ("V", vol),
            ("der(p)", dpdt),
            ("der(piston.x)", v),
            ("q_leak", q_leak),
            ("f", area * p),
            ("piston.f", -area * p),
            ("housing.f", area * p),
        ];
        assert_zero(
            &c.residuals(&vals),
            1e5,
            "(V/K + C)·ṗ = q − A·ẋ − q_leak, force A·p on the piston",
        );
        check_jacobian(&c);
        check_jacobian(
            &Isolated::new(
                &PistonChamber,
                &[("area", area), ("V_dead", v0), ("direction", -1.0)],
            )
            .unwrap(),
        );
    }

    #[test]
    fn seal_sticks_elastically_then_slides_at_its_slip_force() {
        let (k, d, a, fs) = (2e6, 50.0, 1e-5, 300.0);
        let c = Isolated::new(
            &DiaphragmSeal,
            &[("k", k), ("d", d), ("area_eff", a), ("slip_force", fs)],
        )
        .unwrap();
        let (delta, v, p) = (1e-4, 0.003, 2e6);
        let f_grip = k * delta - a * p;
        let f = f_grip + d * v;
        let common = [
            ("piston.x", 0.2e-3),
            ("housing.x", 0.0),
            ("s_rel", 0.2e-3),
            ("der(piston.x)", v),
            ("v_rel", v),
            ("deflection", delta),
            ("port.p", p),
            ("f_grip", f_grip),
            ("f", f),
            ("piston.f", f),
            ("housing.f", -f),
        ];
        // stuck: the lip moves with the piston and the face sweeps A·v
        let mut stuck = common.to_vec();
        stuck.extend([
            ("der(deflection)", v),
            ("v_slip", 0.0),
            ("port.q", a * v),
            ("mode", 0.0),
        ]);
        assert_zero(
            &c.residuals_with_discrete(&stuck, &[("mode", 0.0)]),
            1e3,
            "stuck: der(δ) = v_rel",
        );
        // sliding forward: δ relaxes to (F_s + A·p)/k within t_relax = 1e-5 s
        let rate = ((fs + a * p) / k - delta) / 1e-5;
        let mut slide = common.to_vec();
        slide.extend([
            ("der(deflection)", rate),
            ("v_slip", v - rate),
            ("port.q", a * rate),
            ("mode", 1.0),
        ]);
        assert_zero(
            &c.residuals_with_discrete(&slide, &[("mode", 1.0)]),
            1e3,
            "sliding: the grip is held at the slip force",
        );
        check_jacobian(&c);
    }

    #[test]
    fn accumulator_gas_law_stops_and_capacitance() {
        let (v_tot, p_pre, n) = (2.5e-4, 15e5, 1.4);
        let c = Isolated::new(
            &GasAccumulator,
            &[
                ("V_total", v_tot),
                ("p_precharge", p_pre),
                ("n", n),
                ("R_inlet", 1e9),
            ],
        )
        .unwrap();
        let law = |v_l: f64| (p_pre + P_ATM) * (v_tot / (v_tot - v_l)).powf(n) - P_ATM;
        let v_l = 0.3 * v_tot;
        let (p_g, q) = (law(v_l), 1e-6);
        let vals = [
            ("V_liquid", v_l),
            ("der(V_liquid)", q),
            ("q", q),
            ("port.q", q),
            ("V_gas", v_tot - v_l),
            ("p_gas", p_g),
            ("p_liquid", p_g),
            ("port.p", p_g + 1e9 * q),
            ("p_inlet", p_g + 1e9 * q),
        ];
        assert_zero(
            &c.residuals(&vals),
            1e6,
            "polytropic gas with absolute pressures behind the inlet resistance",
        );
        // small-signal capacitance dV/dp = V_gas/(n·p_abs)
        let h = 1e-9 * v_tot;
        let cap = 2.0 * h / (law(v_l + h) - law(v_l - h));
        let expected = (v_tot - v_l) / (n * (p_g + P_ATM));
        assert!(
            (cap / expected - 1.0).abs() < 1e-6,
            "capacitance {cap} vs V_gas/(n·p_abs) = {expected}"
        );
        // below the precharge the bladder seats: the liquid pressure falls along the stop stiffness
        let k_stop = 1e6 * n * (p_pre + P_ATM) / v_tot;
        let v_neg = -1e-9;
        let p_l = p_pre + k_stop * v_neg;
        let vals = [
            ("V_liquid", v_neg),
            ("V_gas", v_tot),
            ("p_gas", p_pre),
            ("p_liquid", p_l),
            ("port.p", p_l),
            ("p_inlet", p_l),
        ];
        assert_zero(&c.residuals(&vals), 1e6, "empty stop");
        check_jacobian(&c);
        for extra in [
            ("orifice_area", 1e-6),
            ("V_gas_min", 0.2 * v_tot),
            ("stop_stiffness", 1e14),
        ] {
            check_jacobian(
                &Isolated::new(
                    &GasAccumulator,
                    &[("V_total", v_tot), ("p_precharge", p_pre), extra],
                )
                .unwrap(),
            );
        }
        check_jacobian(
            &Isolated::new(
                &GasAccumulator,
                &[
                    ("V_total", v_tot),
                    ("p_precharge", p_pre),
                    ("R_inlet", 1e9),
                    ("orifice_area", 1e-6),
                ],
            )
            .unwrap(),
        );
    }

    #[test]
    fn sensors_read_without_loading_the_circuit() {
        let c = Isolated::new(&PressureSensor, &[]).unwrap();
        assert_zero(
            &c.residuals(&[("port.p", 3e5), ("y", 3e5)]),
            1e5,
            "y = p, no flow drawn",
        );
        let c = Isolated::new(&FlowSensor, &[]).unwrap();
        assert_zero(
            &c.residuals(&[
                ("a.p", 3e5),
                ("b.p", 3e5),
                ("a.q", 1e-5),
                ("b.q", -1e-5),
                ("y", 1e-5),
            ]),
            1e-5,
            "y = q from a to b",
        );
    }
}
