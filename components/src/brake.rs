//! Brake parts the seed models need (pad–disc contact, disc run-out and thickness variation, …).
//!
//! Conventions as in translational and rotational: a flange's `f` / `tau` is
//! the force / torque acting on the component at that flange.

use crate::*;

/// Pad–disc normal contact whose normal force produces the friction torque.
pub struct PadDiscContact;
static PAD_DISC_CONTACT: ComponentSpec = ComponentSpec {
    type_name: "brake.PadDiscContact",
    summary: "Pad–disc contact: one-sided normal spring–damper with a gap (never pulls) and the friction torque μ·R_eff·N on the rotor relative to the support.",
    doc: "Normal direction: with `side = +1` the pad sits on the −x side of the disc face and presses in +x \
          (`side = −1`: the pad is on the +x side). Clearance `s = side·(disc.x − pad.x)` [m], \
          compression `delta = gap − s` [m], `v_c = der(delta)` [m/s]. Normal force [N]: \
          `N = if delta > 0 then max(k·delta + d·v_c, 0) else 0` (both the contact switch and the \
          no-pull bound are relations, hence state events). It pushes pad and disc apart: \
          `pad.f = side·N`, `disc.f = −side·N` (so the pad feels −side·N). \
          Friction: slip speed `w_rel = der(rotor.phi − support.phi)` [rad/s]; friction torque [N·m] \
          `tau = mu·R_eff·N·tanh(w_rel/w_reg)` (the sign of the slip is regularised: a viscous law of \
          slope mu·R_eff·N/w_reg for |w_rel| ≪ w_reg, Coulomb beyond; no exact sticking). It brakes the \
          rotor and loads the support: `rotor.tau = tau`, `support.tau = −tau` (the component's \
          flange torques; the rotor receives −tau). The friction does no work on the normal direction \
          (tangential pad drag is not modelled here). The optional signal output `n` carries N.",
    ports: &[
        port("pad", TRANS, "pad (friction material side), normal direction"),
        port("disc", TRANS, "disc surface, normal direction"),
        port("rotor", ROT, "rotating disc"),
        port("support", ROT, "non-rotating side taking the brake torque (caliper bracket, or ground)"),
        optional_port("n", SIG_OUT, "the normal force N [N] as a signal (e.g. for the pad's abutment friction)"),
    ],
    params: &[
        real("k", Dimension::STIFFNESS, Required, "pad normal contact stiffness"),
        real("d", Dimension::DAMPING, Default(0.0), "pad normal contact damping"),
        real("gap", Dimension::LENGTH, Default(0.0), "clearance at which contact begins"),
        real("mu", Dimension::NONE, Default(0.4), "pad friction coefficient"),
        real("R_eff", Dimension::LENGTH, Required, "effective friction radius").positive(),
        real("w_reg", Dimension::FREQUENCY, Default(0.1), "slip speed of the tanh regularisation of sign(w_rel) [rad/s]"),
        real("side", Dimension::NONE, Default(1.0), "+1: pad on the −x side pressing in +x; −1: pad on the +x side"),
    ],
    vars: &[
        var("delta", Dimension::LENGTH, "compression gap − clearance"),
        var("N", Dimension::FORCE, "normal force (≥ 0)"),
        var("w_rel", Dimension::FREQUENCY, "slip speed rotor − support [rad/s]"),
        var("tau", Dimension::TORQUE, "friction (brake) torque on the rotor, opposing w_rel"),
    ],
};
impl Component for PadDiscContact {
    fn spec(&self) -> &'static ComponentSpec {
        &PAD_DISC_CONTACT
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (delta, n, w_rel, tau) = (s.v("delta"), s.v("N"), s.v("w_rel"), s.v("tau"));
        let side = s.p("side");
        let clearance = side * (s.across("disc") - s.across("pad"));
        s.eq(delta, s.p("gap") - clearance);
        // the compression rate, written on the flange positions so that delta is no state of its own
        let v_c = -(side * s.der(s.across("disc") - s.across("pad")));
        let law = (s.p("k") * delta + s.p("d") * v_c).max(0.0);
        s.eq(n, delta.gt(0.0).select(law, 0.0));
        s.eq(s.through("pad"), side * n);
        s.eq(s.through("disc"), -(side * n));
        let w = s.der(s.across("rotor") - s.across("support"));
        s.eq(w_rel, w);
        s.eq(
            tau,
            s.p("mu") * s.p("R_eff") * n * (w_rel / s.p("w_reg")).tanh(),
        );
        s.eq(s.through("rotor"), tau);
        s.eq(s.through("support"), -tau);
        if s.connected("n") {
            s.eq(s.signal("n"), n);
        }
        Ok(())
    }
}

