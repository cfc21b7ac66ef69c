//! Causal signal blocks: sources and simple math. Inputs `u` (`u1`, `u2`),
//! output `y`. Sources are functions of time, so a position or speed driven by
//! them can be differentiated symbolically.

use crate::*;

const Y: PortSpec = port("y", SIG_OUT, "output");
const U: PortSpec = port("u", SIG_IN, "input");

pub struct Constant;
static CONSTANT: ComponentSpec = ComponentSpec {
    type_name: "signal.Constant",
    summary: "Constant output.",
    doc: "`y = k`.",
    ports: &[Y],
    params: &[real(
        "k",
        Dimension::NONE,
        Required,
        "value (SI; any unit is accepted)",
    )],
    vars: &[],
};
impl Component for Constant {
    fn spec(&self) -> &'static ComponentSpec {
        &CONSTANT
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        s.eq(s.signal("y"), s.p("k"));
        Ok(())
    }
}

pub struct Step;
static STEP: ComponentSpec = ComponentSpec {
    type_name: "signal.Step",
    summary: "Step of a given height at start_time.",
    doc: "`y = offset + (t < start_time ? 0 : height)` (Modelica.Blocks.Sources.Step); the switch is a time event.",
    ports: &[Y],
    params: &[
        real("height", Dimension::NONE, Default(1.0), "height of the step"),
        real("offset", Dimension::NONE, Default(0.0), "value before the step"),
        real("start_time", Dimension::TIME, Default(0.0), "time of the step"),
    ],
    vars: &[],
};
impl Component for Step {
    fn spec(&self) -> &'static ComponentSpec {
        &STEP
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let before = s.time().lt(s.p("start_time"));
        s.eq(
            s.signal("y"),
            s.p("offset") + before.select(0.0, s.p("height")),
        );
        Ok(())
    }
}

pub struct Ramp;
static RAMP: ComponentSpec = ComponentSpec {
    type_name: "signal.Ramp",
    summary: "Linear ramp from offset to offset + height over duration, then held.",
    doc: "`y = offset` before start_time, `offset + height·(t − start_time)/duration` during the ramp, `offset + height` after.",
    ports: &[Y],
    params: &[
        real("height", Dimension::NONE, Default(1.0), "height of the ramp"),
        real("duration", Dimension::TIME, Required, "duration of the ramp").positive(),
        real("offset", Dimension::NONE, Default(0.0), "value before the ramp"),
        real("start_time", Dimension::TIME, Default(0.0), "start of the ramp"),
    ],
    vars: &[],
};
impl Component for Ramp {
    fn spec(&self) -> &'static ComponentSpec {
        &RAMP
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (t, t0, dur, h) = (s.time(), s.p("start_time"), s.p("duration"), s.p("height"));
        let rising = t.lt(t0 + dur).select(h * (t - t0) / dur, h);
        s.eq(s.signal("y"), s.p("offset") + t.lt(t0).select(0.0, rising));
        Ok(())
    }
}

pub struct Sine;
static SINE: ComponentSpec = ComponentSpec {
    type_name: "signal.Sine",
    summary: "Sine wave.",
    doc: "`y = offset + (t < start_time ? 0 : amplitude·sin(2π·freq·(t − start_time) + phase))` (Modelica.Blocks.Sources.Sine).",
    ports: &[Y],
    params: &[
        real("amplitude", Dimension::NONE, Default(1.0), "amplitude"),
        real("freq", Dimension::FREQUENCY, Required, "frequency [Hz]"),
        real("phase", Dimension::NONE, Default(0.0), "phase [rad]"),
        real("offset", Dimension::NONE, Default(0.0), "offset"),
        real("start_time", Dimension::TIME, Default(0.0), "start time"),
    ],
    vars: &[],
};
impl Component for Sine {
    fn spec(&self) -> &'static ComponentSpec {
        &SINE
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (t, t0) = (s.time(), s.p("start_time"));
        let wave = s.p("amplitude")
            * (2.0 * std::f64::consts::PI * s.p("freq") * (t - t0) + s.p("phase")).sin();
        s.eq(s.signal("y"), s.p("offset") + t.lt(t0).select(0.0, wave));
        Ok(())
    }
}

