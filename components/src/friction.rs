//! Coulomb friction with exact sticking: the hybrid state machine shared by
//! every friction element (brakes, clutches, supports).
//!
//! Method of Otter, Elmqvist and Mattsson, "Hybrid Modeling in Modelica
//! based on the Synchronous Data Flow Principle", CACSD'99, as the Modelica
//! Standard Library's `PartialFriction` states it. The element has a path
//! variable `sa`: while stuck the relative acceleration is 0 and the friction
//! force is `sa` (a constraint force); while sliding the acceleration is
//! `sa ∓ f0_max` and the force follows the friction law. `mode` is −1
//! backward, 0 stuck, +1 forward, 2 free (3 unknown, before initialisation).
//! Break-away happens when the stuck force exceeds `f0_max = peak·f0`;
//! `startForward`/`startBackward` hold while the force stays above `f0`
//! (hysteresis) until the relative velocity has left zero.

use std::ops::Not;

use crate::{Ex, Scope};

pub const BACKWARD: f64 = -1.0;
pub const STUCK: f64 = 0.0;
pub const FORWARD: f64 = 1.0;
pub const FREE: f64 = 2.0;
pub const UNKNOWN: f64 = 3.0;

/// What the friction law of a concrete element needs from the state machine.
pub struct Friction<'a> {
    /// Stuck: the force is the constraint force `sa`.
    pub locked: Ex<'a>,
    pub start_forward: Ex<'a>,
    pub start_backward: Ex<'a>,
    /// Current mode (between events equal to its value after the last event).
    pub mode: Ex<'a>,
    pub sa: Ex<'a>,
}

/// Write the state machine of one friction element.
///
/// * `v`, `a`: relative velocity and acceleration of the sliding surfaces
///   (`a` must be `der(v)`, written by the caller);
/// * `f0`, `f0_max`: sliding force at zero speed and the break-away force;
/// * `free`: condition under which the element transmits nothing;
/// * `v_small`: speed above which a reversal restarts sliding at once.
#[allow(clippy::too_many_arguments)]
pub fn state_machine<'a>(
    s: &mut Scope<'a>,
    v: Ex<'a>,
    a: Ex<'a>,
    sa: Ex<'a>,
    f0: Ex<'a>,
    f0_max: Ex<'a>,
    free: Ex<'a>,
    v_small: Ex<'a>,
) -> Friction<'a> {
    let yes = s.num(1.0);
    state_machine_limited(s, v, a, sa, f0, f0_max, free, v_small, yes, yes)
}

/// [`state_machine`] with conditions under which sliding forward / backward
/// may start (a hard stop forbids sliding into it).
#[allow(clippy::too_many_arguments)]
pub fn state_machine_limited<'a>(
    s: &mut Scope<'a>,
    v: Ex<'a>,
    a: Ex<'a>,
    sa: Ex<'a>,
    f0: Ex<'a>,
    f0_max: Ex<'a>,
    free: Ex<'a>,
    v_small: Ex<'a>,
    can_forward: Ex<'a>,
    can_backward: Ex<'a>,
) -> Friction<'a> {
    let mode = s.discrete("mode", UNKNOWN);
    let start_forward = s.discrete("startForward", 0.0);
    let start_backward = s.discrete("startBackward", 0.0);
    let initial = s.initial();

    let stuck = mode.eq_to(STUCK);
    let forward = mode.eq_to(FORWARD);
    let backward = mode.eq_to(BACKWARD);
    let was_free = mode.eq_to(FREE);

    // update rules, evaluated at events with the current (pre) discrete values
    let sf_new = stuck
        .and(
            sa.gt(f0_max)
                .or(start_forward.and(sa.gt(f0)))
                .and(can_forward),
        )
        .or(backward.and(v.gt(v_small)))
        .or(initial.and(v.gt(0.0)));
    let sb_new = stuck
        .and(
            sa.lt(-f0_max)
                .or(start_backward.and(sa.lt(-f0)))
                .and(can_backward),
        )
        .or(forward.and(v.lt(-v_small)))
        .or(initial.and(v.lt(0.0)));
    let to_forward = forward
        .or(was_free)
        .or(sf_new)
        .and(v.gt(0.0))
        .and(can_forward);
    let to_backward = backward
        .or(was_free)
        .or(sb_new)
        .and(v.lt(0.0))
        .and(can_backward);
    let mode_new = free.select(
        FREE,
        to_forward.select(FORWARD, to_backward.select(BACKWARD, STUCK)),
    );
    s.update(start_forward, sf_new);
    s.update(start_backward, sb_new);
    s.update(mode, mode_new);

    // the continuous equations with the discrete values in force
    let locked = free.not().and(
        forward
            .or(start_forward)
            .or(backward)
            .or(start_backward)
            .not(),
    );
    let sliding_acc = start_forward.select(
        sa - f0_max,
        start_backward.select(
            sa + f0_max,
            forward.select(
                sa - f0_max,
                backward.select(sa + f0_max, sa - v.sign() * f0_max),
            ),
        ),
    );
    s.eq(a, locked.select(0.0, free.select(sa, sliding_acc)));
    Friction {
        locked,
        start_forward,
        start_backward,
        mode,
        sa,
    }
}