/// Disc surface position driven by the rotor angle (thickness variation, run-out).
pub struct DiscRunout;
static DISC_RUNOUT: ComponentSpec = ComponentSpec {
    type_name: "brake.DiscRunout",
    summary: "Disc-surface position x = a·sin(order·phi + phase) + offset driven by the rotor angle (DTV and run-out), with the power-consistent reaction torque on the shaft.",
    doc: "`phi = shaft.phi` [rad]; surface position [m] `surface.x = a·sin(order·phi + phase) + offset`. \
          Massless kinematic constraint: the power entering through both flanges is zero, \
          `shaft.tau·w + surface.f·der(surface.x) = 0`, so the reaction torque [N·m] is \
          `shaft.tau = −surface.f·dx/dphi = −surface.f·a·order·cos(order·phi + phase)`. \
          Two opposite disc faces with equal phase give run-out (faces move together); with the \
          phases π apart they give thickness variation (DTV, faces move apart and together).",
    ports: &[port("shaft", ROT, "rotor (its angle drives the surface)"), port("surface", TRANS, "disc face, normal direction")],
    params: &[
        real("a", Dimension::LENGTH, Required, "amplitude of the face displacement"),
        real("order", Dimension::NONE, Default(1.0), "waves per revolution"),
        real("phase", Dimension::NONE, Default(0.0), "phase [rad]"),
        real("offset", Dimension::LENGTH, Default(0.0), "mean face position"),
    ],
    vars: &[],
};
impl Component for DiscRunout {
    fn spec(&self) -> &'static ComponentSpec {
        &DISC_RUNOUT
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (a, order) = (s.p("a"), s.p("order"));
        let arg = order * s.across("shaft") + s.p("phase");
        s.eq(s.across("surface"), a * arg.sin() + s.p("offset"));
        s.eq(
            s.through("shaft"),
            -(s.through("surface") * a * order * arg.cos()),
        );
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// brake.AnnularContact (rotor/stator friction interface over an annulus)
// ---------------------------------------------------------------------------

/// N/m³: the linear coefficient of a contact stress per unit compression.
const STRESS_PER_LENGTH: Dimension = Dimension([-2, 1, -2, 0]);
/// N/m⁴
const STRESS_PER_LENGTH2: Dimension = Dimension([-3, 1, -2, 0]);
/// N/m⁵
const STRESS_PER_LENGTH3: Dimension = Dimension([-4, 1, -2, 0]);

/// Rotor/stator friction interface over an annulus with a cubic contact stress (sinou2006, chevillot).
pub struct AnnularContact;
static ANNULAR_CONTACT: ComponentSpec = ComponentSpec {
    type_name: "brake.AnnularContact",
    summary: "Rotor/stator friction interface over the annulus Ri…Re: cubic contact stress of the local compression and Coulomb friction, integrated in closed form into the normal force, the tilting moments, the brake torque and the tangential friction forces (chevillot Appendix A).",
    doc: "Frame: X is the axle (normal to the friction faces), the stator sits on the −X side of the rotor and \
          the brake pressure pushes it in +X. `theta` is the small rotation about Z (bending in the X–Y plane, \
          paired with a lateral `y`), `psi` the small rotation about Y (X–Z plane, paired with `z`), `phi` the \
          rotation about +X. A face point at radius r and polar angle ϑ (measured about +X from +Z) sits at \
          (y, z) = (−r·sinϑ, r·cosϑ), so small rotations move it axially by r·sinϑ·theta + r·cosϑ·psi and the \
          local compression is sinou2006 eq. (5): \
          `δ(r,ϑ) = d + r·sinϑ·a + r·cosϑ·b`, `d = stator_x − rotor_x − x_contact`, `a = theta_s − theta_r`, \
          `b = psi_s − psi_r` (chevillot eq. A.3 writes −r·cosϑ·b: there theta is about Y, psi about Z and ϑ is measured from Y — the same physics relabelled). \
          Normal stress (sinou eq. 3, chevillot eq. 1): `N = K1·δ + K2·δ² + K3·δ³` [Pa]; tangential stress \
          `T = mu·N` (Coulomb, chevillot eqs. 2–3) along the slip. `contact = \"full\"` (default) assumes permanent full \
          contact, as in both papers (δ > 0 over the whole annulus, i.e. d > Re·√(a²+b²)): the polynomial is \
          not cut at δ = 0 and the integrals have the closed forms below. `contact = \"separating\"` cuts the \
          stress where the faces part (N = 0 for δ ≤ 0): for each of `n_theta` equally spaced angles ϑ_j \
          the compression is linear in r, δ = d + r·s_j with s_j = a·sinϑ_j + b·cosϑ_j, so the touching part of \
          the ray is one interval [r_a, r_b] (found from δ at Ri and Re without branching on the sign of s_j, \
          so no state events arise) over which N·r and N·r² are integrated exactly as polynomials in r; the \
          trapezoid rule in ϑ then sums the rays. It equals the closed forms to round-off in full contact \
          (the integrands are trigonometric polynomials of degree ≤ 4 in ϑ) and is checked against a 2-D \
          quadrature of the cut stress in partial contact; the integrals stay continuously differentiable \
          since the stress vanishes at the edge of the contact patch. \
          Integrals over dA = r·dr·dϑ, with `A_k = π(Re^k − Ri^k)` and `ρ² = a² + b²` (exact for the cubic law; \
          they are chevillot eqs. A.4–A.9 in this frame and are checked against numerical quadrature in the unit tests): \
          normal force `F_N = ∫N dA = K1·A2·d + K2·(A2·d² + A4/4·ρ²) + K3·(A2·d³ + 3A4/4·d·ρ²)`; \
          tilting moments `M_theta = ∫N·r·sinϑ dA = a·B`, `M_psi = ∫N·r·cosϑ dA = b·B`, \
          `B = K1·A4/4 + K2·A4/2·d + K3·(3A4/4·d² + A6/8·ρ²)`; \
          brake torque `T_brake = mu·∫N·r dA = mu·(K1·2A3/3·d + K2·(2A3/3·d² + A5/5·ρ²) + K3·(2A3/3·d³ + 3A5/5·d·ρ²))`; \
          friction force resultants `∫N·sinϑ dA = a·G`, `∫N·cosϑ dA = b·G`, \
          `G = K1·A3/3 + K2·2A3/3·d + K3·(A3·d² + 3A5/20·ρ²)`. \
          The normal part derives from the potential U = ∫Φ(δ) dA (Φ' = N), so the generalized forces on the \
          bodies are −∂U/∂q: the stator is pushed in −X by F_N and tilted back by −M_theta, −M_psi, the rotor the \
          opposite (pressing pushes the bodies apart, a relative tilt is restored). Through variables are the \
          reactions on the component: `stator_x.f = F_N`, `rotor_x.f = −F_N`, `stator_theta.tau = M_theta`, \
          `rotor_theta.tau = −M_theta`, `stator_psi.tau = M_psi`, `rotor_psi.tau = −M_psi`. \
          Friction: slip speed of the rotor relative to the stator about +X, `w_rel = w_r − w_s` with \
          `w_r = der(rotor_phi)` when that port is connected, else the prescribed spin `w_rotor` (the wheel \
          turning at a constant speed, sinou's whirl model), and `w_s = der(stator_phi)` when connected, else 0; \
          `σ = tanh(w_rel/w_reg)` regularises sign(w_rel). The traction on the stator is σ·mu·N along the \
          circumferential direction e_ϑ = (−cosϑ, −sinϑ) (the rotor drags it along), on the rotor the opposite: \
          torque on the stator about +X `tau = σ·T_brake` (`stator_phi.tau = −tau`, `rotor_phi.tau = tau`: the \
          rotor is braked), tangential force on the stator `F_y = −σ·mu·b·G`, `F_z = −σ·mu·a·G` \
          (`stator_y.f = −F_y`, `stator_z.f = −F_z`, `rotor_y.f = F_y`, `rotor_z.f = F_z`). These tangential \
          resultants vanish for parallel faces; a relative tilt shifts the normal stress to one half of the \
          annulus (sinou §3.1, its Fig. 9) and the friction of that half no longer cancels — the whirl coupling. \
          Optional ports left unconnected receive nothing. `mu` is the effective coefficient of the \
          equivalent single interface, mu_eq = 2·N_rotor·μ for a stack of N_rotor rotors (chevillot §2.2.3).",
    ports: &[
        port("stator_x", TRANS, "stator axial position (X)"),
        port("stator_theta", ROT, "stator rotation about Z"),
        port("stator_psi", ROT, "stator rotation about Y"),
        port("rotor_x", TRANS, "rotor axial position (X)"),
        port("rotor_theta", ROT, "rotor rotation about Z"),
        port("rotor_psi", ROT, "rotor rotation about Y"),
        optional_port("stator_y", TRANS, "stator lateral position (Y): receives the friction force F_y"),
        optional_port("stator_z", TRANS, "stator lateral position (Z): receives the friction force F_z"),
        optional_port("rotor_y", TRANS, "rotor lateral position (Y): receives −F_y"),
        optional_port("rotor_z", TRANS, "rotor lateral position (Z): receives −F_z"),
        optional_port("stator_phi", ROT, "stator rotation about X (torque tube / piston housing): receives the brake torque"),
        optional_port("rotor_phi", ROT, "rotor spin about X (else it spins at w_rotor): braked by the friction torque"),
    ],
    params: &[
        real("Ri", Dimension::LENGTH, Required, "inner radius of the rubbing annulus").non_negative(),
        real("Re", Dimension::LENGTH, Required, "outer radius of the rubbing annulus").positive(),
        real("K1", STRESS_PER_LENGTH, Required, "linear coefficient of the contact stress [N/m³]"),
        real("K2", STRESS_PER_LENGTH2, Default(0.0), "quadratic coefficient of the contact stress [N/m⁴]"),
        real("K3", STRESS_PER_LENGTH3, Default(0.0), "cubic coefficient of the contact stress [N/m⁵]"),
        real("mu", Dimension::NONE, Default(0.0), "effective friction coefficient of the interface (2·N_rotor·μ for a stack)"),
        real("x_contact", Dimension::LENGTH, Default(0.0), "stator_x − rotor_x at which the faces touch (zero stress)"),
        real("w_rotor", Dimension::FREQUENCY, Optional, "prescribed rotor spin about +X [rad/s] when rotor_phi is unconnected (required then)"),
        real("w_reg", Dimension::FREQUENCY, Default(0.1), "slip speed of the tanh regularisation of sign(w_rel) [rad/s]"),
        ParamSpec {
            name: "contact",
            kind: ParamKind::Choice(&["full", "separating"]),
            dim: Dimension::NONE,
            default: DefaultValue::Text("full"),
            doc: "`full`: permanent contact, closed forms (chevillot App. A); `separating`: the stress is cut where the faces part",
            bounds: Bounds::ANY,
        },
        real("n_theta", Dimension::NONE, Default(32.0), "angles of the ϑ quadrature of the `separating` law (an integer, 8…512; fixed when the model is flattened, `--set` and sweeps of it are refused)"),
    ],
    vars: &[
        var("d", Dimension::LENGTH, "mean compression stator_x − rotor_x − x_contact"),
        var("F_N", Dimension::FORCE, "normal force ∫N dA (pushes the stator to −X, the rotor to +X)"),
        var("M_theta", Dimension::TORQUE, "∫N·r·sinϑ dA: restoring moment on the stator's theta is −M_theta"),
        var("M_psi", Dimension::TORQUE, "∫N·r·cosϑ dA: restoring moment on the stator's psi is −M_psi"),
        var("T_brake", Dimension::TORQUE, "brake torque magnitude mu·∫N·r dA"),
        var("w_rel", Dimension::FREQUENCY, "slip speed rotor − stator about +X [rad/s]"),
        var("tau", Dimension::TORQUE, "friction torque on the stator about +X (σ·T_brake)"),
        var("F_y", Dimension::FORCE, "tangential friction force on the stator along Y"),
        var("F_z", Dimension::FORCE, "tangential friction force on the stator along Z"),
    ],
};
impl Component for AnnularContact {
    fn spec(&self) -> &'static ComponentSpec {
        &ANNULAR_CONTACT
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (ri, re) = (s.p("Ri"), s.p("Re"));
        let (k1, k2, k3, mu) = (s.p("K1"), s.p("K2"), s.p("K3"), s.p("mu"));
        let d = s.v("d");
        s.eq(
            d,
            s.across("stator_x") - s.across("rotor_x") - s.p("x_contact"),
        );
        let a = s.across("stator_theta") - s.across("rotor_theta");
        let b = s.across("stator_psi") - s.across("rotor_psi");
        let law = StressLaw { ri, re, k1, k2, k3 };
        let ints = match s.text("contact") {
            "full" => law.full_contact(d, a, b),
            "separating" => {
                let n = s.p("n_theta");
                let n = s
                    .value(n)
                    .filter(|n| n.fract() == 0.0 && (8.0..=512.0).contains(n))
                    .ok_or_else(|| {
                        s.bad_param(
                            "n_theta",
                            "a whole number from 8 to 512, known when the model is flattened",
                        )
                    })?;
                law.separating(s, d, a, b, n as usize)
            }
            other => {
                return Err(s.bad_param("contact", format!("`full` or `separating`, got `{other}`")))
            }
        };
        let (fn_, m_th, m_ps) = (s.v("F_N"), s.v("M_theta"), s.v("M_psi"));
        s.eq(fn_, ints.force);
        s.eq(m_th, ints.moment_theta);
        s.eq(m_ps, ints.moment_psi);
        s.eq(s.through("stator_x"), fn_);
        s.eq(s.through("rotor_x"), -fn_);
        s.eq(s.through("stator_theta"), m_th);
        s.eq(s.through("rotor_theta"), -m_th);
        s.eq(s.through("stator_psi"), m_ps);
        s.eq(s.through("rotor_psi"), -m_ps);

