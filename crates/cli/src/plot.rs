//! Time-history plots (PNG or SVG) with plotters: one panel per variable.

use std::path::Path;

use plotters::prelude::*;

use crate::CliError;

/// `render!(path, size, draw(args…))`: calls `draw(root, args…)` on an SVG or PNG drawing area
/// of `size` pixels, chosen by `path`'s extension, and turns a drawing failure into
/// `CliError::Io` naming the file. Returns from the enclosing function with `CliError::Flag`
/// for any other extension.
macro_rules! render {
    ($path:expr, $size:expr, $draw:ident($($arg:expr),* $(,)?)) => {{
        // drawn into a temporary file beside the destination, renamed over it when complete
        let dest: &std::path::Path = $path;
        let staged = $crate::output::Staged::new(dest);
        let path = staged.path();
        let ext = dest
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        let result = match ext.as_str() {
            "svg" => $draw(
                plotters::prelude::SVGBackend::new(path, $size).into_drawing_area(),
                $($arg),*
            ),
            "png" => $draw(
                plotters::prelude::BitMapBackend::new(path, $size).into_drawing_area(),
                $($arg),*
            ),
            _ => {
                return Err($crate::CliError::Flag {
                    flag: "--plot".into(),
                    message: format!("`{}` must end in .png or .svg", dest.display()),
                })
            }
        };
        result
            .map_err(|message| $crate::CliError::Io {
                path: dest.display().to_string(),
                message,
            })
            .and_then(|()| staged.commit())
    }};
}
pub(crate) use render;

/// One curve of a panel, in its display unit.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    pub name: String,
    pub values: Vec<f64>,
}

/// One panel: its caption, the value axis' label (with the unit), its curves.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    pub title: String,
    pub y_label: String,
    pub traces: Vec<Trace>,
}

/// Panels on one page; more go on further pages (`plot-2.png`, …).
pub const PANELS_PER_PAGE: usize = 8;

/// Curve colours of overlaid variables (Tableau 10, readable on white and in print).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// One panel per variable with the unit on the value axis.
pub fn time_plot(
    path: &Path,
    title: &str,
    time: &[f64],
    panels: &[Panel],
) -> Result<Vec<std::path::PathBuf>, CliError> {
    panels_plot(path, title, "time [s]", time, panels)
}

/// Stacked panels of single series over one abscissa; each name is also its axis label.
pub fn xy_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    time: &[f64],
    columns: &[(String, Vec<f64>)],
) -> Result<Vec<std::path::PathBuf>, CliError> {
    let panels: Vec<Panel> = columns
        .iter()
        .map(|(n, v)| Panel {
            title: n.clone(),
            y_label: n.clone(),
            traces: vec![Trace {
                name: n.clone(),
                values: v.clone(),
            }],
        })
        .collect();
    panels_plot(path, title, x_label, time, &panels)
}

/// The file of page `k` (0-based): `plot.png`, `plot-2.png`, `plot-3.png`, …
pub fn page_path(path: &Path, k: usize) -> std::path::PathBuf {
    if k == 0 {
        return path.to_path_buf();
    }
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    path.with_file_name(format!("{stem}-{}.{ext}", k + 1))
}

/// Panels over one abscissa, [`PANELS_PER_PAGE`] to a page; says on standard
/// error where the further pages went. Returns the files written.
pub fn panels_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    x: &[f64],
    panels: &[Panel],
) -> Result<Vec<std::path::PathBuf>, CliError> {
    let pages: Vec<&[Panel]> = if panels.is_empty() {
        vec![&panels[..0]]
    } else {
        panels.chunks(PANELS_PER_PAGE).collect()
    };
    let mut written = Vec::new();
    for (k, page) in pages.iter().enumerate() {
        let file = page_path(path, k);
        let size = (1000, 220 * page.len().max(1) as u32 + 40);
        let page_title = if pages.len() > 1 {
            format!("{title} ({}/{})", k + 1, pages.len())
        } else {
            title.to_string()
        };
        render!(&file, size, draw(&page_title, x_label, x, page))?;
        written.push(file);
    }
    if written.len() > 1 {
        let list: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
        eprintln!(
            "note: {} panels, {PANELS_PER_PAGE} to a page: {}",
            panels.len(),
            list.join(", ")
        );
    }
    Ok(written)
}

