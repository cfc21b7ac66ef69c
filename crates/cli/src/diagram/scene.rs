//! Drawing primitives of a diagram, and their two writers: SVG text (with
//! groups and `data-` attributes a browser or a test can query) and a PNG
//! drawn with plotters' bitmap backend (the groups are ignored there).

use std::fmt::Write as _;

use plotters::prelude::*;

/// A colour as `#rrggbb`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
    fn plotters(self) -> RGBColor {
        RGBColor(self.0, self.1, self.2)
    }
}

pub const BLACK_INK: Rgb = Rgb(40, 40, 40);
pub const GREY: Rgb = Rgb(120, 120, 120);

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Anchor {
    Start,
    Middle,
    End,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    /// `<g class=… data-…>` up to the matching `End`; `title` becomes a tooltip.
    Group {
        class: &'static str,
        attrs: Vec<(&'static str, String)>,
        title: Option<String>,
    },
    End,
    Polyline {
        points: Vec<(f64, f64)>,
        stroke: Rgb,
        width: f64,
        dashed: bool,
        class: Option<&'static str>,
    },
    Polygon {
        points: Vec<(f64, f64)>,
        fill: Option<Rgb>,
        stroke: Rgb,
    },
    Rect {
        x: f64,
        y: f64,
        w: f64,
        h: f64,
        fill: Option<Rgb>,
        stroke: Rgb,
        class: Option<&'static str>,
    },
    Circle {
        cx: f64,
        cy: f64,
        r: f64,
        fill: Option<Rgb>,
        stroke: Rgb,
        class: Option<&'static str>,
        attrs: Vec<(&'static str, String)>,
    },
    Text {
        x: f64,
        y: f64,
        text: String,
        size: f64,
        anchor: Anchor,
        colour: Rgb,
        bold: bool,
    },
}

/// A diagram ready to write.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    pub width: f64,
    pub height: f64,
    pub items: Vec<Item>,
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn pts(points: &[(f64, f64)]) -> String {
    let v: Vec<String> = points
        .iter()
        .map(|(x, y)| format!("{x:.1},{y:.1}"))
        .collect();
    v.join(" ")
}

fn fill_attr(f: Option<Rgb>) -> String {
    f.map(|c| c.hex()).unwrap_or_else(|| "none".into())
}

fn class_attr(c: Option<&str>) -> String {
    c.map(|c| format!(" class=\"{c}\"")).unwrap_or_default()
}

fn data_attrs(attrs: &[(&str, String)]) -> String {
    attrs
        .iter()
        .map(|(k, v)| format!(" data-{k}=\"{}\"", esc(v)))
        .collect()
}

impl Scene {
    /// The SVG document (standalone, or to inline in HTML).
    pub fn to_svg(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"kirchhoff-diagram\" width=\"{w:.0}\" height=\"{h:.0}\" viewBox=\"0 0 {w:.0} {h:.0}\" font-family=\"DejaVu Sans, sans-serif\">",
            w = self.width,
            h = self.height
        );
        let _ = writeln!(
            s,
            "<rect x=\"0\" y=\"0\" width=\"{:.0}\" height=\"{:.0}\" fill=\"#ffffff\"/>",
            self.width, self.height
        );
        for item in &self.items {
            write_item(&mut s, item);
        }
        s.push_str("</svg>\n");
        s
    }

    /// Draw on any plotters area (the PNG writer).
    pub fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String> {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(err)?;
        let p = |(x, y): (f64, f64)| (x.round() as i32, y.round() as i32);
        for item in &self.items {
            match item {
                Item::Group { .. } | Item::End => {}
                Item::Polyline {
                    points,
                    stroke,
                    width,
                    ..
                } => {
                    let style = stroke
                        .plotters()
                        .stroke_width(width.round().max(1.0) as u32);
                    root.draw(&PathElement::new(
                        points.iter().map(|&q| p(q)).collect::<Vec<_>>(),
                        style,
                    ))
                    .map_err(err)?;
                }
                Item::Polygon {
                    points,
                    fill,
                    stroke,
                } => {
                    let v: Vec<(i32, i32)> = points.iter().map(|&q| p(q)).collect();
                    if let Some(f) = fill {
                        root.draw(&plotters::element::Polygon::new(
                            v.clone(),
                            f.plotters().filled(),
                        ))
                        .map_err(err)?;
                    }
                    let mut closed = v.clone();
                    closed.extend(v.first().copied());
                    root.draw(&PathElement::new(closed, stroke.plotters()))
                        .map_err(err)?;
                }
                Item::Rect {
                    x,
                    y,
                    w,
                    h,
                    fill,
                    stroke,
                    ..
                } => {
                    let corners = [p((*x, *y)), p((x + w, y + h))];
                    if let Some(f) = fill {
                        root.draw(&Rectangle::new(corners, f.plotters().filled()))
                            .map_err(err)?;
                    }
                    root.draw(&Rectangle::new(corners, stroke.plotters()))
                        .map_err(err)?;
                }
                Item::Circle {
                    cx,
                    cy,
                    r,
                    fill,
                    stroke,
                    ..
                } => {
                    let c = p((*cx, *cy));
                    let r = r.round().max(1.0) as i32;
                    if let Some(f) = fill {
                        root.draw(&plotters::element::Circle::new(c, r, f.plotters().filled()))
                            .map_err(err)?;
                    }
                    root.draw(&plotters::element::Circle::new(c, r, stroke.plotters()))
                        .map_err(err)?;
                }
                Item::Text {
                    x,
                    y,
                    text,
                    size,
                    anchor,
                    colour,
                    ..
                } => {
                    use plotters::style::text_anchor::{HPos, Pos, VPos};
                    let h = match anchor {
                        Anchor::Start => HPos::Left,
                        Anchor::Middle => HPos::Center,
                        Anchor::End => HPos::Right,
                    };
                    let style = ("sans-serif", *size)
                        .into_font()
                        .color(&colour.plotters())
                        .pos(Pos::new(h, VPos::Bottom));
                    root.draw(&plotters::element::Text::new(
                        text.clone(),
                        p((*x, *y)),
                        style,
                    ))
                    .map_err(err)?;
                }
            }
        }
        root.present().map_err(err)?;
        Ok(())
    }
}

fn write_item(s: &mut String, item: &Item) {
    match item {
        Item::Group {
            class,
            attrs,
            title,
        } => {
            let _ = write!(s, "<g class=\"{class}\"{}>", data_attrs(attrs));
            if let Some(t) = title {
                let _ = write!(s, "<title>{}</title>", esc(t));
            }
            s.push('\n');
        }
        Item::End => s.push_str("</g>\n"),
        Item::Polyline {
            points,
            stroke,
            width,
            dashed,
            class,
        } => {
            let _ = writeln!(
                s,
                "<polyline{} points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{width}\"{}/>",
                class_attr(*class),
                pts(points),
                stroke.hex(),
                if *dashed {
                    " stroke-dasharray=\"5,3\""
                } else {
                    ""
                }
            );
        }
        Item::Polygon {
            points,
            fill,
            stroke,
        } => {
            let _ = writeln!(
                s,
                "<polygon points=\"{}\" fill=\"{}\" stroke=\"{}\"/>",
                pts(points),
                fill_attr(*fill),
                stroke.hex()
            );
        }
        Item::Rect {
            x,
            y,
            w,
            h,
            fill,
            stroke,
            class,
        } => {
            let _ = writeln!(
                s,
                "<rect{} x=\"{x:.1}\" y=\"{y:.1}\" width=\"{w:.1}\" height=\"{h:.1}\" rx=\"4\" fill=\"{}\" stroke=\"{}\"/>",
                class_attr(*class),
                fill_attr(*fill),
                stroke.hex()
            );
        }
        Item::Circle {
            cx,
            cy,
            r,
            fill,
            stroke,
            class,
            attrs,
        } => {
            let _ = writeln!(
                s,
                "<circle{}{} cx=\"{cx:.1}\" cy=\"{cy:.1}\" r=\"{r}\" fill=\"{}\" stroke=\"{}\"/>",
                class_attr(*class),
                data_attrs(attrs),
                fill_attr(*fill),
                stroke.hex()
            );
        }
        Item::Text {
            x,
            y,
            text,
            size,
            anchor,
            colour,
            bold,
        } => {
            let a = match anchor {
                Anchor::Start => "start",
                Anchor::Middle => "middle",
                Anchor::End => "end",
            };
            let _ = writeln!(
                s,
                "<text x=\"{x:.1}\" y=\"{y:.1}\" font-size=\"{size}\" text-anchor=\"{a}\" fill=\"{}\"{}>{}</text>",
                colour.hex(),
                if *bold { " font-weight=\"bold\"" } else { "" },
                esc(text)
            );
        }
    }
}