        // friction: slip direction of the rotor relative to the stator
        let w_r = if s.connected("rotor_phi") {
            s.der(s.across("rotor_phi"))
        } else {
            s.p_opt("w_rotor").ok_or_else(|| {
                s.bad_param(
                    "w_rotor",
                    "the rotor spin [rad/s] (rotor_phi is unconnected), or connect rotor_phi",
                )
            })?
        };
        let w_s = if s.connected("stator_phi") {
            s.der(s.across("stator_phi"))
        } else {
            s.num(0.0)
        };
        let (w_rel, t_brake, tau) = (s.v("w_rel"), s.v("T_brake"), s.v("tau"));
        s.eq(w_rel, w_r - w_s);
        let sigma = (w_rel / s.p("w_reg")).tanh();
        s.eq(t_brake, mu * ints.torque);
        s.eq(tau, sigma * t_brake);
        let (f_y, f_z) = (s.v("F_y"), s.v("F_z"));
        s.eq(f_y, -(sigma * mu * ints.n_cos));
        s.eq(f_z, -(sigma * mu * ints.n_sin));
        if s.connected("stator_phi") {
            s.eq(s.through("stator_phi"), -tau);
        }
        if s.connected("rotor_phi") {
            s.eq(s.through("rotor_phi"), tau);
        }
        for (port, force) in [
            ("stator_y", -f_y),
            ("stator_z", -f_z),
            ("rotor_y", f_y),
            ("rotor_z", f_z),
        ] {
            if s.connected(port) {
                s.eq(s.through(port), force);
            }
        }
        Ok(())
    }
}

/// The cubic stress law of [`AnnularContact`] over the annulus Ri…Re.
struct StressLaw<'a> {
    ri: Ex<'a>,
    re: Ex<'a>,
    k1: Ex<'a>,
    k2: Ex<'a>,
    k3: Ex<'a>,
}

/// The stress integrals over the annulus: `∫N dA`, `∫N·r·sinϑ dA`, `∫N·r·cosϑ dA`,
/// `∫N·r dA`, `∫N·sinϑ dA`, `∫N·cosϑ dA`.
struct StressIntegrals<'a> {
    force: Ex<'a>,
    moment_theta: Ex<'a>,
    moment_psi: Ex<'a>,
    torque: Ex<'a>,
    n_sin: Ex<'a>,
    n_cos: Ex<'a>,
}

impl<'a> StressLaw<'a> {
    /// Closed forms for permanent full contact (chevillot eqs. A.4–A.9 in this frame).
    fn full_contact(&self, d: Ex<'a>, a: Ex<'a>, b: Ex<'a>) -> StressIntegrals<'a> {
        let (ri, re, k1, k2, k3) = (self.ri, self.re, self.k1, self.k2, self.k3);
        // A_k = π(Re^k − Ri^k)
        let area = |k: f64| std::f64::consts::PI * (re.powf(k) - ri.powf(k));
        let (a2, a3, a4, a5, a6) = (area(2.0), area(3.0), area(4.0), area(5.0), area(6.0));
        let rho2 = a * a + b * b;
        let force = k1 * a2 * d
            + k2 * (a2 * d * d + a4 / 4.0 * rho2)
            + k3 * (a2 * d * d * d + 3.0 * a4 / 4.0 * d * rho2);
        let tilt =
            k1 * a4 / 4.0 + k2 * a4 / 2.0 * d + k3 * (3.0 * a4 / 4.0 * d * d + a6 / 8.0 * rho2);
        let torque = k1 * (2.0 * a3 / 3.0) * d
            + k2 * (2.0 * a3 / 3.0 * d * d + a5 / 5.0 * rho2)
            + k3 * (2.0 * a3 / 3.0 * d * d * d + 3.0 * a5 / 5.0 * d * rho2);
        let lateral =
            k1 * a3 / 3.0 + k2 * (2.0 * a3 / 3.0) * d + k3 * (a3 * d * d + 3.0 * a5 / 20.0 * rho2);
        StressIntegrals {
            force,
            moment_theta: a * tilt,
            moment_psi: b * tilt,
            torque,
            n_sin: a * lateral,
            n_cos: b * lateral,
        }
    }

    /// The stress cut at δ = 0: exact in r along each of `n` rays ϑ_j = 2πj/n, trapezoid in ϑ.
    ///
    /// Along a ray δ = d + r·s is linear in r, so `{δ > 0} ∩ [Ri, Re]` is one interval. With
    /// u = δ(Ri), v = δ(Re), its ends as fractions of Re − Ri are
    /// `t_a = min(1, max(0, −u) / max(v − u, ε))` and `t_b = 1 − min(1, max(0, −v) / max(u − v, ε))`
    /// (t_a = 0 when u > 0, the crossing u/(u − v) when only v > 0, 1 when neither; likewise t_b),
    /// written with min/max only, which are not state events. On it N(d + r·s)·r^m is a
    /// polynomial in r, integrated exactly.
    fn separating(
        &self,
        s: &Scope<'a>,
        d: Ex<'a>,
        a: Ex<'a>,
        b: Ex<'a>,
        n: usize,
    ) -> StressIntegrals<'a> {
        let (ri, re, k1, k2, k3) = (self.ri, self.re, self.k1, self.k2, self.k3);
        let zero = s.num(0.0);
        let one = s.num(1.0);
        // a length far below any compression, so that max(·, ε) only guards 0/0; ε² must not
        // underflow, or the derivative of the quotient at a parallel contact would be 0/0
        let eps = s.num(1e-150);
        let w = 2.0 * std::f64::consts::PI / n as f64;
        // N(d + r·s) = c0 + c1·r + c2·r² + c3·r³
        let c0 = d * (k1 + d * (k2 + d * k3));
        let c1_per_s = k1 + d * (2.0 * k2 + 3.0 * d * k3);
        let c2_per_s2 = k2 + 3.0 * d * k3;
        let mut sums = [zero; 6];
        for j in 0..n {
            let th = w * j as f64;
            let (sn, cs) = (th.sin(), th.cos());
            let slope = a * sn + b * cs;
            let (u, v) = (d + ri * slope, d + re * slope);
            let t_a = ((-u).max(zero) / (v - u).max(eps)).min(one);
            let t_b = one - ((-v).max(zero) / (u - v).max(eps)).min(one);
            let t_b = t_b.max(t_a);
            let (r_a, r_b) = (ri + (re - ri) * t_a, ri + (re - ri) * t_b);
            let c = [
                c0,
                slope * c1_per_s,
                slope * slope * c2_per_s2,
                slope * slope * slope * k3,
            ];
            // ∫ r^p dr over [r_a, r_b] for p = 1…5
            let mut pa = r_a;
            let mut pb = r_b;
            let mut moments = Vec::with_capacity(5);
            for p in 1..=5 {
                pa = pa * r_a;
                pb = pb * r_b;
                moments.push((pb - pa) / (p + 1) as f64);
            }
            // I1 = ∫N·r dr, I2 = ∫N·r² dr
            let i1 = c[0] * moments[0] + c[1] * moments[1] + c[2] * moments[2] + c[3] * moments[3];
            let i2 = c[0] * moments[1] + c[1] * moments[2] + c[2] * moments[3] + c[3] * moments[4];
            let (wi1, wi2) = (w * i1, w * i2);
            sums[0] = sums[0] + wi1;
            sums[1] = sums[1] + sn * wi2;
            sums[2] = sums[2] + cs * wi2;
            sums[3] = sums[3] + wi2;
            sums[4] = sums[4] + sn * wi1;
            sums[5] = sums[5] + cs * wi1;
        }
        let [force, moment_theta, moment_psi, torque, n_sin, n_cos] = sums;
        StressIntegrals {
            force,
            moment_theta,
            moment_psi,
            torque,
            n_sin,
            n_cos,
        }
    }
}