/// Tick labels with as many decimals as the tick step needs, and zero
/// written `0` (never `-0.0`): a tick within a millionth of a step of zero
/// is zero. Large or small magnitudes (≥ 10⁵, < 10⁻³) are written
/// `1.5e-5`, with the digits the step needs.
pub fn fmt_tick(v: f64, step: f64, magnitude: f64) -> String {
    if !(step > 0.0 && step.is_finite() && v.is_finite()) {
        return format!("{v}");
    }
    if v.abs() < 1e-6 * step {
        return "0".into();
    }
    let step_exp = (step.log10() + 1e-9).floor() as i32;
    if !(1e-3..1e5).contains(&magnitude) {
        let e = v.abs().log10().floor() as i32;
        let d = (e - step_exp).max(0) as usize;
        return format!("{v:.d$e}");
    }
    let d = (-step_exp).max(0) as usize;
    format!("{v:.d$}")
}

/// The tick step plotters uses on `lo..hi` with `n` labels, and the largest magnitude shown.
pub fn tick_step(lo: f64, hi: f64, n: usize) -> (f64, f64) {
    use plotters::coord::ranged1d::Ranged;
    use plotters::coord::types::RangedCoordf64;
    let pts = RangedCoordf64::from(lo..hi).key_points(n);
    let step = match pts.as_slice() {
        [a, b, ..] => (b - a).abs(),
        _ => (hi - lo).abs(),
    };
    let mag = pts.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    (step, mag)
}

/// Value range of a panel, padded by 5 %; a flat curve gets a unit band.
fn panel_range(traces: &[Trace]) -> (f64, f64) {
    let (mut lo, mut hi) = traces
        .iter()
        .flat_map(|t| t.values.iter())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &y| {
            (a.min(y), b.max(y))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        lo = -1.0;
        hi = 1.0;
    }
    if hi - lo < 1e-300 + 1e-12 * hi.abs() {
        lo -= 0.5 * (1.0 + lo.abs());
        hi += 0.5 * (1.0 + hi.abs());
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

const Y_LABELS: usize = 8;
const X_LABELS: usize = 10;

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    time: &[f64],
    panels: &[Panel],
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, ("sans-serif", 20)).map_err(err)?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    let (t0, t1) = (
        time.first().copied().unwrap_or(0.0),
        time.last().copied().unwrap_or(1.0),
    );
    let t1 = t1.max(t0 + 1e-12);
    let (xs, xm) = tick_step(t0, t1, X_LABELS);
    let x_fmt = |v: &f64| fmt_tick(*v, xs, xm);
    for (area, panel) in areas.iter().zip(panels.iter()) {
        let (lo, hi) = panel_range(&panel.traces);
        let (ys, ym) = tick_step(lo, hi, Y_LABELS);
        let y_fmt = |v: &f64| fmt_tick(*v, ys, ym);
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .x_label_area_size(28)
            .y_label_area_size(90)
            .caption(&panel.title, ("sans-serif", 14))
            .build_cartesian_2d(t0..t1, lo..hi)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_labels(X_LABELS)
            .y_labels(Y_LABELS)
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .x_desc(x_label)
            .y_desc(&panel.y_label)
            .draw()
            .map_err(err)?;
        for (k, tr) in panel.traces.iter().enumerate() {
            let colour = PALETTE[k % PALETTE.len()];
            let series = chart
                .draw_series(LineSeries::new(
                    time.iter().copied().zip(tr.values.iter().copied()),
                    colour.stroke_width(if panel.traces.len() > 1 { 2 } else { 1 }),
                ))
                .map_err(err)?;
            if panel.traces.len() > 1 {
                series.label(tr.name.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                });
            }
        }
        if panel.traces.len() > 1 {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK.mix(0.3))
                .position(SeriesLabelPosition::UpperRight)
                .label_font(("sans-serif", 12))
                .draw()
                .map_err(err)?;
        }
    }
    root.present().map_err(err)?;
    Ok(())
}

/// plotters draws text with a font registered at run time; Debian's
/// fonts-dejavu-core provides it (the README and .ci/run install it).
pub fn register_font() -> Result<(), CliError> {
    use std::sync::OnceLock;
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    let r = DONE.get_or_init(|| {
        let candidates = [
            "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
            "/usr/share/fonts/dejavu/DejaVuSans.ttf",
            "/usr/share/fonts/TTF/DejaVuSans.ttf",
            "/Library/Fonts/Arial.ttf",
            "C:\\Windows\\Fonts\\arial.ttf",
        ];
        for c in candidates {
            if let Ok(bytes) = std::fs::read(c) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                return plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
                    .map_err(|_| format!("the font {c} could not be read"));
            }
        }
        Err("no font found for plot labels; install Debian's fonts-dejavu-core".into())
    });
    r.clone().map_err(|message| CliError::Flag {
        flag: "--plot".into(),
        message,
    })
}