pub struct Expression;
static EXPRESSION: ComponentSpec = ComponentSpec {
    type_name: "signal.Expression",
    summary: "Output given by an expression of time `t` and model parameters.",
    doc: "`y = expr(t)`, e.g. `\"=if(t < T, P0*(1 - cos(pi*t/T))/2, P0)\"`. Comparisons on `t` are time events.",
    ports: &[Y],
    params: &[ParamSpec {
        name: "expr",
        kind: ParamKind::TimeExpr,
        dim: Dimension::NONE,
        default: Required,
        doc: "the expression, a string starting with `=`",
        bounds: Bounds::ANY,
    }],
    vars: &[],
};
impl Component for Expression {
    fn spec(&self) -> &'static ComponentSpec {
        &EXPRESSION
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        s.eq(s.signal("y"), s.p("expr"));
        Ok(())
    }
}

pub struct Table;
static TABLE: ComponentSpec = ComponentSpec {
    type_name: "signal.Table",
    summary: "Piecewise-linear table of time, held constant outside its range.",
    doc: "Linear interpolation in (`time[i]`, `values[i]`); `y = values[0]` before the first time and the last value after the last.",
    ports: &[Y],
    params: &[
        ParamSpec { name: "time", kind: ParamKind::Vector, dim: Dimension::TIME, default: Required, doc: "strictly increasing times", bounds: Bounds::ANY },
        ParamSpec { name: "values", kind: ParamKind::Vector, dim: Dimension::NONE, default: Required, doc: "values at those times", bounds: Bounds::ANY },
    ],
    vars: &[],
};
impl Component for Table {
    fn spec(&self) -> &'static ComponentSpec {
        &TABLE
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (ts, vs) = (s.vector("time"), s.vector("values"));
        if ts.len() != vs.len() || ts.is_empty() {
            return Err(s.bad_param(
                "values",
                format!(
                    "as many values as times ({} times, {} values)",
                    ts.len(),
                    vs.len()
                ),
            ));
        }
        let times: Vec<Option<f64>> = ts.iter().map(|&x| s.peek(x)).collect();
        if let Some(i) = (1..ts.len())
            .find(|&i| matches!((times[i - 1], times[i]), (Some(a), Some(b)) if b <= a))
        {
            return Err(s.bad_param(
                "time",
                format!(
                    "times that increase strictly: time[{i}] = {} s is not after time[{}] = {} s",
                    times[i].unwrap_or(f64::NAN),
                    i - 1,
                    times[i - 1].unwrap_or(f64::NAN)
                ),
            ));
        }
        let t = s.time();
        // build from the last segment backwards: y = t < t_i ? segment_i : (later segments)
        let mut y = vs[vs.len() - 1];
        for i in (1..ts.len()).rev() {
            let seg = vs[i - 1] + (vs[i] - vs[i - 1]) * (t - ts[i - 1]) / (ts[i] - ts[i - 1]);
            y = t.lt(ts[i]).select(seg, y);
        }
        let y = t.lt(ts[0]).select(vs[0], y);
        s.eq(s.signal("y"), y);
        Ok(())
    }
}

pub struct Gain;
static GAIN: ComponentSpec = ComponentSpec {
    type_name: "signal.Gain",
    summary: "Multiplies its input by k.",
    doc: "`y = k·u`.",
    ports: &[U, Y],
    params: &[real("k", Dimension::NONE, Required, "gain")],
    vars: &[],
};
impl Component for Gain {
    fn spec(&self) -> &'static ComponentSpec {
        &GAIN
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        s.eq(s.signal("y"), s.p("k") * s.signal("u"));
        Ok(())
    }
}

