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
        let path: &std::path::Path = $path;
        let ext = path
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
                    message: format!("`{}` must end in .png or .svg", path.display()),
                })
            }
        };
        result.map_err(|message| $crate::CliError::Io {
            path: path.display().to_string(),
            message,
        })
    }};
}
pub(crate) use render;

pub fn time_plot(
    path: &Path,
    title: &str,
    time: &[f64],
    columns: &[(String, Vec<f64>)],
) -> Result<(), CliError> {
    xy_plot(path, title, "time [s]", time, columns)
}

/// Stacked panels of several series over one abscissa.
pub fn xy_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    time: &[f64],
    columns: &[(String, Vec<f64>)],
) -> Result<(), CliError> {
    let panels = columns.len().clamp(1, 8);
    let size = (1000, 220 * panels as u32 + 40);
    render!(
        path,
        size,
        draw(title, x_label, time, &columns[..panels.min(columns.len())])
    )
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    time: &[f64],
    columns: &[(String, Vec<f64>)],
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, ("sans-serif", 20)).map_err(err)?;
    let areas = root.split_evenly((columns.len().max(1), 1));
    let (t0, t1) = (
        time.first().copied().unwrap_or(0.0),
        time.last().copied().unwrap_or(1.0),
    );
    for (area, (name, ys)) in areas.iter().zip(columns.iter()) {
        let (mut lo, mut hi) = ys
            .iter()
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
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .x_label_area_size(28)
            .y_label_area_size(70)
            .caption(name, ("sans-serif", 14))
            .build_cartesian_2d(t0..t1.max(t0 + 1e-12), (lo - pad)..(hi + pad))
            .map_err(err)?;
        chart.configure_mesh().x_desc(x_label).draw().map_err(err)?;
        chart
            .draw_series(LineSeries::new(
                time.iter().copied().zip(ys.iter().copied()),
                &BLUE,
            ))
            .map_err(err)?;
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
    let (p0, p1) = bounds(pts.iter().map(|p| p.0));
    let colour = |v: f64| {
        let f = if p1 > p0 {
            ((v - p0) / (p1 - p0)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        RGBColor((255.0 * f) as u8, 0, (255.0 * (1.0 - f)) as u8)
    };
    let (rx0, rx1) = bounds(pts.iter().map(|p| p.1));
    let (iy0, iy1) = bounds(pts.iter().map(|p| p.2));
    let mut c = ChartBuilder::on(&top)
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(80)
        .caption(
            format!("eigenvalues (blue: low {param}, red: high)"),
            ("sans-serif", 14),
        )
        .build_cartesian_2d(rx0..rx1, iy0..iy1)
        .map_err(err)?;
    c.configure_mesh()
        .x_desc("Re λ [1/s]")
        .y_desc("Im λ [rad/s]")
        .draw()
        .map_err(err)?;
    c.draw_series(
        pts.iter()
            .map(|p| Circle::new((p.1, p.2), 2, colour(p.0).filled())),
    )
    .map_err(err)?;
    let (f0, f1) = bounds(pts.iter().map(|p| p.3));
    let mut c2 = ChartBuilder::on(&bottom)
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(80)
        .caption("frequency (red: unstable)", ("sans-serif", 14))
        .build_cartesian_2d(p0..p1, f0..f1)
        .map_err(err)?;
    c2.configure_mesh()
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
    render!(path, (900, 800), map(title, names, cells))
}

fn map<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    names: (&str, &str),
    cells: &[(f64, f64, Option<f64>)],
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let (x0, x1) = bounds(cells.iter().map(|c| c.0));
    let (y0, y1) = bounds(cells.iter().map(|c| c.1));
    let (f0, f1) = bounds(cells.iter().filter_map(|c| c.2));
    let mut ch = ChartBuilder::on(&root)
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .caption(
            if cells.iter().any(|c| c.2.is_some()) {
                format!("{title}: unstable region coloured by frequency ({f0:.1}–{f1:.1} Hz)")
            } else {
                format!("{title}: stable at every point")
            },
            ("sans-serif", 16),
        )
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    ch.configure_mesh()
        .x_desc(names.0)
        .y_desc(names.1)
        .draw()
        .map_err(err)?;
    ch.draw_series(cells.iter().map(|c| {
        let col = match c.2 {
            None => RGBColor(210, 210, 210),
            Some(f) => {
                let t = if f1 > f0 {
                    ((f - f0) / (f1 - f0)).clamp(0.0, 1.0)
                } else {
                    0.5
                };
                RGBColor(255, (200.0 * (1.0 - t)) as u8, 0)
            }
        };
        Circle::new((c.0, c.1), 3, col.filled())
    }))
    .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}
