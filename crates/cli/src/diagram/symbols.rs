//! Component symbols: which kind a component type is drawn as, and the
//! strokes of each kind inside a symbol area centred on `(cx, cy)`.
//!
//! The shapes follow the schematic conventions an Amesim or Modelica user
//! knows: a hatched block for a mass, a zig-zag for a spring, a dashpot for
//! a damper, two plates for a contact, a vessel for a volume, two facing
//! wedges for an orifice, a long tube for a line, a cylinder with its piston
//! for a chamber, a capsule with a membrane for an accumulator, a circle
//! with an arrow for a source, a dial for a sensor, hatching for a fixed
//! point; a labelled box for the rest.

use super::scene::{Anchor, Item, Rgb, BLACK_INK};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Mass,
    Inertia,
    Spring,
    Damper,
    SpringDamper,
    Contact,
    Volume,
    Orifice,
    Line,
    Chamber,
    Accumulator,
    Source,
    Sensor,
    Ground,
    /// A super-component drawn closed.
    Block,
    /// Any other component: its type's short name in a box.
    Other,
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::Mass => "mass",
            Kind::Inertia => "inertia",
            Kind::Spring => "spring",
            Kind::Damper => "damper",
            Kind::SpringDamper => "spring-damper",
            Kind::Contact => "contact",
            Kind::Volume => "volume",
            Kind::Orifice => "orifice",
            Kind::Line => "line",
            Kind::Chamber => "chamber",
            Kind::Accumulator => "accumulator",
            Kind::Source => "source",
            Kind::Sensor => "sensor",
            Kind::Ground => "ground",
            Kind::Block => "super-component",
            Kind::Other => "box",
        }
    }

    /// A source starts a chain in the layout.
    pub fn is_source(self) -> bool {
        self == Kind::Source
    }
}

/// The symbol of a library type (`translational.Mass` → mass).
pub fn kind_of(type_name: &str) -> Kind {
    let (domain, short) = type_name.rsplit_once('.').unwrap_or(("", type_name));
    let has = |w: &str| short.contains(w);
    match short {
        "Mass" | "MassWithStopAndFriction" => Kind::Mass,
        "Inertia" => Kind::Inertia,
        "Spring" => Kind::Spring,
        "Damper" | "ModalDamping" => Kind::Damper,
        "SpringDamper" => Kind::SpringDamper,
        "Fixed" => Kind::Ground,
        "Pipe" | "Inertance" => Kind::Line,
        "Volume" => Kind::Volume,
        "PistonChamber" | "Piston" => Kind::Chamber,
        _ if has("Contact") || short == "ElastoGap" => Kind::Contact,
        _ if has("Resistance") || has("Orifice") => Kind::Orifice,
        _ if has("Accumulator") => Kind::Accumulator,
        _ if has("Sensor") => Kind::Sensor,
        _ if has("Source") => Kind::Source,
        "Force" | "Torque" | "Velocity" | "Speed" | "Position" => Kind::Source,
        "Ramp" | "Step" | "Sine" | "Constant" | "Table" | "Pulse" if domain == "signal" => {
            Kind::Source
        }
        _ => Kind::Other,
    }
}

fn line(points: Vec<(f64, f64)>) -> Item {
    Item::Polyline {
        points,
        stroke: BLACK_INK,
        width: 1.5,
        dashed: false,
        class: None,
    }
}

fn rect(x: f64, y: f64, w: f64, h: f64, fill: Option<Rgb>) -> Item {
    Item::Rect {
        x,
        y,
        w,
        h,
        fill,
        stroke: BLACK_INK,
        class: None,
    }
}

fn circle(cx: f64, cy: f64, r: f64, fill: Option<Rgb>) -> Item {
    Item::Circle {
        cx,
        cy,
        r,
        fill,
        stroke: BLACK_INK,
        class: None,
        attrs: Vec::new(),
    }
}

fn text(x: f64, y: f64, t: &str, size: f64) -> Item {
    Item::Text {
        x,
        y,
        text: t.to_string(),
        size,
        anchor: Anchor::Middle,
        colour: BLACK_INK,
        bold: false,
    }
}