// ---------------------------------------------------------------------------
// brake.BrakeRod (torque take-out rod with an offset angle, sinou2006 eqs. 14–15)
// ---------------------------------------------------------------------------

/// Torque take-out rod attached to the piston housing with an offset angle α.
pub struct BrakeRod;
static BRAKE_ROD: ComponentSpec = ComponentSpec {
    type_name: "brake.BrakeRod",
    summary: "Torque take-out rod between the piston housing and the (fixed) landing gear, inclined by the offset angle α out of the disc plane: it reacts the brake torque and, for α ≠ 0, couples the housing torsion with its axial motion (sinou2006 eqs. 14–15).",
    doc: "Frame of brake.AnnularContact: X the axle, `theta` about Z, `psi` about Y, `phi` about +X. The rod \
          lug P sits at the distance R_e from the axle and is offset axially by d_e from the housing's \
          reference plane, P = (−d_e, −R_e, 0); the rod leaves P along the tangent −Z tilted by α towards +X, \
          its far end fixed on the landing gear. Small housing motions move P by \
          `u_X = x + R_e·theta` (axial) and `u_T = R_e·phi − d_e·psi` (along the rod's in-plane direction), \
          which is how the signs of sinou eq. 15 (OCR-garbled in the seed) are reconstructed: \
          its F_X = K_rod(R_e·φ_s + x_s + R_e·θ_s)·sinα is K_rod·sinα·(u_T + u_X), and its tangential \
          K_rod·(R_e·φ_s − d_e·ψ_s)·cosα is K_rod·cosα·u_T. Two laws (`law`): \
          `rod` (default) — a two-force member of axial stiffness K_rod: elongation \
          `s = sinα·u_X + cosα·u_T`, tension `K_rod·s`, force components on the housing \
          `−(F_X, F_T)` with `F_X = K_rod·s·sinα`, `F_T = K_rod·s·cosα`; it is conservative (stiffness \
          K_rod·g·gᵀ, g = ∂s/∂q, symmetric for every α). \
          `sinou` — the paper's eq. 15 as printed: each component is projected once, \
          `F_X = K_rod·sinα·(u_T + u_X)`, `F_T = K_rod·cosα·u_T`; its stiffness in (u_X, u_T), \
          K_rod·[[sinα, sinα], [0, cosα]], is non-symmetric for α ≠ 0: housing torsion loads the stack \
          axially (∂F_X/∂phi = K_rod·R_e·sinα) but the axial motion puts no torque on the housing — a \
          circulatory (sprag-slip) coupling that can destabilise by itself; at α = 0 both laws reduce to the \
          symmetric tangential spring K_rod·R_e²·phi. (The paper's third component, K_rod(R_e·φ_s − \
          d_e·θ_s)·cosα along Y, has no place in a single rod and is left out.) \
          The loads act at P: through variables (reactions on the component) `housing_x.f = F_X`, \
          `housing_theta.tau = R_e·F_X`, `housing_psi.tau = −d_e·F_T`, `housing_phi.tau = R_e·F_T`. \
          The rod takes the stator's brake torque: a drag torque τ on the housing about +X settles at \
          phi = τ/(K_rod·R_e²·cos²α) for the `rod` law.",
    ports: &[
        port("housing_x", TRANS, "piston housing / stator axial position (X)"),
        port("housing_theta", ROT, "housing rotation about Z"),
        port("housing_psi", ROT, "housing rotation about Y"),
        port("housing_phi", ROT, "housing torsion about the axle (X)"),
    ],
    params: &[
        real("K_rod", Dimension::STIFFNESS, Required, "axial stiffness of the rod"),
        real("alpha", Dimension::NONE, Default(0.0), "offset angle of the rod out of the disc plane [rad]"),
        real("R_e", Dimension::LENGTH, Required, "distance from the axle to the rod axis").positive(),
        real("d_e", Dimension::LENGTH, Default(0.0), "axial (lateral) offset of the rod lug from the housing plane"),
        ParamSpec {
            name: "law",
            kind: ParamKind::Choice(&["rod", "sinou"]),
            dim: Dimension::NONE,
            default: DefaultValue::Text("rod"),
            doc: "`rod`: conservative two-force member; `sinou`: eq. 15 as printed (non-symmetric for α ≠ 0)",
            bounds: Bounds::ANY,
        },
    ],
    vars: &[
        var("u_X", Dimension::LENGTH, "axial displacement of the lug x + R_e·theta"),
        var("u_T", Dimension::LENGTH, "displacement of the lug along the rod's in-plane direction R_e·phi − d_e·psi"),
        var("F_X", Dimension::FORCE, "axial component of the rod load (the housing feels −F_X)"),
        var("F_T", Dimension::FORCE, "in-plane component of the rod load (the housing feels −F_T)"),
    ],
};
impl Component for BrakeRod {
    fn spec(&self) -> &'static ComponentSpec {
        &BRAKE_ROD
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (k, alpha, r_e, d_e) = (s.p("K_rod"), s.p("alpha"), s.p("R_e"), s.p("d_e"));
        let (u_x, u_t, f_x, f_t) = (s.v("u_X"), s.v("u_T"), s.v("F_X"), s.v("F_T"));
        s.eq(u_x, s.across("housing_x") + r_e * s.across("housing_theta"));
        s.eq(
            u_t,
            r_e * s.across("housing_phi") - d_e * s.across("housing_psi"),
        );
        let (sa, ca) = (alpha.sin(), alpha.cos());
        match s.text("law") {
            "rod" => {
                let tension = k * (sa * u_x + ca * u_t);
                s.eq(f_x, tension * sa);
                s.eq(f_t, tension * ca);
            }
            "sinou" => {
                s.eq(f_x, k * sa * (u_t + u_x));
                s.eq(f_t, k * ca * u_t);
            }
            other => {
                return Err(s.bad_param("law", format!("`rod` or `sinou`, got `{other}`")));
            }
        }
        s.eq(s.through("housing_x"), f_x);
        s.eq(s.through("housing_theta"), r_e * f_x);
        s.eq(s.through("housing_psi"), -(d_e * f_t));
        s.eq(s.through("housing_phi"), r_e * f_t);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{check_jacobian, Isolated};