/// Root locus of a one-parameter sweep: eigenvalues in the complex plane
/// (colour from the first to the last parameter value), and frequency
/// against the parameter (unstable points red); `freq_label` names the
/// frequency the points carry.
pub fn root_locus(
    path: &Path,
    title: &str,
    param: &str,
    freq_label: &str,
    points: &[(f64, f64, f64, f64, bool)],
) -> Result<(), CliError> {
    // points: (param, re, im, freq_hz, stable)
    render!(path, (1000, 900), locus(title, param, freq_label, points))
}

fn bounds(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let pad = 0.05 * (hi - lo).max(1e-12 * (1.0 + hi.abs()));
    (lo - pad, hi + pad)
}

/// Blue (low) to red (high): the parameter's colour on a root locus.
fn param_colour(u: f64) -> RGBColor {
    let f = u.clamp(0.0, 1.0);
    RGBColor((255.0 * f) as u8, 0, (255.0 * (1.0 - f)) as u8)
}

/// Yellow (low) to red (high): the frequency of an unstable point on a stability map.
fn unstable_colour(u: f64) -> RGBColor {
    RGBColor(255, (200.0 * (1.0 - u.clamp(0.0, 1.0))) as u8, 0)
}

/// A vertical colour bar on `area`: `colour(u)`, u from 0 to 1, over the values `lo..hi`,
/// with ticks and `label` on its axis; the tick labels are [`fmt_tick`]'s unless `labels`
/// writes them (a logarithmic scale).
pub(crate) fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    (lo, hi): (f64, f64),
    label: &str,
    colour: &dyn Fn(f64) -> RGBColor,
    labels: Option<&dyn Fn(&f64) -> String>,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let hi = if hi > lo {
        hi
    } else {
        lo + 1e-12 * (1.0 + lo.abs())
    };
    let (step, mag) = tick_step(lo, hi, Y_LABELS);
    let ticks = |v: &f64| fmt_tick(*v, step, mag);
    let fmt: &dyn Fn(&f64) -> String = labels.unwrap_or(&ticks);
    let mut cb = ChartBuilder::on(area)
        .margin(10)
        .margin_top(30)
        .x_label_area_size(30)
        .y_label_area_size(88)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(err)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(Y_LABELS)
        .y_desc(label)
        .y_label_formatter(fmt)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 13))
        .draw()
        .map_err(err)?;
    let steps = 100;
    cb.draw_series((0..steps).map(|i| {
        let a = lo + (hi - lo) * i as f64 / steps as f64;
        let b = lo + (hi - lo) * (i + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            colour((i as f64 + 0.5) / steps as f64).filled(),
        )
    }))
    .map_err(err)?;
    Ok(())
}

