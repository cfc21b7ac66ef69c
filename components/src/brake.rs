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
        real("R_eff", Dimension::LENGTH, Required, "effective friction radius"),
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
        ]);
        assert!(
            r.iter().all(|v| v.abs() < 1e-9),
            "a pressed pad: N = k·delta + d·v, torque μ·R·N: {r:?}"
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