pub struct Add;
static ADD: ComponentSpec = ComponentSpec {
    type_name: "signal.Add",
    summary: "Weighted sum of two inputs.",
    doc: "`y = k1·u1 + k2·u2`.",
    ports: &[
        port("u1", SIG_IN, "first input"),
        port("u2", SIG_IN, "second input"),
        Y,
    ],
    params: &[
        real("k1", Dimension::NONE, Default(1.0), "weight of u1"),
        real("k2", Dimension::NONE, Default(1.0), "weight of u2"),
    ],
    vars: &[],
};
impl Component for Add {
    fn spec(&self) -> &'static ComponentSpec {
        &ADD
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        s.eq(
            s.signal("y"),
            s.p("k1") * s.signal("u1") + s.p("k2") * s.signal("u2"),
        );
        Ok(())
    }
}

pub struct Product;
static PRODUCT: ComponentSpec = ComponentSpec {
    type_name: "signal.Product",
    summary: "Product of two inputs.",
    doc: "`y = u1·u2`.",
    ports: &[
        port("u1", SIG_IN, "first input"),
        port("u2", SIG_IN, "second input"),
        Y,
    ],
    params: &[],
    vars: &[],
};
impl Component for Product {
    fn spec(&self) -> &'static ComponentSpec {
        &PRODUCT
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        s.eq(s.signal("y"), s.signal("u1") * s.signal("u2"));
        Ok(())
    }
}

pub struct Saturation;
static SATURATION: ComponentSpec = ComponentSpec {
    type_name: "signal.Saturation",
    summary: "Limits its input to [lower, upper].",
    doc: "`y = min(max(u, lower), upper)`.",
    ports: &[U, Y],
    params: &[
        real("lower", Dimension::NONE, Required, "lower limit"),
        real("upper", Dimension::NONE, Required, "upper limit"),
    ],
    vars: &[],
};
impl Component for Saturation {
    fn spec(&self) -> &'static ComponentSpec {
        &SATURATION
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        s.eq(
            s.signal("y"),
            s.signal("u").max(s.p("lower")).min(s.p("upper")),
        );
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{check_jacobian, Isolated};

    #[test]
    fn step_switches_at_its_start_time() {
        let c = Isolated::new(
            &Step,
            &[("height", 2.0), ("offset", 0.5), ("start_time", 0.1)],
        )
        .unwrap();
        assert!(
            c.residuals(&[("time", 0.05), ("y", 0.5)])[0].abs() < 1e-15,
            "before the step y = offset"
        );
        assert!(
            c.residuals(&[("time", 0.15), ("y", 2.5)])[0].abs() < 1e-15,
            "after the step y = offset + height"
        );
    }

    #[test]
    fn ramp_holds_at_the_top() {
        let c = Isolated::new(
            &Ramp,
            &[("height", 10.0), ("duration", 2.0), ("start_time", 1.0)],
        )
        .unwrap();
        assert!(
            c.residuals(&[("time", 2.0), ("y", 5.0)])[0].abs() < 1e-12,
            "half way up"
        );
        assert!(
            c.residuals(&[("time", 7.0), ("y", 10.0)])[0].abs() < 1e-12,
            "held"
        );
    }

    #[test]
    fn sine_matches_the_modelica_definition() {
        let c =
            Isolated::new(&Sine, &[("amplitude", 10.0), ("freq", 5.0), ("phase", 0.3)]).unwrap();
        let t: f64 = 0.123;
        let y = 10.0 * (2.0 * std::f64::consts::PI * 5.0 * t + 0.3).sin();
        assert!(c.residuals(&[("time", t), ("y", y)])[0].abs() < 1e-12);
    }

    #[test]
    fn math_blocks_have_exact_jacobians() {
        for (comp, params) in [
            (&Constant as &dyn Component, vec![("k", 2.0)]),
            (&Gain, vec![("k", 3.0)]),
            (&Add, vec![("k2", -1.0)]),
            (&Product, vec![]),
            (&Saturation, vec![("lower", -1.0), ("upper", 1.0)]),
            (&Sine, vec![("freq", 2.0)]),
        ] {
            check_jacobian(&Isolated::new(comp, &params).unwrap());
        }
    }
}