    fn contact() -> Isolated {
        let p = [
            ("k", 1e8),
            ("d", 2e3),
            ("gap", 1e-5),
            ("mu", 0.4),
            ("R_eff", 0.12),
            ("w_reg", 0.1),
            ("side", 1.0),
        ];
        Isolated::new(&PadDiscContact, &p).unwrap()
    }

    #[test]
    fn pressed_pad_gives_normal_force_and_brake_torque() {
        let c = contact();
        // pad 40 µm beyond the disc face (side +1): clearance disc − pad = −40 µm,
        // delta = gap − clearance = 50 µm, closing at 1 mm/s: N = 1e8·5e-5 + 2e3·1e-3 = 5002 N
        let n = 5002.0;
        let tau = 0.4 * 0.12 * n * (100.0f64 / 0.1).tanh();
        let r = c.residuals(&[
            ("pad.x", 4e-5),
            ("disc.x", 0.0),
            ("der(pad.x)", 1e-3),
            ("delta", 5e-5),
            ("N", n),
            ("pad.f", n),
            ("disc.f", -n),
            ("der(rotor.phi)", 100.0),
            ("w_rel", 100.0),
            ("tau", tau),
            ("rotor.tau", tau),
            ("support.tau", -tau),
            ("n", n),
        ]);
        assert!(
            r.iter().all(|v| v.abs() < 1e-9),
            "a pressed pad: N = k·delta + d·v, torque μ·R·N, and the output n carries N: {r:?}"
        );
        check_jacobian(&c);
    }

    #[test]
    fn contact_never_pulls_and_is_free_in_the_gap() {
        let c = contact();
        // compressed 5 µm but separating at 1 m/s: k·delta + d·v < 0, bounded to 0
        let r = c.residuals(&[
            ("pad.x", -5e-6),
            ("der(pad.x)", -1.0),
            ("delta", 5e-6),
            ("w_rel", 50.0),
            ("der(rotor.phi)", 50.0),
        ]);
        assert!(
            r.iter().all(|v| v.abs() < 1e-12),
            "a separating pad exerts no pull and no torque: {r:?}"
        );
        // 20 µm from the face with a 10 µm gap: open, no force and no torque even when closing
        let r = c.residuals(&[
            ("pad.x", -2e-5),
            ("delta", -1e-5),
            ("der(pad.x)", 1.0),
            ("w_rel", 50.0),
            ("der(rotor.phi)", 50.0),
        ]);
        assert!(
            r.iter().all(|v| v.abs() < 1e-12),
            "open gap: N = 0 and tau = 0: {r:?}"
        );
    }

    #[test]
    fn outer_pad_side_reverses_the_normal_direction() {
        let p = [("k", 1e8), ("R_eff", 0.1), ("side", -1.0)];
        let c = Isolated::new(&PadDiscContact, &p).unwrap();
        // pad on the +x side pushed 10 µm into the face at x = 0: N = 1000 N pushes the pad to +x
        let r = c.residuals(&[
            ("pad.x", -1e-5),
            ("delta", 1e-5),
            ("N", 1000.0),
            ("pad.f", -1000.0),
            ("disc.f", 1000.0),
            ("n", 1000.0),
        ]);
        assert!(
            r.iter().all(|v| v.abs() < 1e-9),
            "outer pad: force on the pad is +N·x̂: {r:?}"
        );
        check_jacobian(&c);
    }

    #[test]
    fn runout_position_and_power_consistent_torque() {
        let c = Isolated::new(
            &DiscRunout,
            &[
                ("a", 2e-5),
                ("order", 2.0),
                ("phase", 0.3),
                ("offset", 1e-3),
            ],
        )
        .unwrap();
        let (phi, f) = (0.7, 3000.0);
        let arg = 2.0 * phi + 0.3;
        let x = 2e-5 * f64::sin(arg) + 1e-3;
        let tau = -f * 2e-5 * 2.0 * f64::cos(arg);
        let r = c.residuals(&[
            ("shaft.phi", phi),
            ("surface.x", x),
            ("surface.f", f),
            ("shaft.tau", tau),
        ]);
        assert!(
            r.iter().all(|v| v.abs() < 1e-12),
            "x = a·sin(order·phi + phase) + offset, tau = −f·dx/dphi: {r:?}"
        );
        // zero net power: tau·w + f·dx/dt = 0 for any w
        let w = 157.0;
        let dxdt = 2e-5 * 2.0 * f64::cos(arg) * w;
        assert!((tau * w + f * dxdt).abs() < 1e-9);
        check_jacobian(&c);
    }
}

#[cfg(test)]
mod annular_contact_tests {
    use super::*;
    use crate::testing::{check_jacobian, Isolated};
    use std::f64::consts::PI;

    // residual rows of AnnularContact, in the order its `equations` writes them
    const ROW_F_N: usize = 1;
    const ROW_M_THETA: usize = 2;
    const ROW_M_PSI: usize = 3;
    const ROW_T_BRAKE: usize = 11;
    const ROW_F_Y: usize = 13;
    const ROW_F_Z: usize = 14;