fn locus<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    param: &str,
    freq_label: &str,
    pts: &[(f64, f64, f64, f64, bool)],
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, ("sans-serif", 20)).map_err(err)?;
    let (top, bottom) = root.split_vertically(450);
    let (top, bar) = top.split_horizontally(860);
    let (p0, p1) = bounds(pts.iter().map(|p| p.0));
    let unit = |v: f64| {
        if p1 > p0 {
            ((v - p0) / (p1 - p0)).clamp(0.0, 1.0)
        } else {
            0.0
        }
    };
    let (rx0, rx1) = bounds(pts.iter().map(|p| p.1));
    let (iy0, iy1) = bounds(pts.iter().map(|p| p.2));
    let (xs, xm) = tick_step(rx0, rx1, X_LABELS);
    let (ys, ym) = tick_step(iy0, iy1, Y_LABELS);
    let (fx, fy) = (
        |v: &f64| fmt_tick(*v, xs, xm),
        |v: &f64| fmt_tick(*v, ys, ym),
    );
    let mut c = ChartBuilder::on(&top)
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(80)
        .caption(
            format!("eigenvalues, coloured by {param}"),
            ("sans-serif", 14),
        )
        .build_cartesian_2d(rx0..rx1, iy0..iy1)
        .map_err(err)?;
    c.configure_mesh()
        .x_labels(X_LABELS)
        .y_labels(Y_LABELS)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .x_desc("Re λ [1/s]")
        .y_desc("Im λ [rad/s]")
        .draw()
        .map_err(err)?;
    c.draw_series(
        pts.iter()
            .map(|p| Circle::new((p.1, p.2), 2, param_colour(unit(p.0)).filled())),
    )
    .map_err(err)?;
    colour_bar(&bar, (p0, p1), param, &param_colour, None)?;
    let (f0, f1) = bounds(pts.iter().map(|p| p.3));
    let (xs, xm) = tick_step(p0, p1, X_LABELS);
    let (ys, ym) = tick_step(f0, f1, Y_LABELS);
    let (fx, fy) = (
        |v: &f64| fmt_tick(*v, xs, xm),
        |v: &f64| fmt_tick(*v, ys, ym),
    );
    let mut c2 = ChartBuilder::on(&bottom)
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(80)
        .caption("frequency (red: unstable)", ("sans-serif", 14))
        .build_cartesian_2d(p0..p1, f0..f1)
        .map_err(err)?;
    c2.configure_mesh()
        .x_labels(X_LABELS)
        .y_labels(Y_LABELS)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .x_desc(param)
        .y_desc(freq_label)
        .draw()
        .map_err(err)?;
    // unstable points last: a coalesced pair has both partners at one frequency, and the
    // stable one must not hide the unstable one
    c2.draw_series(
        pts.iter()
            .filter(|p| p.4)
            .map(|p| Circle::new((p.0, p.3), 2, BLUE.filled())),
    )
    .map_err(err)?;
    c2.draw_series(
        pts.iter()
            .filter(|p| !p.4)
            .map(|p| Circle::new((p.0, p.3), 2, RED.filled())),
    )
    .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// Two-parameter stability map: each grid point grey when stable, coloured
/// by the frequency of its most unstable mode when not.
pub fn stability_map(
    path: &Path,
    title: &str,
    names: (&str, &str),
    cells: &[(f64, f64, Option<f64>)],
) -> Result<(), CliError> {
    render!(path, (1000, 800), map(title, names, cells))
}