fn zigzag(x0: f64, x1: f64, y: f64, amp: f64) -> Item {
    let n = 6;
    let lead = 0.15 * (x1 - x0);
    let step = (x1 - x0 - 2.0 * lead) / n as f64;
    let mut pts = vec![(x0, y), (x0 + lead, y)];
    for k in 0..n {
        let s = if k % 2 == 0 { -amp } else { amp };
        pts.push((x0 + lead + (k as f64 + 0.5) * step, y + s));
    }
    pts.push((x1 - lead, y));
    pts.push((x1, y));
    line(pts)
}

fn dashpot(x0: f64, x1: f64, y: f64, h: f64) -> Vec<Item> {
    let xm = 0.5 * (x0 + x1);
    vec![
        line(vec![(x0, y), (xm + 4.0, y)]),
        line(vec![(xm + 4.0, y - 0.6 * h), (xm + 4.0, y + 0.6 * h)]),
        line(vec![
            (xm + 12.0, y - h),
            (xm - 6.0, y - h),
            (xm - 6.0, y + h),
            (xm + 12.0, y + h),
        ]),
        line(vec![(xm - 6.0, y), (x1, y)]),
    ]
}

fn hatch(x0: f64, x1: f64, y: f64, down: bool) -> Vec<Item> {
    let mut v = vec![line(vec![(x0, y), (x1, y)])];
    let d = if down { 6.0 } else { -6.0 };
    let mut x = x0 + 3.0;
    while x < x1 {
        v.push(line(vec![(x, y), (x - 5.0, y + d)]));
        x += 7.0;
    }
    v
}

const HATCH_FILL: Rgb = Rgb(225, 225, 225);
const FLUID: Rgb = Rgb(200, 220, 245);