    /// Gauss–Legendre nodes and weights on [−1, 1] (Newton on P_n, Golub-free textbook recurrence).
    fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
        (0..n)
            .map(|i| {
                let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
                let mut dp = 0.0;
                for _ in 0..100 {
                    let (mut p0, mut p1) = (1.0, x);
                    for k in 2..=n {
                        let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                        p0 = p1;
                        p1 = p2;
                    }
                    dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                    let dx = p1 / dp;
                    x -= dx;
                    if dx.abs() < 1e-16 {
                        break;
                    }
                }
                (x, 2.0 / ((1.0 - x * x) * dp * dp))
            })
            .collect()
    }

    struct Law {
        ri: f64,
        re: f64,
        k: [f64; 3],
        mu: f64,
    }
    impl Law {
        fn stress(&self, delta: f64) -> f64 {
            delta * (self.k[0] + delta * (self.k[1] + delta * self.k[2]))
        }
        fn energy_density(&self, delta: f64) -> f64 {
            delta * delta * (self.k[0] / 2.0 + delta * (self.k[1] / 3.0 + delta * self.k[2] / 4.0))
        }
        /// ∫∫ f(r, ϑ) r dr dϑ over the annulus: Gauss–Legendre (8 points, exact to degree 15) in r
        /// × trapezoid (64 points, exact for trigonometric polynomials of degree < 64) in ϑ;
        /// returns (∫f, ∫|f|).
        fn integrate(&self, f: impl Fn(f64, f64) -> f64) -> (f64, f64) {
            let gl = gauss_legendre(8);
            let m = 64;
            let (half, mid) = ((self.re - self.ri) / 2.0, (self.re + self.ri) / 2.0);
            let (mut sum, mut abs) = (0.0, 0.0);
            for &(x, w) in &gl {
                let r = mid + half * x;
                for j in 0..m {
                    let th = 2.0 * PI * j as f64 / m as f64;
                    let v = f(r, th) * r * w * half * 2.0 * PI / m as f64;
                    sum += v;
                    abs += v.abs();
                }
            }
            (sum, abs)
        }
    }

    /// The contact with law `l` and the default `contact = "full"`.
    fn component(l: &Law) -> Isolated {
        with_law(l, "full", 32.0)
    }

    fn with_law(l: &Law, contact: &str, n_theta: f64) -> Isolated {
        Isolated::with_text(
            &AnnularContact,
            &[
                ("Ri", l.ri),
                ("Re", l.re),
                ("K1", l.k[0]),
                ("K2", l.k[1]),
                ("K3", l.k[2]),
                ("mu", l.mu),
                ("w_reg", 0.1),
                ("n_theta", n_theta),
            ],
            &[("contact", contact)],
        )
        .unwrap()
    }

    /// A reproducible pseudo-random sequence in [0, 1).
    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn closed_forms_equal_quadrature_of_the_stress_integrals() {
        let mut seed = 7u64;
        for _ in 0..25 {
            let ri = 0.05 + 0.15 * lcg(&mut seed);
            let re = ri + 0.02 + 0.2 * lcg(&mut seed);
            // coefficients such that every power of δ ≈ 1 mm contributes
            let k1 = 1e9 * (0.2 + lcg(&mut seed));
            let l = Law {
                ri,
                re,
                k: [
                    k1,
                    k1 / 1e-3 * (lcg(&mut seed) - 0.3),
                    k1 / 1e-6 * lcg(&mut seed),
                ],
                mu: 0.2 + lcg(&mut seed),
            };
            let c = component(&l);
            let q = |seed: &mut u64, s: f64| s * (2.0 * lcg(seed) - 1.0);
            let (xs, xr) = (q(&mut seed, 1e-3), q(&mut seed, 1e-3));
            let (ts, tr, ps, pr) = (
                q(&mut seed, 4e-3),
                q(&mut seed, 4e-3),
                q(&mut seed, 4e-3),
                q(&mut seed, 4e-3),
            );
            let (w_s, w_r) = (q(&mut seed, 1.0), 50.0 * q(&mut seed, 1.0));
            let sigma = ((w_r - w_s) / 0.1).tanh();
            // the physics as defined: local compression, stress, traction on the stator along e_ϑ
            let delta =
                |r: f64, th: f64| (xs - xr) + r * th.sin() * (ts - tr) + r * th.cos() * (ps - pr);
            let n = |r: f64, th: f64| l.stress(delta(r, th));
            let f_n = l.integrate(n);
            let m_theta = l.integrate(|r, th| n(r, th) * r * th.sin());
            let m_psi = l.integrate(|r, th| n(r, th) * r * th.cos());
            let t_brake = l.integrate(|r, th| l.mu * n(r, th) * r);
            // traction σ·μ·N·e_ϑ with e_ϑ = (−cosϑ, −sinϑ) at (y, z) = (−r sinϑ, r cosϑ)
            let f_y = l.integrate(|r, th| sigma * l.mu * n(r, th) * -th.cos());
            let f_z = l.integrate(|r, th| sigma * l.mu * n(r, th) * -th.sin());
            // torque about +X of that traction: y·t_z − z·t_y
            let tau = l.integrate(|r, th| {
                let (y, z) = (-r * th.sin(), r * th.cos());
                let (ty, tz) = (-th.cos(), -th.sin());
                sigma * l.mu * n(r, th) * (y * tz - z * ty)
            });
            let vals = [
                ("stator_x.x", xs),
                ("rotor_x.x", xr),
                ("stator_theta.phi", ts),
                ("rotor_theta.phi", tr),
                ("stator_psi.phi", ps),
                ("rotor_psi.phi", pr),
                ("der(stator_phi.phi)", w_s),
                ("der(rotor_phi.phi)", w_r),
                ("d", xs - xr),
                ("w_rel", w_r - w_s),
                ("F_N", f_n.0),
                ("M_theta", m_theta.0),
                ("M_psi", m_psi.0),
                ("T_brake", t_brake.0),
                ("tau", tau.0),
                ("F_y", f_y.0),
                ("F_z", f_z.0),
                ("stator_x.f", f_n.0),
                ("rotor_x.f", -f_n.0),
                ("stator_theta.tau", m_theta.0),
                ("rotor_theta.tau", -m_theta.0),
                ("stator_psi.tau", m_psi.0),
                ("rotor_psi.tau", -m_psi.0),
                ("stator_phi.tau", -tau.0),
                ("rotor_phi.tau", tau.0),
                ("stator_y.f", -f_y.0),
                ("stator_z.f", -f_z.0),
                ("rotor_y.f", f_y.0),
                ("rotor_z.f", f_z.0),
            ];
            let r = c.residuals(&vals);
            for (row, (name, quad)) in [
                (ROW_F_N, ("F_N", f_n)),
                (ROW_M_THETA, ("M_theta", m_theta)),
                (ROW_M_PSI, ("M_psi", m_psi)),
                (ROW_T_BRAKE, ("T_brake", t_brake)),
                (ROW_F_Y, ("F_y", f_y)),
                (ROW_F_Z, ("F_z", f_z)),
            ] {
                assert!(
                    r[row].abs() <= 1e-10 * quad.1,
                    "{name}: closed form differs from quadrature {} by {} (scale ∫|·| = {})",
                    quad.0,
                    r[row],
                    quad.1
                );
            }
            // every other row (the reactions, tau = σ·T_brake against the traction's own torque)
            let scale = [f_n, m_theta, m_psi, t_brake, tau, f_y, f_z]
                .iter()
                .fold(0.0f64, |m, q| m.max(q.1));
            assert!(
                r.iter().all(|v| v.abs() <= 1e-10 * scale),
                "reactions and the friction torque equal the quadrature of r × traction: {r:?}"
            );
        }
    }

    /// ∫∫ f r dr dϑ with `panels` Gauss–Legendre panels (8 points each) in r and `m` trapezoid
    /// points in ϑ: fine enough for the kink of the cut stress at the edge of the contact patch.
    fn integrate_fine(l: &Law, panels: usize, m: usize, f: impl Fn(f64, f64) -> f64) -> (f64, f64) {
        let gl = gauss_legendre(8);
        let h = (l.re - l.ri) / panels as f64;
        let (mut sum, mut abs) = (0.0, 0.0);
        for k in 0..panels {
            let mid = l.ri + h * (k as f64 + 0.5);
            for &(x, w) in &gl {
                let r = mid + h / 2.0 * x;
                for j in 0..m {
                    let th = 2.0 * PI * j as f64 / m as f64;
                    let v = f(r, th) * r * w * h / 2.0 * 2.0 * PI / m as f64;
                    sum += v;
                    abs += v.abs();
                }
            }
        }
        (sum, abs)
    }

    fn separating(l: &Law, n_theta: f64) -> Isolated {
        with_law(l, "separating", n_theta)
    }

    /// The six stress-integral rows of `c` at the contact state (d, a, b) with the slip
    /// w_rel = 50 rad/s (σ = 1), against the given integrals (F_N, M_theta, M_psi, ∫N·r, ∫N·sinϑ,
    /// ∫N·cosϑ): the residuals of rows F_N, M_theta, M_psi, T_brake, F_y, F_z.
    fn integral_rows(c: &Isolated, l: &Law, (d, a, b): (f64, f64, f64), q: [f64; 6]) -> [f64; 6] {
        let sigma = (50.0f64 / 0.1).tanh();
        let vals = [
            ("stator_x.x", d),
            ("rotor_x.x", 0.0),
            ("stator_theta.phi", a),
            ("rotor_theta.phi", 0.0),
            ("stator_psi.phi", b),
            ("rotor_psi.phi", 0.0),
            ("der(stator_phi.phi)", 0.0),
            ("der(rotor_phi.phi)", 50.0),
            ("d", d),
            ("w_rel", 50.0),
            ("F_N", q[0]),
            ("M_theta", q[1]),
            ("M_psi", q[2]),
            ("T_brake", l.mu * q[3]),
            ("F_y", -sigma * l.mu * q[5]),
            ("F_z", -sigma * l.mu * q[4]),
        ];
        let r = c.residuals(&vals);
        [
            r[ROW_F_N],
            r[ROW_M_THETA],
            r[ROW_M_PSI],
            r[ROW_T_BRAKE],
            r[ROW_F_Y],
            r[ROW_F_Z],
        ]
    }

    fn random_law(seed: &mut u64) -> Law {
        let ri = 0.05 + 0.15 * lcg(seed);
        let re = ri + 0.02 + 0.2 * lcg(seed);
        let k1 = 1e9 * (0.2 + lcg(seed));
        Law {
            ri,
            re,
            k: [k1, k1 / 1e-3 * lcg(seed), k1 / 1e-6 * lcg(seed)],
            mu: 0.2 + lcg(seed),
        }
    }

    #[test]
    fn separating_law_equals_the_closed_forms_in_full_contact() {
        // in full contact the rays' integrands are trigonometric polynomials of degree ≤ 4 in ϑ,
        // which the trapezoid rule with ≥ 5 points integrates exactly
        let mut seed = 11u64;
        for _ in 0..25 {
            let l = random_law(&mut seed);
            let (full, cut) = (component(&l), separating(&l, 8.0));
            let (a, b) = (
                4e-3 * (2.0 * lcg(&mut seed) - 1.0),
                4e-3 * (2.0 * lcg(&mut seed) - 1.0),
            );
            // compressed everywhere: d > Re·ρ
            let d = l.re * (a * a + b * b).sqrt() * (1.0 + lcg(&mut seed)) + 1e-6;
            let n = |r: f64, th: f64| l.stress(d + r * th.sin() * a + r * th.cos() * b);
            let q = [
                l.integrate(n),
                l.integrate(|r, th| n(r, th) * r * th.sin()),
                l.integrate(|r, th| n(r, th) * r * th.cos()),
                l.integrate(|r, th| n(r, th) * r),
                l.integrate(|r, th| n(r, th) * th.sin()),
                l.integrate(|r, th| n(r, th) * th.cos()),
            ];
            let scale = q.iter().fold(0.0f64, |m, x| m.max(x.1));
            let values = q.map(|x| x.0);
            for c in [&full, &cut] {
                let r = integral_rows(c, &l, (d, a, b), values);
                assert!(
                    r.iter().all(|v| v.abs() <= 1e-10 * scale),
                    "in full contact both laws give the stress integrals: {r:?} (scale {scale})"
                );
            }
        }
    }

    #[test]
    fn separating_law_equals_quadrature_of_the_cut_stress_in_partial_contact() {
        let mut seed = 5u64;
        for case in 0..8 {
            let l = random_law(&mut seed);
            let cut = separating(&l, 256.0);
            let full = component(&l);
            let (a, b) = (
                4e-3 * (2.0 * lcg(&mut seed) - 1.0),
                4e-3 * (2.0 * lcg(&mut seed) - 1.0),
            );
            // the patch edge inside the annulus: |d| < Re·ρ
            let d = l.re * (a * a + b * b).sqrt() * (1.6 * lcg(&mut seed) - 0.8);
            let n = |r: f64, th: f64| l.stress((d + r * th.sin() * a + r * th.cos() * b).max(0.0));
            let fine = |f: &dyn Fn(f64, f64) -> f64| integrate_fine(&l, 64, 720, f);
            let q = [
                fine(&|r, th| n(r, th)),
                fine(&|r, th| n(r, th) * r * th.sin()),
                fine(&|r, th| n(r, th) * r * th.cos()),
                fine(&|r, th| n(r, th) * r),
                fine(&|r, th| n(r, th) * th.sin()),
                fine(&|r, th| n(r, th) * th.cos()),
            ];
            let scale = q.iter().fold(0.0f64, |m, x| m.max(x.1));
            let values = q.map(|x| x.0);
            let r = integral_rows(&cut, &l, (d, a, b), values);
            assert!(
                r.iter().all(|v| v.abs() <= 1e-5 * scale),
                "case {case}: the separating law integrates the cut stress: {r:?} (scale {scale})"
            );
            // and the test tells the laws apart: the uncut polynomial counts tensile stress
            let r_full = integral_rows(&full, &l, (d, a, b), values);
            let worst = |r: &[f64; 6]| r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(
                worst(&r_full) > 10.0 * worst(&r),
                "case {case}: permanent contact misses the cut stress by far more ({:e}) than the \
                 separating law ({:e})",
                worst(&r_full),
                worst(&r)
            );
        }
    }

    #[test]
    fn separated_faces_carry_nothing() {
        let mut seed = 3u64;
        let l = random_law(&mut seed);
        let cut = separating(&l, 32.0);
        // the whole annulus open: d < −Re·ρ
        let (a, b) = (1e-3f64, -2e-3f64);
        let d = -1.01 * l.re * (a * a + b * b).sqrt();
        let r = integral_rows(&cut, &l, (d, a, b), [0.0; 6]);
        assert!(
            r.iter().all(|v| *v == 0.0),
            "no stress without contact: {r:?}"
        );
    }

    #[test]
    fn separating_law_jacobian_matches_finite_differences() {
        let c = Isolated::with_text(
            &AnnularContact,
            &[
                ("Ri", 0.5),
                ("Re", 1.2),
                ("K1", 1.0),
                ("K2", 0.5),
                ("K3", 0.2),
                ("mu", 0.4),
                ("x_contact", 0.1),
                ("w_reg", 2.0),
                ("n_theta", 16.0),
            ],
            &[("contact", "separating")],
        )
        .unwrap();
        check_jacobian(&c);
    }

    #[test]
    fn only_the_separating_law_fixes_n_theta_at_flattening() {
        let reals = [("Ri", 0.5), ("Re", 1.2), ("K1", 1.0), ("n_theta", 16.0)];
        let read = |law: &str| {
            Isolated::with_text(&AnnularContact, &reals, &[("contact", law)])
                .unwrap()
                .params_read
        };
        assert_eq!(read("separating"), ["n_theta"]);
        assert!(read("full").is_empty(), "the full-contact law is symbolic");
    }

    #[test]
    fn n_theta_must_be_a_whole_number_in_range() {
        let l = Law {
            ri: 0.1,
            re: 0.2,
            k: [1e9, 0.0, 0.0],
            mu: 0.3,
        };
        for bad in [4.0, 12.5, 1000.0] {
            let e = Isolated::with_text(
                &AnnularContact,
                &[("Ri", l.ri), ("Re", l.re), ("K1", l.k[0]), ("n_theta", bad)],
                &[("contact", "separating")],
            )
            .err()
            .unwrap_or_else(|| panic!("n_theta = {bad} is refused"));
            assert!(e.to_string().contains("n_theta"), "{e}");
        }
    }

    #[test]
    fn normal_reactions_are_the_gradient_of_the_contact_energy() {
        // conservative normal part: through(q) = ∂U/∂q, U = ∫Φ(δ) dA, Φ' = N (FD of quadrature)
        let l = Law {
            ri: 0.12,
            re: 0.21,
            k: [2e9, 5e11, 3e14],
            mu: 0.0,
        };
        let c = component(&l);
        let q0 = [6e-4, -1e-4, 1.5e-3, -5e-4, 8e-4, 2e-4]; // xs, xr, ts, tr, ps, pr
        let energy = |q: &[f64; 6]| {
            l.integrate(|r, th| {
                l.energy_density(
                    (q[0] - q[1]) + r * th.sin() * (q[2] - q[3]) + r * th.cos() * (q[4] - q[5]),
                )
            })
            .0
        };
        let names = [
            "stator_x",
            "rotor_x",
            "stator_theta",
            "rotor_theta",
            "stator_psi",
            "rotor_psi",
        ];
        let through = ["f", "f", "tau", "tau", "tau", "tau"];
        let across = ["x", "x", "phi", "phi", "phi", "phi"];
        let mut vals: Vec<(String, f64)> = names
            .iter()
            .zip(across)
            .zip(q0)
            .map(|((n, a), v)| (format!("{n}.{a}"), v))
            .collect();
        let mut grad = Vec::new();
        for i in 0..6 {
            let h = 1e-9;
            let (mut qp, mut qm) = (q0, q0);
            qp[i] += h;
            qm[i] -= h;
            grad.push((energy(&qp) - energy(&qm)) / (2.0 * h));
        }
        for i in 0..6 {
            vals.push((format!("{}.{}", names[i], through[i]), grad[i]));
        }
        // internal variables from the closed forms (their own rows are checked elsewhere)
        let d = q0[0] - q0[1];
        vals.push(("d".into(), d));
        let f_n = l.integrate(|r, th| {
            l.stress(d + r * th.sin() * (q0[2] - q0[3]) + r * th.cos() * (q0[4] - q0[5]))
        });
        vals.push(("F_N".into(), f_n.0));
        vals.push(("M_theta".into(), grad[2]));
        vals.push(("M_psi".into(), grad[4]));
        let v: Vec<(&str, f64)> = vals.iter().map(|(n, x)| (n.as_str(), *x)).collect();
        let r = c.residuals(&v);
        for (row, scale) in [
            (4, f_n.1),
            (5, f_n.1),
            (6, 1e4),
            (7, 1e4),
            (8, 1e4),
            (9, 1e4),
        ] {
            assert!(
                r[row].abs() <= 1e-5 * scale,
                "reaction row {row} is ∂U/∂q (normal part conservative): residual {}",
                r[row]
            );
        }
        assert!(
            grad[0] > 0.0 && grad[1] < 0.0,
            "pressing (d > 0) pushes the stator to −X and the rotor to +X"
        );
        assert!(
            grad[2] > 0.0 && grad[4] > 0.0,
            "a relative tilt of the stator is restored (moment on the stator −∂U/∂θ < 0)"
        );
    }

    #[test]
    fn friction_opposes_the_slip_and_dissipates() {
        let l = Law {
            ri: 0.15,
            re: 0.25,
            k: [1e9, 0.0, 0.0],
            mu: 0.6,
        };
        let c = component(&l);
        let d = 5e-4;
        let t_expected = 0.6 * 1e9 * 2.0 * PI * (0.25f64.powi(3) - 0.15f64.powi(3)) / 3.0 * d;
        for w_rel in [80.0, -80.0] {
            let (w_s, w_r) = (0.5, 0.5 + w_rel);
            let sigma = (w_rel / 0.1f64).tanh();
            let tau = sigma * t_expected;
            // the rotor feels −rotor_phi.tau = −tau, the stator −stator_phi.tau = +tau
            let torque_on_rotor = -tau;
            let torque_on_stator = tau;
            let r = c.residuals(&[
                ("stator_x.x", d),
                ("d", d),
                ("der(stator_phi.phi)", w_s),
                ("der(rotor_phi.phi)", w_r),
                ("w_rel", w_rel),
                ("F_N", 1e9 * PI * (0.25f64.powi(2) - 0.15f64.powi(2)) * d),
                (
                    "stator_x.f",
                    1e9 * PI * (0.25f64.powi(2) - 0.15f64.powi(2)) * d,
                ),
                (
                    "rotor_x.f",
                    -1e9 * PI * (0.25f64.powi(2) - 0.15f64.powi(2)) * d,
                ),
                ("T_brake", t_expected),
                ("tau", tau),
                ("stator_phi.tau", -tau),
                ("rotor_phi.tau", tau),
            ]);
            assert!(
                r.iter().all(|v| v.abs() < 1e-6),
                "uniform pressure: brake torque μ·K1·d·2π(Re³−Ri³)/3 = {t_expected}: {r:?}"
            );
            assert!(
                torque_on_rotor * w_rel < 0.0,
                "the friction torque on the rotor opposes its slip"
            );
            assert!(
                torque_on_rotor * w_r + torque_on_stator * w_s < 0.0,
                "friction dissipates: the net power of the two friction torques is negative"
            );
        }
    }

    #[test]
    fn annular_contact_jacobian_matches_finite_differences() {
        let c = Isolated::new(
            &AnnularContact,
            &[
                ("Ri", 0.5),
                ("Re", 1.2),
                ("K1", 1.0),
                ("K2", 0.5),
                ("K3", 0.2),
                ("mu", 0.4),
                ("x_contact", 0.1),
                ("w_reg", 2.0),
            ],
        )
        .unwrap();
        check_jacobian(&c);
    }
}

