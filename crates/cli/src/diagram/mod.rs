//! `kirchhoff diagram`: a schematic of a netlist.
//!
//! Blocks are the model's components (a super-component's inner components
//! form one block unless `--expand`), drawn as the symbol of their kind with
//! their ports on the sides where their connections go; connection sets are
//! wires coloured by domain, a set of three or more ports meeting at a dot.
//! The layout is [`layout`]'s layered one; [`scene`] writes SVG or PNG.

pub mod layout;
pub mod scene;
pub mod symbols;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use kirchhoff_components::{lookup, Domain};
use kirchhoff_netlist::Model;

use scene::{Anchor, Item, Rgb, Scene, BLACK_INK, GREY};
use symbols::Kind;

use crate::CliError;

#[derive(clap::Args, Debug)]
pub struct DiagramArgs {
    pub model: PathBuf,
    /// Output file, .svg or .png; default: SVG on standard output.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write a PNG beside the SVG (same name, .png).
    #[arg(long)]
    pub png: bool,
    /// Draw the inner components of super-components instead of one block each.
    #[arg(long)]
    pub expand: bool,
}

/// The domain of a port, for the wire colours.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum WireDomain {
    Translational,
    Rotational,
    Hydraulic,
    Signal,
    Mechanical,
}

impl WireDomain {
    fn of(d: Domain) -> Self {
        match d {
            Domain::Translational => Self::Translational,
            Domain::Rotational => Self::Rotational,
            Domain::Hydraulic => Self::Hydraulic,
            Domain::Signal(_) => Self::Signal,
            Domain::Mechanical => Self::Mechanical,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Self::Translational => "translational",
            Self::Rotational => "rotational",
            Self::Hydraulic => "hydraulic",
            Self::Signal => "signal",
            Self::Mechanical => "mechanical",
        }
    }
    pub fn colour(self) -> Rgb {
        match self {
            Self::Translational => Rgb(46, 125, 50),
            Self::Rotational => Rgb(230, 108, 0),
            Self::Hydraulic => Rgb(21, 101, 192),
            Self::Signal => Rgb(123, 31, 162),
            Self::Mechanical => Rgb(121, 85, 72),
        }
    }
    const ALL: [Self; 5] = [
        Self::Translational,
        Self::Rotational,
        Self::Hydraulic,
        Self::Signal,
        Self::Mechanical,
    ];
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Side {
    Left,
    Right,
    Top,
    Bottom,
}

#[derive(Clone, Debug)]
struct Port {
    label: String,
    domain: WireDomain,
    connected: bool,
    optional: bool,
    side: Side,
    pos: (f64, f64),
}

/// One drawn block: a component, or a closed super-component.
#[derive(Clone, Debug)]
struct Block {
    name: String,
    type_name: String,
    kind: Kind,
    /// The flat names of the components it stands for.
    members: Vec<String>,
    ports: Vec<Port>,
    w: f64,
    h: f64,
    x: f64,
    y: f64,
}

/// A connection set between blocks: (block, port label) of each member.
#[derive(Clone, Debug)]
struct Net {
    members: Vec<(usize, String)>,
    domain: WireDomain,
    path: String,
}

fn port_domain(model: &Model, instance: &str, port: &str) -> Option<(WireDomain, bool)> {
    let inst = model.components.get(instance)?;
    let spec = lookup(&inst.type_name.value)?.spec();
    spec.ports
        .iter()
        .find(|p| p.name == port)
        .map(|p| (WireDomain::of(p.domain), p.optional))
}

/// Blocks and nets of a model; inner connections of a closed super-component are hidden.
fn blocks_and_nets(model: &Model, expand: bool) -> (Vec<Block>, Vec<Net>) {
    let key_of = |name: &str| -> String {
        if expand {
            name.to_string()
        } else {
            name.split('.').next().unwrap_or(name).to_string()
        }
    };
    let mut blocks: Vec<Block> = Vec::new();
    let mut index: HashMap<String, usize> = HashMap::new();
    for (name, inst) in &model.components {
        let key = key_of(name);
        let b = *index.entry(key.clone()).or_insert_with(|| {
            blocks.push(Block {
                name: key.clone(),
                type_name: inst.type_name.value.clone(),
                kind: symbols::kind_of(&inst.type_name.value),
                members: Vec::new(),
                ports: Vec::new(),
                w: 0.0,
                h: 0.0,
                x: 0.0,
                y: 0.0,
            });
            blocks.len() - 1
        });
        blocks[b].members.push(name.clone());
    }
    for b in &mut blocks {
        if b.members.len() > 1 || b.members[0] != b.name {
            b.kind = Kind::Block;
            b.type_name = format!("super-component ({} components)", b.members.len());
        } else if let Some(c) = lookup(&b.type_name) {
            // a plain component shows every port it has, connected or a free end
            for p in c.spec().ports {
                b.ports.push(Port {
                    label: p.name.to_string(),
                    domain: WireDomain::of(p.domain),
                    connected: false,
                    optional: p.optional,
                    side: Side::Right,
                    pos: (0.0, 0.0),
                });
            }
        }
    }
    let mut nets = Vec::new();
    for c in &model.connections {
        let mut members = Vec::new();
        let mut domains = Vec::new();
        for r in &c.ports {
            let key = key_of(&r.instance);
            let Some(&b) = index.get(&key) else { continue };
            let label = if blocks[b].kind == Kind::Block {
                let inner = r.instance.strip_prefix(&format!("{key}.")).unwrap_or("");
                format!("{inner}.{}", r.port)
            } else {
                r.port.clone()
            };
            let d = port_domain(model, &r.instance, &r.port);
            domains.push(d.map(|d| d.0));
            members.push((b, label));
        }
        if members.is_empty() {
            continue;
        }
        // a connection inside a closed super-component is not drawn
        if members.windows(2).all(|w| w[0].0 == w[1].0) && blocks[members[0].0].kind == Kind::Block
        {
            continue;
        }
        let domain = if domains.contains(&Some(WireDomain::Signal)) {
            WireDomain::Signal
        } else {
            domains
                .iter()
                .flatten()
                .copied()
                .find(|d| *d != WireDomain::Mechanical)
                .unwrap_or(WireDomain::Mechanical)
        };
        for (b, label) in &members {
            let ports = &mut blocks[*b].ports;
            match ports.iter_mut().find(|p| &p.label == label) {
                Some(p) => p.connected = true,
                None => ports.push(Port {
                    label: label.clone(),
                    domain,
                    connected: true,
                    optional: false,
                    side: Side::Right,
                    pos: (0.0, 0.0),
                }),
            }
        }
        nets.push(Net {
            members,
            domain,
            path: c.path.clone(),
        });
    }
    // optional ports left open are not drawn (a stiffness matrix has 24)
    for b in &mut blocks {
        b.ports.retain(|p| p.connected || !p.optional);
    }
    (blocks, nets)
}

const MARGIN: f64 = 30.0;
const TOP: f64 = 60.0;
const GAP_X: f64 = 110.0;
const GAP_Y: f64 = 36.0;
const PORT_STEP: f64 = 16.0;

/// Sides of the ports from the layers of what they connect to, then block sizes.
fn assign_sides(blocks: &mut [Block], nets: &[Net], lay: &layout::Layering) {
    let mut others: HashMap<(usize, String), Vec<(f64, f64)>> = HashMap::new();
    for n in nets {
        for (b, label) in &n.members {
            let (_, l0, r0) = lay.place[*b];
            let e = others.entry((*b, label.clone())).or_default();
            for (o, _) in &n.members {
                if o != b {
                    let (_, l, r) = lay.place[*o];
                    e.push((l as f64 - l0 as f64, r as f64 - r0 as f64));
                }
            }
        }
    }
    for (i, b) in blocks.iter_mut().enumerate() {
        let mut keyed: Vec<(f64, usize)> = Vec::new();
        for (k, p) in b.ports.iter_mut().enumerate() {
            let o = others
                .get(&(i, p.label.clone()))
                .cloned()
                .unwrap_or_default();
            let mean = |f: fn(&(f64, f64)) -> f64| {
                if o.is_empty() {
                    0.0
                } else {
                    o.iter().map(f).sum::<f64>() / o.len() as f64
                }
            };
            let dr = mean(|v| v.1);
            let before = o.iter().filter(|v| v.0 < 0.0).count();
            let after = o.iter().filter(|v| v.0 > 0.0).count();
            // what comes from an earlier layer enters on the left (a node fed from the left
            // and feeding on to the right too); only a set within one layer leaves at the top
            // or the bottom, towards the block it joins
            p.side = if o.is_empty() || after > before {
                Side::Right
            } else if before > 0 {
                Side::Left
            } else if dr < 0.0 {
                Side::Top
            } else {
                Side::Bottom
            };
            keyed.push((dr, k));
        }
        // along a side, ports in the order of what they connect to
        keyed.sort_by(|a, b| a.0.total_cmp(&b.0));
        let order: Vec<Port> = keyed.iter().map(|&(_, k)| b.ports[k].clone()).collect();
        b.ports = order;
        let count = |s: Side| b.ports.iter().filter(|p| p.side == s).count() as f64;
        let vertical = count(Side::Left).max(count(Side::Right));
        let horizontal = count(Side::Top).max(count(Side::Bottom));
        b.w = (PORT_STEP * 1.6 * (horizontal + 1.0)).max(124.0);
        b.h = (PORT_STEP * (vertical + 1.0) + 16.0).max(78.0);
    }
}

/// Positions of the blocks: layers side by side, parts of the graph one under another.
fn place(blocks: &mut [Block], nets: &[Net], lay: &layout::Layering) {
    let mut adj: Vec<Vec<usize>> = vec![Vec::new(); blocks.len()];
    for n in nets {
        for (a, _) in &n.members {
            for (b, _) in &n.members {
                if a != b {
                    adj[*a].push(*b);
                }
            }
        }
    }
    let mut y_part = TOP;
    for layers in &lay.layers {
        let mut x = MARGIN;
        let mut bottom: f64 = y_part;
        for (l, layer) in layers.iter().enumerate() {
            let w = layer.iter().map(|&i| blocks[i].w).fold(0.0, f64::max);
            let mut next_free = y_part;
            for &i in layer {
                // pull towards the neighbours already placed in the layer before
                let prev: Vec<f64> = adj[i]
                    .iter()
                    .filter(|&&j| lay.place[j].1 + 1 == l && lay.place[j].0 == lay.place[i].0)
                    .map(|&j| blocks[j].y + 0.5 * blocks[j].h)
                    .collect();
                let want = if prev.is_empty() {
                    next_free
                } else {
                    prev.iter().sum::<f64>() / prev.len() as f64 - 0.5 * blocks[i].h
                };
                let b = &mut blocks[i];
                b.x = x + 0.5 * (w - b.w);
                b.y = want.max(next_free);
                next_free = b.y + b.h + GAP_Y;
                bottom = bottom.max(b.y + b.h);
            }
            x += w + GAP_X;
        }
        y_part = bottom + 2.0 * GAP_Y;
    }
    for b in blocks.iter_mut() {
        let mut count = [0usize; 4];
        for p in &b.ports {
            count[p.side as usize] += 1;
        }
        let mut seen = [0usize; 4];
        let (bx, by, bw, bh) = (b.x, b.y, b.w, b.h);
        for p in &mut b.ports {
            let k = seen[p.side as usize] as f64;
            seen[p.side as usize] += 1;
            let n = count[p.side as usize] as f64;
            let along = |len: f64| len * (k + 1.0) / (n + 1.0);
            p.pos = match p.side {
                Side::Left => (bx, by + along(bh)),
                Side::Right => (bx + bw, by + along(bh)),
                Side::Top => (bx + along(bw), by),
                Side::Bottom => (bx + along(bw), by + bh),
            };
        }
    }
}

fn normal(s: Side) -> (f64, f64) {
    match s {
        Side::Left => (-1.0, 0.0),
        Side::Right => (1.0, 0.0),
        Side::Top => (0.0, -1.0),
        Side::Bottom => (0.0, 1.0),
    }
}

/// A cubic Bézier from `a` leaving along `na` to `b` arriving along `nb`, as 20 segments.
fn curve(a: (f64, f64), na: (f64, f64), b: (f64, f64), nb: (f64, f64)) -> Vec<(f64, f64)> {
    let d = (0.5 * ((b.0 - a.0).abs() + (b.1 - a.1).abs())).clamp(25.0, 140.0);
    let p1 = (a.0 + na.0 * d, a.1 + na.1 * d);
    let p2 = (b.0 + nb.0 * d, b.1 + nb.1 * d);
    (0..=20)
        .map(|k| {
            let t = k as f64 / 20.0;
            let u = 1.0 - t;
            let c = [u * u * u, 3.0 * u * u * t, 3.0 * u * t * t, t * t * t];
            (
                c[0] * a.0 + c[1] * p1.0 + c[2] * p2.0 + c[3] * b.0,
                c[0] * a.1 + c[1] * p1.1 + c[2] * p2.1 + c[3] * b.1,
            )
        })
        .collect()
}

fn draw_net(items: &mut Vec<Item>, blocks: &[Block], n: &Net) {
    // (position, outward normal, `block.port`) of each end
    type End = ((f64, f64), (f64, f64), String);
    let ends: Vec<End> = n
        .members
        .iter()
        .filter_map(|(b, label)| {
            let blk = &blocks[*b];
            blk.ports
                .iter()
                .find(|p| &p.label == label)
                .map(|p| (p.pos, normal(p.side), format!("{}.{}", blk.name, label)))
        })
        .collect();
    let names: Vec<&str> = ends.iter().map(|e| e.2.as_str()).collect();
    items.push(Item::Group {
        class: "wire",
        attrs: vec![
            ("domain", n.domain.name().to_string()),
            ("ports", names.join(" ")),
            ("path", n.path.clone()),
        ],
        title: Some(names.join(" — ")),
    });
    let stroke = n.domain.colour();
    let dashed = n.domain == WireDomain::Signal;
    let mut wire = |points| {
        items.push(Item::Polyline {
            points,
            stroke,
            width: 2.0,
            dashed,
            class: None,
        })
    };
    if ends.len() == 2 {
        wire(curve(ends[0].0, ends[0].1, ends[1].0, ends[1].1));
    } else if ends.len() > 2 {
        let k = ends.len() as f64;
        let j = (
            ends.iter().map(|e| e.0 .0 + 20.0 * e.1 .0).sum::<f64>() / k,
            ends.iter().map(|e| e.0 .1 + 20.0 * e.1 .1).sum::<f64>() / k,
        );
        for e in &ends {
            wire(curve(e.0, e.1, j, (0.0, 0.0)));
        }
        items.push(Item::Circle {
            cx: j.0,
            cy: j.1,
            r: 3.5,
            fill: Some(stroke),
            stroke,
            class: Some("junction"),
            attrs: Vec::new(),
        });
    }
    items.push(Item::End);
}

fn draw_block(items: &mut Vec<Item>, b: &Block) {
    let short = b.type_name.rsplit('.').next().unwrap_or(&b.type_name);
    items.push(Item::Group {
        class: "node",
        attrs: vec![
            ("name", b.name.clone()),
            ("type", b.type_name.clone()),
            ("kind", b.kind.name().to_string()),
        ],
        title: Some(format!("{} ({})", b.name, b.type_name)),
    });
    let fill = if b.kind == Kind::Block {
        Rgb(236, 239, 244)
    } else {
        Rgb(250, 250, 247)
    };
    items.push(Item::Rect {
        x: b.x,
        y: b.y,
        w: b.w,
        h: b.h,
        fill: Some(fill),
        stroke: GREY,
        class: Some("node-box"),
    });
    let (cx, cy) = (b.x + 0.5 * b.w, b.y + 0.5 * b.h + 2.0);
    let label = if b.kind == Kind::Block {
        "[ ... ]"
    } else {
        short
    };
    items.extend(symbols::draw(b.kind, cx, cy, label));
    let text = |y: f64, t: &str, size: f64, colour: Rgb, bold: bool| Item::Text {
        x: cx,
        y,
        text: t.to_string(),
        size,
        anchor: Anchor::Middle,
        colour,
        bold,
    };
    items.push(text(b.y + 14.0, &b.name, 11.0, BLACK_INK, true));
    if !matches!(b.kind, Kind::Other) {
        let t = if b.kind == Kind::Block {
            format!("{} parts", b.members.len())
        } else {
            short.to_string()
        };
        items.push(text(b.y + b.h - 5.0, &t, 9.0, GREY, false));
    }
    for p in &b.ports {
        let colour = p.domain.colour();
        items.push(Item::Circle {
            cx: p.pos.0,
            cy: p.pos.1,
            r: 4.0,
            fill: if p.connected { Some(colour) } else { None },
            stroke: colour,
            class: Some("port"),
            attrs: vec![
                ("port", p.label.clone()),
                ("domain", p.domain.name().into()),
            ],
        });
        let (dx, dy, anchor) = match p.side {
            Side::Left => (6.0, -5.0, Anchor::Start),
            Side::Right => (-6.0, -5.0, Anchor::End),
            // outside the block, beside the wire: inside, the name and type are there
            Side::Top => (6.0, -4.0, Anchor::Start),
            Side::Bottom => (6.0, 12.0, Anchor::Start),
        };
        items.push(Item::Text {
            x: p.pos.0 + dx,
            y: p.pos.1 + dy,
            text: p.label.clone(),
            size: 8.0,
            anchor,
            colour: GREY,
            bold: false,
        });
    }
    items.push(Item::End);
}

/// The schematic of `model`.
pub fn scene(model: &Model, expand: bool) -> Scene {
    let (mut blocks, nets) = blocks_and_nets(model, expand);
    let mut edges = Vec::new();
    for n in &nets {
        for w in n.members.windows(2) {
            edges.push((w[0].0, w[1].0));
        }
        if n.members.len() > 2 {
            edges.push((n.members[0].0, n.members[n.members.len() - 1].0));
        }
    }
    let roots: Vec<bool> = blocks.iter().map(|b| b.kind.is_source()).collect();
    let lay = layout::layer(blocks.len(), &edges, &roots);
    assign_sides(&mut blocks, &nets, &lay);
    place(&mut blocks, &nets, &lay);
    let mut items = Vec::new();
    for n in &nets {
        draw_net(&mut items, &blocks, n);
    }
    for b in &blocks {
        draw_block(&mut items, b);
    }
    let width = blocks.iter().map(|b| b.x + b.w).fold(480.0, f64::max) + MARGIN;
    let height = blocks.iter().map(|b| b.y + b.h).fold(TOP, f64::max) + MARGIN;
    items.push(Item::Text {
        x: MARGIN,
        y: 24.0,
        text: model.name.clone(),
        size: 15.0,
        anchor: Anchor::Start,
        colour: BLACK_INK,
        bold: true,
    });
    // the legend: one swatch per domain that has a wire
    let mut lx = MARGIN;
    for d in WireDomain::ALL {
        if nets.iter().any(|n| n.domain == d) {
            items.push(Item::Polyline {
                points: vec![(lx, 42.0), (lx + 22.0, 42.0)],
                stroke: d.colour(),
                width: 3.0,
                dashed: d == WireDomain::Signal,
                class: Some("legend"),
            });
            items.push(Item::Text {
                x: lx + 27.0,
                y: 46.0,
                text: d.name().into(),
                size: 10.0,
                anchor: Anchor::Start,
                colour: BLACK_INK,
                bold: false,
            });
            lx += 40.0 + 7.0 * d.name().len() as f64;
        }
    }
    Scene {
        width: width.max(lx + MARGIN),
        height,
        items,
    }
}

fn write_png(path: &Path, s: &Scene) -> Result<(), CliError> {
    use plotters::prelude::*;
    crate::plot::register_font()?;
    let size = (s.width.ceil() as u32, s.height.ceil() as u32);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    s.draw(&root).map_err(|message| CliError::Io {
        path: path.display().to_string(),
        message,
    })
}

fn write_text(path: &Path, text: &str) -> Result<(), CliError> {
    crate::output::write_file(path, text)
}

pub fn command(args: DiagramArgs) -> Result<(), CliError> {
    let model = kirchhoff_netlist::load_file(&args.model)?;
    let s = scene(&model, args.expand);
    let Some(out) = &args.out else {
        if args.png {
            return Err(CliError::Flag {
                flag: "--png".into(),
                message: "needs --out FILE.svg (the PNG is written beside it)".into(),
            });
        }
        crate::output::out!("{}", s.to_svg())?;
        return Ok(());
    };
    crate::simulate::refuse_overwrite_inputs("--out", out, &model)?;
    match out.extension().and_then(|e| e.to_str()) {
        Some("svg") => {
            write_text(out, &s.to_svg())?;
            if args.png {
                write_png(&out.with_extension("png"), &s)?;
            }
            Ok(())
        }
        Some("png") => write_png(out, &s),
        _ => Err(CliError::Flag {
            flag: "--out".into(),
            message: format!("`{}` must end in .svg or .png", out.display()),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CHAIN: &str = r#"{"format": "kirchhoff/1", "name": "chain",
        "components": {
          "src": {"type": "hydraulic.PressureSource"},
          "pipe": {"type": "hydraulic.Pipe", "params": {"length": "1 m", "diameter": "3 mm"}},
          "vol": {"type": "hydraulic.Volume", "params": {"V": "1 cm^3"}}
        },
        "fluids": {"oil": {"density": "850 kg/m^3", "bulk_modulus": "1.5 GPa", "viscosity": "10 mPa*s"}},
        "connections": [["src.port", "pipe.a"], ["pipe.b", "vol.port"]]}"#;

    #[test]
    fn a_hydraulic_chain_is_drawn_left_to_right_with_blue_wires() {
        let m = kirchhoff_netlist::load_str(CHAIN, std::path::Path::new("chain.json")).unwrap();
        let (mut blocks, nets) = blocks_and_nets(&m, false);
        let edges: Vec<(usize, usize)> = nets
            .iter()
            .map(|n| (n.members[0].0, n.members[1].0))
            .collect();
        let roots: Vec<bool> = blocks.iter().map(|b| b.kind.is_source()).collect();
        let lay = layout::layer(blocks.len(), &edges, &roots);
        assign_sides(&mut blocks, &nets, &lay);
        place(&mut blocks, &nets, &lay);
        let x = |n: &str| blocks.iter().find(|b| b.name == n).unwrap().x;
        assert!(x("src") < x("pipe") && x("pipe") < x("vol"));
        assert!(nets.iter().all(|n| n.domain == WireDomain::Hydraulic));
        // the pipe's a port faces the source, its b port the volume
        let pipe = blocks.iter().find(|b| b.name == "pipe").unwrap();
        let side = |l: &str| pipe.ports.iter().find(|p| p.label == l).unwrap().side;
        assert_eq!((side("a"), side("b")), (Side::Left, Side::Right));
        let svg = scene(&m, false).to_svg();
        assert_eq!(svg.matches("<g class=\"node\"").count(), 3);
        assert_eq!(svg.matches("data-domain=\"hydraulic\"").count(), 2 + 4);
    }
}