/// The strokes of `kind` in a symbol area of about 72 × 34 around `(cx, cy)`;
/// `label` is the type's short name, written by the boxes.
pub fn draw(kind: Kind, cx: f64, cy: f64, label: &str) -> Vec<Item> {
    let (x0, x1) = (cx - 36.0, cx + 36.0);
    match kind {
        Kind::Mass => vec![
            rect(cx - 22.0, cy - 15.0, 44.0, 30.0, Some(HATCH_FILL)),
            text(cx, cy + 4.0, "m", 12.0),
        ],
        Kind::Inertia => vec![
            line(vec![(x0, cy), (cx - 8.0, cy)]),
            rect(cx - 8.0, cy - 16.0, 16.0, 32.0, Some(HATCH_FILL)),
            line(vec![(cx + 8.0, cy), (x1, cy)]),
            text(cx, cy + 4.0, "J", 11.0),
        ],
        Kind::Spring => vec![zigzag(x0, x1, cy, 8.0)],
        Kind::Damper => dashpot(x0, x1, cy, 8.0),
        Kind::SpringDamper => {
            let mut v = vec![
                line(vec![(x0, cy), (x0 + 8.0, cy)]),
                line(vec![(x0 + 8.0, cy - 9.0), (x0 + 8.0, cy + 9.0)]),
                line(vec![(x1 - 8.0, cy), (x1, cy)]),
                line(vec![(x1 - 8.0, cy - 9.0), (x1 - 8.0, cy + 9.0)]),
                zigzag(x0 + 8.0, x1 - 8.0, cy - 9.0, 4.0),
            ];
            v.extend(dashpot(x0 + 8.0, x1 - 8.0, cy + 9.0, 4.5));
            v
        }
        Kind::Contact => vec![
            line(vec![(x0, cy), (cx - 6.0, cy)]),
            rect(cx - 10.0, cy - 14.0, 4.0, 28.0, Some(BLACK_INK)),
            rect(cx + 6.0, cy - 14.0, 4.0, 28.0, Some(BLACK_INK)),
            line(vec![(cx + 6.0, cy), (x1, cy)]),
            line(vec![(cx - 3.0, cy - 6.0), (cx + 3.0, cy - 6.0)]),
            line(vec![(cx - 3.0, cy + 6.0), (cx + 3.0, cy + 6.0)]),
        ],
        Kind::Volume => vec![
            rect(cx - 18.0, cy - 14.0, 36.0, 28.0, Some(FLUID)),
            text(cx, cy + 4.0, "V", 11.0),
        ],
        Kind::Orifice => vec![
            line(vec![(x0, cy), (x1, cy)]),
            Item::Polygon {
                points: vec![
                    (cx - 10.0, cy - 14.0),
                    (cx + 10.0, cy - 14.0),
                    (cx, cy - 3.0),
                ],
                fill: Some(BLACK_INK),
                stroke: BLACK_INK,
            },
            Item::Polygon {
                points: vec![
                    (cx - 10.0, cy + 14.0),
                    (cx + 10.0, cy + 14.0),
                    (cx, cy + 3.0),
                ],
                fill: Some(BLACK_INK),
                stroke: BLACK_INK,
            },
        ],
        Kind::Line => vec![
            rect(x0 + 2.0, cy - 6.0, 68.0, 12.0, Some(FLUID)),
            line(vec![(x0 + 8.0, cy - 6.0), (x0 + 8.0, cy + 6.0)]),
            line(vec![(x1 - 8.0, cy - 6.0), (x1 - 8.0, cy + 6.0)]),
        ],
        Kind::Chamber => vec![
            line(vec![
                (cx + 20.0, cy - 15.0),
                (cx - 22.0, cy - 15.0),
                (cx - 22.0, cy + 15.0),
                (cx + 20.0, cy + 15.0),
            ]),
            rect(cx - 21.0, cy - 14.0, 22.0, 28.0, Some(FLUID)),
            rect(cx + 1.0, cy - 13.0, 6.0, 26.0, Some(HATCH_FILL)),
            line(vec![(cx + 7.0, cy), (x1, cy)]),
        ],
        Kind::Accumulator => vec![
            rect(cx - 12.0, cy - 16.0, 24.0, 32.0, Some(Rgb(250, 250, 250))),
            rect(cx - 11.0, cy, 22.0, 15.0, Some(FLUID)),
            line(vec![(cx - 12.0, cy), (cx + 12.0, cy)]),
            line(vec![(cx, cy + 16.0), (cx, cy + 20.0)]),
            text(cx, cy - 4.0, "gas", 8.0),
        ],
        Kind::Source => vec![
            circle(cx, cy, 14.0, Some(Rgb(255, 255, 255))),
            line(vec![(cx - 8.0, cy + 7.0), (cx + 8.0, cy - 7.0)]),
            Item::Polygon {
                points: vec![
                    (cx + 9.0, cy - 8.0),
                    (cx + 2.0, cy - 7.0),
                    (cx + 7.0, cy - 2.0),
                ],
                fill: Some(BLACK_INK),
                stroke: BLACK_INK,
            },
        ],
        Kind::Sensor => vec![
            circle(cx, cy, 14.0, Some(Rgb(255, 255, 255))),
            line(vec![(cx, cy + 4.0), (cx + 8.0, cy - 8.0)]),
            line(vec![(cx - 10.0, cy + 4.0), (cx + 10.0, cy + 4.0)]),
        ],
        Kind::Ground => hatch(cx - 22.0, cx + 22.0, cy, true),
        Kind::Block | Kind::Other => vec![text(cx, cy + 4.0, label, 10.0)],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn library_types_get_the_symbols_the_issue_lists() {
        let cases = [
            ("translational.Mass", Kind::Mass),
            ("translational.Spring", Kind::Spring),
            ("translational.Damper", Kind::Damper),
            ("brake.PadDiscContact", Kind::Contact),
            ("hydraulic.Volume", Kind::Volume),
            ("hydraulic.LaminarResistance", Kind::Orifice),
            ("hydraulic.Pipe", Kind::Line),
            ("hydraulic.PistonChamber", Kind::Chamber),
            ("hydraulic.GasAccumulator", Kind::Accumulator),
            ("hydraulic.PressureSource", Kind::Source),
            ("signal.Ramp", Kind::Source),
            ("hydraulic.PressureSensor", Kind::Sensor),
            ("signal.Gain", Kind::Other),
        ];
        for (t, k) in cases {
            assert_eq!(kind_of(t), k, "{t}");
        }
    }
}