#[cfg(test)]
mod brake_rod_tests {
    use super::*;
    use crate::testing::{check_jacobian, Isolated};

    const PORTS: [(&str, &str, &str); 4] = [
        ("housing_x", "x", "f"),
        ("housing_theta", "phi", "tau"),
        ("housing_psi", "phi", "tau"),
        ("housing_phi", "phi", "tau"),
    ];

    fn rod(alpha: f64, law: &str) -> Isolated {
        Isolated::with_text(
            &BrakeRod,
            &[
                ("K_rod", 5e7),
                ("alpha", alpha),
                ("R_e", 0.3),
                ("d_e", 0.08),
            ],
            &[("law", law)],
        )
        .unwrap()
    }

    /// The reactions (through variables) the rod's equations give at q, solved row by row:
    /// the equations are explicit assignments, so evaluate with the internal variables first.
    fn reactions(c: &Isolated, q: [f64; 4], alpha: f64, law: &str) -> [f64; 4] {
        let (k, r_e, d_e) = (5e7, 0.3, 0.08);
        let (sa, ca) = (alpha.sin(), alpha.cos());
        let u_x = q[0] + r_e * q[1];
        let u_t = r_e * q[3] - d_e * q[2];
        let (f_x, f_t) = match law {
            "rod" => (
                k * (sa * u_x + ca * u_t) * sa,
                k * (sa * u_x + ca * u_t) * ca,
            ),
            _ => (k * sa * (u_t + u_x), k * ca * u_t),
        };
        let th = [f_x, r_e * f_x, -d_e * f_t, r_e * f_t];
        let mut vals: Vec<(String, f64)> = vec![
            ("u_X".into(), u_x),
            ("u_T".into(), u_t),
            ("F_X".into(), f_x),
            ("F_T".into(), f_t),
        ];
        for (i, (p, a, t)) in PORTS.iter().enumerate() {
            vals.push((format!("{p}.{a}"), q[i]));
            vals.push((format!("{p}.{t}"), th[i]));
        }
        let v: Vec<(&str, f64)> = vals.iter().map(|(n, x)| (n.as_str(), *x)).collect();
        let r = c.residuals(&v);
        assert!(
            r.iter().all(|x| x.abs() < 1e-6),
            "the component's equations are the lug kinematics and the {law} law: {r:?}"
        );
        th
    }