/// The friction force of a sliding element for a friction law `mu(|v|)`:
/// `f = if locked then sa else if free then 0 else scale·(±mu)`.
pub fn friction_force<'a>(
    fr: &Friction<'a>,
    free: Ex<'a>,
    scale: Ex<'a>,
    mu_fwd: Ex<'a>,
    mu_bwd: Ex<'a>,
) -> Ex<'a> {
    let sliding = fr.start_forward.select(
        mu_fwd,
        fr.start_backward
            .select(-mu_bwd, fr.mode.eq_to(FORWARD).select(mu_fwd, -mu_bwd)),
    );
    fr.locked.select(fr.sa, free.select(0.0, scale * sliding))
}

/// The whole friction law of an element pressed by a normal force (brakes and
/// clutches): `fn = fn_max·f_normalized`, sliding force `cgeo·mu(|v|)·fn`,
/// break-away at `peak·cgeo·mu(0)·fn`, free when fn ≤ 0. Writes the `fn`
/// equation and the state machine; returns the friction force (or torque) and
/// the mode, for the caller's `f = law` and `mode = …` equations.
/// `small` names the parameter of the speed above which a reversal restarts sliding.
pub fn normally_loaded<'a>(
    s: &mut Scope<'a>,
    v: Ex<'a>,
    a: Ex<'a>,
    small: &str,
) -> Result<(Ex<'a>, Ex<'a>), crate::ComponentError> {
    let (fnv, sa) = (s.v("fn"), s.v("sa"));
    s.eq(fnv, s.p("fn_max") * s.signal("f_normalized"));
    let mu0 = mu_of(s, s.num(0.0))?;
    let f0 = mu0 * s.p("cgeo") * fnv;
    let f0_max = s.p("peak") * f0;
    let free = fnv.le(0.0);
    let fr = state_machine(s, v, a, sa, f0, f0_max, free, s.p(small));
    let (mu_f, mu_b) = (mu_of(s, v)?, mu_of(s, -v)?);
    Ok((
        friction_force(&fr, free, s.p("cgeo") * fnv, mu_f, mu_b),
        fr.mode,
    ))
}

/// The friction coefficient at speed `|v|`: the constant `mu`, or linear
/// interpolation in the table `mu_table` of [speed, mu] rows (held constant
/// beyond its ends), as Modelica's `mu_pos` table.
pub fn mu_of<'a>(s: &Scope<'a>, speed: Ex<'a>) -> Result<Ex<'a>, crate::ComponentError> {
    if !s.given("mu_table") {
        return Ok(s.p("mu"));
    }
    let rows = s.matrix("mu_table");
    if rows.is_empty() || rows.iter().any(|r| r.len() != 2) {
        return Err(s.bad_param(
            "mu_table",
            "rows of two numbers [speed, mu], at least one row",
        ));
    }
    let mut y = rows[rows.len() - 1][1];
    for i in (1..rows.len()).rev() {
        let (x0, y0, x1, y1) = (rows[i - 1][0], rows[i - 1][1], rows[i][0], rows[i][1]);
        y = speed
            .lt(x1)
            .select(y0 + (y1 - y0) * (speed - x0) / (x1 - x0), y);
    }
    Ok(speed.lt(rows[0][0]).select(rows[0][1], y))
}

/// Parameters every Coulomb friction element shares (Modelica names).
#[macro_export]
macro_rules! friction_params {
    ($small:literal, $small_name:literal, $small_dim:expr, $cgeo_dim:expr, $cgeo_doc:literal) => {
        [
            $crate::real("mu", $crate::Dimension::NONE, $crate::Default(0.5), "friction coefficient (used when no mu_table is given)"),
            $crate::ParamSpec {
                name: "mu_table",
                kind: $crate::ParamKind::Matrix,
                dim: $crate::Dimension::NONE,
                default: $crate::Optional,
                doc: "rows [relative speed (SI), mu] for a speed-dependent coefficient, linear between rows",
                bounds: $crate::Bounds::ANY,
            },
            $crate::real("peak", $crate::Dimension::NONE, $crate::Default(1.0), "break-away factor: stuck until the friction exceeds peak·mu(0)·cgeo·fn"),
            $crate::real("cgeo", $cgeo_dim, $crate::Default(1.0), $cgeo_doc),
            $crate::real("fn_max", $crate::Dimension::FORCE, $crate::Required, "normal force at f_normalized = 1"),
            $crate::real($small_name, $small_dim, $crate::Default($small), "speed above which a reversal restarts sliding at once (Modelica's default)"),
        ]
    };
}