fn map<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    names: (&str, &str),
    cells: &[(f64, f64, Option<f64>)],
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let any_unstable = cells.iter().any(|c| c.2.is_some());
    let (main, bar) = if any_unstable {
        root.split_horizontally(860)
    } else {
        (root.clone(), root.margin(0, 0, 0, 0))
    };
    let (x0, x1) = bounds(cells.iter().map(|c| c.0));
    let (y0, y1) = bounds(cells.iter().map(|c| c.1));
    let (f0, f1) = bounds(cells.iter().filter_map(|c| c.2));
    let (xs, xm) = tick_step(x0, x1, X_LABELS);
    let (ys, ym) = tick_step(y0, y1, Y_LABELS);
    let (fx, fy) = (
        |v: &f64| fmt_tick(*v, xs, xm),
        |v: &f64| fmt_tick(*v, ys, ym),
    );
    let mut ch = ChartBuilder::on(&main)
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .caption(
            if any_unstable {
                format!("{title}: grey stable, colour: frequency of the most unstable mode")
            } else {
                format!("{title}: stable at every point")
            },
            ("sans-serif", 16),
        )
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    ch.configure_mesh()
        .x_labels(X_LABELS)
        .y_labels(Y_LABELS)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .x_desc(names.0)
        .y_desc(names.1)
        .draw()
        .map_err(err)?;
    let unit = |f: f64| {
        if f1 > f0 {
            ((f - f0) / (f1 - f0)).clamp(0.0, 1.0)
        } else {
            0.5
        }
    };
    ch.draw_series(cells.iter().map(|c| {
        let col = match c.2 {
            None => RGBColor(210, 210, 210),
            Some(f) => unstable_colour(unit(f)),
        };
        Circle::new((c.0, c.1), 3, col.filled())
    }))
    .map_err(err)?;
    if any_unstable {
        colour_bar(
            &bar,
            (f0, f1),
            "frequency of the most unstable mode [Hz]",
            &unstable_colour,
            None,
        )?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Variables sharing one panel: what `--plot-group a,b` asked for (each entry one group).
pub fn parse_groups(entries: &[String], names: &[String]) -> Result<Vec<Vec<usize>>, CliError> {
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for e in entries {
        let mut g = Vec::new();
        for v in e.split(',').map(str::trim).filter(|v| !v.is_empty()) {
            let Some(i) = names.iter().position(|n| n == v) else {
                return Err(CliError::Flag {
                    flag: format!("--plot-group {e}"),
                    message: format!(
                        "`{v}` is not a plotted variable; plotted: {}",
                        names.join(", ")
                    ),
                });
            };
            if groups.iter().flatten().chain(&g).any(|&j| j == i) {
                return Err(CliError::Flag {
                    flag: format!("--plot-group {e}"),
                    message: format!("`{v}` is already in a group"),
                });
            }
            g.push(i);
        }
        if !g.is_empty() {
            groups.push(g);
        }
    }
    Ok(groups)
}

/// Panels of a result: one per group (overlaid curves), one per other
/// variable, in the order of the variables; values in their display units,
/// the unit on the value axis. A group's variables must share a unit (a
/// panel has one value axis).
pub fn result_panels(
    names: &[String],
    columns: &[Vec<f64>],
    dim_of: &dyn Fn(&str) -> kirchhoff_netlist::Dimension,
    units: &crate::display::UnitChoice,
    groups: &[String],
) -> Result<Vec<Panel>, CliError> {
    units.check_vars(|v| names.iter().any(|n| n.as_str() == v))?;
    let groups = parse_groups(groups, names)?;
    let shown: Vec<crate::display::DisplayUnit> = names
        .iter()
        .map(|n| units.for_var(n, dim_of(n)))
        .collect::<Result<_, _>>()?;
    let mut panels = Vec::new();
    let mut done = vec![false; names.len()];
    for i in 0..names.len() {
        if done[i] {
            continue;
        }
        let members = groups
            .iter()
            .find(|g| g.contains(&i))
            .cloned()
            .unwrap_or_else(|| vec![i]);
        let unit = &shown[members[0]];
        if let Some(&j) = members.iter().find(|&&j| shown[j].name != unit.name) {
            let listed: Vec<&str> = members.iter().map(|&k| names[k].as_str()).collect();
            return Err(CliError::Flag {
                flag: format!("--plot-group {}", listed.join(",")),
                message: format!(
                    "`{}` is shown in {} and `{}` in {}: the curves of a panel share one value axis, so group variables of one dimension and one display unit",
                    names[members[0]], unit.name, names[j], shown[j].name
                ),
            });
        }
        let traces: Vec<Trace> = members
            .iter()
            .map(|&j| {
                done[j] = true;
                Trace {
                    name: names[j].clone(),
                    values: columns[j].iter().map(|&v| shown[j].show(v)).collect(),
                }
            })
            .collect();
        let listed: Vec<&str> = traces.iter().map(|t| t.name.as_str()).collect();
        let title = listed.join(", ");
        panels.push(Panel {
            y_label: format!(
                "{}{}",
                if listed.len() > 1 { "" } else { listed[0] },
                unit.bracket()
            )
            .trim()
            .to_string(),
            title,
            traces,
        });
    }
    Ok(panels)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue17_ticks_have_the_steps_precision_and_no_negative_zero() {
        // ticks 2e-6 apart around zero (a ±1e-5 signal): the old labels were 0.0 / -0.0
        let (step, mag) = tick_step(-1.05e-5, 1.05e-5, Y_LABELS);
        let labels: Vec<String> = (-5..=5)
            .map(|k| {
                fmt_tick(
                    k as f64 * step + if k == 0 { -1e-22 } else { 0.0 },
                    step,
                    mag,
                )
            })
            .collect();
        assert!(labels.contains(&"0".to_string()), "{labels:?}");
        assert!(labels.iter().all(|l| !l.starts_with("-0")), "{labels:?}");
        let distinct: std::collections::BTreeSet<&String> = labels.iter().collect();
        assert_eq!(distinct.len(), labels.len(), "{labels:?}");
        // decimals follow the step: 0.5 apart needs one, 0.25 … never occurs, 20 apart none
        assert_eq!(fmt_tick(1.5, 0.5, 3.0), "1.5");
        assert_eq!(fmt_tick(0.30000000000000004, 0.1, 1.0), "0.3");
        assert_eq!(fmt_tick(40.0, 20.0, 100.0), "40");
        assert_eq!(fmt_tick(-2e-6, 2e-6, 1e-5), "-2e-6");
        assert_eq!(fmt_tick(1.2e6, 2e5, 2e6), "1.2e6");
    }

    #[test]
    fn pages_are_numbered_from_the_second() {
        let p = Path::new("out/plot.png");
        assert_eq!(page_path(p, 0), Path::new("out/plot.png"));
        assert_eq!(page_path(p, 2), Path::new("out/plot-3.png"));
    }
}