    /// ∂(reaction_i)/∂q_j by central differences of the checked reactions.
    fn stiffness(c: &Isolated, alpha: f64, law: &str) -> [[f64; 4]; 4] {
        let mut k = [[0.0; 4]; 4];
        for j in 0..4 {
            let h = 1e-6;
            let (mut qp, mut qm) = ([0.0; 4], [0.0; 4]);
            qp[j] = h;
            qm[j] = -h;
            let (fp, fm) = (reactions(c, qp, alpha, law), reactions(c, qm, alpha, law));
            for i in 0..4 {
                k[i][j] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        k
    }

    #[test]
    fn rod_reacts_the_brake_torque_through_its_tangential_stiffness() {
        // a drag torque τ on the housing, α = 0: phi = τ/(K·R_e²) (no other coupling)
        let c = rod(0.0, "rod");
        let tau = 3e4;
        let phi = tau / (5e7 * 0.09);
        let th = reactions(&c, [0.0, 0.0, 0.0, phi], 0.0, "rod");
        assert!(
            (th[3] - tau).abs() < 1e-9 * tau && th[0].abs() < 1e-12,
            "at α = 0 the rod is a tangential spring K·R_e² on phi: {th:?}"
        );
        check_jacobian(&c);
        check_jacobian(&rod(0.2, "sinou"));
    }

    #[test]
    fn rod_law_is_conservative_and_sinou_law_is_circulatory() {
        for alpha in [0.0, 0.15, 0.4] {
            let k = stiffness(&rod(alpha, "rod"), alpha, "rod");
            let ks = stiffness(&rod(alpha, "sinou"), alpha, "sinou");
            let scale = 5e7;
            for i in 0..4 {
                for j in 0..4 {
                    assert!(
                        (k[i][j] - k[j][i]).abs() < 1e-6 * scale,
                        "a two-force member derives from U = K·s²/2: symmetric stiffness (α = {alpha})"
                    );
                    if alpha == 0.0 {
                        assert!(
                            (ks[i][j] - k[i][j]).abs() < 1e-6 * scale,
                            "at α = 0 the printed law is the same tangential spring"
                        );
                    }
                }
            }
            // printed law: torsion loads the stack axially, the stack puts no torque on the housing
            let (x_from_phi, phi_from_x) = (ks[0][3], ks[3][0]);
            assert!(
                (x_from_phi - 5e7 * 0.3 * alpha.sin()).abs() < 1e-6 * scale
                    && phi_from_x.abs() < 1e-6,
                "sinou eq. 15: ∂F_X/∂phi = K·R_e·sinα, ∂(R_e·F_T)/∂x = 0 (α = {alpha})"
            );
            if alpha > 0.0 {
                assert!(
                    (x_from_phi - phi_from_x).abs() > 1e-3 * scale * alpha,
                    "the printed law is non-symmetric for α ≠ 0"
                );
            }
        }
    }
}
